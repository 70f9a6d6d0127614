"""Closed-loop simulation with voltage saturation: ``x' = A x + B sat(-K x)`` from an initial
state, by the exact piecewise matrix-exponential engine (default), RK2 or Radau, with every
index accumulated along the run and the exact remainder to infinity added; optionally under
an external impulse, step or band-limited noise at a beam node (:class:`Disturbance`).

``simulate(plant, controller, x0, method="exact", options=None, ...)``: each method of
:data:`METHODS` has its own options class (:class:`ExactOptions`, :class:`RK2Options`,
:class:`RadauOptions`); ``options`` may also be a dict of that method's fields. A dynamic
compensator (LQG, IFF, PPF, DVF) runs as the loop ``z = [x; x_c]`` (:mod:`.compensated`); a
sampled controller (``sample_rate=``, zero-order hold, optional delay) is exact hold by hold
(:mod:`.sampled`).

Layer 6 of the pipeline. May import: :mod:`flexdamp.structure`, :mod:`flexdamp.actuators`,
:mod:`flexdamp.plant`, :mod:`flexdamp.metrics`, :mod:`flexdamp.control`.
"""

from ..plant.initial import modal_initial_state, parse_modes
from .api import INTEGRATORS, simulate
from .disturbance import DISTURBANCE_KINDS, Disturbance
from .hardware import Hardware
from .loop import ClosedLoop
from .methods import METHODS, Method, make_options
from .options import ExactOptions, RadauOptions, RK2Options
from .resolution import ENERGY_SHARE, SAMPLES_PER_PERIOD, aliased_modes
from .result import Indices, RunStats, SimulationResult

__all__ = ["Hardware", "simulate", "INTEGRATORS", "METHODS", "Method", "make_options", "ExactOptions", "RK2Options",
           "RadauOptions", "modal_initial_state", "parse_modes", "ClosedLoop", "Indices", "RunStats",
           "SimulationResult", "Disturbance", "DISTURBANCE_KINDS", "aliased_modes", "SAMPLES_PER_PERIOD",
           "ENERGY_SHARE"]
