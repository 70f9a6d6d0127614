"""Structural models: beam finite elements and their modes."""

from .beam import Beam, element_mass, element_stiffness, hermite_shape_functions
from .modes import Modes, normal_modes

__all__ = ["Beam", "Modes", "normal_modes", "element_mass", "element_stiffness", "hermite_shape_functions"]
