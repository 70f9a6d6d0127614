"""Actuators: the DC motor, and the bodies and drives each actuator type adds."""

from .base import Actuator, Drive, Frame, RigidBody
from .motor import DCMotor
from .proof_mass import ProofMass
from .reaction_wheel import ReactionWheel

__all__ = ["Actuator", "Drive", "Frame", "RigidBody", "DCMotor", "ProofMass", "ReactionWheel"]
