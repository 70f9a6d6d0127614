"""The study's performance indices: J, J_P, J_D, and the energy audit."""

from .lyapunov import lyapunov_indices

__all__ = ["lyapunov_indices"]
