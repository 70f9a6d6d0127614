"""A sampled (digital) state-feedback controller: zero-order hold at ``f_s``, optional one-sample delay.

The command is computed from the state sampled at ``t_k = k / f_s`` and held: ``V(t) = V_k`` on
``[t_k, t_k+1)``, with ``V_k = sat(-K x_k)`` or, with a one-sample computational delay,
``V_k = sat(-K x_{k-1})`` (``V_0 = 0``: nothing computed yet). Saturation acts on the held value.
Between samples the plant is linear with a constant input, so with ``w = [x; V]``, ``w' = F w``,
``F = [[A, B], [0, 0]]``, every interval is exact: ``w(t_k + s) = e^{F s} w_k`` (the top blocks of
``e^{F h}`` are the zero-order-hold discretisation ``Phi, Gamma``), and every index over it is
``w_k' X(h) w_k`` with ``X(s) = int_0^s e^{F't} W e^{F t} dt`` (Van Loan's block exponential at a
step short against the motor pole, doubled up: ``X(2s) = X(s) + e^{F's} X(s) e^{F s}``; a direct
Van Loan exponential at ``h`` would multiply ``e^{+|lambda| h}`` by ``e^{-|lambda| h}``).

The motor powers are split into drawn and returned on sub-intervals of each hold (exact end values
and first two derivatives, :func:`.tally.positive_part`; where the power changes sign, halved with
exact propagators until the split converges, :class:`PowerSplit`), graded from the motor pole's time
constant at the hold's start, where each held-voltage step starts its transient. Once the sampled loop provably cannot
saturate again (its command stays inside the limits on a Lyapunov ellipsoid of the closed-loop
sample map), the rest is added exactly: ``sum_k w_k' X w_k = w' Y w`` with
``Y = M' Y M + X`` (a discrete Lyapunov equation).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from .loop import ClosedLoop
from .result import SimulationResult
from .exact.power_split import _SPLIT_DEPTH, refine_halves
from .tally import Tally, positive_part

__all__ = ["hold_integrals", "zoh", "sampled_margin", "discrete_lyapunov", "sample_ended", "run_sampled", "check_rate",
           "PowerSplit"]


def zoh(A: NDArray, B: NDArray, h: float) -> tuple[NDArray, NDArray]:
    """Zero-order-hold discretisation ``(Phi, Gamma)`` of ``x' = A x + B V`` over ``h`` (s)."""
    n, m = B.shape
    E = sla.expm(_F(A, B) * h)
    return E[:n, :n], E[:n, n:]


def sampled_margin(A: NDArray, B: NDArray, K: NDArray, rate: float, delay: bool = False) -> float:
    """Stability margin (1/s) of the unsaturated loop ``V = -K x`` sampled at ``rate`` (Hz) with a zero-order
    hold: ``-ln(rho) f_s``, ``rho`` the spectral radius of the map from sample to sample (over ``[x; V]`` with
    a one-sample ``delay``); the continuous loop's ``-max Re lambda`` as ``rate -> inf``, < 0 when unstable."""
    Phi, Gam = zoh(A, B, 1.0 / rate)
    m = B.shape[1]
    M = np.block([[Phi, Gam], [-K, np.zeros((m, m))]]) if delay else Phi - Gam @ K
    rho = float(np.abs(np.linalg.eigvals(M)).max())
    return float(-np.log(rho) * rate)


def discrete_lyapunov(M: NDArray, X: NDArray) -> NDArray[np.float64]:
    """``Y = sum_k (M')^k X M^k``, the solution of ``M' Y M - Y + X = 0`` (``M`` Schur stable), solved on
    the balanced ``D^-1 M D`` (a diagonal of powers of two, exact): the map over ``[x; V]`` mixes volts
    with metres and its condition number falls from about 1e7 to 30, so SciPy's solve no longer warns
    of a singular system (rcond 1e-19 unbalanced; both agree to 1e-12 on the study's plants)."""
    _, (d, _) = sla.matrix_balance(M, permute=False, separate=True)
    Yb = sla.solve_discrete_lyapunov((M / d[:, None] * d[None, :]).T, X * d[:, None] * d[None, :])
    return Yb / d[:, None] / d[None, :]


