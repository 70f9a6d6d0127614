"""Structural models: Bernoulli-Euler beam finite elements (Hermite cubics, consistent mass), the
3-D frame beam (axial, torsion, bending in two planes), the bar-by-bar space truss of the Mini-Mast
with its equivalent beam, and their normal modes.

Layer 1 of the pipeline: imports no other flexdamp package.
"""

from .beam import Beam, bending_cantilever_frequencies, element_mass, element_stiffness, hermite_shape_functions
from .frame3d import Beam3D, cantilever_frequencies, frame_element_mass, frame_element_stiffness
from .modes import Modes, normal_modes
from .truss import EquivalentBeam, SpaceTruss, TrussBeam, TrussBeam3D, equivalent_beam

__all__ = ["Beam", "Beam3D", "Modes", "normal_modes", "element_mass", "element_stiffness", "hermite_shape_functions",
           "bending_cantilever_frequencies",
           "frame_element_mass", "frame_element_stiffness", "cantilever_frequencies", "SpaceTruss", "TrussBeam",
           "TrussBeam3D", "EquivalentBeam", "equivalent_beam"]
