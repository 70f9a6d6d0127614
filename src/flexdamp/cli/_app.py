"""The shared Typer app, input parsing helpers and options of the ``flexdamp`` CLI.

Bad input of any kind ends with ONE line ``error: <field>: <message>`` on stderr
and exit status 2, never a traceback; results computed before the error are
still written.
"""

from __future__ import annotations

import math
import os
import re
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Optional

import typer
from rich.console import Console

try:  # newer typer vendors click and raises its own copies of click's exceptions
    from typer._click import exceptions as clickexc
except ImportError:  # pragma: no cover - older typer depends on click
    from click import exceptions as clickexc  # noqa: F401 (re-exported: cli/__init__ imports it from here)
__all__ = ["app", "InputError", "ScenarioOpt", "JobsOpt", "DEFAULT_OUT"]

app = typer.Typer(
    add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
    rich_markup_mode=None,  # help texts are plain: their [brackets] (TOML tables, extras) are shown
    help="Compare actuators for vibration control of a flexible beam (Clark's planar comparison).",
)

DEFAULT_OUT = Path("flexdamp-out")
_FIELD = re.compile(r"^[\w.\[\]\-]+( [\w.\[\]\-/]+){0,2}: ")  # a field, or where in a file: "cases[0] x grid[0]: "


class InputError(ValueError):
    """Bad command-line input: ``field: message``."""


def _console() -> Console:
    # rich defaults to 80 columns off a terminal, which folds the wide comparison table;
    # no markup: messages and table cells show their [brackets] (extras, TOML tables, ids)
    # (COLUMNS, when set, is the width either way)
    return Console(width=None if sys.stdout.isatty() or os.environ.get("COLUMNS") else 200, markup=False)


def _note(text: str) -> None:
    """A note on how a command runs (not a result): on stderr, so a pipe of stdout carries results only."""
    # piped: the width COLUMNS asks for, else long lines (a log keeps a note on one line)
    wide = sys.stderr.isatty() or os.environ.get("COLUMNS")
    Console(stderr=True, markup=False, width=None if wide else 200).print(text)


def _nodes(text: Optional[str]) -> Optional[list[int]]:
    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    if not all(re.fullmatch(r"[+-]?\d+", p) for p in parts):  # a sign parses: the range check names it
        raise InputError(f"nodes: expected comma-separated integers such as 2,3,4, no empty entries "
                         f"(got {text!r})")
    return [int(p) for p in parts]


def _beam_node(text: str, field: str, n_elements: int | None = None, boundary: str = "clamped") -> int | str:
    """A beam node number or ``"tip"`` from the command line: ``1 .. n_elements`` on a clamped beam (the
    root is held: a load there reaches nothing), ``0 .. n_elements`` on a free-floating one."""
    if text.strip().lower() == "tip":
        return "tip"
    if not text.strip().isdigit():
        raise InputError(f"{field}: expected a beam node number or 'tip' (got {text!r})")
    k = int(text)
    if n_elements is not None:
        low = 0 if boundary == "free" else 1
        if k == 0 and low == 1:
            raise InputError(f"{field}: node 0 is clamped to the ground (beam.boundary = \"clamped\"); must be a "
                             f"beam node in [1, {n_elements}] or 'tip' (got 0)")
        if k > n_elements:
            raise InputError(f"{field}: must be a beam node in [{low}, {n_elements}] or 'tip' (got {k})")
    return k


def _vmax(text: Optional[str]) -> Optional[float]:
    if text is None:
        return None
    if text.strip().lower() in ("none", "inf"):
        return math.inf
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    from ..scenario.params import MAGNITUDE

    if not MAGNITUDE[0] <= v <= MAGNITUDE[1]:  # the scenario's range of every physical value
        raise InputError(f"vmax: must be a number in [{MAGNITUDE[0]:.0e}, {MAGNITUDE[1]:.0e}] V or 'none' "
                         f"(got {text!r})")
    return v


def _positive(name: str, value: Optional[float], unit: str) -> Optional[float]:
    if value is not None and not (value > 0 and math.isfinite(value)):
        raise InputError(f"{name}: must be a finite number > 0 {unit} (got {value})")
    return value


