"""Linear proof mass actuator: a DC motor drives a secondary mass along a ballscrew (Sec. 4.1)."""

from __future__ import annotations

from dataclasses import dataclass

from ._checks import non_negative, positive
from ._inertial import InertialActuator
from .motor import DCMotor

__all__ = ["ProofMass"]


@dataclass(frozen=True)
class ProofMass(InertialActuator):
    """Proof mass actuator at a beam node, pushing laterally.

    Coordinate ``x``: lateral displacement of the secondary mass relative to the
    stator (m). Motor shaft speed ``xdot / G_p``.

    Parameters
    ----------
    node : int
        Beam node (1..n; 0 only on a free-floating beam).
    motor : DCMotor
    stator_mass, stator_inertia : float
        ``m1`` (kg), ``I1`` (kg m^2): moves with the node.
    secondary_mass, secondary_inertia : float
        ``m2`` (kg), ``I2`` (kg m^2): translates with the node plus ``x``, rotates with the node.
    lead : float
        Ballscrew gain ``G_p`` (m/rad), > 0.
    """

    kind = "proof_mass"
    display_name = "proof mass"
    coordinate = "x"
    motion = "lateral"
    moving_name = "secondary_mass"

    node: int
    motor: DCMotor
    stator_mass: float = 8.0
    stator_inertia: float = 8.0
    secondary_mass: float = 12.0
    secondary_inertia: float = 12.0
    lead: float = 8.0851e-4

    def __post_init__(self) -> None:
        positive(self.kind, secondary_mass=self.secondary_mass, lead=self.lead)
        non_negative(self.kind, stator_mass=self.stator_mass, stator_inertia=self.stator_inertia,
                     secondary_inertia=self.secondary_inertia)

    def moving(self) -> tuple[float, float, float]:
        return self.secondary_mass, self.secondary_inertia, self.lead
