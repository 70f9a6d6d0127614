"""What every actuator is made of: rigid bodies moving with frames, and motor drives.

An actuator never writes matrices of the whole plant. It declares

* its own generalized coordinates (names, local to the actuator),
* the rigid bodies it adds, each with the linear map from the plant's generalized
  velocities to the body's lateral, axial and rotational velocity (a :class:`Frame`),
* its motor drives, each with the map from generalized velocities to shaft speed,

and the plant turns these into ``M``, ``C``, ``F`` (see :mod:`flexdamp.plant`), the
way ``sympy.physics.mechanics`` builds equations from bodies and their velocities.
All motions are small (linearised about the nominal configuration).

Sign conventions: *lateral* is the beam's deflection direction, *axial* runs from
root to tip, *rotation* is positive in the sense of a positive beam slope
``dy/dx`` (it turns the beam axis toward +lateral).
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import NDArray

from .kinematics import Frame, Kinematics
from .motor import DCMotor

if TYPE_CHECKING:  # pragma: no cover
    from ..structure import Beam

__all__ = ["Frame", "RigidBody", "Drive", "Actuator"]


@dataclass(frozen=True)
class RigidBody:
    """A lumped rigid body: mass (kg) and inertia about its centre (kg m^2)."""

    name: str
    mass: float
    inertia: float
    frame: Frame

    def mass_matrix(self) -> NDArray[np.float64]:
        """``M`` such that the body's kinetic energy is ``1/2 qdot' M qdot``."""
        f = self.frame
        return self.mass * (np.outer(f.lateral, f.lateral) + np.outer(f.axial, f.axial)) + self.inertia * np.outer(
            f.rotation, f.rotation
        )


@dataclass(frozen=True)
class Drive:
    """One motor and the row mapping ``qdot`` to its shaft speed (rad/s)."""

    name: str
    motor: DCMotor
    shaft_speed: NDArray[np.float64]


class Actuator(ABC):
    """An actuator type. Subclasses are small: parameters, coordinates, bodies, drives.

    A subclass sets ``kind`` (the study's name, e.g. ``"proof_mass"``) and
    registers itself; the plant needs no other change to use it.
    """

    kind: ClassVar[str]
    registry: ClassVar[dict[str, type["Actuator"]]] = {}
    #: How reports and figures name the type ("proof mass"); default: ``kind`` with spaces.
    display_name: ClassVar[str]
    #: True if no other such actuator may share its node (the truss bays).
    exclusive_node: ClassVar[bool] = False
    #: Units of the type in the study's placement (see :meth:`study_nodes`).
    study_units: ClassVar[int] = 1

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if "kind" in cls.__dict__:
            if "display_name" not in cls.__dict__:  # a subclass with its own kind is not its parent
                cls.display_name = cls.kind.replace("_", " ")
            Actuator.registry[cls.kind] = cls

    # ---- where units of the type may sit (before any beam is built) --------
    @classmethod
    def node_rule(cls) -> str:
        """``"required"`` (units sit at chosen nodes), ``"optional"`` (the class has its own place,
        e.g. the tip or the root) or ``"none"`` (no ``node`` field: a fixed place)."""
        f = {f.name: f for f in dataclasses.fields(cls)}.get("node")
        if f is None:
            return "none"
        has_default = f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
        return "optional" if has_default else "required"

    @classmethod
    def candidate_nodes(cls, n_elements: int, boundary: str = "clamped") -> list[int]:
        """Nodes one unit may take on an ``n_elements`` beam (a placement search's default).

        Default: any node but the clamped root. :meth:`check_fits` and the plant decide.
        """
        return list(range(1 if boundary == "clamped" else 0, n_elements + 1))

    @classmethod
    def study_nodes(cls, n_elements: int) -> tuple[int, ...]:
        """The study's placement of :attr:`study_units` units, scaled to ``n_elements`` (default: the tip)."""
        return (n_elements,)

    @abstractmethod
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the generalized coordinates the actuator adds (local, e.g. ``"x"``)."""

    def check_fits(self, beam: "Beam") -> None:
        """Raise ``ValueError`` naming the field if the actuator cannot sit on ``beam``."""

    @property
    def attachment_nodes(self) -> tuple[int, ...]:
        """Beam nodes the actuator is mounted on (for clash checks and plots)."""
        return ()

    def nodes_on(self, beam: "Beam") -> tuple[int, ...]:
        """Beam nodes the actuator occupies on ``beam``; resolves defaults such as "the tip"."""
        return self.attachment_nodes

    def carries_beam_from(self, beam: "Beam") -> int | None:
        """Node ``k`` above which the beam is carried by this actuator, or ``None``.

        The beam's elements above node ``k`` then hang on :meth:`carrier_frame`
        (``k = 0``: the whole beam, e.g. the planar truss at the root).
        """
        return None

    def carrier_frame(self, kin: "Kinematics") -> Frame:
        """The frame the beam segment above :meth:`carries_beam_from` is clamped to."""
        raise NotImplementedError(f"{self.kind} does not carry the beam")

    @abstractmethod
    def bodies(self, kin: "Kinematics") -> list[RigidBody]:
        """Rigid bodies the actuator adds (their kinetic energy joins ``M``)."""

    @abstractmethod
    def drives(self, kin: "Kinematics") -> list[Drive]:
        """Motor drives (back-emf damping joins ``C``, torque joins ``F``)."""

    def extra_mass(self, kin: "Kinematics") -> NDArray[np.float64] | None:
        """Kinetic energy not expressible as lumped rigid bodies (``1/2 qdot' M qdot``)."""
        return None

    def outputs(self, kin: "Kinematics") -> dict[str, NDArray[np.float64]]:
        """Named linear outputs ``row @ q`` worth recording (e.g. link length changes, m)."""
        return {}
