"""A sampled (digital) full-state controller on the ODE integrators, for the hardware limits.

The exact holds of :mod:`.sampled` propagate ``x' = A x + B V_k`` with the held voltage constant.
An amplifier's current limit acts *within* a hold: it clips the held command to the window
``K_B omega(t) -+ R_a I_max`` as the shaft speed changes (:class:`.hardware.HardwareModel`), so the
applied voltage is no longer constant and the hold is not exact. Here the controller is the same
(the command computed from the state sampled at ``t_k = k / f_s``, ``V_k = sat(-K x_k)``, or
``sat(-K x_{k-1})`` with a one-sample delay, ``V_0 = 0``; held until ``t_{k+1}``) and the plant with
its hardware is integrated hold by hold: RK2 with a whole number of steps per hold (the largest step
within ``options.step``), or Radau restarted at every sample (the held command is a jump there).

The run stops at the energy tolerance (checked at the samples) or ``t_max``; no exact remainder is
added (the sampled loop with a current limit has no provable linear tail here): the indices end at
``t_end`` and the result says so in its notes. With the limits inactive this is the loop of
:func:`.sampled.run_sampled` integrated numerically: the tests hold the two to each other.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from .hardware import Hardware, HardwareModel
from .loop import ClosedLoop
from .ode import radau_system
from .options import RadauOptions, RK2Options
from .result import SimulationResult
from .sampled import sample_ended
from .tally import Tally

__all__ = ["run_sampled_ode"]


def run_sampled_ode(loop: ClosedLoop, x0: NDArray, rate: float, delay: bool, method: str, options, *,
                    t_max: float, energy_tol: float, t_record: float = 0.0, out_dt: float = 0.01,
                    power_split: bool = True,
                    progress: Callable[[float, float], None] | None = None) -> SimulationResult:
    """The sampled loop with ``loop.hardware`` from ``x0`` at ``rate`` (Hz) on ``method`` (``"rk2"``
    with :class:`.options.RK2Options`, ``"radau"`` with :class:`.options.RadauOptions`)."""
    p = loop.plant
    if getattr(p, "physical", p) is not p:
        raise ValueError("controller: a sampled controller needs a full-state gain (lqr, energy_lqr)")
    hw = loop.hardware if loop.hardware is not None else Hardware()
    model = HardwareModel(loop, hw)
    h = 1.0 / rate
    n, m = model.n, model.m
    K, vmax = loop.K, loop.V_max
    tally = Tally(loop, x0, model.names, power_split=power_split)
    E0, WE = tally.E0, p.energy_matrix
    k_max = int(math.ceil(t_max / h - 1e-9))
    every = max(1, int(round(out_dt / h)))
    y = model.initial(np.asarray(x0, float))
    acc = np.zeros(model.n_int)
    sat_time, sat_any = np.zeros(m), 0.0
    peak_i = float(np.abs(model.outputs(y)[2]).max(initial=0.0))
    peak_s = model.stroke(y)
    step = _stepper(model, h, method, options)
    x_prev = y[:n].copy()
    ended_by, k = "time_limit", 0
    while k < k_max:
        x = y[:n]
        cmd = np.zeros(m) if (delay and k == 0) else -K @ (x_prev if delay else x)
        model.held = np.clip(cmd, -vmax, vmax)
        tally.peak_cmd = np.maximum(tally.peak_cmd, np.abs(cmd))
        if k % every == 0:
            tally.record(k * h, *model.outputs(y))
        x_prev = x.copy()
        y, a, st, sa, pk_i, pk_s = step(y, k * h)
        acc += a
        sat_time += st
        sat_any += sa
        peak_i, peak_s = max(peak_i, pk_i), max(peak_s, pk_s)
        tally.peak_V = np.maximum(tally.peak_V, np.abs(model.applied(y)))
        k += 1
        t = k * h
        if progress is not None:
            progress(t, t_max)
        if sample_ended(tally, float(y[:n] @ WE @ y[:n]), t, E0, rate, t_record, energy_tol):
            ended_by = "energy_tolerance"
            break
    t_end = k * h
    tally.record(t_end, *model.outputs(y))
    names = model.names
    kf = len(names)
    drawn, absolute = acc[kf : kf + m], acc[kf + m : kf + 2 * m]
    tally.add_sums(acc[:kf], drawn=drawn, returned=drawn - absolute, sat_time=sat_time, sat_any=sat_any)
    info = {"peak_current_A": peak_i}
    if model.stops.size:
        info["peak_stroke_m"] = peak_s
    res = tally.finish(t_end, y[:n], ended_by, integrator=f"sampled {method}", stored=model.stored(y), own_tail=None,
                       step=h, **info)
    return res


def _stepper(model: HardwareModel, h: float, method: str, options):
    """``step(y, t) -> (y_next, integrals, sat_time, sat_any, peak_current, peak_stroke)`` over one hold."""
    ny, m = model.n_y, model.m
    if method == "rk2":
        if not isinstance(options, RK2Options):
            raise ValueError("options: the sampled rk2 run needs RK2Options (its step)")
        subs = max(1, int(math.ceil(h / options.step * (1 - 1e-12))))
        dt = h / subs
        rate = model.loop.fastest_rate
        if dt * rate > 2.0:
            raise ValueError(f"options.step: RK2 is unstable for this plant above {2.0 / rate:.3g} s "
                             f"(fastest pole |lambda| = {rate:.3g} 1/s), got {dt:g}")

        def rk2(y: NDArray, t: float):
            acc = np.zeros(model.n_int)
            st, sa = np.zeros(m), 0.0
            pk_i, pk_s = 0.0, 0.0
            for j in range(subs):
                k1, g1 = model(y, t + j * dt)
                k2, g2 = model(y + dt * k1, t + (j + 1) * dt)
                sat = model.saturated(y)
                st += dt * sat
                sa += dt * bool(sat.any())
                y = y + 0.5 * dt * (k1 + k2)
                acc += 0.5 * dt * (g1 + g2)
                pk_i = max(pk_i, float(np.abs(model.outputs(y)[2]).max(initial=0.0)))
                pk_s = max(pk_s, model.stroke(y))
            return y, acc, st, sa, pk_i, pk_s
        return rk2
    if method != "radau":
        raise ValueError(f"method: a sampled run with hardware limits runs on rk2 or radau, not {method!r}")
    if not isinstance(options, RadauOptions):
        raise ValueError("options: the sampled radau run needs RadauOptions (its rtol)")
    from scipy.integrate import solve_ivp

    rtol = options.rtol
    n_int = model.n_int
    fun, jac = radau_system(model, ny)

    peaks = [0.0, 0.0]
    last = [h]  # the previous hold's last step: the next hold starts with it (a restart would probe down)

    def watch(t, z):  # at each accepted step; constant, so it never fires
        peaks[0] = max(peaks[0], float(np.abs(model.outputs(z[:ny])[2]).max(initial=0.0)))
        peaks[1] = max(peaks[1], model.stroke(z[:ny]))
        return 1.0

    loop = model.loop
    vscale = np.where(np.isfinite(loop.V_max), loop.V_max, 1.0)

    def radau(y: NDArray, t: float):
        x = y[: model.n]
        scale = np.maximum(np.abs(x), 1e-3 * max(float(np.abs(x).max()), 1e-300))
        added = np.concatenate([vscale / loop.plant.R_a] * (model.i_at is not None)
                               + [vscale] * (model.v_at is not None)) if ny > model.n else np.zeros(0)
        atol = rtol * np.concatenate([scale, added, np.ones(n_int + m + 1)])
        z0 = np.concatenate([y, np.zeros(n_int + m + 1)])
        peaks[0] = peaks[1] = 0.0
        sol = solve_ivp(fun, (t, t + h), z0, method="Radau", jac=jac, rtol=rtol, atol=atol, events=[watch],
                        t_eval=[t + h], first_step=min(last[0], h))
        if sol.t.size and sol.nfev:
            last[0] = max(h / max(sol.njev + sol.nlu, 1), 1e-9)
        if sol.status < 0:
            raise ArithmeticError(f"radau: {sol.message}")
        z = sol.y[:, -1]
        watch(t + h, z)
        return (z[:ny], z[ny : ny + n_int], z[ny + n_int : ny + n_int + m], float(z[-1]), peaks[0], peaks[1])
    return radau
