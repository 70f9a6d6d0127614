"""A second exact method for the saturated loop, for the tests: each region's flow in closed form.

Not part of flexdamp: measured 2-4x slower than the default (dyadic) exact engine in NumPy
(its per-step overhead: about 1 ms a step, a step per switch), it is kept here as an
independent check of that engine, which it shares nothing with but the regions' matrices
(``Ahat``, the probe, the forms) and the tally that names the indices. The region is balanced
before its Schur form (the eigenvalues' rounding is then relative to the balanced norm, not to
the stiff motor pole's: the closed-form state agrees with ``expm`` to 5e-12 at 0.5 s, 2e-8
unbalanced).

In a region the loop is ``z' = Ahat z`` (:mod:`flexdamp.simulate.exact.regions`). Its complex Schur form, sorted to
put the eigenvalue 0 first and block-diagonalised (a Sylvester equation), splits
``Ahat = M diag(T_s, Lambda) M^-1``: ``T_s`` (``k x k``, upper triangular, its diagonal zero to
rounding) holds the constant input and the free angles of the saturated motors it drives (a
Jordan chain: such an angle ramps), ``Lambda`` is diagonal, every other mode. So
``z(s) = M [e^{T_s s} a; e^{Lambda s} b]`` with ``e^{T_s s}`` a polynomial of degree below
``k + 2`` (the two extra terms carry the diagonal's rounding): the commands, voltages and
currents at any time, and every quadratic index over any interval (:meth:`ModalRegion.integrals`),
are closed-form sums. No step size enters the flow or the indices.

What is located numerically is where the switches (and the sign changes of the motor powers,
for the drawn/returned split) are: the first root of a command against its limit, on a grid of
12 points per period of the fastest oscillation the probe still carries (finer near a switch,
for the motors' fast electrical transients). Between grid points a root can hide only where the
cubic Hermite interpolant of the end values and slopes comes within its error bound
(``sum_j a_j min(2, (|lambda_j| d)^4 / 384)``, as ``ClosedLoop.switch_step`` bounds it)
of the limit: such intervals are sampled 32 times finer. The root is refined by safeguarded
Newton steps to rounding.

A region whose basis ``M`` is ill-conditioned (``cond >= 1e8``: a defective mode other than the
eigenvalue 0, rigid-body modes) raises :class:`NotModal`.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from flexdamp.simulate.exact.grid import MAX_STEP
from flexdamp.simulate.exact.probe import probe_layout
from flexdamp.simulate.exact.regions import Region, RegionCache
from flexdamp.simulate.loop import ClosedLoop
from flexdamp.simulate.result import SimulationResult
from flexdamp.simulate.tally import Tally

__all__ = ["ModalRegion", "ModalSolver", "NotModal", "run_modal"]

_ZERO = 1e-12  # |lambda| <= _ZERO ||Ahat||_1: the eigenvalue 0 (rounding of an exact zero is ~1e-17)
_COND = 1e8  # a worse-conditioned modal basis: NotModal
_EXTRA = 2  # polynomial terms beyond the Jordan chain: the rounding of T_s's diagonal
_PER_PERIOD = 12  # grid points per period of the fastest oscillation carried
_POINTS = 256  # most grid points of one step
_FIRST = 16  # grid points of the first step in a region
_FRESH = 12  # finer points (d 2^-j, j = 12..1) at the start of a segment: the motors' fast transients
_FINE = 32  # a suspect grid interval is sampled this much finer
_SERIES = 30  # terms of the series of int_0^T s^p e^{lambda s} ds where |lambda T| < 1
_STUCK = 64  # switches in a row at the same instant: chattering, NotModal


class NotModal(ArithmeticError):
    """A region of the run has no well-conditioned modal basis, or the switches chatter."""


def _psi(lam: NDArray, T: NDArray, P: int) -> NDArray[np.complex128]:
    """``int_0^T s^p e^{lam s} ds`` for ``p < P``: ``(len(T), P, len(lam))``.

    ``p = 0``: ``expm1(lam T) / lam`` (NumPy's complex ``expm1`` keeps its digits near 0; ``T``
    where ``lam = 0``). ``p > 0``: where ``|lam T| < 1`` the power series (no cancellation), else
    the recursion ``psi_p = (T^p e^{lam T} - p psi_{p-1}) / lam`` (stable there for ``p < 7``).
    """
    T = np.asarray(T, dtype=float)
    x = T[:, None] * lam[None, :]
    zero = lam == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        psi0 = np.where(zero[None, :], T[:, None], np.expm1(x) / np.where(zero, 1.0, lam)[None, :])
    if P == 1:
        return psi0[:, None, :]
    out = np.empty((T.size, P, lam.size), dtype=complex)
    out[:, 0] = psi0
    ex = np.exp(x)
    prev = psi0
    inv = 1.0 / np.where(zero, 1.0, lam)[None, :]
    for p in range(1, P):
        prev = (T[:, None] ** p * ex - p * prev) * inv
        out[:, p] = prev
    small = np.abs(x) < 1.0
    if small.any():
        ti, li = np.nonzero(small)
        xs = x[ti, li][:, None] ** np.arange(_SERIES) / _FACT  # (k, M)
        m = np.arange(_SERIES)
        for p in range(1, P):
            out[ti, p, li] = (xs / (p + m + 1)).sum(axis=1) * T[ti] ** (p + 1)
    return out


_FACT = np.cumprod(np.concatenate([[1.0], np.arange(1.0, _SERIES)]))


class ModalRegion:
    """One saturation region (a ``Region``) in modal coordinates.

    Attributes
    ----------
    k, lam : int, ndarray
        The size of the block of the eigenvalue 0, and the other eigenvalues (1/s).
    cond : float
        The condition number of the basis ``M``.
    """

    def __init__(self, region: Region):
        # balanced first (D^-1 Ahat D): the eigenvalues' rounding is relative to the balanced norm
        A, (D, _) = sla.matrix_balance(region.Ahat, permute=False, separate=True)
        N = A.shape[0]
        scale = float(np.abs(A).sum(axis=0).max()) or 1.0
        T, Q, k = sla.schur(A.astype(complex), output="complex", sort=lambda lam: abs(lam) <= _ZERO * scale)
        T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
        X = sla.solve_sylvester(T11, -T22, -T12) if 0 < k < N else np.zeros((k, N - k), dtype=complex)
        lam, W = np.linalg.eig(T22) if k < N else (np.zeros(0, complex), np.zeros((0, 0), complex))
        Vs = Q[:, :k]
        Vf = (Q[:, k:] + Vs @ X) @ W
        Vs, Vf = D[:, None] * Vs, D[:, None] * Vf  # back to z
        M = np.hstack([Vs, Vf])
        self.cond = float(np.linalg.cond(M))
        if not self.cond < _COND:
            raise NotModal(f"region {region.pattern}: modal basis condition {self.cond:.3g}")
        self.region, self.pattern, self.k, self.lam = region, region.pattern, k, lam
        self.Minv = np.linalg.inv(M)
        self.Vs, self.Vf = Vs, Vf
        self.P = P = k + _EXTRA
        Tp = [np.eye(k, dtype=complex)]
        for p in range(1, P):
            Tp.append(Tp[-1] @ T11 / p)
        self.Tpow = np.array(Tp)  # T_s^p / p!
        self.slow_rate = float(np.abs(np.diag(T11)).max()) if k else 0.0
        probe = region.probe
        self.PS, self.PF = probe @ Vs, probe @ Vf
        self.N = N
        self._outS = np.ascontiguousarray(np.vstack([Vs, self.PS]).T)  # states and probes at once
        self._outF = np.ascontiguousarray(np.vstack([Vf, self.PF]).T)
        forms = region.forms
        L = region.L
        Fz = np.einsum("ai,fab,bj->fij", L, forms.W, L)
        Fz = 0.5 * (Fz + Fz.transpose(0, 2, 1))
        Fm = np.einsum("ai,fab,bj->fij", M, Fz, M)
        self.Fss, self.Fsf = np.ascontiguousarray(Fm[:, :k, :k]), np.ascontiguousarray(Fm[:, :k, k:])
        self.Fff_flat = np.ascontiguousarray(Fm[:, k:, k:]).reshape(len(Fm), -1)
        self.mu = (lam[:, None] + lam[None, :]).ravel()
        with np.errstate(divide="ignore"):
            self._inv_mu = np.where(self.mu != 0, 1.0 / np.where(self.mu != 0, self.mu, 1.0), 0.0)
        pq = np.arange(P)[:, None] + np.arange(P)[None, :] + 1
        self._pq = pq

    def coords(self, z: NDArray) -> tuple[NDArray, NDArray]:
        c = self.Minv @ z
        return c[: self.k], c[self.k:]

    def advance(self, a: NDArray, b: NDArray, s: float) -> tuple[NDArray, NDArray]:
        """The modal coordinates ``s`` seconds on."""
        return (s ** np.arange(self.P)) @ (self.Tpow @ a), b * np.exp(self.lam * s)

    def _parts(self, a: NDArray, b: NDArray, s: NDArray) -> tuple[NDArray, NDArray]:
        Sp = s[:, None] ** np.arange(self.P)
        return Sp @ (self.Tpow @ a), np.exp(np.outer(s, self.lam)) * b

    def at(self, a: NDArray, b: NDArray, s: NDArray) -> tuple[NDArray, NDArray]:
        """The augmented states ``(len(s), n+1)`` and the probes ``(len(s), 8m)`` at times ``s`` on."""
        As, Bs = self._parts(a, b, s)
        out = (As @ self._outS + Bs @ self._outF).real
        return out[:, : self.N], out[:, self.N:]

    def rows_at(self, alpha: NDArray, b: NDArray, rows: NDArray, s: NDArray) -> NDArray[np.float64]:
        """Probe ``rows`` at times ``s``, ``(len(s), len(rows))``, from ``alpha = Tpow @ a``."""
        Sp = s[:, None] ** np.arange(self.P)
        return (Sp @ (alpha @ self.PS[rows].T) + np.exp(np.outer(s, self.lam)) @ (self.PF[rows] * b).T).real

    def states(self, a: NDArray, b: NDArray, s: NDArray) -> NDArray[np.float64]:
        """The augmented states ``(len(s), n+1)`` at times ``s`` on."""
        As, Bs = self._parts(a, b, s)
        return (As @ self.Vs.T + Bs @ self.Vf.T).real

    def integrals(self, a: NDArray, b: NDArray, T: NDArray) -> NDArray[np.float64]:
        """Every form's integral over ``[0, T]`` for each ``T`` (s): ``(len(T), forms)``."""
        T = np.asarray(T, dtype=float)
        nT, P, nf = T.size, self.P, self.lam.size
        alpha = self.Tpow @ a  # (P, k): a(s) = sum_p s^p alpha_p
        S = np.matmul(np.matmul(alpha, self.Fss), alpha.T)  # (forms, P, P)
        H = T[:, None, None] ** self._pq / self._pq
        out = S.reshape(S.shape[0], -1) @ H.reshape(nT, -1).T  # (forms, nT)
        if nf:
            G = np.matmul(alpha, self.Fsf).reshape(S.shape[0], -1)  # (forms, P nf)
            Psi = _psi(self.lam, T, P) * b  # (nT, P, nf)
            out = out + 2 * (G @ Psi.reshape(nT, -1).T)
            out = out + self.Fff_flat @ (self._phi(T) * np.outer(b, b).ravel()).T
        return out.real.T

    def _phi(self, T: NDArray) -> NDArray[np.complex128]:
        """``int_0^T e^{(lam_i + lam_j) s} ds``, ``(len(T), nf^2)``: ``(e^{lam_i T} e^{lam_j T} - 1) /
        (lam_i + lam_j)``, and ``expm1`` where ``|(lam_i + lam_j) T| < 0.5`` (no cancellation)."""
        E = np.exp(np.outer(T, self.lam))
        out = ((E[:, :, None] * E[:, None, :]).reshape(T.size, -1) - 1.0) * self._inv_mu
        x = np.outer(T, self.mu)
        near = np.abs(x) < 0.5
        if near.any():
            ti, li = np.nonzero(near)
            mu = self.mu[li]
            out[ti, li] = np.where(mu != 0, np.expm1(x[ti, li]) * self._inv_mu[li], T[ti])
        return out

    def amplitudes(self, b: NDArray, rows: slice | NDArray) -> NDArray[np.float64]:
        """``|PF_rj b_j|``: what mode ``j`` moves probe row ``r`` by now, ``(rows, modes)``."""
        return np.abs(self.PF[rows] * b)


