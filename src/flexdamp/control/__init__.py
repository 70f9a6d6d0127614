"""Controllers: full-state LQR (the study's), energy-optimal LQR (its Sec. 7.2 proposal).

Layer 5 of the pipeline. May import: :mod:`flexdamp.structure`, :mod:`flexdamp.actuators`,
:mod:`flexdamp.plant`, :mod:`flexdamp.metrics`.
"""

from .energy_lqr import energy_lqr, energy_weights
from .lqr import LQRDesign, NotStabilizableError, RiccatiAccuracyError, lqr, weight_matrix

__all__ = ["LQRDesign", "lqr", "weight_matrix", "NotStabilizableError", "RiccatiAccuracyError",
           "energy_lqr", "energy_weights"]
