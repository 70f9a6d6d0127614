"""The study's indices of every modal initial state and of their sums: modal Gram matrices.

For the linear, unsaturated closed loop ``x' = (A - B K) x`` every index of the study that is
a quadratic form of the state (``J``, ``J_D``, the copper loss ``J_R``, the net electrical
energy ``J_P``) is ``x0' X x0`` with ``X`` from a Lyapunov equation. With the modal initial
states ``x_k`` (mode ``k`` of the locked structure holding ``e`` J of strain energy), the
``n_modes x n_modes`` matrix ``G = Phi' X Phi`` (``Phi = [x_1 ... x_n]``) holds them all:

* a single mode at energy ``E1``: ``(E1 / e) G_kk``;
* the study's "all modes" condition (``e`` J in every mode): ``1' G 1`` = the sum of the
  diagonal **plus the cross terms** ``2 sum_{i<j} G_ij``.

This module also computes the one index flexdamp does not otherwise report: ``J_D`` over the
beam's own energy (kinetic energy of the beam's mass, strain energy of the beam), for the
reading "J_D counts beam energy only".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..metrics import closed_loop_gramians, solve_lyapunov
from ..plant import Plant, modal_initial_state

__all__ = ["ModalGrams", "modal_grams", "beam_energy_matrix", "GRAM_INDICES"]

#: Indices held as modal Gram matrices: J (with the 1/2 of Eq. 5.1), J_P (net), J_D (total
#: mechanical energy), J_D_beam (beam energy only), J_R (copper loss).
GRAM_INDICES = ("J", "J_P", "J_D", "J_D_beam", "J_R")


def beam_energy_matrix(plant: Plant) -> NDArray[np.float64]:
    """``W_B`` with the beam's own energy ``E_beam = x' W_B x`` (J): beam mass's kinetic energy
    (``plant.mass_parts["beam"]``) plus the strain energy (only the beam is elastic)."""
    n = plant.n_q
    W = np.zeros((2 * n, 2 * n))
    W[:n, :n] = 0.5 * plant.K
    W[n:, n:] = 0.5 * plant.mass_parts["beam"]
    return W


@dataclass(frozen=True)
class ModalGrams:
    """Gram matrices ``G[index]`` (``n_modes x n_modes``) of the modal states at ``energy`` J each."""

    grams: dict[str, NDArray[np.float64]]
    energy: float
    n_modes: int

    def single(self, index: str, mode: int, energy: float) -> float:
        """Index of mode ``mode`` (1-based) alone at ``energy`` J of strain energy."""
        return float(self.grams[index][mode - 1, mode - 1] * energy / self.energy)

    def combined(self, index: str, modes=None) -> float:
        """Index of the sum of the modal states (``modes`` 1-based, default all), ``energy`` J each."""
        G = self.grams[index]
        sel = np.arange(self.n_modes) if modes is None else np.asarray(modes) - 1
        return float(G[np.ix_(sel, sel)].sum())

    def cross(self, index: str, modes=None) -> float:
        """The cross terms ``sum_{i != j} G_ij`` of :meth:`combined`."""
        G = self.grams[index]
        sel = np.arange(self.n_modes) if modes is None else np.asarray(modes) - 1
        sub = G[np.ix_(sel, sel)]
        return float(sub.sum() - np.trace(sub))


def modal_grams(plant: Plant, K: NDArray, Q: NDArray, R: NDArray, energy: float = 20.0,
                n_modes: int | None = None) -> ModalGrams:
    """:class:`ModalGrams` of ``plant`` under ``V = -K x`` (no saturation).

    ``energy`` is the strain energy of each modal state (J); ``n_modes`` defaults to every
    flexible mode of the locked structure (the study's "all" condition).
    """
    Acl = plant.A - plant.B @ K
    X = closed_loop_gramians(plant, K, Q, R, names=("J", "J_P", "J_D", "J_R"))
    XB = solve_lyapunov(Acl.T, -beam_energy_matrix(plant))
    X["J_D_beam"] = 0.5 * (XB + XB.T)
    if n_modes is None:
        locked = plant.locked_modes()
        n_modes = int(np.sum(locked.omega > 1e-6 * max(locked.omega.max(), 1e-300)))
    Phi = np.column_stack([modal_initial_state(plant, k, energy=energy) for k in range(1, n_modes + 1)])
    grams = {name: Phi.T @ X[name] @ Phi for name in GRAM_INDICES}
    return ModalGrams({k: 0.5 * (G + G.T) for k, G in grams.items()}, float(energy), n_modes)
