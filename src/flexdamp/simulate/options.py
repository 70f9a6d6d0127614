"""Options of the built-in integration methods (frozen dataclasses that validate themselves).

One class per method of :data:`flexdamp.simulate.methods.METHODS`; each field has a
default except where the method cannot choose one (RK2's step). Out-of-range values give
one-line ``ValueError``s naming ``options.<field>`` and the allowed range.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

__all__ = ["ExactOptions", "RK2Options", "RadauOptions", "positive_number"]


def positive_number(name: str, value: Any, unit: str, *, optional: bool = False, what: str = "") -> float | None:
    """``value`` as a float if it is a finite number > 0 (or ``None`` when ``optional``),
    else ``ValueError`` naming ``options.<name>`` and the allowed range."""
    if value is None and optional:
        return None
    if isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value) and value > 0:
        return float(value)
    allowed = f"{'None (' + what + ') or ' if optional else ''}a finite number > 0 {unit}".rstrip()
    raise ValueError(f"options.{name}: must be {allowed}, got {value!r}")


@dataclass(frozen=True)
class ExactOptions:
    """Options of the exact engine (``method="exact"``): piecewise matrix-exponential
    propagation, exact within each saturation pattern (the stiff motor pole costs nothing).

    Parameters
    ----------
    switch_step : float or None
        Base step (s) at which saturation switches are looked for (the commands are
        checked at each step's end and along their cubic Hermite interpolant). ``None``
        (default): adaptive, from the lightly damped modes that still move the commands by
        more than 1e-4 V_max, coarsening as they decay (never past ``out_dt``). Was
        ``simulate(..., dt=)`` with the exact integrator.
    levels : int
        Dyadic refinements of the base step used to locate a switch, 1 to 40: a switch
        is placed within ``switch_step 2^-levels``. 16 puts the study's indices within
        ~1e-11 of 30 levels (measured) at two thirds of the cost.
    cache_mb : float
        Memory (MiB, > 0) the engine may keep for propagators and integral matrices
        (least recently used evicted and rebuilt when needed). Only large models with many
        saturation patterns reach it: a 206-state run uses it all and runs ~1.4x faster
        with 512.
    """

    switch_step: float | None = None
    levels: int = 16
    cache_mb: float = 128.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "switch_step", positive_number("switch_step", self.switch_step, "s", optional=True,
                                                  what="adaptive"))
        if not (isinstance(self.levels, numbers.Integral) and not isinstance(self.levels, bool)
                and 1 <= self.levels <= 40):
            raise ValueError(f"options.levels: must be an integer from 1 to 40, got {self.levels!r}")
        set_(self, "levels", int(self.levels))
        set_(self, "cache_mb", positive_number("cache_mb", self.cache_mb, "MiB"))


@dataclass(frozen=True)
class RK2Options:
    """Options of ``method="rk2"``: Heun's method (explicit second-order Runge-Kutta) with a
    fixed step, like the study's ACSL runs.

    Parameters
    ----------
    step : float
        The fixed step (s), > 0; required. Explicit, so it must resolve the motor pole:
        above ``2 / |lambda|_max`` the run is refused. Was ``simulate(..., dt=)`` with the
        RK2 integrator.
    """

    step: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "step", positive_number("step", self.step, "s"))


#: The smallest relative tolerance SciPy's Radau keeps (100 eps; below, it warns and uses this).
RTOL_MIN = 100 * 2.220446049250313e-16  # 100 * numpy.finfo(float).eps


@dataclass(frozen=True)
class RadauOptions:
    """Options of ``method="radau"``: SciPy's ``solve_ivp(method="Radau")`` with the analytic
    Jacobian, on the state augmented with the index integrands.

    Parameters
    ----------
    rtol : float
        Relative tolerance, in ``[RTOL_MIN, 1)`` (``RTOL_MIN = 100 eps``, SciPy's floor); the absolute tolerance is ``rtol`` times the scale
        of each initial state (at least 1e-3 of the largest).
    handover : bool
        A run with hardware limits (current limit, end stops) hands over to the exact engine once
        its state is inside the unsaturated loop's invariant ellipsoid (no limit can act again;
        ``flexdamp.simulate.ode._Handover``); ``False``: Radau to the end.
    """

    rtol: float = 1e-10
    handover: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.handover, bool):
            raise ValueError(f"options.handover: must be true or false, got {self.handover!r}")
        r = self.rtol
        if not (isinstance(r, numbers.Real) and not isinstance(r, bool) and RTOL_MIN <= r < 1):
            raise ValueError(f"options.rtol: must be a number in [{RTOL_MIN:.3g}, 1) (SciPy raises a smaller "
                             f"one to 100 eps), got {r!r}")
        object.__setattr__(self, "rtol", float(r))
