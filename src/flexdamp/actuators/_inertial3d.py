"""What the two 3-D inertial actuators share: a stator on a node and one part moving along or about an axis.

The 3-D siblings of :mod:`._inertial`: the proof mass slides along ``axis``, the wheel turns about
it; both add one coordinate relative to the stator and one motor turning at ``coordinate rate /
gain``. Stator and moving part have isotropic inertia about their centres (the study gives one
number each, for the planar rotation), except the wheel (see
:class:`~.reaction_wheel_3d.ReactionWheel3D`).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ._checks import non_negative, positive
from .base import Drive
from .spatial import Kinematics3D, RigidBody3D, SpatialActuator, unit_axis

__all__ = ["InertialActuator3D"]


class InertialActuator3D(SpatialActuator):
    """Base of :class:`ProofMass3D` and :class:`ReactionWheel3D` (not registered itself)."""

    coordinate: ClassVar[str]
    motion: ClassVar[str]  # "translation" or "rotation"
    moving_name: ClassVar[str]

    axis: object
    stator_mass: float
    stator_inertia: float

    def _check(self, **moving: float) -> None:
        """Axis, the moving part's positive values (``moving``) and the stator's."""
        unit_axis(self.axis, self.kind)
        positive(self.kind, **moving)
        non_negative(self.kind, stator_mass=self.stator_mass, stator_inertia=self.stator_inertia)

    @property
    def direction(self) -> np.ndarray:
        """Unit vector of ``axis`` in the beam's axes (x along the beam)."""
        return unit_axis(self.axis, self.kind)

    def moving(self) -> tuple[float, np.ndarray, float]:
        """Moving part's mass (kg), inertia tensor (kg m^2) and transmission gain."""
        raise NotImplementedError

    def spin_momentum(self) -> np.ndarray | None:
        """Angular momentum of a steady spin of the moving part (N m s); ``None``: none."""
        return None

    def coordinate_names(self) -> tuple[str, ...]:
        return (self.coordinate,)

    def bodies(self, kin: Kinematics3D) -> list[RigidBody3D]:
        node = kin.node(self.node)
        rel = np.outer(self.direction, kin.coordinate(self, self.coordinate))
        mass, inertia, _ = self.moving()
        return [
            RigidBody3D("stator", self.stator_mass, self.stator_inertia * np.eye(3), node),
            RigidBody3D(self.moving_name, mass, inertia, node.moved(**{self.motion: rel}), self.spin_momentum()),
        ]

    def drives(self, kin: Kinematics3D) -> list[Drive]:
        gain = self.moving()[2]
        return [Drive("motor", self.motor, kin.coordinate(self, self.coordinate) / gain)]
