"""General-purpose integrators of the saturated loop: fixed-step RK2 and SciPy's Radau.

Both integrate the state together with the index integrands (an augmented
ODE), so they serve as an independent check of the exact integrator, and RK2
reproduces the study's ACSL method. Their options: :class:`.options.RK2Options`,
:class:`.options.RadauOptions`.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from .disturbance import Forcing
from .hardware import HardwareModel
from .loop import ClosedLoop
from .options import RadauOptions, RK2Options
from .result import SimulationResult
from .tally import Tally

__all__ = ["run_rk2", "run_radau"]


class _Integrands:
    """The study's loop for the runners: ``y = x``, ``y -> (xdot, integrands)`` with integrands
    ``[forms..., drawn_k..., |p_k|...]`` (the interface :class:`.hardware.HardwareModel` shares)."""

    def __init__(self, loop: ClosedLoop):
        self.loop = loop
        p = loop.plant
        self.plant = p
        self.A, self.B, self.K = p.A, p.B, loop.K
        self.vmax = loop.V_max
        self.names = list(loop.forms)
        self.W = np.array([loop.forms[k] for k in self.names])
        self.G = loop.current_matrix
        self.m = p.n_motors
        self.n = self.n_y = p.n_states
        self.n_int = len(self.names) + 2 * self.m

    def initial(self, x0: NDArray) -> NDArray:
        return np.array(x0, dtype=float)

    def __call__(self, x: NDArray, t: float = 0.0, jacobian: bool = False):
        """``(xdot, integrands)``; with ``jacobian`` also ``d xdot/dx`` and ``d integrands/dx``
        (piecewise, exact away from switches). The loop is time-invariant: ``t`` (s) is the
        runners' interface (a forced run's :class:`_Forced` reads it)."""
        u = np.clip(-self.K @ x, -self.vmax, self.vmax)
        xdot = self.A @ x + self.B @ u
        w = np.concatenate([x, u])
        forms = np.einsum("i,kij,j->k", w, self.W, w)
        power = u * (self.G @ w)
        g = np.concatenate([forms, np.clip(power, 0, None), np.abs(power)])
        if not jacobian:
            return xdot, g
        n = x.size
        cmd = -self.K @ x
        lin = (np.abs(cmd) <= self.vmax).astype(float)
        du = -(lin[:, None] * self.K)  # (m, n)
        Jx = self.A + self.B @ du
        dw = np.vstack([np.eye(n), du])
        dforms = 2 * np.einsum("kij,j,ia->ka", self.W, w, dw)
        i = self.G @ w
        dpower = du * i[:, None] + u[:, None] * (self.G @ dw)
        return xdot, g, Jx, np.vstack([dforms, (power > 0)[:, None] * dpower, np.sign(power)[:, None] * dpower])

    def applied(self, x: NDArray) -> NDArray:
        return self.loop.applied(x)

    def outputs(self, x: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """``x``, applied voltages and currents."""
        u = self.loop.applied(x)
        return x, u, self.plant.currents(x, u)

    def saturated(self, x: NDArray) -> NDArray:
        return np.abs(-self.K @ x) > self.vmax

    def stored(self, y: NDArray) -> float:
        return 0.0

    def stroke(self, y: NDArray) -> float:
        return 0.0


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


class _Forced:
    """A model (:class:`_Integrands` or :class:`.hardware.HardwareModel`) with an external step
    or noise ``e w(t)`` added to ``x'`` and its work ``w d'q'`` (J) as the last integrand. The
    force acts on the structure whatever drives the motors, so the hardware states are untouched."""

    def __init__(self, model, forcing: Forcing):
        self.model, self.forcing = model, forcing
        self.n_int = model.n_int + 1

    def __getattr__(self, name):  # everything else is the model's
        return getattr(self.model, name)

    def __call__(self, y: NDArray, t: float = 0.0, jacobian: bool = False):
        out = self.model(y, t, jacobian)
        f, n = self.forcing, self.model.n
        ydot = out[0].copy()
        ydot[:n] += f(t)
        g = np.append(out[1], f.power(t, y[:n]))
        if not jacobian:
            return ydot, g
        nq = f.d.size
        row = np.zeros((1, y.size))
        row[0, nq : 2 * nq] = f.w(t) * f.d  # d(w d'qdot)/dy
        return ydot, g, out[2], np.vstack([out[3], row])


def _has_hardware(loop: ClosedLoop) -> bool:
    return loop.hardware is not None and loop.hardware.active


def _model(loop: ClosedLoop):
    """The ODE the runners integrate: the study's loop, or with its :class:`.hardware.Hardware`;
    either with the loop's external step or noise (:class:`_Forced`)."""
    model = HardwareModel(loop, loop.hardware) if _has_hardware(loop) else _Integrands(loop)
    return model if loop.forcing is None else _Forced(model, loop.forcing)


