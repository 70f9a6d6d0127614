"""``simulate``: one closed-loop run with voltage saturation, by a registered method."""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..control import Compensator, LQRDesign
from ..control.lqr import weight_matrix
from ..plant import Plant
from .compensated import CompensatedLoop, LoopPlant
from .disturbance import Disturbance, Forcing
from .hardware import Hardware
from .loop import ClosedLoop
from . import methods
from .methods import METHODS
from .result import SimulationResult
from .sampled import check_rate, run_sampled
from .sampled_limit import run_sampled_limited
from .sampled_ode import run_sampled_ode

__all__ = ["simulate", "INTEGRATORS"]

#: The registered method names (:data:`.methods.METHODS`), the default first.
INTEGRATORS: tuple[str, ...] = tuple(METHODS)


def _j_weights(J_weights, n: int, m: int) -> tuple[NDArray, NDArray] | None:
    """``(Q, R)`` of the reported ``J`` as ``n x n`` and ``m x m`` matrices: each a scalar (times
    identity), a diagonal or a matrix, as :func:`flexdamp.control.lqr` takes them."""
    if J_weights is None:
        return None
    if not isinstance(J_weights, (tuple, list)) or len(J_weights) != 2:
        raise ValueError(f"J_weights: expected a pair (Q, R), got {type(J_weights).__name__}"
                         + (f" of {len(J_weights)}" if isinstance(J_weights, (tuple, list)) else ""))
    try:
        return weight_matrix(J_weights[0], n, "Q"), weight_matrix(J_weights[1], m, "R")
    except ValueError as exc:
        raise ValueError(f"J_weights: {exc}") from None


def _loop(plant: Plant, controller: Any, V_max, J_weights, forcing: Forcing | None = None,
          hardware: Hardware | None = None) -> ClosedLoop:
    n, m = plant.n_states, plant.n_motors
    J_weights = _j_weights(J_weights, n, m)
    if isinstance(controller, Compensator):
        if controller.n_motors != m or controller.C.shape[1] != n:
            raise ValueError(f"controller: the compensator reads {controller.C.shape[1]} states and drives "
                             f"{controller.n_motors} motors; the plant has {n} and {m}")
        A_z, B_z, K_z = controller.loop(plant.A, plant.B)
        Q, R = J_weights if J_weights is not None else (np.zeros((n, n)), np.eye(m))
        if forcing is not None:  # the force acts on the plant's x only: e padded with zeros for x_c
            forcing = replace(forcing, e=np.concatenate([forcing.e, np.zeros(controller.n_c)]))
        return CompensatedLoop(LoopPlant(plant, A_z, B_z), K_z, Q, R, V_max=V_max, forcing=forcing, hardware=hardware)
    if isinstance(controller, LQRDesign):
        Q, R = J_weights if J_weights is not None else (controller.Q, controller.R)
        return ClosedLoop(plant, controller.K, Q, R, V_max=V_max, S=controller.S, forcing=forcing, hardware=hardware)
    if controller is None:
        K = np.zeros((m, n))
    else:
        try:
            K = np.asarray(controller, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"controller: expected an LQRDesign, a gain matrix K of shape ({m}, {n}) or None, "
                             f"got {type(controller).__name__}") from None
        if K.shape != (m, n):
            raise ValueError(f"controller: a gain matrix K must have shape (n_motors, n_states) = ({m}, {n}), "
                             f"got {K.shape}")
        if not np.all(np.isfinite(K)):
            raise ValueError("controller: the gain matrix K must be finite")
    Q, R = J_weights if J_weights is not None else (np.zeros((n, n)), np.eye(m))
    return ClosedLoop(plant, K, Q, R, V_max=V_max, forcing=forcing, hardware=hardware)


#: The most output samples a run may record (``t_max / out_dt``). Each sample keeps the whole
#: state, voltages, currents and energy: 2e6 samples of the study's 22-state plant are about
#: 0.5 GB, of a 200-state model 3.5 GB. The default (600 s at 0.01 s) records 6e4.
MAX_OUTPUT_SAMPLES = 2_000_000


#: The most output samples :func:`indices_out_dt` gives a run read for its indices alone.
INDICES_ONLY_SAMPLES = 10_000


def indices_out_dt(t_max: float, out_dt: float) -> float:
    """An output interval (s) for a run read for its indices alone, which are exact whatever the grid:
    ``out_dt``, coarsened so that ``t_max`` takes at most :data:`INDICES_ONLY_SAMPLES` samples (a long
    ``t_max`` is then no reason to refuse the run, nor to keep its state every 10 ms)."""
    return max(out_dt, t_max / INDICES_ONLY_SAMPLES)


