"""Actuators: the DC motor, and the bodies and drives each actuator type adds.

Every module in this package is imported here, so an actuator type defined in a
new file registers itself (``Actuator.registry[kind]``) and is exported under its
class name: adding a fifth actuator touches one new file and nothing else. The kinematics
contract (:mod:`.kinematics`: what an actuator may ask of the plant) and the motor's current
law (:func:`.motor.armature_current`) live here; the 3-D contract (:mod:`.spatial`: frames with
three translations and rotations, bodies with spin) and its actuators (``*_3d``) too, in their
own registry (:attr:`SpatialActuator.registry`).

Layer 2 of the pipeline. May import: :mod:`flexdamp.structure`.
"""

import importlib
import pkgutil

from .base import Actuator, Drive, Frame, RigidBody
from .motor import DCMotor

for _mod in pkgutil.iter_modules(__path__):
    if not _mod.name.startswith("_"):
        importlib.import_module(f"{__name__}.{_mod.name}")

from .spatial import Frame3D, Kinematics3D, RigidBody3D, SpatialActuator, spatial_actuator_class  # noqa: E402

for _cls in list(Actuator.registry.values()) + list(SpatialActuator.registry.values()):
    globals()[_cls.__name__] = _cls

__all__ = ["Actuator", "Drive", "Frame", "RigidBody", "DCMotor", "actuator_class", "display_name", "Frame3D", "Kinematics3D",
           "RigidBody3D", "SpatialActuator", "spatial_actuator_class"] + sorted(
    c.__name__ for c in list(Actuator.registry.values()) + list(SpatialActuator.registry.values())
)


def actuator_class(kind: str) -> type[Actuator]:
    """The actuator class registered under ``kind`` (e.g. ``"proof_mass"``)."""
    try:
        return Actuator.registry[kind]
    except KeyError:
        raise ValueError(f"actuator: unknown type {kind!r}; available: {', '.join(sorted(Actuator.registry))}") from None


def display_name(kind: str) -> str:
    """The words a report, figure or table uses for actuator type ``kind`` (its class's ``display_name``)."""
    return actuator_class(kind).display_name
