"""Controllers: full-state LQR (the study's), energy-optimal LQR (its Sec. 7.2 proposal), the
fast design for searches, the steady-state Kalman filter and LQG, the collocated laws (DVF, IFF,
PPF) as dynamic compensators, and the registry of controller names.

Layer 5 of the pipeline. May import: :mod:`flexdamp.structure`, :mod:`flexdamp.actuators`,
:mod:`flexdamp.plant`, :mod:`flexdamp.metrics`.
"""

from .energy_lqr import energy_lqr, energy_weights
from .kalman import KalmanFilter, NotDetectableError, kalman, modal_force_input
from .compensator import Compensator, lqg
from .collocated import dvf, iff, ppf, tune_gain, tuned
from .fast import design_fast
from .lqr import LQRDesign, NotStabilizableError, PlantScaleError, RiccatiAccuracyError, lqr, weight_matrix
from .registry import CONTROLLERS, ControlSettings, Controller, check_controller, check_full_state, controller_names, get_controller

__all__ = ["LQRDesign", "lqr", "weight_matrix", "NotStabilizableError", "RiccatiAccuracyError", "PlantScaleError",
           "energy_lqr", "energy_weights", "design_fast",
           "CONTROLLERS", "Controller", "ControlSettings", "controller_names", "check_controller",
           "get_controller", "KalmanFilter", "NotDetectableError", "kalman", "modal_force_input", "Compensator", "lqg", "check_full_state", "dvf", "iff", "ppf", "tune_gain", "tuned"]