def check_output_grid(t_max: float, out_dt: float, t_field: str = "t_max", dt_field: str = "out_dt") -> None:
    """``ValueError`` naming ``dt_field`` when ``t_max / out_dt`` exceeds :data:`MAX_OUTPUT_SAMPLES`."""
    n = t_max / out_dt
    if not n <= MAX_OUTPUT_SAMPLES * (1 + 1e-9):  # rounding of t_max / (t_max / cap)
        raise ValueError(f"{dt_field}: {t_field} / {dt_field} = {n:.3g} output samples, above the limit of "
                         f"{MAX_OUTPUT_SAMPLES:,} (memory: each sample keeps the whole state); use an output "
                         f"interval of at least {t_max / MAX_OUTPUT_SAMPLES:.3g} s or a shorter {t_field}")


def simulate(
    plant: Plant,
    controller: LQRDesign | ArrayLike | None,
    x0: ArrayLike,
    method: str = "exact",
    options: Any = None,
    *,
    V_max: float | ArrayLike | None = None,
    t_max: float = 600.0,
    energy_tol: float = 1e-6,
    t_record: float = 0.0,
    out_dt: float = 0.01,
    power_split: bool = True,
    J_weights: tuple[NDArray, NDArray] | None = None,
    progress: Callable[[float, float], None] | None = None,
    sample_rate: float | None = None,
    delay: bool = False,
    disturbance: Disturbance | None = None,
    hardware: Hardware | dict | None = None,
) -> SimulationResult:
    """Simulate ``x' = A x + B sat(-K x)`` from ``x0`` with integration method ``method``.

    Parameters
    ----------
    plant : Plant
    controller : LQRDesign, Compensator, array_like or None
        An :class:`~flexdamp.control.LQRDesign`: its gain ``K``, and its Riccati solution
        ``S`` proves when saturation can no longer occur. A plain gain matrix ``K`` of
        shape ``(n_motors, n_states)`` (``V_cmd = -K x``, V): the loop then computes its
        own Lyapunov matrix. ``None``: open loop with every motor at ``V = 0`` (back-emf
        damping only). A :class:`~flexdamp.control.Compensator` (LQG, IFF, PPF, DVF): the loop
        ``z = [x; x_c]`` with the compensator starting at rest (``x_c = 0``; LQG: the estimate
        starts at zero), its states in the result's ``compensator_x``.
    x0 : array_like
        Initial state ``[q0, qdot0]``.
    method : str
        A registered method (:data:`INTEGRATORS`): ``"exact"`` (default) piecewise
        matrix-exponential propagation, exact within each saturation pattern (handles the
        stiff motor pole exactly); ``"rk2"`` fixed-step second-order Runge-Kutta (Heun),
        like the study's ACSL runs; ``"radau"`` SciPy's Radau with the analytic Jacobian.
    options : options object or dict, optional
        The method's options: :class:`~flexdamp.simulate.ExactOptions` (``switch_step``,
        ``levels``, ``cache_mb``), :class:`~flexdamp.simulate.RK2Options` (``step``,
        required) or :class:`~flexdamp.simulate.RadauOptions` (``rtol``), or a dict of
        that method's fields; ``None``: the method's defaults.
    V_max : float or array_like, optional
        Voltage limit per motor (V); default the motors' own; ``numpy.inf`` for none.
    t_max : float
        Time limit (s), > 0.
    energy_tol : float
        Stop once the energy is below ``energy_tol * E0`` (and ``t >= t_record``), in
        (0, 1). The exact remainder of the unsaturated loop is then added, so indices are
        not truncated.
    t_record : float
        Keep running (and recording) at least this long (s), e.g. for plots.
    out_dt : float
        Output interval of the time series (s), > 0.
    power_split : bool
        Also compute drawn-only and absolute electrical energy (costs a little with the
        exact method).
    J_weights : (Q, R), optional
        Weights of the reported ``J``, each a scalar (times identity), a diagonal or a matrix
        (as :func:`flexdamp.control.lqr` takes them; ``(1e4, 1.0)`` is the study's); default the
        controller's (an ``LQRDesign``: an energy LQR's are its own, not the study's), else zero
        state weight and ``R = I``.
    progress : callable, optional
        ``progress(t, t_max)``: the simulated time reached (s) and the time limit, at most
        every 0.2 s of wall time, with increasing ``t``, and once at the end with the run's
        ``t_end`` (which may be before ``t_max``: a run stops at the energy tolerance). It
        only observes: the results are bit-identical without it.
    sample_rate : float, optional
        Run the controller sampled at this rate (Hz) with a zero-order hold instead of
        continuously (:mod:`.sampled`; exact between samples, ``method`` and ``options`` unused);
        a full-state gain only. With ``hardware``: the current limit alone runs exact on the default
        ``method`` (:mod:`.sampled_limit`: the limit's switches located within each hold, the exact
        remainder added once no limit can act again); with ``"rk2"`` or ``"radau"``, or with end
        stops, the holds are integrated by that method (:mod:`.sampled_ode`), without a remainder.
    delay : bool
        With ``sample_rate``: a one-sample computational delay (the command computed from sample
        ``k`` is applied from sample ``k + 1``).
    disturbance : Disturbance, optional
        An external force or moment at a beam node (:mod:`flexdamp.simulate.disturbance`):
        an ``impulse`` starts the run from ``x0`` plus its velocity jump (any method); a
        ``step`` or ``noise`` acts over the whole run, which then goes to ``t_max`` (no energy
        stop, no exact tail: the disturbance goes on), on a method with ``forcing`` support
        (``radau``, ``rk2``; the exact engine has no external input). ``x0`` may then be zero.
        Under a compensator the force acts on the plant only (the estimator sees it through
        the sensors); a sampled controller takes an impulse only.
    hardware : Hardware or dict, optional
        The actuators as built (:class:`~flexdamp.simulate.Hardware`, or a dict of its fields):
        amplifier current limit, voltage slew rate, motor inductance, proof-mass end stops. Only
        ``"rk2"`` and ``"radau"`` model them; the exact engine refuses (``ValueError``), except
        for a sampled controller with the current limit alone (see ``sample_rate``). Under a
        compensator the current limit, slew rate and stops act on the loop ``z = [x; x_c]`` (the
        compensator fed the applied voltage), not the inductance; a sampled controller takes the
        current limit and the stops (:mod:`.sampled_ode`). The run's ``stats`` then carry ``peak_current_A`` (and
        ``peak_stroke_m`` with end stops), its indices ``J_stop`` (energy the stops took).

    Returns
    -------
    SimulationResult
        Indices, diagnostics (``stats``: typed run statistics) and the time series.

    Raises
    ------
    ValueError
        One line naming the argument: an unknown ``method``; an option the method does not
        have (``options.dt: not an option of method 'exact'; its options: ...``); a
        missing or out-of-range option; a bad controller, ``x0`` or setting.

    Notes
    -----
    The keywords this replaces: ``integrator=`` is ``method``; ``dt=`` was the exact
    engine's switch-detection step (now ``ExactOptions.switch_step``) or RK2's fixed step
    (``RK2Options.step``); ``levels=`` and ``cache_mb=`` are ``ExactOptions`` fields and
    ``rtol=`` is ``RadauOptions.rtol``.

    Examples
    --------
    >>> run = simulate(plant, design, x0)                                # doctest: +SKIP
    >>> run = simulate(plant, design.K, x0, "rk2", {"step": 5e-5})      # doctest: +SKIP
    >>> run = simulate(plant, design, x0, options=ExactOptions(cache_mb=512))  # doctest: +SKIP
    """
    chosen, opts = methods.resolve(method, options)
    if not t_max > 0:
        raise ValueError(f"t_max: must be > 0 s, got {t_max!r}")
    if not 0 < energy_tol < 1:
        raise ValueError(f"energy_tol: must be in (0, 1), got {energy_tol!r}")
    if not out_dt > 0:
        raise ValueError(f"out_dt: must be > 0 s, got {out_dt!r}")
    if not np.isfinite(t_max):
        raise ValueError(f"t_max: must be finite, got {t_max!r}")
    check_output_grid(t_max, out_dt)
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (plant.n_states,):
        raise ValueError(f"x0: expected {plant.n_states} states, got shape {x0.shape}")
    hw = _hardware(hardware)
    if hw is not None and isinstance(controller, Compensator) and hw.inductance is not None:
        raise ValueError(f"hardware.inductance: not modelled under the compensator {controller.name!r} (a current "
                         "state would change what its sensors read); the current limit, slew rate and end stops are")
    if hw is not None and (sample_rate is not None or delay) and (hw.inductance is not None or hw.slew_rate is not None):
        raise ValueError(f"sample_rate: a sampled controller models the current limit and end stops, not "
                         f"({hw.describe()})")
    sampled = sample_rate is not None or delay
    # the sampled loop with the current limit alone is exact (:mod:`.sampled_limit`): no refusal
    exact_limited = sampled and hw is not None and hw.current_limit is not None and hw.stroke_limit is None
    if hw is not None and chosen.name == "exact" and not exact_limited:
        raise ValueError(f"method: the exact engine does not model hardware limits ({hw.describe()}); "
                         "use method='radau' (or 'rk2')")
    forcing = None
    if disturbance is not None:
        if not isinstance(disturbance, Disturbance):
            raise ValueError(f"disturbance: expected a Disturbance, got {type(disturbance).__name__}")
        x0 = x0 + disturbance.jump(plant)
        forcing = disturbance.forcing(plant, t_max)
        if forcing is not None and (sample_rate is not None or delay):
            raise ValueError(f"disturbance: a sampled controller runs exact holds without an external input; a "
                             f"{disturbance.kind} needs the continuous controller (an impulse is fine)")
        if forcing is not None and not chosen.forcing:
            able = ", ".join(k for k, v in METHODS.items() if v.forcing)
            raise ValueError(f"method: a {disturbance.kind} disturbance needs a method that integrates an external "
                             f"input ({able}); {method!r} propagates x' = A x + B sat(-K x), which has none")
    loop = _loop(plant, controller, V_max, J_weights, forcing, hw)
    if sample_rate is not None or delay:
        if sample_rate is None:
            raise ValueError("delay: a computational delay needs a sample_rate")
        if isinstance(loop, CompensatedLoop):
            raise ValueError("sample_rate: a sampled controller needs a full-state gain (lqr, energy_lqr), "
                             "not a compensator")
        rate = check_rate(sample_rate)
        every = None if progress is None else _Every(progress, t_max)
        if hw is not None and chosen.name == "exact":  # the current limit alone: exact (:mod:`.sampled_limit`)
            res = run_sampled_limited(loop, x0, rate, bool(delay), t_max=t_max, energy_tol=energy_tol,
                                      t_record=t_record, out_dt=out_dt, power_split=power_split, progress=every)
        elif hw is not None:  # the limits act within a hold: integrated hold by hold (:mod:`.sampled_ode`)
            res = run_sampled_ode(loop, x0, rate, bool(delay), chosen.name, opts, t_max=t_max, energy_tol=energy_tol,
                                  t_record=t_record, out_dt=out_dt, power_split=power_split, progress=every)
        else:
            res = run_sampled(loop, x0, rate, bool(delay), t_max=t_max, energy_tol=energy_tol, t_record=t_record,
                              out_dt=out_dt, power_split=power_split, progress=every)
        if every is not None:
            every.end(res.t_end)
        return res
    if isinstance(loop, CompensatedLoop):  # the compensator starts at rest (LQG: the estimate at 0)
        x0 = np.concatenate([x0, np.zeros(loop.plant.n_compensator)])
    if progress is None:
        return chosen.run(loop, x0, opts, t_max=t_max, energy_tol=energy_tol, t_record=t_record, out_dt=out_dt,
                          power_split=power_split)
    every = _Every(progress, t_max)
    res = chosen.run(loop, x0, opts, t_max=t_max, energy_tol=energy_tol, t_record=t_record, out_dt=out_dt,
                     power_split=power_split, progress=every)
    every.end(res.t_end)
    return res


