"""The study's indices as quadratic forms of ``w = [x; V]`` (state and applied voltages).

Every index is ``int w' W w dt``:

* ``J``   = 1/2 int (x'Qx + V'RV) dt                   (LQR cost, Eq. 5.1)
* ``J_P`` = int sum_k V_k i_k dt                       (electrical energy drawn, net, J; Eq. 5.7)
* ``J_D`` = int E dt                                   (time integral of mechanical energy, J s; Eq. 5.8)
* ``J_R`` = int sum_k R_a i_k^2 dt                     (copper loss, J; for the energy audit)
* ``J_S`` = int qdot' C_s qdot dt                      (structural dissipation, J; only for a plant
                                                        with structural damping ``C_s``)
* ``P[k]`` = int V_k i_k dt per motor                  (to split drawn and regenerated energy)

with ``i = G w`` the armature currents (:attr:`~flexdamp.plant.Plant.current_matrix`, the motor law
of :func:`~flexdamp.actuators.motor.armature_current`). The reported values are named and
assembled in :mod:`.indices`; this module only defines the integrands.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..plant import Plant

__all__ = ["quadratic_forms", "output_forms", "copper_loss_form", "structural_loss_form", "INDEX_NAMES"]

INDEX_NAMES = ("J", "J_P", "J_D", "J_R")


def copper_loss_form(plant: Plant) -> NDArray[np.float64]:
    """``W_R`` with ``sum_k R_a i_k^2 = w' W_R w`` over ``w = [x; V]`` (W): the integrand of ``J_R``."""
    G = plant.current_matrix
    return G.T @ np.diag(plant.R_a) @ G


def structural_loss_form(plant: Plant) -> NDArray[np.float64] | None:
    """``W_S`` with ``qdot' C_s qdot = w' W_S w`` (W): the integrand of ``J_S``; ``None`` for an
    undamped structure (:attr:`~flexdamp.plant.Plant.structural_C`)."""
    if plant.structural_C is None:
        return None
    n, m = plant.n_q, plant.n_motors
    W = np.zeros((2 * n + m, 2 * n + m))
    W[n:2 * n, n:2 * n] = plant.structural_C
    return W


def quadratic_forms(plant: Plant, Q: NDArray, R: NDArray) -> dict[str, NDArray[np.float64]]:
    """Symmetric ``W`` of each index over ``w = [x; V]``; keys ``J, J_P, J_D, J_R, P0, P1, ...``."""
    n, m = plant.n_states, plant.n_motors
    G = plant.current_matrix  # i = G w
    Vsel = np.hstack([np.zeros((m, n)), np.eye(m)])
    out: dict[str, NDArray[np.float64]] = {}
    WJ = np.zeros((n + m, n + m))
    WJ[:n, :n] = 0.5 * Q
    WJ[n:, n:] = 0.5 * R
    out["J"] = WJ
    WD = np.zeros((n + m, n + m))
    WD[:n, :n] = plant.energy_matrix
    out["J_D"] = WD
    total = np.zeros((n + m, n + m))
    for k in range(m):
        Pk = np.outer(Vsel[k], G[k])
        Pk = 0.5 * (Pk + Pk.T)
        out[f"P{k}"] = Pk
        total += Pk
    out["J_P"] = total
    out["J_R"] = copper_loss_form(plant)
    WS = structural_loss_form(plant)
    if WS is not None:  # only a damped structure has it: the study's runs integrate what they did
        out["J_S"] = WS
    return out


def output_forms(plant: Plant) -> dict[str, NDArray[np.float64]]:
    """The electrical indices as forms of the motor outputs ``y = [V; i]`` (voltages, currents).

    ``S`` per index (``2m x 2m``, symmetric) with ``y'Sy`` the integrand of
    :func:`quadratic_forms`' ``J_P``, ``J_R`` and ``P{k}``. The current is a small difference
    of large terms (``V`` and the back-emf); integrating ``y'Sy`` from the outputs' values
    keeps that difference, where a form ``w'Ww`` of the full state would lose it.
    """
    m = plant.n_motors
    out: dict[str, NDArray[np.float64]] = {}
    total = np.zeros((2 * m, 2 * m))
    for k in range(m):
        Sk = np.zeros((2 * m, 2 * m))
        Sk[k, m + k] = Sk[m + k, k] = 0.5
        out[f"P{k}"] = Sk
        total += Sk
    out["J_P"] = total
    SR = np.zeros((2 * m, 2 * m))
    SR[m:, m:] = np.diag(plant.R_a)
    out["J_R"] = SR
    return out
