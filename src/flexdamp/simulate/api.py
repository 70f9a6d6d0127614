"""``simulate``: one closed-loop run with voltage saturation."""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..control import LQRDesign
from ..plant import Plant
from .exact import run_exact
from .loop import ClosedLoop
from .result import SimulationResult

__all__ = ["simulate", "INTEGRATORS"]

INTEGRATORS = ("exact", "rk2", "radau")


def simulate(
    plant: Plant,
    controller: LQRDesign | None,
    x0: ArrayLike,
    *,
    V_max: float | ArrayLike | None = None,
    integrator: Literal["exact", "rk2", "radau"] = "exact",
    t_max: float = 600.0,
    energy_tol: float = 1e-6,
    t_record: float = 0.0,
    out_dt: float = 0.01,
    dt: float | None = None,
    levels: int = 16,
    power_split: bool = True,
    J_weights: tuple[NDArray, NDArray] | None = None,
    rtol: float = 1e-10,
    cache_mb: float = 128.0,
) -> SimulationResult:
    """Simulate ``x' = A x + B sat(-K x)`` from ``x0``.

    Parameters
    ----------
    plant : Plant
    controller : LQRDesign or None
        Gain ``K``; its ``S`` proves when saturation can no longer occur. ``None``:
        open loop with every motor at ``V = 0`` (back-emf damping only).
    x0 : array_like
        Initial state ``[q0, qdot0]``.
    V_max : float or array_like, optional
        Voltage limit per motor (V); default the motors' own; ``numpy.inf`` for none.
    integrator : {"exact", "rk2", "radau"}
        ``"exact"``: piecewise matrix-exponential propagation (default, handles the
        stiff motor pole exactly). ``"rk2"``: fixed-step second-order Runge-Kutta
        (Heun), like the study's ACSL runs; needs ``dt``. ``"radau"``: SciPy's Radau
        with the analytic Jacobian, tolerance ``rtol``.
    t_max : float
        Time limit (s), > 0.
    energy_tol : float
        Stop once the energy is below ``energy_tol * E0`` (and ``t >= t_record``). The
        exact remainder of the unsaturated loop is then added, so indices are not
        truncated.
    t_record : float
        Keep running (and recording) at least this long (s), e.g. for plots.
    out_dt : float
        Output interval of the time series (s).
    dt : float, optional
        Base step (s): the exact integrator's switch-detection step, fixed (default:
        adaptive, from the lightly damped modes that still move the commands by more
        than 1e-4 V_max, coarsening as they decay), or the RK2 step (required).
    levels : int
        Dyadic refinements of the base step used to locate saturation switches (exact
        integrator): a switch is placed within ``dt 2^-levels``. 16 puts the study's
        indices within ~1e-11 of 30 levels (measured) at two thirds of the cost.
    power_split : bool
        Also compute drawn-only and absolute electrical energy (costs a little).
    J_weights : (Q, R), optional
        Weights of the reported ``J``; default the controller's.
    cache_mb : float
        Memory (MiB) the exact integrator may keep for propagators and integral matrices
        (least recently used evicted and rebuilt when needed). Only large models with many
        saturation patterns reach it: a 206-state run uses it all and runs ~1.4x faster
        with 512.
    """
    if not t_max > 0:
        raise ValueError(f"t_max: must be > 0 s, got {t_max!r}")
    if not 0 < energy_tol < 1:
        raise ValueError(f"energy_tol: must be in (0, 1), got {energy_tol!r}")
    if not out_dt > 0:
        raise ValueError(f"out_dt: must be > 0 s, got {out_dt!r}")
    if not cache_mb > 0:
        raise ValueError(f"cache_mb: must be > 0 MiB, got {cache_mb!r}")
    if dt is not None and not dt > 0:
        raise ValueError(f"dt: must be > 0 s, got {dt!r}")
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (plant.n_states,):
        raise ValueError(f"x0: expected {plant.n_states} states, got shape {x0.shape}")
    if controller is None:
        n, m = plant.n_states, plant.n_motors
        Q, R = J_weights if J_weights is not None else (np.zeros((n, n)), np.eye(m))
        loop = ClosedLoop(plant, np.zeros((m, n)), Q, R, V_max=V_max)
    else:
        Q, R = J_weights if J_weights is not None else (controller.Q, controller.R)
        loop = ClosedLoop(plant, controller.K, Q, R, V_max=V_max, S=controller.S)
    if integrator == "exact":
        return run_exact(
            loop, x0, t_max=t_max, energy_tol=energy_tol, t_record=t_record, out_dt=out_dt, h=dt,
            levels=levels, power_split=power_split, store_bytes=cache_mb * 2**20,
        )
    if integrator in ("rk2", "radau"):
        from .ode import run_radau, run_rk2

        if integrator == "rk2":
            if dt is None:
                raise ValueError("dt: the rk2 integrator needs a fixed step dt (s)")
            return run_rk2(loop, x0, dt=dt, t_max=t_max, energy_tol=energy_tol, t_record=t_record, out_dt=out_dt)
        return run_radau(loop, x0, t_max=t_max, energy_tol=energy_tol, t_record=t_record, out_dt=out_dt, rtol=rtol)
    raise ValueError(f"integrator: must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
