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
:func:`flexdamp.explore.reduction.index_changes` reports by how much.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .assembly import Plant

__all__ = ["ReducedPlant", "reduce_modes"]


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