class _Peaks:
    """Largest ``|i|`` (A) and proof-mass ``|x|`` (m) over the accepted steps (the current of every run, the
    stroke and the stats of a hardware run)."""

    def __init__(self, ints):
        self.ints, self.current, self.stroke = ints, 0.0, 0.0

    def __call__(self, y: NDArray, i: NDArray | None = None) -> None:
        """The peaks at ``y``; ``i``: its currents when the caller has them already."""
        i = self.ints.outputs(y)[2] if i is None else i
        self.current = max(self.current, float(np.abs(i).max(initial=0.0)))
        self.stroke = max(self.stroke, self.ints.stroke(y))

    def info(self) -> dict:
        if not _has_hardware(self.ints.loop):
            return {}
        out = {"peak_current_A": self.current}
        if self.ints.stops.size:
            out["peak_stroke_m"] = self.stroke
        return out


def _finish(tally: Tally, ints, acc: NDArray, sat_time, sat_any, t, y, ended_by, integrator, *, peaks: _Peaks,
            **info):
    tally.saw_current(peaks.current)  # at every accepted step, not only the recorded ones
    k = len(ints.names)
    m = ints.m
    drawn = acc[k : k + m]
    absolute = acc[k + m : k + 2 * m]
    if tally.loop.forcing is not None:
        tally.work = float(acc[k + 2 * m])
    tally.add_sums(acc[:k], drawn=drawn, returned=drawn - absolute, sat_time=sat_time, sat_any=sat_any)
    return tally.finish(t, y[: ints.n], ended_by, integrator=integrator, stored=ints.stored(y), **info)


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
    ints = _model(loop)
    tally = Tally(loop, x0, ints.names, power_split=power_split)
    p = loop.plant
    n = ints.n
    y = ints.initial(x0)
    peaks = _Peaks(ints)
    peaks(y)
    acc = np.zeros(ints.n_int)
    sat_time = np.zeros(ints.m)
    sat_any = 0.0
    every = max(1, int(round(out_dt / dt)))
    n_max = int(np.ceil(t_max / dt))
    E0 = tally.E0
    tally.record(0.0, *ints.outputs(y))
    ended_by = "time_limit"
    step = 0
    forced = loop.forcing is not None  # an external step or noise: run to t_max (no free decay)
    for step in range(1, n_max + 1):
        k1, g1 = ints(y, (step - 1) * dt)
        yp = y + dt * k1
        k2, g2 = ints(yp, step * dt)
        sat = ints.saturated(y)
        sat_time += dt * sat
        sat_any += dt * bool(sat.any())
        y = y + 0.5 * dt * (k1 + k2)
        acc += 0.5 * dt * (g1 + g2)
        t = step * dt
        x = y[:n]
        E = float(x @ p.energy_matrix @ x)
        if not np.isfinite(E):
            raise ArithmeticError(f"rk2: the run diverged at t = {t:.4g} s (step = {dt:g} s unresolved)")
        tally.watch_energy(t, E)
        tally.peak_cmd = np.maximum(tally.peak_cmd, np.abs(loop.command(x)))
        out = ints.outputs(y)  # x, applied voltages, currents: once a step for the peaks and the record
        tally.peak_V = np.maximum(tally.peak_V, np.abs(out[1]))
        peaks(y, out[2])
        if step % every == 0:
            tally.record(t, *out)
        if progress is not None and step % 256 == 0:
            progress(t, t_max)
        if t >= t_record and E <= energy_tol * E0 and not forced:
            ended_by = "energy_tolerance"
            break
    t = step * dt
    if tally.times[-1] != t:
        tally.record(t, *ints.outputs(y))
    return _finish(tally, ints, acc, sat_time, sat_any, t, y, ended_by, "rk2", step=dt, peaks=peaks, **peaks.info())


def radau_system(model, ny: int):
    """``(fun, jac)`` for ``solve_ivp``: the model's ``ny`` states, then its integrands, each motor's
    saturation time and the any-motor saturation time, integrated alongside (``model(y, t)``,
    ``model.saturated(y)``, ``model.n_int``: :func:`_model`'s or a hardware model's contract)."""

    def fun(t, z):
        ydot, g = model(z[:ny], t)
        sat = model.saturated(z[:ny]).astype(float)
        return np.concatenate([ydot, g, sat, [float(sat.any())]])

    def jac(t, z):
        _, _, Jy, Jg = model(z[:ny], t, jacobian=True)
        J = np.zeros((z.size, z.size))
        J[:ny, :ny] = Jy
        J[ny : ny + model.n_int, :ny] = Jg
        return J

    return fun, jac


