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

:func:`reduce_below` keeps the locked modes below a frequency cut-off (the truss model's
``structure.truss_modal_cutoff``). The reduced plant's locked modes are the full model's first
``N`` (shapes the unit vectors, families the full model's), so modal initial states are the full
model's exactly, and :meth:`ReducedPlant.state_weight` maps the study's ``Q I`` of the full state, so
the designs and ``J`` weigh what they weigh on the full model.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..structure import Modes
from .assembly import Plant

__all__ = ["ReducedPlant", "reduce_modes", "reduce_below", "modes_below"]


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

    def state_weight(self, Q: float) -> NDArray[np.float64]:
        """The full model's ``Q I`` in reduced coordinates (:meth:`weight`)."""
        return self.weight(float(Q))

    @cached_property
    def _locked(self) -> tuple[Modes, tuple[str, ...]]:
        # the kept coordinates are the full model's first n_modes locked modes (mass-normalised): its
        # locked system is diag(1), diag(omega^2) exactly, and each mode keeps the full model's family
        # (a degenerate pair stays resolved by plane, as on the full model)
        full, fams = self.full._locked
        n = self.n_modes
        shapes = np.zeros((self.n_q, n))
        shapes[np.arange(n), np.arange(n)] = 1.0
        return Modes(full.omega[:n].copy(), shapes), tuple(fams[:n])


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


def modes_below(plant: Plant, cutoff_hz: float) -> int:
    """How many locked-actuator modes of ``plant`` lie below ``cutoff_hz`` (Hz), at least 1."""
    if not (np.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise ValueError(f"cutoff_hz: must be finite and > 0, got {cutoff_hz!r}")
    f = plant.locked_modes().omega / (2 * np.pi)
    return max(1, int(np.count_nonzero(f < cutoff_hz)))


def reduce_below(plant: Plant, cutoff_hz: float) -> ReducedPlant:
    """:func:`reduce_modes` keeping every locked mode below ``cutoff_hz`` (Hz) and every actuator
    coordinate exactly (at least the first mode)."""
    return reduce_modes(plant, modes_below(plant, cutoff_hz))
