"""General-purpose integrators of the saturated loop: fixed-step RK2 and SciPy's Radau.

Both integrate the state together with the index integrands (an augmented
ODE), so they serve as an independent check of the exact integrator, and RK2
reproduces the study's ACSL method. Their options: :class:`.options.RK2Options`,
:class:`.options.RadauOptions`.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import NDArray

from .loop import ClosedLoop
from .options import RadauOptions, RK2Options
from .result import SimulationResult
from .tally import Tally

__all__ = ["run_rk2", "run_radau"]


class _Integrands:
    """``x -> (xdot, integrands)`` with integrands ``[forms..., drawn_k..., |p_k|...]``."""

    def __init__(self, loop: ClosedLoop):
        self.loop = loop
        p = loop.plant
        self.A, self.B, self.K = p.A, p.B, loop.K
        self.vmax = loop.V_max
        self.names = list(loop.forms)
        self.W = np.array([loop.forms[k] for k in self.names])
        self.G = loop.current_matrix
        self.m = p.n_motors
        self.forcing = loop.forcing
        # a forced run also integrates the disturbance's work (the last integrand)
        self.n_int = len(self.names) + 2 * self.m + (self.forcing is not None)

    def __call__(self, x: NDArray, t: float = 0.0) -> tuple[NDArray, NDArray]:
        u = np.clip(-self.K @ x, -self.vmax, self.vmax)
        xdot = self.A @ x + self.B @ u
        w = np.concatenate([x, u])
        forms = np.einsum("i,kij,j->k", w, self.W, w)
        power = u * (self.G @ w)
        if self.forcing is None:
            return xdot, np.concatenate([forms, np.clip(power, 0, None), np.abs(power)])
        xdot = xdot + self.forcing(t)
        return xdot, np.concatenate([forms, np.clip(power, 0, None), np.abs(power), [self.forcing.power(t, x)]])

    def jacobian(self, x: NDArray, t: float = 0.0) -> tuple[NDArray, NDArray]:
        """``d xdot/dx`` and ``d integrands/dx`` (piecewise, exact away from switches)."""
        n = x.size
        cmd = -self.K @ x
        lin = (np.abs(cmd) <= self.vmax).astype(float)
        du = -(lin[:, None] * self.K)  # (m, n)
        u = np.clip(cmd, -self.vmax, self.vmax)
        Jx = self.A + self.B @ du
        w = np.concatenate([x, u])
        dw = np.vstack([np.eye(n), du])
        dforms = 2 * np.einsum("kij,j,ia->ka", self.W, w, dw)
        i = self.G @ w
        dpower = du * i[:, None] + u[:, None] * (self.G @ dw)
        power = u * i
        rows = [dforms, (power > 0)[:, None] * dpower, np.sign(power)[:, None] * dpower]
        if self.forcing is not None:  # d(w d'qdot)/dx
            nq = self.forcing.d.size
            rows.append(np.concatenate([np.zeros(nq), self.forcing.w(t) * self.forcing.d])[None])
        return Jx, np.vstack(rows)


def _forced_scale(loop: ClosedLoop, x0: NDArray) -> NDArray:
    """Absolute-tolerance scale per state of a forced run: the larger of ``|x0|`` and the
    unsaturated loop's static response ``|A_cl^-1 e| |w|`` (or, for a loop with no static
    response, ``|e| |w|`` over the fastest rate)."""
    f = loop.forcing
    size = max(abs(f.value), float(np.max(np.abs(f.values))) if f.values is not None else 0.0)
    try:
        static = np.abs(np.linalg.solve(loop.Acl, f.e)) * size
    except np.linalg.LinAlgError:
        static = np.zeros_like(f.e)
    if not np.all(np.isfinite(static)) or not static.max() > 0:
        static = np.abs(f.e) * size / loop.fastest_rate
    s = np.maximum(np.abs(np.asarray(x0, float)), static)
    return np.maximum(s, 1e-3 * s.max())


def _finish(tally: Tally, ints: _Integrands, acc: NDArray, sat_time, sat_any, t, x, ended_by, integrator, **info):
    k = len(ints.names)
    m = ints.m
    drawn = acc[k : k + m]
    absolute = acc[k + m : k + 2 * m]
    if ints.forcing is not None:
        tally.work = float(acc[k + 2 * m])
    tally.add_sums(acc[:k], drawn=drawn, returned=drawn - absolute, sat_time=sat_time, sat_any=sat_any)
    return tally.finish(t, x, ended_by, integrator=integrator, **info)


def run_rk2(
    loop: ClosedLoop, x0: NDArray, options: RK2Options, *, t_max: float, energy_tol: float, t_record: float,
    out_dt: float, power_split: bool = True, progress: Callable[[float, float], None] | None = None,
) -> SimulationResult:
    """Heun's method (explicit RK2) with the fixed step ``options.step`` (s); ``progress(t, t_max)``
    every 256 steps if given."""
    dt = options.step
    rate = loop.fastest_rate
    if dt * rate > 2.0:
        raise ValueError(
            f"options.step: RK2 is unstable for this plant above {2.0 / rate:.3g} s "
            f"(fastest pole |lambda| = {rate:.3g} 1/s), got {dt:g}"
        )
    ints = _Integrands(loop)
    tally = Tally(loop, x0, ints.names, power_split=power_split)
    p = loop.plant
    x = np.array(x0, dtype=float)
    acc = np.zeros(ints.n_int)
    sat_time = np.zeros(ints.m)
    sat_any = 0.0
    every = max(1, int(round(out_dt / dt)))
    n_max = int(np.ceil(t_max / dt))
    E0 = tally.E0
    tally.record(0.0, x, loop.applied(x), p.currents(x, loop.applied(x)))
    ended_by = "time_limit"
    step = 0
    forced = ints.forcing is not None  # an external step or noise: run to t_max (no free decay)
    for step in range(1, n_max + 1):
        k1, g1 = ints(x, (step - 1) * dt)
        xp = x + dt * k1
        k2, g2 = ints(xp, step * dt)
        sat = np.abs(-loop.K @ x) > loop.V_max
        sat_time += dt * sat
        sat_any += dt * bool(sat.any())
        x = x + 0.5 * dt * (k1 + k2)
        acc += 0.5 * dt * (g1 + g2)
        t = step * dt
        E = float(x @ p.energy_matrix @ x)
        if not np.isfinite(E):
            raise ArithmeticError(f"rk2: the run diverged at t = {t:.4g} s (step = {dt:g} s unresolved)")
        tally.watch_energy(t, E)
        tally.peak_cmd = np.maximum(tally.peak_cmd, np.abs(loop.command(x)))
        u = loop.applied(x)
        tally.peak_V = np.maximum(tally.peak_V, np.abs(u))
        if step % every == 0:
            tally.record(t, x, u, p.currents(x, u))
        if progress is not None and step % 256 == 0:
            progress(t, t_max)
        if t >= t_record and E <= energy_tol * E0 and not forced:
            ended_by = "energy_tolerance"
            break
    t = step * dt
    if tally.times[-1] != t:
        u = loop.applied(x)
        tally.record(t, x, u, p.currents(x, u))
    return _finish(tally, ints, acc, sat_time, sat_any, t, x, ended_by, "rk2", step=dt)


def run_radau(
    loop: ClosedLoop, x0: NDArray, options: RadauOptions, *, t_max: float, energy_tol: float, t_record: float,
    out_dt: float, power_split: bool = True, progress: Callable[[float, float], None] | None = None,
) -> SimulationResult:
    """SciPy ``solve_ivp(method="Radau")`` with the analytic Jacobian, on the augmented ODE,
    to the relative tolerance ``options.rtol``; ``progress(t, t_max)`` after each accepted step
    if given (an event function that never fires: the steps are unchanged)."""
    from scipy.integrate import solve_ivp

    rtol = options.rtol
    ints = _Integrands(loop)
    tally = Tally(loop, x0, ints.names, power_split=power_split)
    p = loop.plant
    n = p.n_states
    m = ints.m
    E0 = tally.E0
    vmax = loop.V_max

    def fun(t, y):
        xdot, g = ints(y[:n], t)
        sat = (np.abs(-loop.K @ y[:n]) > vmax).astype(float)
        return np.concatenate([xdot, g, sat, [float(sat.any())]])

    def jac(t, y):
        Jx, Jg = ints.jacobian(y[:n], t)
        J = np.zeros((y.size, y.size))
        J[:n, :n] = Jx
        J[n : n + ints.n_int, :n] = Jg
        return J

    def low_energy(t, y):
        x = y[:n]
        return float(x @ p.energy_matrix @ x) - energy_tol * E0

    low_energy.terminal = True
    low_energy.direction = -1

    reached = [0.0]

    def report(t, y):  # evaluated at each accepted step; constant, so it never fires
        # the step before: the end event may be located inside the step just taken
        progress(reached[0], t_max)
        reached[0] = max(reached[0], float(t))
        return 1.0

    watch = [report] if progress is not None else []
    y = np.concatenate([np.asarray(x0, float), np.zeros(ints.n_int + m + 1)])
    forcing = ints.forcing
    if forcing is None:
        x_scale = np.maximum(np.abs(x0), 1e-3 * np.max(np.abs(x0)))
        stop, extra = low_energy, {}
    else:  # from rest, the scale is the static response to the step or to one held noise value
        x_scale = _forced_scale(loop, x0)
        # run to t_max (the disturbance goes on); never step over a held noise value
        stop, extra = None, ({"max_step": forcing.hold} if forcing.values is not None else {})
    scale = np.concatenate([x_scale, np.ones(ints.n_int + m + 1)])
    atol = rtol * scale
    t0, ended_by = 0.0, "time_limit"
    times, states = [0.0], [y.copy()]
    for t_end, events in ((min(t_record, t_max), None), (t_max, stop)):
        if t_end <= t0:
            continue
        grid = np.arange(np.floor(t0 / out_dt + 1) * out_dt, t_end, out_dt)
        grid = np.append(grid[grid < t_end * (1 - 1e-12)], t_end)
        evs = ([events] if events is not None else []) + watch  # low_energy stays t_events[0]
        sol = solve_ivp(fun, (t0, t_end), y, method="Radau", jac=jac, rtol=rtol, atol=atol, t_eval=grid,
                        events=evs or None, **extra)
        if sol.status < 0:
            raise ArithmeticError(f"radau: {sol.message}")
        times += list(sol.t)
        states += list(sol.y.T)
        if events is not None and sol.status == 1:
            t0, y = float(sol.t_events[0][-1]), sol.y_events[0][-1]
            times.append(t0)
            states.append(y)
            ended_by = "energy_tolerance"
            break
        t0, y = float(sol.t[-1]), sol.y[:, -1]
    for t, s in zip(times, states):
        x = s[:n]
        if t > 0:
            tally.watch_energy(t, float(x @ p.energy_matrix @ x))
        u = loop.applied(x)
        tally.record(t, x, u, p.currents(x, u))
        tally.peak_cmd = np.maximum(tally.peak_cmd, np.abs(loop.command(x)))
        tally.peak_V = np.maximum(tally.peak_V, np.abs(u))
    x = y[:n]
    acc = y[n : n + ints.n_int]
    sat_time = y[n + ints.n_int : n + ints.n_int + m]
    return _finish(tally, ints, acc, sat_time, float(y[-1]), t0, x, ended_by, "radau", rtol=rtol)