class _Handover:
    """Radau -> exact hand-over of a hardware run: once no limit can act again along the
    unsaturated loop, the rest of the run is that linear loop, which the exact engine integrates
    exactly (with the power split) from there.

    The constraint rows are linear, ``|C x| <= b``: the voltage rows ``K x`` and the hardware's
    current and stroke rows (:meth:`.loop.ClosedLoop.hardware_rows`). Two invariant sets prove
    them, either one enough, checked at each of Radau's accepted steps (an event: ``O(n^2)``):

    * the invariant ellipsoid ``x'Px <= c`` (:attr:`.loop.ClosedLoop.invariant_ellipsoid`, ``P``
      from the loop's Lyapunov equation);
    * the modal bound ``sum_j |C_i v_j| |c_j| <= b_i`` (:meth:`.loop.ClosedLoop.row_bound`,
      ``x = sum_j v_j c_j`` in closed-loop modes, each decaying; the set it bounds is invariant).

    On a lightly damped structure with a stiff motor pole the ellipsoid is far too round: on the
    2-element proof-mass loop (current limit 2 A) ``x'Px / c`` is still 5e9 at t = 3 s, where the
    modal bound is 0.93 of the limits (measured); it is kept for loops whose eigenbasis is
    ill-conditioned (where ``row_bound`` falls back to it anyway).

    ``why`` says why a run is not handed over (``None``: it may be): added states (slew rate,
    inductance) the exact engine does not have, an external step or noise, or an unstable loop.
    """

    #: Margin on the limits: the hand-over state is Radau's (dense output, to its tolerance),
    #: so it is taken a little inside the proven set.
    MARGIN = 1e-6

    def __init__(self, loop: ClosedLoop, n: int):
        self.loop, self.n = loop, n
        hw = loop.hardware
        self.why: str | None = None
        if loop.forcing is not None:
            self.why = "an external step or noise acts"
        elif not hw.linear_tail:
            added = " and ".join(w for w, on in (("the slew amplifier's", hw.slew_rate is not None),
                                                 ("the inductance's", hw.inductance is not None)) if on)
            self.why = f"{added} states are not states of the exact engine's loop x' = A x + B sat(-K x)"
        elif not loop.asymptotically_stable:
            self.why = "the unsaturated loop is not asymptotically stable (no invariant set)"
        else:
            finite = np.isfinite(loop.V_max)
            Ch, bh = loop.hardware_rows()
            self.C = np.vstack([loop.K[finite], Ch])
            self.b = np.concatenate([loop.V_max[finite], bh]) * (1 - self.MARGIN)
            ell = loop.invariant_ellipsoid
            self.P, self.level = (None, None) if ell is None else (ell[0], ell[1] * (1 - self.MARGIN))

    def event(self, t, z) -> float:
        """Below zero inside a proven set: the smaller of ``x'Px / level`` and the largest modal
        bound over its limit, minus 1."""
        x = z[: self.n]
        modal = float(np.max(self.loop.row_bound(self.C, x) / self.b))
        if self.P is None:
            return modal - 1.0
        return min(float(x @ self.P @ x) / self.level, modal) - 1.0

    def inside(self, x) -> bool:
        return self.event(0.0, x) <= 0.0

    def finish(self, x, t_h: float, *, t_max: float, E_target: float, t_record: float, out_dt: float,
               power_split: bool):
        """The exact engine on the loop without hardware from ``x`` at ``t_h`` (s) to the same energy
        target (J) or ``t_max``: its solver (its tally holds each motor's drawn and returned energy)."""
        from dataclasses import replace

        from .exact import ExactSolver
        from .options import ExactOptions

        free = replace(self.loop, hardware=None)
        E_h = float(free.plant.energy(x))
        tol = min(max(E_target / E_h, 1e-300), 1 - 1e-12) if E_h > 0 else 0.5
        o = ExactOptions()
        solver = ExactSolver(free, x, t_max=t_max - t_h, energy_tol=tol, t_record=max(t_record - t_h, 0.0),
                             out_dt=out_dt, h=o.switch_step, levels=o.levels, power_split=power_split,
                             store_bytes=o.cache_mb * 2**20)
        solver.tally.inner = True  # the Radau run's tally says what qualifies the whole run's tail
        solver.run()
        return solver


