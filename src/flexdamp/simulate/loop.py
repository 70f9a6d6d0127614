"""The saturated closed loop ``x' = A x + B sat(-K x)`` and what all integrators share."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ..metrics.gramians import closed_loop_gramians, solve_lyapunov
from ..metrics import quadratic_forms
from ..plant import Plant
from .disturbance import Forcing
from .hardware import Hardware, stroke_coordinates

__all__ = ["ClosedLoop"]


def _lightly_damped(lam: NDArray[np.complex128]) -> NDArray[np.bool_]:
    """``zeta < 0.5``: ``|Im lambda| > sqrt(3) |Re lambda|``."""
    return np.abs(lam.imag) > np.sqrt(3.0) * np.abs(lam.real)


@dataclass(eq=False)
class ClosedLoop:
    """A plant under full-state feedback with voltage saturation.

    Parameters
    ----------
    plant : Plant
    K : ndarray ``(m, n)``
        Feedback gain, ``V_cmd = -K x`` (V).
    Q, R : ndarray
        Weights of the reported LQR cost ``J`` (the study's, whatever the controller).
    V_max : ndarray, optional
        Limit per motor (V); default the motors' own; ``inf`` for none.
    S : ndarray, optional
        A Lyapunov matrix of the unsaturated loop (e.g. the Riccati solution); its
        level sets inside the linear region prove the loop will never saturate again.
    forcing : Forcing, optional
        An external input ``e w(t)`` added to ``x'`` (a step or noise disturbance,
        :mod:`.disturbance`); only the ODE methods integrate it.
    hardware : Hardware, optional
        Current and slew-rate limits, inductance, end stops (:mod:`.hardware`); ``None``: the
        study's ideal actuators. Only the general-purpose integrators model them.
    """

    plant: Plant
    K: NDArray[np.float64]
    Q: NDArray[np.float64]
    R: NDArray[np.float64]
    V_max: NDArray[np.float64] | None = None
    S: NDArray[np.float64] | None = None
    forcing: Forcing | None = None
    hardware: Hardware | None = None
    _forms: dict = field(init=False, repr=False)

    def __post_init__(self) -> None:
        p = self.plant
        self.K = np.asarray(self.K, dtype=float)
        if self.K.shape != (p.n_motors, p.n_states):
            raise ValueError(f"K: expected shape {(p.n_motors, p.n_states)}, got {self.K.shape}")
        if self.V_max is None:
            self.V_max = p.V_max
        else:
            try:
                self.V_max = np.broadcast_to(np.asarray(self.V_max, float), (p.n_motors,))
            except (TypeError, ValueError):
                raise ValueError(f"V_max: expected a number (V) or one per motor ({p.n_motors}), "
                                 f"got {np.shape(self.V_max) or type(self.V_max).__name__}") from None
        if not np.all(self.V_max > 0):  # NaN fails too
            raise ValueError("V_max: must be > 0 V (or inf for no limit)")
        self._forms = self._index_forms()

    def _index_forms(self) -> dict[str, NDArray[np.float64]]:
        """The index forms over ``[x; V]`` (:func:`~flexdamp.metrics.quadratic_forms`)."""
        return quadratic_forms(self.plant, self.Q, self.R)

    @property
    def forms(self) -> dict[str, NDArray[np.float64]]:
        return self._forms

    @property
    def current_matrix(self) -> NDArray[np.float64]:
        """``i = G [x; V]`` (A): the plant's :attr:`~flexdamp.plant.Plant.current_matrix`."""
        return self.plant.current_matrix

    @cached_property
    def Acl(self) -> NDArray[np.float64]:
        return self.plant.A - self.plant.B @ self.K

    @cached_property
    def lyapunov(self) -> NDArray[np.float64]:
        """``P > 0`` with ``Acl' P + P Acl < 0`` (given ``S``, else from ``Q + K'RK``)."""
        if self.S is not None:
            return self.S
        P = solve_lyapunov(self.Acl.T, -(self.Q + self.K.T @ self.R @ self.K))
        return 0.5 * (P + P.T)

    @cached_property
    def asymptotically_stable(self) -> bool:
        return bool(np.max(np.linalg.eigvals(self.Acl).real) < 0)

    @cached_property
    def _modal(self):
        lam, V = np.linalg.eig(self.Acl)
        cond = np.linalg.cond(V)
        return lam, V, self.K @ V, cond

    @cached_property
    def _open_modal(self):
        lam, V = np.linalg.eig(self.plant.A)
        return lam, V, np.linalg.cond(V)

    @cached_property
    def _spectra(self) -> list[tuple[NDArray, NDArray, NDArray, NDArray]] | None:
        """Per spectrum (closed loop; fully saturated open loop), for its lightly damped modes:
        eigenvalues, ``|K v_j|``, rows of ``V^-1`` and a bound on each mode's share of the
        response to a saturated input (``|V^-1 B| V_max / |lambda|``); ``None`` if an
        eigenvector basis is ill-conditioned."""
        lam_c, V_c, _, cond_c = self._modal
        lam_o, V_o, cond_o = self._open_modal
        if max(cond_c, cond_o) >= 1e8:
            return None
        vm = np.where(np.isfinite(self.V_max), self.V_max, 0.0)
        out = []
        for lam, V, Vinv, saturated in ((lam_c, V_c, self._modal_inverse, False), (lam_o, V_o, np.linalg.inv(V_o), True)):
            # only oscillations can hide a crossing between checks; a fast overdamped transient
            # shows in the end values and slopes and makes the check refine the step
            light = _lightly_damped(lam)
            # the linear region has no saturated input
            forced = (np.abs(Vinv[light] @ self.plant.B) @ vm) / np.abs(lam[light]) if saturated else np.zeros(light.sum())
            out.append((lam[light], np.abs(self.K @ V[:, light]), Vinv[light], forced))
        return out

    def switch_step(self, x: NDArray[np.float64], tol: float, longest: float) -> float:
        """Longest step ``longest 2^-k`` over which cubic Hermite interpolation of the commands
        (from exact end values and slopes) is within ``tol`` (V) of the truth, from ``x``.

        Each lightly damped (``zeta < 0.5``) mode ``j`` moves command ``i`` by
        ``a_ij = |K_i v_j| |c_j|`` (``c = V^-1 x``, plus the forced share in the
        saturated open loop); interpolating ``e^{lambda s}``
        over a step ``tau`` errs by at most ``min(2, |lambda tau|^4 / 384)`` of it. The
        step must satisfy ``sum_j a_ij min(2, |lambda_j tau|^4/384) <= tol`` for every
        motor, in both spectra (closed loop and fully saturated open loop). Falls back to
        resolving every lightly damped mode when an eigenvector basis is ill-conditioned.
        """
        spectra = self._spectra
        if spectra is None:
            w = self.fastest_light_oscillation
            return min(longest, 2 * np.pi / w / 12) if w > 0 else longest
        taus = longest * 2.0 ** -np.arange(48)
        ok = np.ones(taus.size, bool)
        for (lam, KV, Vinv, forced), err in zip(spectra, self._interpolation_errors(longest)):
            amp = KV * (np.abs(Vinv @ x) + forced)  # (m, modes)
            ok &= (err @ amp.T <= tol).all(axis=1)
        return float(taus[np.argmax(ok)]) if ok.any() else float(taus[-1])

    def _interpolation_errors(self, longest: float) -> list[NDArray[np.float64]]:
        """Per spectrum, ``min(2, |lambda tau|^4 / 384)`` for ``tau = longest 2^-k``, ``(48, modes)``
        (the same for every state: kept per ``longest``)."""
        kept = self.__dict__.setdefault("_errors_by_step", {})
        if longest not in kept:
            taus = longest * 2.0 ** -np.arange(48)
            kept[longest] = [np.minimum(2.0, (np.abs(lam)[None, :] * taus[:, None]) ** 4 / 384.0)
                             for lam, *_ in self._spectra]
        return kept[longest]

    @cached_property
    def fastest_light_oscillation(self) -> float:
        """Largest ``|Im lambda|`` (rad/s) of the lightly damped (``zeta < 0.5``) modes of the
        closed loop and of the fully saturated open loop."""
        lam = np.concatenate([self._modal[0], self._open_modal[0]])
        light = lam[_lightly_damped(lam)]
        return float(np.abs(light.imag).max()) if light.size else 0.0

    @cached_property
    def _modal_inverse(self) -> NDArray[np.complex128]:
        return np.linalg.inv(self._modal[1])

    def command_bound(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Upper bound on ``sup_{t>=0} |K_i x(t)|`` along the unsaturated loop from ``x`` (V).

        Writes ``x`` in closed-loop modes, ``x = sum_j v_j c_j``; every mode decays, so
        ``|K_i x(t)| <= sum_j |K_i v_j| |c_j|``. Falls back to the ellipsoid bound
        ``sqrt(x'Px K_i P^-1 K_i')`` when the eigenvectors are ill-conditioned.
        """
        lam, V, KV, cond = self._modal
        if cond < 1e8:
            c = self._modal_inverse @ x
            slack = 1e-12 * cond * np.abs(KV).sum(axis=1) * np.abs(c).max()
            return np.abs(KV) @ np.abs(c) + slack
        Pinv = np.linalg.inv(self.lyapunov)
        return np.sqrt((x @ self.lyapunov @ x) * np.einsum("ij,jk,ik->i", self.K, Pinv, self.K))

    def in_invariant_set(self, x: NDArray[np.float64]) -> bool:
        """True if the unsaturated loop from ``x`` provably never saturates (nor, with
        :attr:`hardware`, reaches a current limit or an end stop; never with added states)."""
        if not np.all(self.command_bound(x) <= (1 - 1e-9) * self.V_max):
            return False
        hw = self.hardware
        if hw is None or not hw.active:
            return True
        if not hw.linear_tail:
            return False
        C, b = self.hardware_rows()
        return bool(np.all(self.row_bound(C, x) <= (1 - 1e-9) * b))

    def hardware_rows(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The hardware's limits as linear rows of the unsaturated loop, ``|C x| <= b``: the current
        limit ``|R_a i| = |(K + K_B S_x) x| <= R_a I_max`` per motor and the end stops ``|x_s| <=
        stroke_limit`` per proof mass (empty without either). Only for :attr:`Hardware.linear_tail`
        (the slew amplifier's and inductance's states are not states of this loop)."""
        p, hw = self.plant, self.hardware
        rows, limits = [np.zeros((0, p.n_states))], [np.zeros(0)]
        if hw is not None and hw.current_limit is not None:  # R_a i = -(K + K_B S_x) x on the linear loop
            rows.append(self.K + p.K_B[:, None] * p.motor_speed_matrix)
            limits.append(p.R_a * hw.current_limit)
        if hw is not None and hw.stroke_limit is not None:
            idx = stroke_coordinates(getattr(p, "physical", p))  # under a compensator: the plant's q leads z
            rows.append(np.eye(p.n_states)[idx])
            limits.append(np.full(idx.size, hw.stroke_limit))
        return np.vstack(rows), np.concatenate(limits)

    @cached_property
    def invariant_ellipsoid(self) -> tuple[NDArray[np.float64], float] | None:
        """``(P, c)``: the ellipsoid ``{x: x'Px <= c}`` of the unsaturated loop (``P`` :attr:`lyapunov`,
        so ``x'Px`` decreases along it and the set is invariant) inside which every constraint row
        stays within its limit: the voltage rows ``|K_i x| <= V_max`` and :meth:`hardware_rows`.
        ``c = min_i b_i^2 / (C_i P^-1 C_i')`` (the largest ``|C_i x|`` on the level set ``c`` is
        ``sqrt(c C_i P^-1 C_i')``). ``None`` if the loop is not asymptotically stable, ``P`` is not
        positive definite, or no row limits anything."""
        if not self.asymptotically_stable:
            return None
        P = self.lyapunov
        try:
            L = np.linalg.cholesky(P)
        except np.linalg.LinAlgError:
            return None
        finite = np.isfinite(self.V_max)
        C, b = self.K[finite], self.V_max[finite]
        if self.hardware is not None and self.hardware.active:
            Ch, bh = self.hardware_rows()
            C, b = np.vstack([C, Ch]), np.concatenate([b, bh])
        if not b.size:
            return None
        W = np.linalg.solve(L, C.T)  # C P^-1 C' = W'W
        return P, float(np.min(b**2 / np.einsum("ij,ij->j", W, W)))

    def row_bound(self, C: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Upper bound on ``sup_{t>=0} |C_i x(t)|`` along the unsaturated loop from ``x``, as
        :meth:`command_bound` (modal sum; the ellipsoid bound when the eigenbasis is ill-conditioned)."""
        _, V, _, cond = self._modal
        if cond < 1e8:
            CV = C @ V
            c = self._modal_inverse @ x
            return np.abs(CV) @ np.abs(c) + 1e-12 * cond * np.abs(CV).sum(axis=1) * np.abs(c).max()
        Pinv = np.linalg.inv(self.lyapunov)
        return np.sqrt((x @ self.lyapunov @ x) * np.einsum("ij,jk,ik->i", C, Pinv, C))

    def relevant_frequency(self, x: NDArray[np.float64], rel: float = 1e-4) -> float:
        """Largest ``|Im lambda|`` (rad/s) of the closed-loop modes still carrying amplitude in ``x``."""
        lam, V, KV, cond = self._modal
        c = np.abs(self._modal_inverse @ x) * np.linalg.norm(V, axis=0)
        keep = c >= rel * c.max() if c.max() > 0 else np.zeros_like(c, bool)
        return float(np.abs(lam.imag[keep]).max()) if keep.any() else 0.0

    @cached_property
    def tail_gramians(self) -> dict[str, NDArray[np.float64]]:
        return closed_loop_gramians(self.plant, self.K, self.Q, self.R)

    def tail(self, x: NDArray[np.float64]) -> dict[str, float]:
        """Exact remainder of every form from ``x`` to infinity, unsaturated."""
        return {k: float(x @ X @ x) for k, X in self.tail_gramians.items()}

    def command(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return -self.K @ x

    def applied(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.clip(-self.K @ x, -self.V_max, self.V_max)

    @cached_property
    def fastest_rate(self) -> float:
        """Largest ``|lambda|`` over the closed loop and the fully saturated open loop (1/s)."""
        return float(max(np.abs(self._modal[0]).max(), np.abs(self._open_modal[0]).max()))
