"""What the two inertial actuators share: a stator on a node and a moving part driven through a gain.

The proof mass and the reaction wheel are "completely analogous" (Sec. 7.3): one
moves a secondary mass laterally, the other spins a wheel; both add one
coordinate relative to the stator and one motor turning at ``coordinate rate /
gain``. Subclasses name their fields in the study's words and say which motion
the coordinate is.
"""

from __future__ import annotations

from typing import ClassVar

from ._checks import node_on_beam
from .base import Actuator, Drive, RigidBody
from .motor import DCMotor

__all__ = ["InertialActuator"]


class InertialActuator(Actuator):
    """Base of :class:`ProofMass` and :class:`ReactionWheel` (not registered itself)."""

    #: name of the added coordinate, and the motion of the moving part it is
    coordinate: ClassVar[str]
    motion: ClassVar[str]  # "lateral" or "rotation"
    moving_name: ClassVar[str]

    node: int
    motor: DCMotor
    stator_mass: float
    stator_inertia: float

    study_units = 3

    @classmethod
    def study_nodes(cls, n_elements: int) -> tuple[int, ...]:
        """L/2, 3L/4 and the tip (Sec. 6.1), on the nearest nodes of a mesh not divisible by 4."""
        n = n_elements
        if n % 4 == 0:
            return (n // 2, 3 * n // 4, n)
        return tuple(sorted({max(1, round(n / 2)), max(1, round(3 * n / 4)), n}))

    def moving(self) -> tuple[float, float, float]:
        """Moving part's mass (kg), inertia (kg m^2) and transmission gain."""
        raise NotImplementedError

    def coordinate_names(self) -> tuple[str, ...]:
        return (self.coordinate,)

    def check_fits(self, beam) -> None:
        node_on_beam(self.kind, self.node, beam.n_elements, allow_root=True)

    @property
    def attachment_nodes(self) -> tuple[int, ...]:
        return (self.node,)

    def bodies(self, kin) -> list[RigidBody]:
        node = kin.node(self.node)
        rel = kin.coordinate(self, self.coordinate)
        mass, inertia, _ = self.moving()
        return [
            RigidBody("stator", self.stator_mass, self.stator_inertia, node),
            RigidBody(self.moving_name, mass, inertia, node.moved(**{self.motion: rel})),
        ]

    def drives(self, kin) -> list[Drive]:
        gain = self.moving()[2]
        return [Drive("motor", self.motor, kin.coordinate(self, self.coordinate) / gain)]
