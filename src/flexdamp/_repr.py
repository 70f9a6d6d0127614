"""Short text and HTML summaries for notebooks (never a matrix dump)."""

from __future__ import annotations

from html import escape
from typing import Iterable


def fmt(v: object) -> str:
    """A number to 4 significant digits, anything else as text."""
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, (int, float)) or hasattr(v, "__float__"):
        try:
            f = float(v)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            return str(v)
        return f"{int(f)}" if f.is_integer() and abs(f) < 1e6 else f"{f:.4g}"
    return str(v)


def html_table(title: str, rows: Iterable[tuple[str, object]]) -> str:
    """A two-column table with a caption."""
    body = "".join(f"<tr><th style='text-align:left'>{escape(k)}</th><td style='text-align:left'>{escape(fmt(v))}</td></tr>"
                   for k, v in rows)
    return f"<table><caption style='text-align:left'><b>{escape(title)}</b></caption>{body}</table>"


def text_line(title: str, rows: Iterable[tuple[str, object]]) -> str:
    """``Title(k=v, ...)`` on one line."""
    return f"{title}(" + ", ".join(f"{k}={fmt(v)}" for k, v in rows) + ")"
