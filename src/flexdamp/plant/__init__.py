"""Plant assembly: named coordinates, ``M, C, K, F``, state space and energy matrices."""

from .assembly import Plant, assemble
from .forms import INDEX_NAMES, output_forms, quadratic_forms
from .export import export_plant, read_export, to_statespace
from .kinematics import Kinematics
from .rigid import deflate_rigid_body, rigid_body_modes

from .reduction import ReducedPlant, index_changes, reduce_modes

__all__ = ["Plant", "assemble", "Kinematics", "quadratic_forms", "output_forms", "INDEX_NAMES",
           "deflate_rigid_body", "rigid_body_modes", "export_plant", "read_export", "to_statespace",
           "ReducedPlant", "reduce_modes", "index_changes"]
