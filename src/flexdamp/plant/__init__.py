"""Plant assembly: named coordinates, ``M, C, K, F``, state space and energy matrices."""

from .assembly import Plant, assemble
from .kinematics import Kinematics

__all__ = ["Plant", "assemble", "Kinematics"]