def _controller(name: Optional[str], field: str = "controller") -> Optional[str]:
    """``name`` if it is a registered controller (or ``None``: the scenario's)."""
    from ..control import check_controller

    return None if name is None else check_controller(name, field)


def _full_state(name: Optional[str], field: str = "controller") -> Optional[str]:
    """``name`` if it is a registered full-state controller (or ``None``), for the commands that read
    the gain ``K`` itself (place, export, study)."""
    from ..control import check_full_state

    return None if name is None else check_full_state(name, field)


def _scenario(path: Optional[Path], integrator: Optional[str] = None, dt: Optional[float] = None):
    """The scenario at ``path`` (default the built-in one). A file whose integrator needs a step it does not
    give (``integrator = "rk2"`` without ``dt``) loads when the command line supplies what it lacks
    (``--dt``, or another ``--integrator``): those then take the file's place."""
    from ..scenario import ScenarioError, load_scenario

    try:
        return load_scenario(path)
    except ScenarioError as exc:
        if (integrator is None and dt is None) or not str(exc).startswith("simulation.dt:"):
            raise
        given = {k: v for k, v in (("integrator", integrator), ("dt", dt)) if v is not None}
        try:
            return load_scenario(path, {"simulation": given})
        except ScenarioError:
            raise exc from None


def _method_options(sc, integrator: Optional[str], dt: Optional[float]) -> tuple[Optional[str], Optional[dict]]:
    """``--integrator`` and ``--dt`` as ``simulate``'s ``method`` and ``options`` (``None``: the
    scenario's). ``--dt`` is the step of the method run: the exact engine's switch-detection
    step (``switch_step``) or RK2's fixed step (``step``), :data:`flexdamp.scenario.DT_OPTION`."""
    from ..scenario import dt_options
    from ..simulate import INTEGRATORS

    if integrator is not None and integrator not in INTEGRATORS:
        raise InputError(f"integrator: must be one of {', '.join(INTEGRATORS)} (got {integrator!r})")
    _positive("dt", dt, "s")
    if dt is not None and dt > sc.simulation.t_max.value:
        raise InputError(f"dt: must be at most the run's time limit simulation.t_max = {sc.simulation.t_max.value:g} s "
                         f"(got {dt:g})")
    method = integrator or sc.simulation.integrator.value
    scenario_step = sc.simulation.dt is not None and method == sc.simulation.integrator.value
    if method == "rk2" and dt is None and not scenario_step:
        raise InputError("dt: the rk2 integrator needs --dt (s)")
    return integrator, (dt_options(method, dt, field="dt") if dt is not None else None)


@contextmanager
def _dt_named(sc, integrator: Optional[str]) -> Iterator[None]:
    """Errors about the step option that ``--dt`` (or the scenario's ``dt``) set name ``dt``."""
    from ..scenario import DT_OPTION

    prefix = f"options.{DT_OPTION.get(integrator or sc.simulation.integrator.value)}: "
    try:
        yield
    except ValueError as exc:
        if str(exc).startswith(prefix):
            raise InputError("dt: " + str(exc)[len(prefix):]) from None
        raise


ScenarioOpt = typer.Option(None, "--scenario", "-s", help="Scenario TOML overriding the default (any subset).")

#: ``-j`` of every command that runs on local processes (``--workers``: place's and sweep's former name).
JobsOpt = typer.Option(None, "--jobs", "-j", "--workers",
                       help="Local processes (default 2 on a machine with 2 cores or more).")


def _jobs(jobs: Optional[int]) -> int:
    """The local processes ``--jobs`` asks for (default :func:`flexdamp.study.parallel.default_jobs`), checked."""
    from ..study.parallel import default_jobs

    if jobs is not None and jobs < 1:
        raise InputError(f"jobs: must be >= 1 (got {jobs})")
    cores = os.cpu_count() or 1
    if jobs is not None and jobs > cores:
        _note(f"note: jobs: {jobs} processes share this machine's {cores} cores (no faster than {cores}; the "
              "search or sweep starts at most as many as it has tasks)")
    return jobs or default_jobs()
