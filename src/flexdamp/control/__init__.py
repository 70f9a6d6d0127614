"""Controllers: LQR and friends."""

from .lqr import LQRDesign, NotStabilizableError, RiccatiAccuracyError, lqr, weight_matrix

__all__ = ["LQRDesign", "lqr", "weight_matrix", "NotStabilizableError", "RiccatiAccuracyError"]
from .gramians import closed_loop_gramians  # noqa: E402

__all__ += ["closed_loop_gramians"]
from .energy_lqr import energy_lqr, energy_weights  # noqa: E402

__all__ += ["energy_lqr", "energy_weights"]