def run_radau(
    loop: ClosedLoop, x0: NDArray, options: RadauOptions, *, t_max: float, energy_tol: float, t_record: float,
    out_dt: float, power_split: bool = True, progress: Callable[[float, float], None] | None = None,
) -> SimulationResult:
    """SciPy ``solve_ivp(method="Radau")`` with the analytic Jacobian, on the augmented ODE,
    to the relative tolerance ``options.rtol``; ``progress(t, t_max)`` after each accepted step
    if given (an event function that never fires: the steps are unchanged)."""
    from scipy.integrate import solve_ivp

    rtol = options.rtol
    ints = _model(loop)
    tally = Tally(loop, x0, ints.names, power_split=power_split)
    p = loop.plant
    n, ny = ints.n, ints.n_y
    m = ints.m
    E0 = tally.E0
    peaks = _Peaks(ints)

    fun, jac = radau_system(ints, ny)

    def low_energy(t, y):
        x = y[:n]
        return float(x @ p.energy_matrix @ x) - energy_tol * E0

    low_energy.terminal = True
    low_energy.direction = -1

    reached = [0.0]

    def report(t, y):  # evaluated at each accepted step; constant, so it never fires
        # the step before: the end event may be located inside the step just taken
        if progress is not None:
            progress(reached[0], t_max)
        reached[0] = max(reached[0], float(t))
        peaks(y[:ny])  # the peak current (every run) and stroke at every accepted step
        return 1.0

    hardware = _has_hardware(loop)
    watch = [report]
    hand = _Handover(loop, n) if hardware and options.handover else None
    if hand is not None and hand.why is None:
        def handover(t, z):
            return hand.event(t, z)

        handover.terminal = True
        handover.direction = -1
    else:
        handover = None
    y0 = ints.initial(x0)
    y = np.concatenate([y0, np.zeros(ints.n_int + m + 1)])
    peaks(y0)
    forcing = loop.forcing
    if forcing is None:
        x_scale = np.maximum(np.abs(x0), 1e-3 * np.max(np.abs(x0)))
        stop, extra = low_energy, {}
    else:  # from rest, the scale is the static response to the step or to one held noise value
        x_scale = _forced_scale(loop, x0)
        # run to t_max (the disturbance goes on); never step over a held noise value
        stop, extra = None, ({"max_step": forcing.hold} if forcing.values is not None else {})
    # the added states' scale: the stall current, the supply voltage
    vscale = np.where(np.isfinite(loop.V_max), loop.V_max, 1.0)
    added = [vscale / p.R_a] * (hardware and ints.i_at is not None) + [vscale] * (hardware and ints.v_at is not None)
    added = np.concatenate(added) if added else np.zeros(0)
    scale = np.concatenate([x_scale, added, np.ones(ints.n_int + m + 1)])
    atol = rtol * scale
    t0, ended_by = 0.0, "time_limit"
    times, states = [0.0], [y.copy()]
    handed = hand is not None and hand.why is None and hand.inside(y0[:n])  # never limited from the start
    for t_end, events in ((min(t_record, t_max), None), (t_max, stop)):
        if t_end <= t0 or handed:
            continue
        grid = np.arange(np.floor(t0 / out_dt + 1) * out_dt, t_end, out_dt)
        grid = np.append(grid[grid < t_end * (1 - 1e-12)], t_end)
        # low_energy stays t_events[0], the hand-over the next
        evs = ([events] if events is not None else []) + ([handover] if handover is not None else []) + watch
        sol = solve_ivp(fun, (t0, t_end), y, method="Radau", jac=jac, rtol=rtol, atol=atol, t_eval=grid,
                        events=evs or None, **extra)
        if sol.status < 0:
            raise ArithmeticError(f"radau: {sol.message}")
        if np.size(sol.t):  # none when an event ends the run before the first output time
            times += list(sol.t)
            states += list(np.asarray(sol.y).T)
        if sol.status == 1:
            k = 0 if events is not None and sol.t_events[0].size else 1 if events is not None else 0
            t0, y = float(sol.t_events[k][-1]), sol.y_events[k][-1]
            times.append(t0)
            states.append(y)
            if events is not None and k == 0:
                ended_by = "energy_tolerance"
            else:
                handed = True
            break
        t0, y = float(sol.t[-1]), sol.y[:, -1]
    if handed and t0 < t_max:
        # on to the next output time: the exact engine's run ends on its output grid (the last output time
        # before its t_max), so it starts on the same grid to end at t_max (no limit acts in between)
        t_g = math.ceil(t0 / out_dt - 1e-9) * out_dt
        if t_g < t0:  # t0 just past a grid time (within the rounding slack): the next one, not that one
            t_g += out_dt
        t_g = min(t_g, t_max)
        if t_g > t0:
            sol = solve_ivp(fun, (t0, t_g), y, method="Radau", jac=jac, rtol=rtol, atol=atol, t_eval=[t_g],
                            events=([stop] if stop is not None and t0 >= t_record else []) + watch or None)
            if sol.status < 0:
                raise ArithmeticError(f"radau: {sol.message}")
            if sol.status == 1:  # the energy tolerance on the way: the run ends there
                t0, y, handed, ended_by = float(sol.t_events[0][-1]), sol.y_events[0][-1], False, "energy_tolerance"
            else:
                t0, y = t_g, sol.y[:, -1]
            times.append(t0)
            states.append(y)
    for t, s in zip(times, states):
        x, u, i = ints.outputs(s[:ny])
        if t > 0:
            tally.watch_energy(t, float(x @ p.energy_matrix @ x))
        tally.record(t, x, u, i)
        tally.peak_cmd = np.maximum(tally.peak_cmd, np.abs(loop.command(x)))
        tally.peak_V = np.maximum(tally.peak_V, np.abs(u))
        peaks(s[:ny])
    acc = y[ny : ny + ints.n_int]
    sat_time = y[ny + ints.n_int : ny + ints.n_int + m]
    if not handed or t0 >= t_max:
        res = _finish(tally, ints, acc, sat_time, float(y[-1]), t0, y[:ny], ended_by, "radau", rtol=rtol,
                      peaks=peaks, **peaks.info())
        if hand is not None and hand.why is not None:  # after the tally's own notes
            from dataclasses import replace

            res = replace(res, notes=res.notes + (f"radau ran to the end: no hand-over to the exact engine "
                                                  f"({hand.why})",))
        return res
    # no limit can act again: the exact engine from here, its indices added to Radau's
    solver = hand.finish(y[:n], t0, t_max=t_max, E_target=energy_tol * E0, t_record=t_record, out_dt=out_dt,
                         power_split=power_split)
    sub, st = solver.finish(), solver.tally
    # the exact run's sums over its span: its totals less the tail it added (the tail is added again
    # below, after the energy audit of the whole span, as every run's)
    tail = solver.loop.tail(solver.x) if sub.tail_added else {}
    drawn, returned = st.drawn.copy(), st.returned.copy()
    for j in range(m):
        part = tail.get(f"P{j}", 0.0)
        if part >= 0:
            drawn[j] -= part
        else:
            returned[j] -= part
    if power_split:
        per_motor = drawn + returned
    else:  # only the sum of the P_k is reported (J_P_net): all of it on the first motor
        per_motor = np.eye(m)[0] * (sub.indices.J_P_net - sum(tail.get(f"P{j}", 0.0) for j in range(m)))
    vals = {"J": sub.indices.J, "J_D": sub.indices.J_D, "J_R": sub.indices.J_R, "J_S": sub.indices.J_S or 0.0}
    sums = np.zeros(len(ints.names))
    for j, name in enumerate(ints.names):
        if name[0] == "P" and name[1:].isdigit():
            sums[j] = per_motor[int(name[1:])]
        else:
            sums[j] = vals.get(name, 0.0) - tail.get(name, 0.0)
    tally.add_sums(sums, drawn=drawn, returned=returned)
    n_x = sub.x.shape[1]
    z = sub.x if sub.compensator_x is None else np.hstack([sub.x, sub.compensator_x])
    if z.shape[0] > 1:
        tally.record_many(sub.t[1:] + t0, z[1:], sub.V[1:], sub.current[1:])
        tally.watch_block(sub.t[1:] + t0, sub.energy[1:])
    tally.peak_V = np.maximum(tally.peak_V, sub.peak_voltage)
    tally.peak_cmd = np.maximum(tally.peak_cmd, sub.peak_command)
    peaks.current = max(peaks.current, sub.peak_current)  # the exact engine's, at its steps
    if ints.stops.size:
        peaks.stroke = max(peaks.stroke, float(np.abs(sub.x[:, ints.stops[ints.stops < n_x]]).max(initial=0.0)))
    tally.notes.append(f"handed over to the exact engine at t = {t0:.6g} s (inside an invariant set of the "
                       "unsaturated loop: no voltage, current or stroke limit can act again)")
    tally.notes.extend(sub.notes)
    own = tail if sub.tail_added else None
    return _finish(tally, ints, acc, sat_time, float(y[-1]), t0 + sub.t_end, solver.x, sub.ended_by, "radau",
                   rtol=rtol, handover_time=t0, own_tail=own, peaks=peaks, **peaks.info())
