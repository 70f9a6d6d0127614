"""The ``flexdamp`` command line.

Each command group lives in its own module and registers on the shared app; every
command's progress display comes from :mod:`flexdamp.cli.progress`. The CLI may import
every layer; nothing imports it.
Bad input of any kind ends with ONE line ``error: <field>: <message>`` on stderr
and exit status 2, never a traceback; results computed before the error are
still written.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
import threading

import typer

from ._app import _FIELD, InputError, app, clickexc
from ..outputs import tidy_on_failure
from . import core  # noqa: F401,E402  (importing registers the commands)
from . import beyond  # noqa: F401,E402  (place, sweep, export)
from . import study_cmd  # noqa: F401,E402  (study)
from . import calibrate_cmd  # noqa: F401,E402  (calibrate)
from . import frequency_cmd  # noqa: F401,E402  (frequency)
from . import truss_cmd  # noqa: F401,E402  (truss)
from . import rates_cmd  # noqa: F401,E402  (rates)

__all__ = ["app", "main", "InputError"]


def _one_line(field: str, message: str) -> str:
    message = " ".join(str(message).split())
    return f"error: {field}: {message}" if field else f"error: {message}"


def _describe(exc: BaseException) -> str:
    msg = " ".join(str(exc).split()) or type(exc).__name__
    if _FIELD.match(msg):
        return _one_line("", msg)
    return _one_line("input", msg)


def _typed(opts: list[str], argv: list[str] | None) -> tuple[str | None, str | None]:
    """The option of ``opts`` the command line used (an alias as typed) and the value given to it: the last
    one where it is given twice, as click takes it."""
    args, found = list(argv or []), (None, None)
    for i, a in enumerate(args):
        for o in opts:
            if a == o:
                found = o, args[i + 1] if i + 1 < len(args) else None
            elif a.startswith(o + "="):
                found = o, a[len(o) + 1:]
    return found


_KINDS = (("integer", "an integer"), ("number", "a number"), ("float", "a number"), ("boolean", "true or false"))


def _kind_wanted(message: str) -> str:
    """``"must be an integer"`` for the parser's "Input should be a valid integer, unable to parse..." (typer)
    or "'x' is not a valid integer." (click): the field's own words; another message as it is."""
    for word, words in _KINDS:
        if re.search(rf"(should be|is not) a valid {word}\b", message):
            return f"must be {words}"
    return message.rstrip(".")


def _usage(exc: clickexc.UsageError, argv: list[str] | None = None) -> str:
    param = getattr(exc, "param", None)
    hint = None
    if param is not None:
        opts = getattr(param, "opts", None) or [param.name]
        used, value = _typed(list(opts), argv)
        longs = [o for o in opts if o.startswith("--")] or list(opts)
        hint = (used if used and used.startswith("--") else longs[0]).lstrip("-")  # an alias as typed
        if isinstance(exc, clickexc.BadParameter) and value is not None:  # say what was given
            return _one_line(hint, f"{_kind_wanted(exc.message)} (got {value!r})")
    elif isinstance(exc, clickexc.NoSuchOption):
        hint = exc.option_name.lstrip("-")
        return _one_line(hint, "no such option" + (f"; did you mean {', '.join(exc.possibilities)}?"
                                                   if exc.possibilities else ""))
    if isinstance(exc, clickexc.MissingParameter):
        return _one_line(hint or "usage", "missing (required)")
    msg = exc.message if isinstance(exc, clickexc.BadParameter) else exc.format_message()
    m = re.match(r"No such command '(.*)'", msg)
    if m:
        return _one_line("command", f"no such command {m.group(1)!r}; see flexdamp --help")
    return _one_line(hint or "usage", msg)


def _blas_threads():
    """Limit BLAS threads for the run (``FLEXDAMP_BLAS_THREADS``, default 1).

    The study's matrices are small (tens of states): multi-threaded BLAS makes
    SciPy's ``expm`` several times slower on them (on a loaded 2-core machine a 23-square
    ``expm`` took 22 ms with 2 threads, 0.3 ms with 1). NumPy and SciPy each ship their own
    OpenBLAS, loaded on first import: in a fresh process (the CLI's) neither is loaded yet,
    so the limit goes in the environment, where every build and every worker process reads
    it; where they are loaded (``main`` called in-process) both are limited in place.
    """
    from threadpoolctl import threadpool_limits

    value = os.environ.get("FLEXDAMP_BLAS_THREADS", "1")
    try:
        limit = None if value.strip().lower() in ("", "default", "none") else int(value)
    except ValueError:
        limit = 0
    if limit is not None and not 1 <= limit <= 4096:
        raise InputError(f"FLEXDAMP_BLAS_THREADS: must be an integer in [1, 4096] or 'default' (got {value!r})")
    if limit is None:
        return contextlib.nullcontext()
    if "numpy" not in sys.modules:
        for var in _BLAS_ENV:
            os.environ[var] = str(limit)
        return contextlib.nullcontext()
    import scipy.linalg  # noqa: F401  (loads SciPy's own OpenBLAS, so that the limit reaches it too)
    return threadpool_limits(limits=limit, user_api="blas")


