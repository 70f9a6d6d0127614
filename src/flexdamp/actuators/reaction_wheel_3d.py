"""3-D reaction wheel: a DC motor turns a wheel about any axis at a node, optionally spinning (a momentum wheel)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import non_negative
from ._inertial3d import InertialActuator3D
from .motor import DCMotor

__all__ = ["ReactionWheel3D"]


@dataclass(frozen=True)
class ReactionWheel3D(InertialActuator3D):
    """Reaction wheel at a beam node, applying moments about ``axis``.

    Coordinate ``theta``: wheel rotation about ``axis`` relative to the stator (rad). Motor shaft
    speed ``thetadot / G_r``. With ``axis="z"`` and no spin on a clamped beam this is the planar
    :class:`~flexdamp.actuators.ReactionWheel` (the x-y plane's rotation is about z).

    A spin bias ``spin_rate`` (wheel speed relative to the stator, rad/s) gives the wheel the
    angular momentum ``h = I2 spin_rate axis``: the gyroscopic matrix of
    :meth:`~flexdamp.actuators.spatial.RigidBody3D.gyroscopic_matrix`. The model is linear about
    the steady spin: the bias is held by a constant voltage at zero current (frictionless
    bearings), and the motor's voltage, current and limit in the plant are the control's
    increments on top of it; the motor's own rotor is not spinning (``rotor_inertia`` has no
    gyroscopic term).

    Parameters
    ----------
    node : int
    motor : DCMotor
    axis : {"x", "y", "z"} or three numbers
        Spin axis in the beam's axes (x along the beam).
    stator_mass, stator_inertia : float
        ``m1`` (kg), ``I1`` (kg m^2, about every axis).
    wheel_mass, wheel_inertia : float
        ``m2`` (kg), ``I2`` (kg m^2, about the spin axis).
    wheel_transverse_inertia : float or None
        Wheel inertia about a diameter (kg m^2); ``None``: ``I2 / 2`` (a thin disk).
    gear_ratio : float
        ``G_r`` (wheel speed per motor speed), > 0.
    spin_rate : float
        Steady wheel speed (rad/s), any sign; 0 = the study's reaction wheel.
    """

    kind = "reaction_wheel_3d"
    display_name = "reaction wheel (3-D)"
    coordinate = "theta"
    motion = "rotation"
    moving_name = "wheel"

    node: int
    motor: DCMotor
    axis: object = "z"
    stator_mass: float = 8.0
    stator_inertia: float = 8.0
    wheel_mass: float = 12.0
    wheel_inertia: float = 12.0
    wheel_transverse_inertia: float | None = None
    gear_ratio: float = 8.0851e-4
    spin_rate: float = 0.0

    def __post_init__(self) -> None:
        self._check(wheel_inertia=self.wheel_inertia, gear_ratio=self.gear_ratio)
        non_negative(self.kind, wheel_mass=self.wheel_mass)
        if self.wheel_transverse_inertia is not None:
            non_negative(self.kind, wheel_transverse_inertia=self.wheel_transverse_inertia)
        if isinstance(self.spin_rate, bool) or not math.isfinite(self.spin_rate):
            raise ValueError(f"{self.kind}.spin_rate: must be a finite number (rad/s), got {self.spin_rate!r}")

    def moving(self) -> tuple[float, np.ndarray, float]:
        a = self.direction
        It = 0.5 * self.wheel_inertia if self.wheel_transverse_inertia is None else self.wheel_transverse_inertia
        J = self.wheel_inertia * np.outer(a, a) + It * (np.eye(3) - np.outer(a, a))
        return self.wheel_mass, J, self.gear_ratio

    def spin_momentum(self) -> np.ndarray | None:
        return None if self.spin_rate == 0 else self.wheel_inertia * self.spin_rate * self.direction
