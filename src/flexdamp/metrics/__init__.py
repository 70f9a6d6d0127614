"""The study's performance indices: J, J_P, J_D, the energy audit, and closed-loop damping."""

from .damping import modal_damping
from .lyapunov import fast_indices, lyapunov_indices, state_integral

__all__ = ["lyapunov_indices", "fast_indices", "state_integral", "modal_damping"]
