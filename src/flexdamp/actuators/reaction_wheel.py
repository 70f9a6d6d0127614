"""Reaction wheel actuator: a DC motor spins a wheel through a gear (Sec. 4.2)."""

from __future__ import annotations

from dataclasses import dataclass

from ._checks import non_negative, positive
from ._inertial import InertialActuator
from .motor import DCMotor

__all__ = ["ReactionWheel"]


@dataclass(frozen=True)
class ReactionWheel(InertialActuator):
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
    display_name = "reaction wheel"
    coordinate = "theta"
    motion = "rotation"
    moving_name = "wheel"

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

    def moving(self) -> tuple[float, float, float]:
        return self.wheel_mass, self.wheel_inertia, self.gear_ratio
