"""Energy-optimal LQR (Sec. 7.2, Eqs. 7.1-7.2): penalise mechanical energy and electrical power.

The study proposes minimising ``J_E = int (T + V + P) dt`` with ``P = sum_k v_k i_k``
the power supplied to the motors. Net power is indefinite (a motor can return
energy), but along any trajectory the energy balance gives

    int P dt = int sum_k R_a i_k^2 dt - (E(0) - E(inf)),

so with ``E(inf) = 0`` minimising ``int (E + P) dt`` is minimising
``int (E + sum_k R_a i_k^2) dt``: mechanical energy plus copper loss, a positive
semi-definite quadratic cost in ``(x, V)`` with a state-input cross term, because
``i = (V - K_B omega) / R_a``. This module builds that cost with a user weight
between the two terms and solves it as an LQR problem.

The mechanical energy does not see where the actuators' free coordinates sit
(a proof mass's stroke, a wheel's angle, the truss's rigid-body position), so a
small ``stroke_weight`` on actuator coordinates keeps those modes detectable.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..metrics import copper_loss_form
from ..plant import Plant
from .lqr import LQRDesign, lqr

__all__ = ["energy_lqr", "energy_weights"]


def energy_weights(
    plant: Plant, weight: float = 0.5, stroke_weight: float = 1.0
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``Q, R, N`` with ``1/2 (x'Qx + V'RV + 2 x'NV) = (1-w) E + w sum R_a i^2 + stroke``.

    Parameters
    ----------
    plant : Plant
    weight : float
        ``w`` in ``(0, 1)``: 0.5 weighs energy and copper loss equally, i.e. the
        study's Eq. 7.2 (``T + V + P``) up to the constant ``E(0)``.
    stroke_weight : float
        Weight (J/m^2, or J/rad^2) on the squared actuator coordinates, >= 0.
    """
    if not 0 < weight < 1:
        raise ValueError(f"energy_lqr.weight: must be in (0, 1), got {weight!r}")
    if not stroke_weight >= 0:
        raise ValueError(f"energy_lqr.stroke_weight: must be >= 0, got {stroke_weight!r}")
    n = plant.n_states
    # copper loss sum_k R_a i_k^2 = w' W_R w over w = [x; V], split into its state, cross and voltage blocks
    W_R = copper_loss_form(plant)
    Q_cu, N_cu, D = W_R[:n, :n], W_R[:n, n:], W_R[n:, n:]
    Q = 2 * ((1 - weight) * plant.energy_matrix + weight * Q_cu)
    stroke = np.zeros(n)
    stroke[plant.actuator_coordinates] = stroke_weight
    Q = Q + 2 * np.diag(stroke)
    return 0.5 * (Q + Q.T), 2 * weight * D, 2 * weight * N_cu


def energy_lqr(plant: Plant, weight: float = 0.5, stroke_weight: float = 1.0, **kwargs) -> LQRDesign:
    """LQR design minimising mechanical energy plus copper loss (see :func:`energy_weights`)."""
    Q, R, N = energy_weights(plant, weight, stroke_weight)
    return lqr(plant.A, plant.B, Q, R, N, **kwargs)
