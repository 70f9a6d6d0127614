"""The study's performance indices, in one home: their definitions as quadratic forms
(J, J_P net / drawn / absolute, J_R, J_D), their integrals to infinity along a linear
closed loop (Lyapunov equations), the energy audit, and closed-loop damping per mode.

Layer 4 of the pipeline. May import: :mod:`flexdamp.structure`, :mod:`flexdamp.actuators`,
:mod:`flexdamp.plant`. A closed loop is given here as a gain matrix ``K`` (``V = -K x``), so
the indices do not depend on how the gain was designed.
"""

from .damping import (FAST_BENDING, RIGID_BENDING, bending_ratio, closed_loop_zeta, damping_ratio, is_rigid,
                      modal_damping, mode_eigenvalue, rigid_labels)
from .forms import INDEX_NAMES, copper_loss_form, output_forms, quadratic_forms
from .indices import Indices, energy_audit
from .gramians import BalancedSchur, closed_loop_gramians, loop_gramians, lyapunov_many, solve_lyapunov
from .augmented import augmented_forms, augmented_gramians, augmented_indices, pad_forms
from .lyapunov import fast_indices, lyapunov_indices, state_integral

__all__ = ["BalancedSchur", "Indices", "energy_audit", "INDEX_NAMES", "quadratic_forms", "copper_loss_form", "output_forms",
           "closed_loop_gramians", "loop_gramians", "lyapunov_many", "pad_forms", "augmented_forms",
           "augmented_gramians", "augmented_indices",
           "solve_lyapunov", "lyapunov_indices", "fast_indices", "state_integral", "modal_damping", "mode_eigenvalue",
           "closed_loop_zeta", "damping_ratio", "bending_ratio", "rigid_labels", "is_rigid",
           "RIGID_BENDING", "FAST_BENDING"]