class _Columns:
    """Functions whose roots the solver locates, each affine in one probe row: column ``c`` is
    ``alpha_c pr[rows_c] + beta_c`` with slope ``alpha_c pr[rates_c]``, of motor ``motor_c``."""

    def __init__(self, rows, rates, alpha, beta, motor):
        self.rows, self.rates = np.array(rows, dtype=int), np.array(rates, dtype=int)
        self.alpha, self.beta = np.array(alpha, dtype=float), np.array(beta, dtype=float)
        self.motor = np.array(motor, dtype=int)
        self._pair = {c: np.array([r, q]) for c, (r, q) in enumerate(zip(self.rows, self.rates))}

    def values(self, PR: NDArray) -> tuple[NDArray, NDArray]:
        """Every column and its slope at probes ``PR`` (rows of times)."""
        return PR[:, self.rows] * self.alpha + self.beta, PR[:, self.rates] * self.alpha

    def column(self, region: ModalRegion, alpha: NDArray, b: NDArray, c: int, s: NDArray) -> tuple[NDArray, NDArray]:
        """Column ``c`` and its slope at times ``s`` (the region's two probe rows only)."""
        v = region.rows_at(alpha, b, self._pair[c], s)
        return self.alpha[c] * v[:, 0] + self.beta[c], self.alpha[c] * v[:, 1]


