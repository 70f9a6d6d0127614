"""Book-keeping shared by the integrators: indices, power split, saturation, series, tail."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .loop import ClosedLoop
from .result import Indices, SimulationResult

__all__ = ["Tally", "positive_part"]

_GRID = np.linspace(0.0, 1.0, 33)
_B = np.stack([2 * _GRID**3 - 3 * _GRID**2 + 1, _GRID**3 - 2 * _GRID**2 + _GRID, -2 * _GRID**3 + 3 * _GRID**2, _GRID**3 - _GRID**2])
# trapezoid weights on the grid, per unit step length
_TRAP = np.full(len(_GRID), 1.0 / (len(_GRID) - 1))
_TRAP[[0, -1]] *= 0.5


def positive_part(total, p0, d0, p1, d1, tau):
    """Split exact step integrals ``total`` of powers ``p`` (arrays over motors) into drawn (> 0)
    and returned (< 0) parts.

    The sign pattern comes from the cubic Hermite interpolant of each ``p`` (exact
    end values and slopes); the parts are corrected so they add up to ``total``.
    """
    c = np.tensordot(_B.T, np.array([p0, tau * d0, p1, tau * d1]), axes=(1, 0))  # (33, ...)
    cpos = np.maximum(c, 0.0)
    pos = np.tensordot(_TRAP, cpos, axes=(0, 0)) * tau
    neg = np.tensordot(_TRAP, c - cpos, axes=(0, 0)) * tau
    span = pos - neg
    wpos = np.divide(pos, span, out=(total >= 0).astype(float), where=span > 0)
    delta = total - (pos + neg)
    # all weights are positive: neg == 0 exactly when c >= 0 on the whole grid, pos == 0 when c <= 0
    drawn = np.where(neg == 0, total, np.where(pos == 0, 0.0, pos + delta * wpos))
    return drawn, total - drawn


class Tally:
    """Accumulates one run; :meth:`finish` turns it into a :class:`SimulationResult`."""

    def __init__(self, loop: ClosedLoop, x0: NDArray, names: list[str], *, power_split: bool):
        self.loop = loop
        self.names = names
        self.power_split = power_split
        p = loop.plant
        m = p.n_motors
        self.acc = np.zeros(len(names))
        self.drawn = np.zeros(m)
        self.returned = np.zeros(m)
        self.sat_time = np.zeros(m)
        self.sat_any = 0.0
        self.peak_V = np.zeros(m)
        self.peak_cmd = np.abs(loop.command(x0))
        self.n_switches = 0
        self.E0 = float(p.energy(np.asarray(x0, float)))
        if not self.E0 > 0:
            raise ValueError("initial: the initial state holds no energy")
        self.t_1pct: float | None = None
        self._last = (0.0, self.E0)
        # time series, in chunks of rows (one per record call or block)
        self._series: list[tuple[NDArray, NDArray, NDArray, NDArray]] = []
        self.last_time: float | None = None
        self.notes: list[str] = []
        self.result: SimulationResult | None = None

    def record(self, t: float, x: NDArray, V: NDArray, i: NDArray) -> None:
        """Store one output sample."""
        self._series.append((np.array([t], float), np.array(x)[None], np.array(V)[None], np.array(i)[None]))
        self.last_time = t

    def record_many(self, t: NDArray, x: NDArray, V: NDArray, i: NDArray) -> None:
        """Store output samples ``t`` ``(s,)`` with rows ``x``, ``V``, ``i``."""
        self._series.append((np.array(t, float), np.array(x), np.array(V), np.array(i)))
        self.last_time = float(t[-1])

    def _stack(self, k: int) -> NDArray:
        return np.concatenate([part[k] for part in self._series])

    @property
    def times(self) -> NDArray:
        return self._stack(0)

    def add_step(self, tau, region, integrals, p_idx, probe0, probe1, m) -> None:
        """One exact step of ``region``: ``integrals`` of every form, probes at both ends."""
        self.acc += integrals
        if region.any_saturated:
            self.sat_time += tau * region.saturated
            self.sat_any += tau
        self.peak_cmd = np.maximum(self.peak_cmd, np.abs(probe1[:m]))
        self.peak_V = np.maximum(self.peak_V, np.abs(probe1[2 * m : 3 * m]))
        if self.power_split and self.drawn.size:
            V0, i0, dV0, di0 = (probe0[k * m : (k + 1) * m] for k in range(2, 6))
            V1, i1, dV1, di1 = (probe1[k * m : (k + 1) * m] for k in range(2, 6))
            drawn, returned = positive_part(
                integrals[p_idx], V0 * i0, dV0 * i0 + V0 * di0, V1 * i1, dV1 * i1 + V1 * di1, tau
            )
            self.drawn += drawn
            self.returned += returned

    def add_block(self, tau, region, totals, steps_p, PR, m) -> None:
        """Many equal steps of one region at once: ``totals`` of every form ``(k,)``, the
        motor powers' integrals per step ``steps_p`` ``(s, m)`` (``None`` without the
        power split), probes ``PR`` ``(s+1, 6m)``."""
        s = PR.shape[0] - 1
        self.acc += totals
        if region.any_saturated:
            self.sat_time += s * tau * region.saturated
            self.sat_any += s * tau
        self.peak_cmd = np.maximum(self.peak_cmd, np.abs(PR[1:, :m]).max(axis=0))
        self.peak_V = np.maximum(self.peak_V, np.abs(PR[1:, 2 * m : 3 * m]).max(axis=0))
        if self.power_split and self.drawn.size:
            V, i, dV, di = (PR[:, k * m : (k + 1) * m] for k in range(2, 6))
            p, dp = V * i, dV * i + V * di
            drawn, returned = positive_part(steps_p, p[:-1], dp[:-1], p[1:], dp[1:], tau)
            self.drawn += drawn.sum(axis=0)
            self.returned += returned.sum(axis=0)

    def watch_block(self, t, E) -> None:
        if self.t_1pct is None:
            hit = np.nonzero(E <= 0.01 * self.E0)[0]
            if hit.size:
                j = int(hit[0])
                if j > 0:
                    self._last = (float(t[j - 1]), float(E[j - 1]))
                self.watch_energy(float(t[j]), float(E[j]))
        self._last = (float(t[-1]), float(E[-1]))

    def add_sums(self, integrals, drawn=None, returned=None, sat_time=None, sat_any=0.0) -> None:
        """For integrators that accumulate their own quadratures."""
        self.acc += integrals
        if drawn is not None:
            self.drawn += drawn
            self.returned += returned
        if sat_time is not None:
            self.sat_time += sat_time
            self.sat_any += sat_any

    def watch_energy(self, t: float, E: float) -> None:
        if self.t_1pct is None and E <= 0.01 * self.E0:
            t0, E0 = self._last
            target = 0.01 * self.E0
            if E0 > target and E > 0:  # interpolate log E between step ends
                frac = np.log(E0 / target) / np.log(E0 / E)
                self.t_1pct = float(t0 + frac * (t - t0))
            else:
                self.t_1pct = float(t)
        self._last = (t, E)

    def finish(self, t_end: float, x_end: NDArray, ended_by: str, *, integrator: str, **info) -> SimulationResult:
        loop, p = self.loop, self.loop.plant
        vals = dict(zip(self.names, self.acc))
        if "J_P" not in vals:  # integrated per motor only
            vals["J_P"] = sum(vals[f"P{k}"] for k in range(p.n_motors))
        E_end = float(p.energy(x_end))
        audit = (self.E0 - E_end + vals["J_P"] - vals["J_R"]) / self.E0
        tail_added = False
        if loop.asymptotically_stable and (loop.in_invariant_set(x_end) or not np.all(np.isfinite(loop.V_max))):
            tail = loop.tail(x_end)
            for k in vals:
                vals[k] += tail[k]
            for k in range(p.n_motors):
                part = tail[f"P{k}"]
                if part >= 0:
                    self.drawn[k] += part
                else:
                    self.returned[k] += part
            tail_added = True
        else:
            why = "could still saturate" if loop.asymptotically_stable else "is not asymptotically stable"
            self.notes.append(f"stopped at t = {t_end:.4g} s by {ended_by} while the loop {why}: indices are truncated there")
        for k, v in vals.items():
            if not np.isfinite(v):
                raise ArithmeticError(f"{integrator}: index {k} is not finite (the run diverged)")
        idx = Indices(
            J=float(vals["J"]),
            J_P_net=float(vals["J_P"]),
            J_P_drawn=float(self.drawn.sum()) if self.power_split else None,
            J_P_abs=float((self.drawn - self.returned).sum()) if self.power_split else None,
            J_D=float(vals["J_D"]),
            J_R=float(vals["J_R"]),
        )
        for key, value in info.items():
            self.notes.append(f"{key}={value}")
        states = self._stack(1)
        self.result = SimulationResult(
            integrator=integrator,
            indices=idx,
            E0=self.E0,
            E_end=E_end,
            t_end=float(t_end),
            energy_audit=float(audit),
            ended_by=ended_by,
            tail_added=tail_added,
            saturation_time=self.sat_time.copy(),
            saturated_time_any=float(self.sat_any),
            peak_voltage=self.peak_V.copy(),
            peak_command=self.peak_cmd.copy(),
            time_to_1pct=self.t_1pct,
            n_switches=self.n_switches,
            t=self._stack(0),
            x=states,
            V=self._stack(2),
            current=self._stack(3),
            energy=np.sum((states @ p.energy_matrix) * states, axis=1),
            notes=tuple(self.notes),
        )
        return self.result
