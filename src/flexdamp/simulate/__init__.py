"""Closed-loop simulation with voltage saturation: ``x' = A x + B sat(-K x)`` from an initial
state, by the exact piecewise matrix-exponential engine (default), RK2 or Radau, with every
index accumulated along the run and the exact remainder to infinity added.

Layer 6 of the pipeline. May import: :mod:`flexdamp.structure`, :mod:`flexdamp.actuators`,
:mod:`flexdamp.plant`, :mod:`flexdamp.metrics`, :mod:`flexdamp.control`.
"""

from ..plant.initial import modal_initial_state, parse_modes
from .api import INTEGRATORS, simulate
from .loop import ClosedLoop
from .result import Indices, SimulationResult

__all__ = ["simulate", "INTEGRATORS", "modal_initial_state", "parse_modes", "ClosedLoop", "Indices", "SimulationResult"]