def _hardware(hardware: Hardware | dict | None) -> Hardware | None:
    """``hardware`` as a :class:`Hardware` with some effect on, else ``None``."""
    if hardware is None:
        return None
    if isinstance(hardware, dict):
        unknown = sorted(set(hardware) - set(Hardware.field_names()))
        if unknown:
            raise ValueError(f"hardware.{unknown[0]}: not a hardware field; fields: {', '.join(Hardware.field_names())}")
        hardware = Hardware(**hardware)
    if not isinstance(hardware, Hardware):
        raise ValueError(f"hardware: expected a Hardware or a dict of its fields, got {type(hardware).__name__}")
    return hardware if hardware.active else None


class _Every:
    """``progress(t, t_max)`` at most every ``interval`` s of wall time, ``t`` increasing."""

    def __init__(self, progress: Callable[[float, float], None], t_max: float, interval: float = 0.2):
        self.progress, self.t_max, self.interval = progress, t_max, interval
        self.last_t, self.next_wall = -math.inf, time.monotonic() + interval

    def __call__(self, t: float, _t_max: float | None = None) -> None:
        now = time.monotonic()
        if now >= self.next_wall and t > self.last_t:
            self.next_wall = now + self.interval
            self.last_t = t = min(float(t), self.t_max)
            self.progress(t, self.t_max)

    def end(self, t_end: float) -> None:
        self.progress(float(t_end), self.t_max)
