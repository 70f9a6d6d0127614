"""Closed-loop simulation with voltage saturation."""

from .api import INTEGRATORS, simulate
from .initial import modal_initial_state, parse_modes
from .loop import ClosedLoop
from .result import Indices, SimulationResult

__all__ = ["simulate", "INTEGRATORS", "modal_initial_state", "parse_modes", "ClosedLoop", "Indices", "SimulationResult"]
