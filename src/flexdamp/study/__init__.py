"""The reproduction of Clark's study: running its cases, Table 1 beside the study's, the
findings of its Sec. 7.1 tested on the numbers, its figures, the report and ``results.json``.

Plots live in :mod:`flexdamp.study.plots` (imported on demand: matplotlib is slow to load).
Robustness to unmodelled modes (a design run on a finer truth beam) is :mod:`flexdamp.study.spillover`
(imported on demand); the second table, controllers you could build run on that truth beam with the
current limit, is :mod:`flexdamp.study.practical` (``flexdamp study --practical``; imported on demand).

Layer 8 of the pipeline. May import every layer below it, up to :mod:`flexdamp.scenario`
(re-exported here: ``flexdamp.study.load_scenario`` keeps working).
"""

from ..scenario import CaseSpec, Param, Scenario, ScenarioError, load_scenario

_LAZY = {"CaseResult": "cases", "compare": "cases", "run_case": "cases", "table1": "reference"}


def __getattr__(name: str):
    # the cases pull in pandas and the engine: `flexdamp modes` uses only the tables (0.3 s less at start-up)
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["Scenario", "CaseSpec", "Param", "ScenarioError", "load_scenario", "run_case", "compare",
           "CaseResult", "table1"]