#: The thread-count variables of the BLAS builds NumPy and SciPy come with (OpenBLAS, MKL, OpenMP).
_BLAS_ENV = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


class Stopped(BaseException):
    """Ctrl-C or SIGTERM: raised from the signal handler so that every ``finally`` runs (pools
    end their workers, sweeps and studies write what they finished). A ``BaseException`` that
    is not ``KeyboardInterrupt``: neither click nor typer nor ``except Exception`` swallows it."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _stop(signum, frame) -> None:
    raise Stopped(signum)


@contextlib.contextmanager
def _signals():
    """SIGINT and SIGTERM end the command through :class:`Stopped` (main thread only), then the
    previous handlers come back (``main`` is also called in-process, by tests)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


class _Held:
    ok = False


@contextlib.contextmanager
def _held_warnings():
    """Numerical warnings (overflow, LAPACK) are held back: after an error its one line says
    what went wrong and they are dropped; after a success each distinct one is shown once,
    one line ``warning: <category>: <message>``."""
    import warnings

    held = _Held()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        yield held
    if held.ok:
        seen = set()
        for w in caught:
            line = f"warning: {w.category.__name__}: {' '.join(str(w.message).split())}"
            if line not in seen:
                seen.add(line)
                print(line, file=sys.stderr)


_STOP_MESSAGE = {signal.SIGINT: ("error: interrupted", 130), signal.SIGTERM: ("error: terminated", 143)}


#: The options that name a file or folder, by the field their errors name: an empty value (an unset shell
#: variable) would otherwise be the current folder, and a command would write its files there
_PATH_OPTIONS = {"-o": "out", "--out": "out", "-s": "scenario", "--scenario": "scenario", "--compare-to": "compare-to"}


def _empty_path(argv: list[str]) -> str | None:
    """The field of the first path option given an empty value in ``argv`` (``-o ""``, ``--out=``), if any."""
    for i, arg in enumerate(argv):
        name, eq, value = arg.partition("=")
        if name in _PATH_OPTIONS and (not value.strip() if eq else i + 1 < len(argv) and not argv[i + 1].strip()):
            return _PATH_OPTIONS[name]
    return None


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0; 2 for bad input; 1 for an internal error;
    130 after Ctrl-C, 143 after SIGTERM, each with one ``error:`` line)."""
    empty = _empty_path(sys.argv[1:] if argv is None else argv)
    if empty is not None:
        print(f"error: {empty}: an empty path; name a file or folder (a '.' for the current one)", file=sys.stderr)
        return 2
    command = typer.main.get_command(app)
    try:
        with _signals(), _held_warnings() as held:
            with _blas_threads(), tidy_on_failure():
                rc = command.main(args=argv, prog_name="flexdamp", standalone_mode=False)
            held.ok = True
        if rc == 130:  # typer turns a KeyboardInterrupt into Exit(130), silently
            print("error: interrupted", file=sys.stderr)
        return rc if isinstance(rc, int) else 0
    except Stopped as exc:
        message, rc = _STOP_MESSAGE.get(exc.signum, ("error: interrupted", 130))
        print(message, file=sys.stderr)
        return rc
    except clickexc.UsageError as exc:
        if type(exc).__name__ == "NoArgsIsHelpError" and exc.ctx is not None:
            print(exc.ctx.get_help())  # bare `flexdamp` (or a bare group): the help, status 2 as click does
            return 2
        print(_usage(exc, sys.argv[1:] if argv is None else argv), file=sys.stderr)
        return 2
    except (typer.Abort, KeyboardInterrupt):
        print("error: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a file or folder the user named
        print(_describe(exc), file=sys.stderr)
        return 2
    except (ValueError, ArithmeticError, KeyError) as exc:
        msg = " ".join(str(exc).split())
        if _FIELD.match(msg) or (isinstance(exc, ArithmeticError) and msg):
            print(_describe(exc), file=sys.stderr)  # bad input names its field (one line, status 2)
            return 2
        # a ValueError or KeyError naming no field is a bug, not bad input: said as one (status 1), traceback if asked
        if os.environ.get("FLEXDAMP_DEBUG"):
            raise
        print(_one_line("internal", f"{type(exc).__name__}: {msg or type(exc).__name__} (set FLEXDAMP_DEBUG=1 "
                                    "for the traceback)"), file=sys.stderr)
        return 1
    except Exception as exc:  # a bug, not bad input: still one line unless asked for the traceback
        if os.environ.get("FLEXDAMP_DEBUG"):
            raise
        print(_one_line("internal", f"{type(exc).__name__}: {exc} (set FLEXDAMP_DEBUG=1 for the traceback)"),
              file=sys.stderr)
        return 1
