"""3-D proof mass: a DC motor drives a secondary mass along any axis at a node (Sec. 4.1, out of the plane)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import non_negative
from ._inertial3d import InertialActuator3D
from .motor import DCMotor

__all__ = ["ProofMass3D"]


@dataclass(frozen=True)
class ProofMass3D(InertialActuator3D):
    """Proof mass at a beam node, pushing along ``axis``.

    Coordinate ``x``: displacement of the secondary mass along ``axis`` relative to the stator (m).
    Motor shaft speed ``xdot / G_p``. With ``axis="y"`` on a clamped beam this is the planar
    :class:`~flexdamp.actuators.ProofMass` (the inertias about the other two axes take the same value).

    Parameters
    ----------
    node : int
        Beam node (1..n; 0 only on a free beam).
    motor : DCMotor
    axis : {"x", "y", "z"} or three numbers
        Direction of travel in the beam's axes (x along the beam).
    stator_mass, stator_inertia : float
        ``m1`` (kg), ``I1`` (kg m^2, about every axis).
    secondary_mass, secondary_inertia : float
        ``m2`` (kg), ``I2`` (kg m^2, about every axis).
    lead : float
        Ballscrew gain ``G_p`` (m/rad), > 0.
    """

    kind = "proof_mass_3d"
    display_name = "proof mass (3-D)"
    coordinate = "x"
    motion = "translation"
    moving_name = "secondary_mass"

    node: int
    motor: DCMotor
    axis: object = "y"
    stator_mass: float = 8.0
    stator_inertia: float = 8.0
    secondary_mass: float = 12.0
    secondary_inertia: float = 12.0
    lead: float = 8.0851e-4

    def __post_init__(self) -> None:
        self._check(secondary_mass=self.secondary_mass, lead=self.lead)
        non_negative(self.kind, secondary_inertia=self.secondary_inertia)

    def moving(self) -> tuple[float, np.ndarray, float]:
        return self.secondary_mass, self.secondary_inertia * np.eye(3), self.lead
