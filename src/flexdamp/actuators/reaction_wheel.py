"""Reaction wheel actuator: a DC motor spins a wheel through a gear (Sec. 4.2)."""

from __future__ import annotations

from dataclasses import dataclass

from ._checks import node_on_beam, non_negative, positive
from .base import Actuator, Drive, RigidBody
from .motor import DCMotor

__all__ = ["ReactionWheel"]


@dataclass(frozen=True)
class ReactionWheel(Actuator):
    """Reaction wheel actuator at a beam node, applying moments.

    Coordinate ``theta``: wheel rotation relative to the stator (rad). Motor shaft
    speed ``thetadot / G_r``.

    Parameters
    ----------
    node : int
        Beam node (1..n; 0 only on a free-floating beam).
    motor : DCMotor
    stator_mass, stator_inertia : float
        ``m1`` (kg), ``I1`` (kg m^2).
    wheel_mass, wheel_inertia : float
        ``m2`` (kg), ``I2`` (kg m^2).
    gear_ratio : float
        ``G_r``: wheel speed per motor speed, > 0.
    """

    kind = "reaction_wheel"

    node: int
    motor: DCMotor
    stator_mass: float = 8.0
    stator_inertia: float = 8.0
    wheel_mass: float = 12.0
    wheel_inertia: float = 12.0
    gear_ratio: float = 8.0851e-4

    def __post_init__(self) -> None:
        positive(self.kind, wheel_inertia=self.wheel_inertia, gear_ratio=self.gear_ratio)
        non_negative(self.kind, stator_mass=self.stator_mass, stator_inertia=self.stator_inertia,
                     wheel_mass=self.wheel_mass)

    def coordinate_names(self) -> tuple[str, ...]:
        return ("theta",)

    def check_fits(self, beam) -> None:
        node_on_beam(self.kind, self.node, beam.n_elements, allow_root=True)

    @property
    def attachment_nodes(self) -> tuple[int, ...]:
        return (self.node,)

    def bodies(self, kin) -> list[RigidBody]:
        node = kin.node(self.node)
        theta = kin.coordinate(self, "theta")
        return [
            RigidBody("stator", self.stator_mass, self.stator_inertia, node),
            RigidBody("wheel", self.wheel_mass, self.wheel_inertia, node.moved(rotation=theta)),
        ]

    def drives(self, kin) -> list[Drive]:
        return [Drive("motor", self.motor, kin.coordinate(self, "theta") / self.gear_ratio)]