class ModalSolver:
    """One run of the exact engine's modal solver from ``x0``, advanced by :meth:`step`; the
    arguments and the stopping rules are ``ExactSolver``'s (no switch step or
    levels: none enters).

    Attributes
    ----------
    t : float
        Time (s).
    region : ModalRegion
        The region of the state; ``a``, ``b`` its modal coordinates.
    status, ended_by : str
        As ``ExactSolver``'s.
    """

    def __init__(self, loop: ClosedLoop, x0: NDArray[np.float64], *, t_max: float, energy_tol: float,
                 t_record: float, out_dt: float, power_split: bool):
        plant = loop.plant
        self.loop, self.n, self.m = loop, plant.n_states, plant.n_motors
        self.layout = lay = probe_layout(self.m)
        self.t_max, self.energy_tol, self.t_record, self.out_dt = t_max, energy_tol, t_record, out_dt
        self.power_split = power_split and self.m > 0
        m = self.m
        keep = ["J", "J_D", "J_R"] + ([f"P{k}" for k in range(m)] if self.power_split else ["J_P"])
        keep += [k for k in ("J_S",) if k in loop.forms]
        forms = {k: loop.forms[k] for k in keep}
        self.cache = RegionCache(plant.A, plant.B, loop.K, loop.V_max, forms, loop.current_matrix, out_dt, 1)
        names = self.cache.names
        self.per_motor = np.array([names.index(f"P{k}") for k in range(m)], dtype=int) if self.power_split else None
        self._vmax = np.asarray(loop.V_max, dtype=float)
        self._modal: dict[tuple[int, ...], ModalRegion] = {}
        self.WE = plant.energy_matrix
        x0 = np.asarray(x0, dtype=float)
        self.tally = Tally(loop, x0, names, power_split=power_split)
        z = np.append(x0, 1.0)
        self.region = self._region(self.cache.classify(loop.command(x0)))
        self.a, self.b = self.region.coords(z)
        pr = self.region.region.probe @ z
        self.tally.record(0.0, x0, pr[lay.voltage], pr[lay.current])
        self.tally.entered(0.0, self.region.pattern)
        self.t, self.fresh, self.free = 0.0, True, False
        self._next_out = 1
        self._stuck = 0
        self._points = _FIRST
        self._exit_cols: dict[tuple[int, ...], _Columns] = {}
        self._power_cols: dict[tuple[int, ...], _Columns] = {}
        self.alpha = self.region.Tpow @ self.a
        self.first_step = self.longest_step = None
        self.status, self.ended_by = "running", None
        self._result: SimulationResult | None = None

    def _region(self, pattern: tuple[int, ...]) -> ModalRegion:
        if pattern not in self._modal:
            self._modal[pattern] = ModalRegion(self.cache[pattern])
        return self._modal[pattern]

    @property
    def z(self) -> NDArray[np.float64]:
        return self.region.states(self.a, self.b, np.zeros(1))[0]

    # -- the grid ------------------------------------------------------------------------------

    def _spacing(self) -> float:
        """The grid step (s): 12 points per period of the fastest oscillation the commands,
        voltages or currents still carry (1e-10 of the largest share of a row), at most
        ``MAX_STEP`` (and the slow block's rounding kept negligible)."""
        r, lay = self.region, self.layout
        rows = np.r_[lay.command, lay.voltage, lay.current]
        amp = r.amplitudes(self.b, rows)
        if amp.size:
            top = amp.max(axis=1, keepdims=True)
            carried = (amp > 1e-10 * top).any(axis=0) & (np.abs(r.lam.imag) > 0)
            w = float(np.abs(r.lam.imag[carried]).max()) if carried.any() else 0.0
        else:
            w = 0.0
        d = MAX_STEP if w <= 0 else min(MAX_STEP, 2 * math.pi / w / _PER_PERIOD)
        if r.slow_rate > 0:
            d = min(d, 1e-3 / (r.slow_rate * _POINTS))
        return d

    def _grid(self, d: float) -> NDArray[np.float64]:
        """The step's grid from 0: after a switch 16 points (and the finer start), then 4x more
        per step up to 256 (a region may soon be left: the points past the switch are wasted)."""
        self._points = _FIRST if self.fresh else min(4 * self._points, _POINTS)
        s = d * np.arange(1, self._points + 1)
        if self.fresh:
            s = np.concatenate([d * 2.0 ** -np.arange(_FRESH, 0, -1), s])
        return np.concatenate([[0.0], s])

    # -- roots ---------------------------------------------------------------------------------

    def _margins(self, s: NDArray, d: NDArray) -> NDArray[np.float64]:
        """Bound on the cubic Hermite interpolant's error of every probe row over each grid
        interval ``[s_i, s_i + d_i]``: ``(intervals, rows)``."""
        r = self.region
        if not r.lam.size:
            return np.zeros((s.size, r.PF.shape[0]))
        amp = np.abs(r.PF * self.b)  # (rows, modes) at the step's start
        decay = np.exp(np.outer(s, r.lam.real))  # (intervals, modes)
        err = np.minimum(2.0, (np.abs(r.lam)[None, :] * d[:, None]) ** 4 / 384.0)
        return (decay * err) @ amp.T + 1e-13 * amp.sum(axis=1)[None, :]

    def _roots(self, cols: _Columns, s: NDArray, PR: NDArray, margin: NDArray, first: bool) -> list[tuple[float, int]]:
        """Sign changes of the columns ``cols`` on the grid ``s`` (probes ``PR``): the first one
        (``first``) or all, as ``(time, column)``."""
        f, df = cols.values(PR)
        if first:
            f[0] = np.maximum(f[0], 0.0)  # on the boundary after a switch: inside
        lo, hi = f[:-1], f[1:]
        brackets = [(s[i], s[i + 1], lo[i, c], int(c)) for i, c in zip(*np.nonzero((lo >= 0) != (hi >= 0)))]
        # a root pair between grid points: where the interpolant's extremum comes within its error of zero
        turn = np.sign(df[:-1]) != np.sign(df[1:])
        if turn.any():
            h = np.diff(s)[:, None]
            q = _hermite_extreme(lo, hi, df[:-1] * h, df[1:] * h)
            near = turn & ((lo >= 0) == (hi >= 0)) & ((np.abs(q) <= margin[:, cols.rows]) | ((q >= 0) != (lo >= 0)))
            for i, c in zip(*np.nonzero(near)):
                if first and brackets and s[i] >= brackets[0][0]:
                    break
                fine = np.linspace(s[i], s[i + 1], _FINE + 1)
                col = cols.column(self.region, self.alpha, self.b, c, fine)[0]
                flips = np.nonzero((col[:-1] >= 0) != (col[1:] >= 0))[0]
                brackets += [(fine[j], fine[j + 1], col[j], int(c)) for j in flips]
        brackets.sort()
        if first and brackets:
            brackets = [b for b in brackets if b[0] == brackets[0][0]]
        out = sorted((self._refine(cols, a, b, fa, c), c) for a, b, fa, c in brackets)
        return out[:1] if first else out

    def _refine(self, cols: _Columns, a: float, b: float, fa: float, c: int) -> float:
        """The root of column ``c`` (value ``fa`` at ``a``) in ``[a, b]``: safeguarded Newton
        (bisection where a step leaves the bracket), to 1e-12 of the bracket."""
        # (Newton may close in from one side only: its last iterate, not the bracket's end)
        tol = 1e-12 * (b - a)
        x = 0.5 * (a + b)
        for _ in range(80):
            fv, dv = cols.column(self.region, self.alpha, self.b, c, np.array([x]))
            fx, dfx = float(fv[0]), float(dv[0])
            if (fx >= 0) == (fa >= 0):
                a, fa = x, fx
            else:
                b = x
            nx = x - fx / dfx if dfx != 0 else 0.5 * (a + b)
            if not a < nx < b:
                nx = 0.5 * (a + b)
            if abs(nx - x) <= tol:
                return nx
            if b - a <= tol:
                return b
            x = nx
        return b

    # -- stepping ------------------------------------------------------------------------------

    def step(self) -> str | None:
        """Advance over one grid (up to the first switch, the energy stop or ``t_max``)."""
        if self.status != "running":
            raise RuntimeError("step: the run has finished")
        r, tally = self.region, self.tally
        d = self._spacing()
        self.first_step = d if self.first_step is None else self.first_step
        self.longest_step = max(self.longest_step or 0.0, d)
        s = self._grid(d)
        left = self.t_max - self.t
        if s[-1] >= left:
            s = np.concatenate([s[s < left], [left]])
        Z, PR = r.at(self.a, self.b, s)
        end, why, switch = s[-1], None, None
        self.alpha = r.Tpow @ self.a
        exits = self._exits(r)
        if not self.free and exits.rows.size:
            margin = self._margins(s[:-1], np.diff(s))
            got = self._roots(exits, s, PR, margin, first=True)
            if got:
                end, switch = got[0]
                switch = int(exits.motor[switch])
        E = np.einsum("ij,jk,ik->i", Z[:, : self.n], self.WE, Z[:, : self.n])
        tt = self.t + s
        stop = np.nonzero((tt[1:] >= self.t_record) & (E[1:] <= self.energy_tol * tally.E0) & (s[1:] <= end))[0]
        if stop.size:
            end, switch, why = s[1 + stop[0]], None, "energy_tolerance"
        if switch is None and why is None and end >= left:
            why = "time_limit"
        Ze, PRe = r.at(self.a, self.b, np.array([end]))
        self._book(s, PR, E, end, Ze[0], PRe[0])
        if switch is not None:
            self._switch(switch, end, Ze[0])
        else:
            self.a, self.b = r.advance(self.a, self.b, end)
            self.t += end
            self.fresh = False
            self._stuck = 0
        if why is None and not self.free and not any(self.region.pattern) and \
                self.loop.in_invariant_set(Ze[0, : self.n]):
            self.free = True  # no motor can saturate again
            if not self.power_split and self.t >= self.t_record:
                why = "invariant_set"
        if why is None and self.t >= self.t_max:
            why = "time_limit"
        if why is not None:
            self.status, self.ended_by = "finished", why
        return self.ended_by

    def _book(self, s: NDArray, PR: NDArray, E: NDArray, end: float, ze: NDArray, pre: NDArray) -> None:
        """The tally over ``[t, t + end]`` (state ``ze``, probe ``pre`` at its end): integrals, the
        power split, saturation time, peaks, energy watch and the output samples."""
        r, lay, tally = self.region, self.layout, self.tally
        inside = s[1:] < end
        PRk = np.vstack([PR[1:][inside], pre])
        tally.peak_cmd = np.maximum(tally.peak_cmd, np.abs(PRk[:, lay.command]).max(axis=0))
        tally.peak_V = np.maximum(tally.peak_V, np.abs(PRk[:, lay.voltage]).max(axis=0))
        sat = np.array(r.pattern) != 0
        drawn = returned = None
        if self.power_split:
            I, drawn, returned = self._split(s, PR, end, pre, self._margins(s[:-1], np.diff(s)))
        else:
            I = r.integrals(self.a, self.b, np.array([end]))[0]
        tally.add_sums(I, drawn, returned, end * sat, end if sat.any() else 0.0)
        x_end = ze[: self.n]
        tally.watch_block(self.t + np.concatenate([s[1:][inside], [end]]),
                          np.concatenate([E[1:][inside], [x_end @ self.WE @ x_end]]))
        outs = []
        while self._next_out * self.out_dt <= self.t + end * (1 + 1e-15):
            outs.append(self._next_out * self.out_dt)
            self._next_out += 1
        if outs:
            so = np.clip(np.array(outs) - self.t, 0.0, end)
            Zo, Po = r.at(self.a, self.b, so)
            tally.record_many(np.array(outs), Zo[:, : self.n], Po[:, lay.voltage], Po[:, lay.current])

    def _split(self, s: NDArray, PR: NDArray, end: float, pre: NDArray,
               margin: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """Every form's integral over ``[0, end]``, and each motor's drawn and returned energy there:
        its power ``V i`` integrated exactly between the roots of ``V`` and of ``i`` (one sign between)."""
        r, m = self.region, self.m
        keep = s < end
        sg = np.concatenate([s[keep], [end]])
        cols = self._powers(r)
        roots = self._roots(cols, sg, np.vstack([PR[keep], pre]), margin[: keep.sum()], first=False)
        T = np.array(sorted({t for t, _ in roots if 0 < t < end}) + [end])
        cum = r.integrals(self.a, self.b, T)  # (breakpoints, forms): one call for every motor
        drawn, returned = np.zeros(m), np.zeros(m)
        for k in range(m):
            mine = np.array([t for t, c in roots if cols.motor[c] == k and 0 < t < end] + [end])
            at = np.searchsorted(T, mine)
            pieces = np.diff(np.concatenate([[0.0], cum[at, self.per_motor[k]]]))
            drawn[k] = pieces[pieces > 0].sum()
            returned[k] = pieces[pieces <= 0].sum()
        return cum[-1], drawn, returned

    def _exits(self, r: ModalRegion) -> _Columns:
        """The region's exit columns: ``V_max -+ u`` of a linear motor, ``+-u - V_max`` of a
        saturated one (> 0 inside)."""
        if r.pattern not in self._exit_cols:
            lay, vm = self.layout, self._vmax
            rows, rates, alpha, beta, motor = [], [], [], [], []
            for k, p in enumerate(r.pattern):
                if not np.isfinite(vm[k]):
                    continue
                for sign in ((-1.0, 1.0) if p == 0 else (float(p),)):
                    rows.append(lay.command.start + k)
                    rates.append(lay.command_rate.start + k)
                    alpha.append(sign)
                    beta.append(vm[k] if p == 0 else -vm[k])
                    motor.append(k)
            self._exit_cols[r.pattern] = _Columns(rows, rates, alpha, beta, motor)
        return self._exit_cols[r.pattern]

    def _powers(self, r: ModalRegion) -> _Columns:
        """The columns whose roots bound the sign of each motor's power: ``V`` of the linear
        motors (a saturated one's is constant) and every ``i``."""
        if r.pattern not in self._power_cols:
            lay = self.layout
            lin = [k for k, p in enumerate(r.pattern) if p == 0]
            ks = lin + list(range(self.m))
            rows = [lay.voltage.start + k for k in lin] + [lay.current.start + k for k in range(self.m)]
            rates = [lay.voltage_rate.start + k for k in lin] + [lay.current_rate.start + k for k in range(self.m)]
            self._power_cols[r.pattern] = _Columns(rows, rates, [1.0] * len(rows), [0.0] * len(rows), ks)
        return self._power_cols[r.pattern]

    def _switch(self, column: int, end: float, z: NDArray) -> None:
        """Into the region the crossing of motor ``column`` at ``t + end`` (state ``z``) leads to."""
        r = self.region
        pattern = list(r.pattern)
        u = float(self.loop.command(z[: self.n])[column])
        pattern[column] = 0 if pattern[column] else (1 if u > 0 else -1)
        self._stuck = self._stuck + 1 if end <= 1e-14 * max(self.t, 1.0) else 0
        if self._stuck > _STUCK:
            raise NotModal(f"chattering at t = {self.t:.6g} s")
        self.t += end
        self.region = self._region(tuple(pattern))
        self.a, self.b = self.region.coords(z)
        self.fresh = True
        self.tally.n_switches += 1
        self.tally.entered(self.t, self.region.pattern)

    def run(self, progress: Callable[[float, float], None] | None = None) -> SimulationResult:
        """Step to the end and :meth:`finish`; ``progress(t, t_max)`` (s) after each step if given."""
        while self.status == "running":
            self.step()
            if progress is not None:
                progress(self.t, self.t_max)
        return self.finish()

    def finish(self) -> SimulationResult:
        """The result of the finished run (the tail added by the tally where the loop is free)."""
        if self.status != "finished":
            raise RuntimeError("finish: the run has not finished (step until status is 'finished')")
        if self._result is None:
            z, lay = self.z, self.layout
            if self.tally.last_time != self.t:
                pr = self.region.region.probe @ z
                self.tally.record(self.t, z[: self.n], pr[lay.voltage], pr[lay.current])
            self._result = self.tally.finish(self.t, z[: self.n], self.ended_by, integrator="exact",
                                             regions=len(self._modal), step=self.first_step,
                                             longest_step=self.longest_step, store_MB=0.0, rebuilt=0)
        return self._result


def _hermite_extreme(f0, f1, g0, g1):
    """The extreme value of the cubic Hermite interpolant on ``[0, 1]`` with end values ``f0, f1``
    and end slopes ``g0, g1`` (per unit interval), at its interior stationary point."""
    # p(t) = f0 + g0 t + c2 t^2 + c3 t^3
    c2 = 3 * (f1 - f0) - 2 * g0 - g1
    c3 = 2 * (f0 - f1) + g0 + g1
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.maximum(c2 * c2 - 3 * c3 * g0, 0.0)
        sq = np.sqrt(disc)
        t1 = np.where(c3 != 0, (-c2 + sq) / (3 * c3), np.where(c2 != 0, -g0 / (2 * c2), 0.5))
        t2 = np.where(c3 != 0, (-c2 - sq) / (3 * c3), t1)
    best = np.minimum(np.abs(f0), np.abs(f1)) * np.sign(f0)
    for t in (t1, t2):
        t = np.clip(np.nan_to_num(t, nan=0.5), 0.0, 1.0)
        v = f0 + g0 * t + c2 * t * t + c3 * t ** 3
        best = np.where(np.abs(v) < np.abs(best), v, best)
    return best


def run_modal(loop: ClosedLoop, x0: NDArray[np.float64], *, t_max: float, energy_tol: float, t_record: float,
              out_dt: float, power_split: bool,
              progress: Callable[[float, float], None] | None = None) -> SimulationResult:
    """:class:`ModalSolver` run to its end (raises :class:`NotModal` where it does not apply)."""
    return ModalSolver(loop, x0, t_max=t_max, energy_tol=energy_tol, t_record=t_record, out_dt=out_dt,
                       power_split=power_split).run(progress)
