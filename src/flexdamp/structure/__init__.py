"""Structural models: Bernoulli-Euler beam finite elements (Hermite cubics, consistent mass) and
their normal modes.

Layer 1 of the pipeline: imports no other flexdamp package.
"""

from .beam import Beam, element_mass, element_stiffness, hermite_shape_functions
from .modes import Modes, normal_modes

__all__ = ["Beam", "Modes", "normal_modes", "element_mass", "element_stiffness", "hermite_shape_functions"]
