"""The integration methods :func:`~flexdamp.simulate.simulate` can run, each with its own options.

:data:`METHODS` maps a method's name to a :class:`Method`: its options class (a frozen
dataclass that validates itself) and its runner. Every runner has one signature::

    run(loop, x0, options, *, t_max, energy_tol, t_record, out_dt, power_split, progress=None) -> SimulationResult

(``progress(t, t_max)``, s, reports how far the run is; it must not change the stepping) so adding an integrator is one new module (its options class and runner) and one entry
in :data:`METHODS`; :func:`~flexdamp.simulate.simulate` needs no change. A method that adds
``loop.forcing(t)`` to the state derivative (an external step or noise) says so with
``forcing=True``.

The built-in methods' options classes are in :mod:`.options`. The exact engine
(:mod:`.exact`) keeps its own keyword signature; :func:`run_exact_method` adapts
:class:`ExactOptions` to it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Callable

from numpy.typing import NDArray

from .exact import run_exact
from .loop import ClosedLoop
from .ode import run_radau, run_rk2
from .options import ExactOptions, RadauOptions, RK2Options
from .result import SimulationResult

__all__ = ["Method", "METHODS", "ExactOptions", "RK2Options", "RadauOptions", "make_options", "resolve",
           "run_exact_method"]


def run_exact_method(loop: ClosedLoop, x0: NDArray, options: ExactOptions, *, t_max: float, energy_tol: float,
                     t_record: float, out_dt: float, power_split: bool,
                     progress: Callable[[float, float], None] | None = None) -> SimulationResult:
    """The exact engine (:func:`.exact.run_exact`) with :class:`ExactOptions`."""
    return run_exact(loop, x0, t_max=t_max, energy_tol=energy_tol, t_record=t_record, out_dt=out_dt,
                     h=options.switch_step, levels=options.levels, power_split=power_split,
                     store_bytes=options.cache_mb * 2**20, progress=progress)


Runner = Callable[..., SimulationResult]


@dataclass(frozen=True)
class Method:
    """A registered integration method: its options class and its runner
    ``run(loop, x0, options, *, t_max, energy_tol, t_record, out_dt, power_split)``."""

    name: str
    options: type
    run: Runner
    #: Whether the runner integrates an external input ``loop.forcing`` (a step or noise disturbance).
    forcing: bool = False

    @property
    def fields(self) -> tuple[str, ...]:
        """The names of the method's options."""
        return tuple(f.name for f in dataclasses.fields(self.options))


#: The registered methods, by name (the first is the default).
METHODS: Mapping[str, Method] = MappingProxyType({m.name: m for m in (
    Method("exact", ExactOptions, run_exact_method),
    Method("rk2", RK2Options, run_rk2, forcing=True),
    Method("radau", RadauOptions, run_radau, forcing=True),
)})


def make_options(method: str, options: Any = None) -> Any:
    """``method``'s options object from ``options``: ``None`` (every default), an instance of
    the method's options class, or a dict of its fields.

    Raises ``ValueError`` (one line, naming the field) for an unknown method, an option the
    method does not have, a missing required option, an options object of another method,
    or a value out of range.
    """
    return resolve(method, options)[1]


def resolve(method: str, options: Any = None) -> tuple[Method, Any]:
    """The registered :class:`Method` named ``method`` and its options object (see :func:`make_options`)."""
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    m = METHODS[method]
    its = f"its options: {', '.join(m.fields)}" if m.fields else "it has no options"
    if options is None:
        options = {}
    if isinstance(options, m.options):
        return m, options
    if isinstance(options, Mapping):
        for key in options:
            if key not in m.fields:
                raise ValueError(f"options.{key}: not an option of method {method!r}; {its}")
        for f in dataclasses.fields(m.options):
            if f.name not in options and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ValueError(f"options.{f.name}: required by method {method!r} (no default); {its}")
        return m, m.options(**options)
    for other in METHODS.values():
        if isinstance(options, other.options):
            raise ValueError(f"options: {type(options).__name__} is for method {other.name!r}, not {method!r}; "
                             f"use {m.options.__name__} or a dict ({its})")
    raise ValueError(f"options: expected {m.options.__name__} or a dict of its fields ({its}), "
                     f"got {type(options).__name__}")
