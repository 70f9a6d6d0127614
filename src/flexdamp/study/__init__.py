"""The study: scenario files, running cases, comparing actuators, plots.

Plots live in :mod:`flexdamp.study.plots` (imported on demand: matplotlib is slow to load).
"""

from .cases import CaseResult, compare, run_case
from .params import Param, ScenarioError
from .reference import table1
from .scenario import CaseSpec, Scenario, load_scenario

__all__ = ["Scenario", "CaseSpec", "Param", "ScenarioError", "load_scenario", "run_case", "compare",
           "CaseResult", "table1"]
