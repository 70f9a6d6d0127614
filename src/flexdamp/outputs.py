"""Output files: one check of an output folder or file before any work, one atomic writer.

Every file flexdamp writes (CSV, JSON, Parquet, reports, PNG, exports, sweep parts) goes
through :func:`atomic_path`: it is written to a temporary file in the same folder and
renamed over the target (``os.replace``), so a target is either the previous complete
file or the new complete file, never a torn one (a full disk, a kill, Ctrl-C).
:func:`check_out_dir` and :func:`check_out_file` run before any computation, so a file
where a folder is wanted, an unwritable or unreachable path fails at once, not after the
work. Errors are :class:`OutputError` lines ``<option>: <message>`` (``out: ...``). Inside
:func:`tidy_on_failure` (the CLI's commands), a folder that the check created and that is still
empty when the command fails is removed again: bad input found later leaves no empty folder.

Used by every layer that writes (study, explore, cli); imports nothing of flexdamp.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import tempfile
from pathlib import Path
from typing import Iterator

__all__ = ["OutputError", "atomic_path", "write_text", "write_bytes", "check_out_dir", "check_out_file",
           "tidy_on_failure"]

#: The folders :func:`check_out_dir` created inside the innermost :func:`tidy_on_failure` (``None``
#: outside one): a context variable, so each command (and each thread) keeps its own list.
_CREATED: contextvars.ContextVar[list[Path] | None] = contextvars.ContextVar("flexdamp_created_folders",
                                                                               default=None)


class OutputError(ValueError):
    """An output path that cannot be written: ``<option>: <message>`` on one line."""


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


@contextlib.contextmanager
def atomic_path(path: str | Path, field: str = "out") -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, so writers that infer the format from it
    work) that replaces ``path`` when the block ends normally; removed when it does not.

    An ``OSError`` while writing (no space left, permissions) becomes an :class:`OutputError`
    naming ``field``; the previous ``path``, if any, is untouched.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OutputError(f"{field}: cannot write {path} ({_reason(exc)})") from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text(path: str | Path, text: str, field: str = "out") -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; ``path``."""
    with atomic_path(path, field) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | Path, data: bytes, field: str = "out") -> Path:
    """Write ``data`` to ``path`` atomically; ``path``."""
    with atomic_path(path, field) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def check_out_dir(path: str | Path, field: str = "out") -> Path:
    """Create the output folder ``path`` if needed and check that files can be written in it.

    Raises :class:`OutputError` ``<field>: ...`` when ``path`` or one of its parents is a
    file, when it cannot be created (unreachable, read-only) or written into.
    """
    p = Path(path)
    try:
        if p.exists() and not p.is_dir():
            raise OutputError(f"{field}: {p} is a file, not a folder")
        anc = p
        while not anc.exists() and anc != anc.parent:
            anc = anc.parent
    except OSError as exc:  # e.g. a name too long to look up
        raise OutputError(f"{field}: cannot create folder {p} ({_reason(exc)})") from None
    if anc.exists() and not anc.is_dir():
        raise OutputError(f"{field}: cannot create folder {p}: {anc} is a file")
    # the folders this call may create, deepest first: each step of the path as written (not '..'), judged
    # by its normalised form ('new/../old' creates 'new', never counts 'old' as new)
    chain = [q for q in (p.absolute(), *p.absolute().parents) if q.name not in ("..", ".")]
    existed = {q: os.path.isdir(os.path.normpath(q)) for q in chain}
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{field}: cannot create folder {p} ({_reason(exc)})") from None
    finally:  # those made, also when a deeper one failed (a name too long)
        created = _CREATED.get()
        if created is not None:
            created.extend(q for q in chain if not existed[q] and os.path.isdir(q))  # (never raises)
    try:
        fd, probe = tempfile.mkstemp(dir=p, prefix=".flexdamp-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{field}: cannot write into folder {p} ({_reason(exc)})") from None
    return p


@contextlib.contextmanager
def tidy_on_failure() -> Iterator[None]:
    """Remove the folders :func:`check_out_dir` created in this block if the block fails and they
    are still empty (deepest first; a folder holding anything, a result or a user's file, stays)."""
    created: list[Path] = []
    token = _CREATED.set(created)
    try:
        yield
    except BaseException:
        for q in sorted(created, key=lambda q: len(q.parts), reverse=True):  # (absolute: check_out_dir's chain)
            with contextlib.suppress(OSError):
                q.rmdir()  # only an empty folder goes
        raise
    finally:
        _CREATED.reset(token)


def check_out_file(path: str | Path, field: str = "out") -> Path:
    """Check that the file ``path`` can be written (its folder is created if needed)."""
    p = Path(path)
    if p.is_dir():
        raise OutputError(f"{field}: {p} is a folder, not a file")
    check_out_dir(p.parent if str(p.parent) else Path("."), field)
    return p
