"""The study's performance indices: J, J_P, J_D, the energy audit, and closed-loop damping."""

from .damping import modal_damping
from .lyapunov import lyapunov_indices

__all__ = ["lyapunov_indices", "modal_damping"]