def _F(A: NDArray, B: NDArray) -> NDArray:
    n, m = B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    return F


def hold_integrals(A: NDArray, B: NDArray, forms: list[NDArray], h: float) -> tuple[NDArray, list[NDArray]]:
    """``e^{F h}`` and ``X(h) = int_0^h e^{F't} W e^{F t} dt`` for each form ``W`` over ``w = [x; V]``
    with ``V`` held (see the module docstring)."""
    F = _F(A, B)
    N = F.shape[0]
    rate = float(np.abs(np.linalg.eigvals(F)).max()) if N else 0.0
    k = max(0, math.ceil(math.log2(max(rate * h, 1e-300)))) if rate * h > 0.5 else 0
    s = h / 2**k
    Ws = np.array(forms).reshape(len(forms), N, N)
    # Van Loan at s: expm([[-F', W], [0, F]] s) = [[., E12], [0, e^{F s}]], X(s) = e^{F s}' E12
    Xs = []
    for W in Ws:
        M = np.block([[-F.T, W], [np.zeros((N, N)), F]]) * s
        E = sla.expm(M)
        Es, E12 = E[N:, N:], E[:N, N:]
        Xs.append(Es.T @ E12)
    Es = sla.expm(F * s)
    for _ in range(k):
        Xs = [X + Es.T @ X @ Es for X in Xs]
        Es = Es @ Es
    return Es, [0.5 * (X + X.T) for X in Xs]


def sample_ended(tally: Tally, E: float, t: float, E0: float, rate: float, t_record: float,
                 energy_tol: float) -> bool:
    """The checks at each sample time ``t`` (s) of a sampled run, with the energy ``E`` (J) there: a
    divergence (``E`` not finite or above ``1e12 E0``) raises ``ArithmeticError``, the energy is
    watched by the tally, and ``True`` says the run has decayed to ``energy_tol E0`` (after ``t_record``)."""
    if not math.isfinite(E) or E > 1e12 * E0:
        raise ArithmeticError(f"sampled: the run diverged at t = {t:.4g} s (the loop is unstable at {rate:g} Hz)")
    tally.watch_energy(t, E)
    return t >= t_record and E <= energy_tol * E0


def check_rate(rate: object, field: str = "sample_rate") -> float:
    """``rate`` (Hz) as a float if finite and > 0, else a one-line ``ValueError`` naming ``field``."""
    ok = isinstance(rate, (int, float)) and not isinstance(rate, bool) and math.isfinite(rate) and rate > 0
    if not ok:
        raise ValueError(f"{field}: must be a finite rate > 0 Hz, got {rate!r}")
    return float(rate)


def _substeps(loop: ClosedLoop, h: float) -> int:
    """Uniform sub-intervals per hold for the power split: 16 per period of the fastest lightly
    damped oscillation (closed loop and open loop), at least 1, at most 64."""
    w = loop.fastest_light_oscillation
    return int(min(64, max(1, math.ceil(h * w / (2 * math.pi) * 16)))) if w > 0 else 1


def _widths(loop: ClosedLoop, h: float) -> list[float]:
    """The power split's sub-intervals of a hold (s): first a geometric run from a sixteenth of the
    fastest time constant (every held-voltage step starts the motor pole's transient, 85 us on a
    study motor: over uniform sub-intervals of milliseconds its current crossed zero unseen), each
    twice the last, up to the uniform width of :func:`_substeps`; then equal ones to the end."""
    uniform = h / _substeps(loop, h)
    F = _F(loop.plant.A, loop.plant.B)
    rate = float(np.abs(np.linalg.eigvals(F)).max()) if F.size else 0.0
    graded, d = [], 0.0625 / rate if rate > 0 else uniform
    while d < uniform and sum(graded) + d < h:
        graded.append(d)
        d *= 2
    rest = h - sum(graded)
    count = max(1, math.ceil(rest / uniform - 1e-9))
    return graded + [rest / count] * count


