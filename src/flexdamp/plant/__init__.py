"""Plant assembly: named coordinates, ``M, C, K, F``, state space and energy matrices."""

from .assembly import Plant, assemble
from .forms import INDEX_NAMES, quadratic_forms
from .kinematics import Kinematics

__all__ = ["Plant", "assemble", "Kinematics", "quadratic_forms", "INDEX_NAMES"]
from .reduction import ReducedPlant, index_changes, reduce_modes  # noqa: E402

__all__ += ["ReducedPlant", "reduce_modes", "index_changes"]
