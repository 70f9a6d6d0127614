"""Modal reduction of large structural models (used only when asked for).

The generalized coordinates are replaced by ``q = T r`` with
``r = [eta_1 .. eta_N, q_a]``: the amplitudes of the first ``N`` modes of the
structure with every actuator coordinate held fixed (:meth:`Plant.locked_modes`,
mass-normalised) and all actuator coordinates ``q_a`` unchanged. Every matrix
of the plant is projected (``T' M T``, ``T' K T``, ``T' F``, ``S T``, ``G T``),
so the reduced model is a :class:`~flexdamp.plant.Plant` that :func:`flexdamp.control.lqr`
and :func:`flexdamp.simulate.simulate` take as it is. Its locked system is
``diag(1)`` / ``diag(omega_k^2)``: its frequencies are the full model's first
``N`` locked frequencies exactly. The indices are quadratic forms of the state,
so they do not depend on the coordinates; only the truncation changes them, and
:func:`index_changes` reports by how much.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .assembly import Plant

__all__ = ["ReducedPlant", "reduce_modes", "index_changes"]


@dataclass(frozen=True, eq=False, kw_only=True)
class ReducedPlant(Plant):
    """A :class:`Plant` in modal-plus-actuator coordinates ``q = basis @ r``.

    Attributes
    ----------
    full : Plant
        The model it was reduced from.
    basis : ndarray ``(full.n_q, n_q)``
        ``T``: full generalized coordinates from the reduced ones.
    n_modes : int
        Locked structural modes kept.
    """

    full: Plant
    basis: NDArray[np.float64]
    n_modes: int

    @property
    def state_basis(self) -> NDArray[np.float64]:
        """``blockdiag(T, T)``: full state from the reduced state."""
        T = self.basis
        Z = np.zeros_like(T)
        return np.block([[T, Z], [Z, T]])

    def expand_state(self, x: ArrayLike) -> NDArray[np.float64]:
        """Full-model state(s) ``(n_full, ...)`` of reduced state(s) ``x`` ``(n, ...)``."""
        return np.tensordot(self.state_basis, np.asarray(x, dtype=float), axes=1)

    def reduce_state(self, x_full: ArrayLike) -> NDArray[np.float64]:
        """Reduced state nearest (least squares) to a full-model state; exact if it lies in the basis."""
        return np.linalg.lstsq(self.state_basis, np.asarray(x_full, dtype=float), rcond=None)[0]

    def weight(self, Q: float | ArrayLike) -> NDArray[np.float64]:
        """The full model's state weight ``Q`` (scalar or ``(n_full, n_full)``) in reduced coordinates."""
        Qf = np.asarray(Q, dtype=float)
        if Qf.ndim == 0:
            Qf = float(Qf) * np.eye(self.full.n_states)
        elif Qf.ndim == 1:
            Qf = np.diag(Qf)
        P = self.state_basis
        W = P.T @ Qf @ P
        return 0.5 * (W + W.T)


def reduce_modes(plant: Plant, n_modes: int) -> ReducedPlant:
    """Keep the first ``n_modes`` locked-actuator modes of ``plant`` plus all actuator coordinates.

    Parameters
    ----------
    plant : Plant
        Full model.
    n_modes : int
        Structural modes kept, ``1 <= n_modes <=`` number of beam coordinates
        (all of them: an exact change of coordinates).

    Returns
    -------
    ReducedPlant
        Coordinates ``beam.mode1 .. beam.mode{N}`` (modal amplitudes, kg^1/2 m)
        followed by the actuator coordinates in the full model's order.
    """
    b = plant.beam_coordinates
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)):
        raise TypeError(f"n_modes: expected an integer, got {type(n_modes).__name__}")
    if not 1 <= n_modes <= len(b):
        raise ValueError(f"n_modes: must be in [1, {len(b)}] (the beam has {len(b)} coordinates), got {n_modes}")
    locked = plant.locked_modes()
    a = plant.actuator_coordinates
    T = np.zeros((plant.n_q, n_modes + len(a)))
    T[:, :n_modes] = locked.shapes[:, :n_modes]
    T[a, n_modes + np.arange(len(a))] = 1.0

    names = tuple(f"beam.mode{k}" for k in range(1, n_modes + 1)) + tuple(plant.coordinates[i] for i in a)
    projected = plant.transformed(T, names)
    return ReducedPlant(
        **{f.name: getattr(projected, f.name) for f in fields(Plant)}, full=plant, basis=T, n_modes=int(n_modes)
    )


def index_changes(
    plant: Plant,
    reduced: ReducedPlant,
    x0: ArrayLike,
    *,
    Q: float | ArrayLike = 1e4,
    R: float | ArrayLike = 1.0,
    saturated: bool = True,
    **simulate_options,
) -> dict[str, dict[str, float]]:
    """Each index of the full and the reduced model from the same initial state.

    Each model gets its own LQR design with the same physical weights (``Q`` of the
    full state, mapped by :meth:`ReducedPlant.weight`); ``x0`` is a full-model state
    (projected onto the reduced basis). ``saturated``: simulate with the motors'
    voltage limits (indices only), else the exact unsaturated (Lyapunov) indices.

    Returns
    -------
    dict
        ``{index: {"full": ..., "reduced": ..., "relative_change": ...}}`` for
        ``J``, ``J_P`` (net), ``J_D``, ``J_R``.
    """
    from ..control import lqr
    from ..metrics import lyapunov_indices
    from ..simulate import simulate

    x0 = np.asarray(x0, dtype=float)
    xr = reduced.reduce_state(x0)
    Qr = reduced.weight(Q)
    full_design = lqr(plant.A, plant.B, Q, R)
    red_design = lqr(reduced.A, reduced.B, Qr, R)
    if saturated:
        options = {"power_split": False, **simulate_options}
        f = simulate(plant, full_design, x0, **options).indices
        r = simulate(reduced, red_design, xr, **options).indices
        vals = [(k, getattr(f, a), getattr(r, a)) for k, a in (("J", "J"), ("J_P", "J_P_net"), ("J_D", "J_D"), ("J_R", "J_R"))]
    else:
        f = lyapunov_indices(plant, full_design.K, x0, full_design.Q, full_design.R)
        r = lyapunov_indices(reduced, red_design.K, xr, red_design.Q, red_design.R)
        vals = [(k, f[k], r[k]) for k in ("J", "J_P", "J_D", "J_R")]
    return {
        k: {"full": float(a), "reduced": float(b), "relative_change": float((b - a) / a) if a != 0 else float(b - a)}
        for k, a, b in vals
    }
