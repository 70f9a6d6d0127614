"""Scenarios: the TOML schema (pydantic), file reading and merging over the built-in default,
parameters with units and provenance (:mod:`~flexdamp.scenario.schema`,
:mod:`~flexdamp.scenario.params`), and building beams, motors, actuators and plants from a
validated scenario on request (:mod:`~flexdamp.scenario.build`).

Layer 7 of the pipeline. May import every layer below it: :mod:`flexdamp.structure`,
:mod:`flexdamp.actuators`, :mod:`flexdamp.plant`, :mod:`flexdamp.metrics`,
:mod:`flexdamp.control`, :mod:`flexdamp.simulate`.
"""

from .build import ScenarioBuilder
from .params import Param, ScenarioError
from .schema import (
    DT_OPTION, CaseSpec, Scenario, actuator_fields, default_scenario_path, dt_options, load_scenario, method_options,
    read_toml, scenario_from_dict,
)

__all__ = ["Scenario", "ScenarioBuilder", "CaseSpec", "Param", "ScenarioError", "load_scenario", "read_toml",
           "default_scenario_path", "actuator_fields", "scenario_from_dict", "DT_OPTION", "dt_options", "method_options"]
