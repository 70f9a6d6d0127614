"""Where a motor enters or leaves saturation: the region checks of the exact integrator.

A step stays in its region if the commanded voltage does, checked at the step's end and
along the cubic Hermite interpolant of the command (exact end values and slopes); the
switch-detection step is chosen so that this interpolation errs by at most
``SWITCH_TOL * V_max`` (:func:`content_step`). A step that fails the check is followed by the
steps its interpolant says stop short of the switch (:func:`descent`), the last stretch as a
Taylor piece where it is short enough (:func:`approach`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..loop import ClosedLoop
from . import kernels
from .grid import TimeGrid
from .probe import ProbeLayout

__all__ = ["default_step", "content_step", "base_level", "measured_coarsening", "region_bounds", "stays", "descent",
           "approach", "first_exit", "SWITCH_TOL"]

_BITS = 8  # a failed step's interpolant is sampled at 2^_BITS points to say where it leaves its region
SWITCH_TOL = 1e-4  # a mode moving the command by less than this fraction of V_max need not be resolved


def default_step(loop: ClosedLoop, out_dt: float) -> float:
    """About 12 steps per period of the fastest lightly damped (zeta < 0.5) oscillation: the
    worst-case switch-detection step (a fixed reference; runs adapt with :func:`content_step`)."""
    w = loop.fastest_light_oscillation
    return min(out_dt, 2 * np.pi / w / 12) if w > 0 else out_dt


def content_step(loop: ClosedLoop, x: NDArray, out_dt: float) -> float:
    """The longest step (``out_dt 2^-k``) over which the switch check's interpolation of
    the commands from ``x`` errs by at most ``SWITCH_TOL * V_max`` (see
    :meth:`ClosedLoop.switch_step`)."""
    vm = loop.V_max[np.isfinite(loop.V_max)]
    if not vm.size:  # nothing can saturate: the step only sets the output grid
        return out_dt
    return loop.switch_step(x, SWITCH_TOL * float(vm.min()), out_dt)


def base_level(loop: ClosedLoop, x: NDArray, out_dt: float, grid: TimeGrid) -> int:
    """The base level :func:`content_step` allows from ``x`` (never coarser than the output grid)."""
    step = content_step(loop, x, out_dt)
    return min(0, max(grid.coarsest, math.ceil(math.log2(grid.h / step) - 1e-9)))


def region_bounds(pattern: NDArray, vmax: NDArray, finite: NDArray) -> tuple[NDArray, NDArray]:
    """Per motor, the range ``[lo, hi]`` the command must stay in for the region not to change."""
    tol = 1e-12 * vmax
    with np.errstate(invalid="ignore"):
        lo = np.where(pattern == 0, np.where(finite, -vmax - tol, -np.inf), np.where(pattern > 0, vmax - tol, -np.inf))
        hi = np.where(pattern == 0, np.where(finite, vmax + tol, np.inf), np.where(pattern < 0, -vmax + tol, np.inf))
    return lo, hi


def stays(bounds: tuple[NDArray, NDArray], pr0: NDArray, pr1: NDArray, layout: ProbeLayout, tau: float) -> bool:
    """Does the commanded voltage stay within the region over the step?

    The command is checked at the step's end and at three interior points of its
    cubic Hermite interpolant (exact end values and slopes) against ``bounds``
    (see :func:`region_bounds`).
    """
    return kernels.hermite_stays(pr0, pr1, layout.m, tau, bounds[0], bounds[1])


def descent(bounds, pr0: NDArray, pr1: NDArray, layout: ProbeLayout, tau: float, level: int, finest: int) -> list[int]:
    """Levels of the steps to take after a level-``level`` step failed the region check.

    The cubic Hermite interpolant of the command says (to 2^-8 of the step) where it
    leaves the region; the steps up to the last sample before that are taken at once,
    as the binary digits of that fraction, so a switch is closed in on several levels
    per failed step instead of one, and then a step of one sample, which should straddle
    the switch. Every planned step is still checked.
    """
    safe = kernels.hermite_first_sample(pr0, pr1, layout.m, tau, bounds[0], bounds[1], 2**_BITS)
    safe = safe if safe >= 0 else 2**_BITS - 1  # samples that stay inside
    plan = [level + 1 + i for i in range(_BITS) if safe >> (_BITS - 1 - i) & 1 and level + 1 + i <= finest]
    return plan + [min(level + _BITS, finest)]  # then a step of one sample, across the switch


def approach(bounds, pr0: NDArray, pr1: NDArray, layout: ProbeLayout, grid: TimeGrid, j: int, finest: int,
             cap: float) -> tuple[list[int | None], int]:
    """Plan the approach to a switch inside the failed level-``j`` step from probes ``pr0`` to
    ``pr1``: the levels of the steps to take (:func:`descent`, down to level ``finest``), their
    last part (or all of it) one Taylor piece (``None``) where that is at most ``cap`` units long.
    Returns the plan and the units of its Taylor piece (0 if it has none)."""
    if grid.span(j) <= cap:
        return [None], grid.span(j)
    steps = descent(bounds, pr0, pr1, layout, grid.h * 2.0**-j, j, finest)
    units, cut = 0, len(steps)
    while cut and units + grid.span(steps[cut - 1]) <= cap:
        cut -= 1
        units += grid.span(steps[cut])
    if cut == len(steps):
        return steps, 0
    return steps[:cut] + [None], units


def first_exit(bounds: tuple[NDArray, NDArray], PR: NDArray, layout: ProbeLayout, tau: float) -> int:
    """Index of the first step of a block whose command leaves the region, or -1 (the
    block version of :func:`stays`)."""
    return kernels.hermite_first_exit(PR, layout.m, tau, bounds[0], bounds[1])


def measured_coarsening(PR: NDArray, layout: ProbeLayout, tau: float, tol: float, most: int) -> int:
    """How many levels coarser than ``tau`` the switch check may step, measured on exact samples.

    ``PR`` holds the probes at the ends of consecutive steps of ``tau`` (rows ``0..s``). For
    ``2^q`` steps at once, the check's cubic Hermite interpolant of the command (from the end
    values and slopes) is compared with the exact command at every sample inside, over every
    window of ``2^q`` steps in ``PR``; the result is the largest ``q <= most`` whose error stays
    within ``tol / 4`` (and every smaller one's). This sees the content the modal bound of
    :func:`content_step` overstates (an ill-conditioned eigenbasis adds up amplitudes that
    cancel), for modes the samples resolve: it is measured at the base step ``content_step``
    gives, right after each switch, where new content is excited.
    """
    u, du = PR[:, layout.command], PR[:, layout.command_rate]
    q = 0
    while q < most:
        s = 2 ** (q + 1)
        if u.shape[0] <= s:
            break
        x = np.arange(1, s) / s  # interior samples of a window
        H = np.stack([2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x, -2 * x**3 + 3 * x**2, x**3 - x**2], axis=1)
        w = u.shape[0] - s  # windows
        g = np.stack([u[:w], s * tau * du[:w], u[s : s + w], s * tau * du[s : s + w]])  # (4, w, m)
        interp = np.einsum("jc,cwm->wjm", H, g)
        exact = np.stack([u[j : j + w] for j in range(1, s)], axis=1)  # (w, s-1, m)
        if np.abs(interp - exact).max() > tol / 4:
            break
        q += 1
    return q