class PowerSplit:
    """Drawn energy of each motor over cells of one linear law ``z' = F z`` (``F = [[A, B], [0, 0]]``,
    ``V = V_rows z``, ``i = i_rows z``), from the cells' exact start and end states and the exact
    integrals of their powers.

    Each cell is split by its power's quintic Hermite interpolant (:func:`.tally.positive_part`);
    where that changes sign, the cell is halved with exact propagators and integrals until two
    successive splits agree to ``_SPLIT_RTOL`` of its absolute energy (at most ``_SPLIT_DEPTH``
    halvings), as the exact engine's :mod:`.exact.power_split` does: the interpolant cannot follow
    a transient of the motor pole over a long cell (measured: 3e-5 of a 4 ms cell's energy)."""

    def __init__(self, A: NDArray, B: NDArray, P_forms: list[NDArray], V_rows: NDArray, i_rows: NDArray):
        self.A, self.B, self.P_forms = A, B, P_forms
        F = _F(A, B)
        self.rows = [V_rows, V_rows @ F, V_rows @ F @ F, i_rows, i_rows @ F, i_rows @ F @ F]
        self._halves: dict[float, tuple[NDArray, NDArray]] = {}

    def _power(self, Z: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        V, dV, ddV, i, di, ddi = (Z @ r.T for r in self.rows)
        return V * i, dV * i + V * di, ddV * i + 2 * dV * di + V * ddi

    def _half(self, width: float) -> tuple[NDArray, NDArray]:
        if width not in self._halves:
            if len(self._halves) > 256:  # the widths after switches are many: keep the store bounded
                self._halves.clear()
            E, X = hold_integrals(self.A, self.B, self.P_forms, width)
            self._halves[width] = (E, np.array(X))
        return self._halves[width]

    def drawn(self, starts: NDArray, ends: NDArray, total: NDArray, width: float, depth: int = _SPLIT_DEPTH,
              whole=None) -> NDArray:
        """Drawn energy ``(cells, m)`` (J) of cells of ``width`` (s) from ``starts`` to ``ends``
        ``(cells, N)`` with power integrals ``total`` ``(cells, m)``; returned is ``total - drawn``."""
        drawn, returned = whole if whole is not None else \
            positive_part(total, *self._power(starts), *self._power(ends), width)
        mixed = (drawn != 0) & (returned != 0)
        rows = np.nonzero(mixed.any(axis=1))[0]
        if depth == 0 or not rows.size:
            return drawn
        E, XP = self._half(width / 2)
        z, e1, tot, mix = starts[rows], ends[rows], total[rows], mixed[rows]
        zm = z @ E.T
        first = np.einsum("kij,ci,cj->ck", XP, z, z)
        mid = self._power(zm)
        h1 = positive_part(first, *self._power(z), *mid, width / 2)
        h2 = positive_part(tot - first, *mid, *self._power(e1), width / 2)
        out = drawn.copy()
        out[rows] = refine_halves(drawn[rows], returned[rows], mix, h1, h2, lambda need, whole: self.drawn(
            np.vstack([z[need], zm[need]]), np.vstack([zm[need], e1[need]]),
            np.vstack([first[need], (tot - first)[need]]), width / 2, depth - 1, whole))
        return out


class _Hold:
    """Exact integrals of one hold interval for many holds at once."""

    def __init__(self, loop: ClosedLoop, h: float, power_split: bool):
        p = loop.plant
        self.n, self.m = p.n_states, p.n_motors
        self.names = list(loop.forms)
        widths = _widths(loop, h) if power_split else [h]
        self.widths = sorted(set(widths), key=widths.index)
        width_of = [self.widths.index(d) for d in widths]
        # per distinct width: e^{F d} and the forms' X(d); per sub-interval: its width's
        per = [hold_integrals(p.A, p.B, [loop.forms[k] for k in self.names], d) for d in self.widths]
        self.Xd = np.array([per[g][1] for g in width_of])  # (subs, forms, n+m, n+m)
        powers = [np.eye(self.n + self.m)]
        for g in width_of:
            powers.append(per[g][0] @ powers[-1])
        self.Esub = np.array(powers)  # (subs+1, n+m, n+m): the sub-interval ends from the hold's start
        self.groups = [np.array([i for i, g in enumerate(width_of) if g == j]) for j in range(len(self.widths))]
        self.split = power_split and self.m > 0
        self.P_idx = [self.names.index(f"P{j}") for j in range(self.m)] if self.split else []
        N = self.n + self.m
        self.XP = [np.hstack(list(per[j][1][i] for i in self.P_idx)) if self.split else np.zeros((N, 0))
                   for j in range(len(self.widths))]  # per width (N, m N)
        V_rows = np.hstack([np.zeros((self.m, self.n)), np.eye(self.m)])  # V held: w's last entries
        self.splitter = PowerSplit(p.A, p.B, [loop.forms[f"P{j}"] for j in range(self.m)], V_rows,
                                   loop.current_matrix)

    def __call__(self, w: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """For holds starting at ``w`` ``(B, n+m)``: the forms' integrals summed ``(k,)``, the motors'
        drawn and returned energy summed ``(m,)``, and the end states ``(B, n)``."""
        N = w.shape[1]
        subs = len(self.Esub) - 1
        W = (w @ self.Esub.reshape(-1, N).T).reshape(w.shape[0], subs + 1, N)  # (B, subs+1, n+m)
        acc = np.zeros(len(self.names))
        drawn, returned = np.zeros(self.m), np.zeros(self.m)
        for j, idx in enumerate(self.groups):  # the sub-intervals of one width together
            starts = W[:, idx].reshape(-1, N)
            acc += np.einsum("fij,ij->f", self.Xd[idx[0]], starts.T @ starts)
            if not self.split:
                continue
            ends = W[:, idx + 1].reshape(-1, N)
            tot = ((starts @ self.XP[j]) * np.tile(starts, (1, self.m))).reshape(-1, self.m, N).sum(axis=2)
            a = self.splitter.drawn(starts, ends, tot, self.widths[j])
            drawn += a.sum(axis=0)
            returned += (tot - a).sum(axis=0)
        return acc, drawn, returned, W[:, -1, : self.n]


def run_sampled(loop: ClosedLoop, x0: NDArray, rate: float, delay: bool = False, *, t_max: float,
                energy_tol: float, t_record: float = 0.0, out_dt: float = 0.01, power_split: bool = True,
                progress: Callable[[float, float], None] | None = None, block: int = 512) -> SimulationResult:
    """Run the sampled loop from ``x0`` at ``rate`` (Hz) until the energy is below ``energy_tol E0``
    (after ``t_record``) or ``t_max``; the rest is added exactly once the loop cannot saturate again.

    Holds are taken one at a time while a motor may saturate, then (the sample map linear) in
    blocks of ``block``."""
    p = loop.plant
    if getattr(p, "physical", p) is not p:
        raise ValueError("controller: a sampled controller needs a full-state gain (lqr, energy_lqr)")
    h = 1.0 / check_rate(rate)
    m = p.n_motors
    hold = _Hold(loop, h, power_split)
    names = hold.names
    K, vmax, G = loop.K, loop.V_max, loop.current_matrix
    tally = Tally(loop, x0, names, power_split=power_split)
    E0, WE = tally.E0, p.energy_matrix
    every = max(1, int(round(out_dt / h)))
    acc = np.zeros(len(names))
    drawn, returned = np.zeros(m), np.zeros(m)
    sat_time, sat_any = np.zeros(m), 0.0
    M, Xh, S = _sample_map(p.A, p.B, K, hold, delay)
    stable = bool(np.max(np.abs(np.linalg.eigvals(M))) < 1)
    x = np.asarray(x0, float).copy()
    V = np.zeros(m) if delay else np.clip(-K @ x, -vmax, vmax)
    k_max = int(math.ceil(t_max / h - 1e-9))
    ended_by, k, linear = "time_limit", 0, False
    while k < k_max:
        if not linear and k % 64 == 0 and stable and np.all(np.abs(-K @ x) < vmax) and np.all(np.abs(V) < vmax):
            z = np.concatenate([x, V]) if delay else x
            linear = _cannot_saturate(M, K, S, z, vmax)
        if linear:  # a block of holds of the linear sample map z_{k+1} = M z_k
            a, dr, rt, b_used, x, V, done, _ = linear_block(hold, M, tally, x, V, k, min(block, k_max - k), h,
                                                          delay=delay, every=every, t_record=t_record,
                                                          energy_tol=energy_tol)
            acc += a
            drawn += dr
            returned += rt
            k += b_used
            if done:
                ended_by = "energy_tolerance"
                break
        else:  # one hold at a time: V may be clipped
            w = np.concatenate([x, V])
            if k % every == 0:
                tally.record(k * h, x, V, G @ w)
            a, dr, rt, ends = hold(w[None])
            acc += a
            drawn += dr
            returned += rt
            sat = np.abs(V) >= vmax * (1 - 1e-12)
            sat_time += h * sat
            sat_any += h * bool(sat.any())
            tally.peak_cmd = np.maximum(tally.peak_cmd, np.abs(K @ x))
            tally.peak_V = np.maximum(tally.peak_V, np.abs(V))
            tally.saw_current(G @ w)
            x_next = ends[0]
            V = np.clip(-K @ (x if delay else x_next), -vmax, vmax)
            x = x_next
            k += 1
            t = k * h
            if sample_ended(tally, float(x @ WE @ x), t, E0, rate, t_record, energy_tol):
                ended_by = "energy_tolerance"
                break
        if progress is not None:
            progress(k * h, t_max)
    t_end = k * h
    tally.record(t_end, x, V, G @ np.concatenate([x, V]))
    tally.add_sums(acc, drawn=drawn, returned=returned, sat_time=sat_time, sat_any=sat_any)
    z = np.concatenate([x, V]) if delay else x
    tail = None
    if stable and _cannot_saturate(M, K, S, z, vmax):
        Y = [discrete_lyapunov(M, X) for X in Xh]
        tail = {name: float(z @ Yf @ z) for name, Yf in zip(names, Y)}
        tally.bound_tail_current(float(modal_reach(M, current_rows(hold, G, K, delay), z).max(initial=0.0)), t_end)
    return tally.finish(t_end, x, ended_by, integrator="sampled", own_tail=tail, step=h)


def linear_block(hold: _Hold, M: NDArray, tally: Tally, x: NDArray, V: NDArray, k: int, b: int, h: float, *,
                 delay: bool, every: int, t_record: float, energy_tol: float):
    """Up to ``b`` holds of the unsaturated sample map ``M`` from sample ``k`` at ``(x, V)``, stopping
    after the first whose end is below the energy tolerance (after ``t_record``); records every
    ``every``-th sample on ``tally`` and its peaks.

    Returns the forms' integrals, drawn and returned energy (per motor), the holds taken, the state
    and held command at the next sample, whether the tolerance was reached, and the holds' starts
    ``w = [x; V]`` ``(holds, n+m)``."""
    loop = tally.loop
    n, K, G, WE = hold.n, loop.K, loop.current_matrix, loop.plant.energy_matrix
    z = np.concatenate([x, V]) if delay else x
    Z = [z]
    for _ in range(b):
        Z.append(M @ Z[-1])
    Z = np.array(Z)
    xs = Z[:, :n]
    Vs = Z[:, n:] if delay else -xs @ K.T
    E = np.einsum("bi,ij,bj->b", xs[1:], WE, xs[1:])
    t = (k + 1 + np.arange(b)) * h
    done = np.nonzero((t >= t_record) & (E <= energy_tol * tally.E0))[0]
    b_used = int(done[0]) + 1 if done.size else b
    w = np.hstack([xs[:b_used], Vs[:b_used]])
    a, dr, rt, _ = hold(w)
    for j in range(b_used):
        if (k + j) % every == 0:
            tally.record((k + j) * h, xs[j], Vs[j], G @ w[j])
    tally.watch_block(t[:b_used], E[:b_used])
    tally.peak_cmd = np.maximum(tally.peak_cmd, np.abs(Vs[: b_used + 1]).max(axis=0))
    tally.peak_V = np.maximum(tally.peak_V, np.abs(Vs[:b_used]).max(axis=0))
    tally.saw_current(w @ G.T)
    return a, dr, rt, b_used, xs[b_used], Vs[b_used], bool(done.size), w


def _sample_map(A, B, K, hold: _Hold, delay: bool):
    """The unsaturated loop from sample to sample, ``z_{k+1} = M z_k``, one hold's forms over ``z``
    and the map ``S`` with ``x = S z``: ``z = x`` (no delay, ``V = -K x``) or ``z = [x; V]`` (delay)."""
    n, m = B.shape
    Eh = hold.Esub[-1]
    Phi, Gam = Eh[:n, :n], Eh[:n, n:]
    Es = hold.Esub[:-1]
    Xh = np.einsum("sia,sfij,sjb->fab", Es, hold.Xd, Es)  # one hold's forms over w
    if delay:
        M = np.block([[Phi, Gam], [-K, np.zeros((m, m))]])
        L = np.eye(n + m)
        S = np.hstack([np.eye(n), np.zeros((n, m))])
    else:
        M = Phi - Gam @ K
        L = np.vstack([np.eye(n), -K])
        S = np.eye(n)
    return M, [L.T @ X @ L for X in Xh], S


def modal_reach(M: NDArray, C: NDArray, z: NDArray) -> NDArray[np.float64]:
    """Upper bound on ``sup_{k>=0} |C_i M^k z|`` for every row ``i`` (every ``|mu_j| < 1``).

    Writes ``z = sum_j v_j c_j`` in the eigenvectors of ``M``, so ``|C M^k z| <= sum_j |C v_j| |c_j|``;
    falls back to the invariant ellipsoid of ``M' P M - P = -I`` when the eigenvectors are
    ill-conditioned (as :meth:`.loop.ClosedLoop.command_bound` does)."""
    mu, Vec = np.linalg.eig(M)
    cond = np.linalg.cond(Vec)
    if cond < 1e8:
        c = np.linalg.solve(Vec, z)
        CV = np.abs(C @ Vec)
        return CV @ np.abs(c) + 1e-12 * cond * CV.sum(axis=1) * np.abs(c).max()
    P = discrete_lyapunov(M, np.eye(M.shape[0]))
    P = 0.5 * (P + P.T)
    return np.sqrt(float(z @ P @ z) * np.einsum("ij,jk,ik->i", C, np.linalg.inv(P), C))


def current_rows(hold: _Hold, G: NDArray, K: NDArray, delay: bool) -> NDArray[np.float64]:
    """The motors' currents at every sub-grid point of a hold from its sample's ``z``:
    ``i(t_k + s) = G e^{F s} L z_k`` stacked over the points ``(points m, dim z)``."""
    n, m = hold.n, hold.m
    L = np.eye(n + m) if delay else np.vstack([np.eye(n), -K])
    return np.vstack([G @ E @ L for E in hold.Esub])


def _cannot_saturate(M, K, S, z, vmax) -> bool:
    """True if ``|K x_j| < V_max`` for every later sample of the unsaturated sample map from ``z``
    (:func:`modal_reach` of the rows ``K S``, ``x = S z``)."""
    if not np.all(np.isfinite(vmax)):
        return True
    return bool(np.all(modal_reach(M, K @ S, z) <= (1 - 1e-9) * vmax))
