"""Every dotted ``flexdamp.`` name the documentation quotes resolves: a module, or an attribute of one.

A renamed or moved function leaves a stale name in README.md, ARCHITECTURE.md or docs/ that a user
would copy; this test finds it (it found ``flexdamp.simulate.sampled_margin``, which is
``flexdamp.simulate.sampled.sampled_margin``).
"""

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", ROOT / "ARCHITECTURE.md", *sorted((ROOT / "docs").rglob("*.md"))]
NAME = re.compile(r"`(flexdamp(?:\.[A-Za-z_][A-Za-z0-9_]*)+)")


def _names() -> list[tuple[str, str]]:
    found = {}
    for path in DOCS:
        for name in NAME.findall(path.read_text(encoding="utf-8")):
            found.setdefault(name, path.relative_to(ROOT).as_posix())
    return sorted(found.items())


def _resolves(name: str) -> bool:
    parts = name.split(".")
    for k in range(len(parts), 0, -1):  # the longest importable module, then attributes below it
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        try:
            for attr in parts[k:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return False
        return True
    return False


def test_the_docs_quote_names():
    assert len(_names()) > 20  # the pattern finds them (a test of the test)


@pytest.mark.parametrize("name, where", _names())
def test_quoted_name_resolves(name, where):
    assert _resolves(name), f"{where} quotes {name}, which does not resolve"


def test_a_stale_name_is_caught():
    assert not _resolves("flexdamp.simulate.sampled_margin")
    assert _resolves("flexdamp.simulate.sampled.sampled_margin")
