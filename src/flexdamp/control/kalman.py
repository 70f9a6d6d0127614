"""Steady-state Kalman filter of a plant seen through sensors, with process noise on the modal forces.

The plant with noise is ``x' = A x + B V + G w``, ``y = C x + D V + v`` with white ``w`` (intensity
``W``) and ``v`` (intensity ``diag(noise)``, the sensors'). ``w`` are the *modal forces* of the beam's
modes (actuators locked, mass-normalised shapes ``Phi``): the generalized force ``M Phi w`` on ``q``,
so ``G = [0; Phi]`` and mode ``j`` obeys ``eta_j'' + omega_j^2 eta_j = w_j`` (``w_j`` in N/sqrt(kg),
``W`` in N^2 s / kg); and, optionally, on the motor voltages (``G = B``, intensity in V^2 s: torque
ripple and friction), which reaches the actuators' own coordinates (a free proof mass's stroke is a
marginal mode: without noise on it the filter would trust the model there and estimate it
infinitely slowly). The estimator ``xhat' = A xhat + B V + L (y - C xhat - D V)`` has the gain
``L = P C' N^-1`` with ``P`` the stabilising solution of the filter Riccati equation
``A P + P A' - P C' N^-1 C P + G W G' = 0``: the dual of the regulator's, solved by :func:`.lqr`
(same balancing and residual check) on ``(A', C')``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..plant import Plant
from ..plant.sensors import Measurement, measurement
from .lqr import NotStabilizableError, RiccatiAccuracyError, lqr

__all__ = ["KalmanFilter", "kalman", "modal_force_input", "NotDetectableError"]


class NotDetectableError(ValueError):
    """The sensors cannot see a mode that does not decay by itself."""


@dataclass(frozen=True)
class KalmanFilter:
    """A steady-state Kalman filter.

    Attributes
    ----------
    L : ndarray ``(n, p)``
        Estimator gain.
    P : ndarray ``(n, n)``
        Steady-state error covariance ``E[(x - xhat)(x - xhat)']`` (state units squared).
    sensors : Measurement
        ``C``, ``D`` and the measurement noise intensities.
    G, W : ndarray
        Process-noise input ``(n, r)`` and intensity ``(r, r)``.
    residual : float
        Relative residual of the filter Riccati equation.
    eigenvalues : ndarray
        Of ``A - L C`` (1/s).
    """

    L: NDArray[np.float64]
    P: NDArray[np.float64]
    sensors: Measurement
    G: NDArray[np.float64]
    W: NDArray[np.float64]
    residual: float
    eigenvalues: NDArray[np.complex128]


def modal_force_input(plant: Plant, n_modes: int | None = None) -> NDArray[np.float64]:
    """``G = [0; Phi]`` for the lowest ``n_modes`` locked beam modes (default all): the state input of
    their modal forces (see the module docstring)."""
    shapes = plant.locked_modes().shapes
    r = shapes.shape[1] if n_modes is None else int(n_modes)
    if not 1 <= r <= shapes.shape[1]:
        raise ValueError(f"process_modes: must be in 1..{shapes.shape[1]}, got {n_modes!r}")
    return np.vstack([np.zeros((plant.n_q, r)), shapes[:, :r]])


def kalman(plant: Plant, sensors, process_noise: float = 1.0, n_modes: int | None = None,
           voltage_noise: float = 0.0) -> KalmanFilter:
    """The steady-state Kalman filter of ``plant`` seen by ``sensors`` (:class:`~flexdamp.plant.sensors.Sensor`).

    Parameters
    ----------
    plant : Plant
    sensors : sequence of Sensor
        What is measured, with each sensor's noise intensity.
    process_noise : float
        Intensity of each modal force (N^2 s / kg), > 0.
    n_modes : int, optional
        How many of the lowest beam modes the process noise drives (default all).
    voltage_noise : float
        Intensity of a white disturbance on each motor voltage (V^2 s), >= 0.

    Raises
    ------
    NotDetectableError
        If a mode that does not decay by itself is invisible to the sensors.
    RiccatiAccuracyError
        If the Riccati solution fails its residual check.
    """
    if not (np.isfinite(process_noise) and process_noise > 0):
        raise ValueError(f"process_noise: must be a finite intensity > 0 N^2 s/kg, got {process_noise!r}")
    if not (np.isfinite(voltage_noise) and voltage_noise >= 0):
        raise ValueError(f"voltage_noise: must be a finite intensity >= 0 V^2 s, got {voltage_noise!r}")
    meas = measurement(plant, sensors)
    G = modal_force_input(plant, n_modes)
    W = process_noise * np.eye(G.shape[1])
    if voltage_noise > 0:
        G = np.hstack([G, plant.B])
        W = np.block([[W, np.zeros((W.shape[0], plant.n_motors))],
                      [np.zeros((plant.n_motors, W.shape[0])), voltage_noise * np.eye(plant.n_motors)]])
    try:
        dual = lqr(plant.A.T, meas.C.T, G @ W @ G.T, np.diag(meas.noise))
    except NotStabilizableError as exc:
        raise NotDetectableError("sensors: (A, C) is not detectable: " + str(exc).split(": ", 1)[1]
                                 + f"; the sensors {', '.join(meas.names)} do not see it") from None
    except RiccatiAccuracyError as exc:
        raise RiccatiAccuracyError(f"Kalman filter: {exc}") from None
    L = dual.K.T
    return KalmanFilter(L=L, P=dual.S, sensors=meas, G=G, W=W, residual=dual.residual,
                        eigenvalues=np.linalg.eigvals(plant.A - L @ meas.C))
