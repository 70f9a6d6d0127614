"""Controllers: full-state LQR (the study's), energy-optimal LQR (its Sec. 7.2 proposal), the
fast design for searches, and the registry of controller names.

Layer 5 of the pipeline. May import: :mod:`flexdamp.structure`, :mod:`flexdamp.actuators`,
:mod:`flexdamp.plant`, :mod:`flexdamp.metrics`.
"""

from .energy_lqr import energy_lqr, energy_weights
from .fast import design_fast
from .lqr import LQRDesign, NotStabilizableError, PlantScaleError, RiccatiAccuracyError, lqr, weight_matrix
from .registry import CONTROLLERS, ControlSettings, Controller, check_controller, controller_names, get_controller

__all__ = ["LQRDesign", "lqr", "weight_matrix", "NotStabilizableError", "RiccatiAccuracyError", "PlantScaleError",
           "energy_lqr", "energy_weights", "design_fast",
           "CONTROLLERS", "Controller", "ControlSettings", "controller_names", "check_controller",
           "get_controller"]
