"""Robustness to unmodelled modes: design on the scenario's beam, run on a finer "truth" beam.

The truth model has ``truth_elements`` elements (an integer multiple of the design's, so every design
node is a truth node) and structural damping (the scenario's ``beam.damping_ratio``, or
:data:`TRUTH_DAMPING` where the scenario has none): it has modes the design never saw. The controller
is carried over unchanged:

* a full-state gain reads the truth's states at the design's coordinates (``x_d = T x``, the nodal
  displacements and slopes at the design nodes and the actuators' own states), so ``K_truth = K T``:
  the residual modes leak into the commands (observation spillover) and the motors drive them
  (control spillover);
* a compensator keeps its dynamics and gains and reads the same sensors placed on the truth model
  (LQG's estimator, IFF's and PPF's filters); DVF keeps its gain on the truth's shaft speeds.

Reported per actuator and controller: the truth loop's stability margin (``-max Re lambda``), the
least closed-loop damping ratio of the residual modes (beam modes past the design's count), whether
the loop is unstable, and (optionally) the saturated run's indices.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from ..control import Compensator, dvf, iff, ppf
from ..metrics import modal_damping
from ..plant import Plant, assemble
from ..plant.sensors import location_sensors, measurement
from ..scenario import Scenario, ScenarioBuilder
from ..scenario.params import ScenarioError
from ..simulate import modal_initial_state, simulate
from ..structure import Beam
from .cases import CaseResult, _sim_kwargs, case_row, nodes_used, prepare

__all__ = ["TRUTH_DAMPING", "truth_damping", "truth_plant", "carry_over", "spillover_row", "spillover_table", "run_truth_case"]

#: Modal damping ratio of the truth model where the scenario's beam has none (assumed; the issue's 1 %).
TRUTH_DAMPING = 0.01


def truth_damping(scenario: Scenario) -> tuple[float | list[float], bool]:
    """The truth model's structural damping ratio(s): the scenario's ``beam.damping_ratio``, or
    :data:`TRUTH_DAMPING` where it has none; and whether it is that assumed value."""
    damping = ScenarioBuilder(scenario).structural_damping()
    if damping is None:
        return TRUTH_DAMPING, True
    if isinstance(damping, list) and len(set(damping)) == 1:
        damping = damping[-1]
    return damping, False


def _ratio(scenario: Scenario, truth_elements: int) -> int:
    n = scenario.beam_params.n_elements.value
    if truth_elements <= n or truth_elements % n:
        raise ScenarioError(f"truth-elements: must be a multiple of the design's {n} elements above it "
                            f"(every design node a truth node), got {truth_elements}")
    return truth_elements // n


def truth_plant(scenario: Scenario, kind: str, nodes: list[int] | None, truth_elements: int) -> Plant:
    """The finer, damped plant of ``kind`` with the actuators at the same places along the beam."""
    r = _ratio(scenario, truth_elements)
    b = scenario.beam_params
    if any(isinstance(v.value, list) for v in (b.EI, b.mass_per_length)):
        raise ScenarioError("truth-elements: the beam's EI and mass are given per element; a finer mesh needs "
                            "uniform values")
    build = ScenarioBuilder(scenario)
    beam = Beam(b.length.value, b.EI.value, b.mass_per_length.value, truth_elements)
    if nodes is None:
        nodes = next((c.nodes for c in scenario.study.cases if c.actuator == kind), None)
    fine = None if nodes is None else [k * r for k in nodes]
    return assemble(beam, build.actuators(kind, fine, beam=beam), boundary=build.boundary,
                    structural_damping=truth_damping(scenario)[0])


def state_map(design: Plant, truth: Plant, ratio: int) -> np.ndarray:
    """``T`` with ``x_design = T x_truth``: each design coordinate (beam node ``k`` -> truth node ``k r``,
    actuator coordinates by name) and its rate."""
    T = np.zeros((design.n_q, truth.n_q))
    for i, c in enumerate(design.coordinates):
        name = c
        for prefix in ("beam.y", "beam.beta"):
            if c.startswith(prefix) and c[len(prefix):].isdigit():
                name = f"{prefix}{int(c[len(prefix):]) * ratio}"
        T[i, truth.index(name)] = 1.0
    return np.block([[T, np.zeros_like(T)], [np.zeros_like(T), T]])


def carry_over(design_plant: Plant, design: Any, truth: Plant, ratio: int):
    """The design's controller acting on ``truth`` (see the module docstring): a gain matrix or a
    :class:`~flexdamp.control.Compensator`."""
    if not isinstance(design, Compensator):
        return design.K @ state_map(design_plant, truth, ratio)
    if design.name == "lqg":
        sensors = location_sensors(truth)
        meas = measurement(truth, sensors)
        def fine(name: str) -> str:  # a beam node's sensor moves to the truth's node at the same place
            kind, _, target = name.partition("@")
            return f"{kind}@{int(target) * ratio}" if target.isdigit() else name

        if meas.names != tuple(fine(n) for n in design.sensor_names):
            raise ScenarioError(f"truth-elements: the sensors do not carry over ({meas.names} vs {design.sensor_names})")
        return design.on(truth, meas.C, meas.D)
    law = {"dvf": dvf, "iff": iff, "ppf": ppf}[design.name]
    return law(truth, design.gain)


def _loop_matrix(truth: Plant, ctrl) -> np.ndarray:
    if isinstance(ctrl, Compensator):
        return ctrl.closed_loop_matrix(truth)
    return truth.A - truth.B @ ctrl


def spillover_row(scenario: Scenario, kind: str, controller: str, truth_elements: int,
                  nodes: list[int] | None = None) -> dict[str, Any]:
    """Stability margin, residual-mode damping and instability of one design on the truth model."""
    design_plant, design = prepare(scenario, kind, nodes, controller=controller)
    truth = truth_plant(scenario, kind, nodes, truth_elements)
    ctrl = carry_over(design_plant, design, truth, truth_elements // scenario.beam_params.n_elements.value)
    Acl = _loop_matrix(truth, ctrl)
    lam = np.linalg.eigvals(Acl)
    margin = float(-lam.real.max())
    n_design_modes = len(design_plant.locked_modes().omega)
    damp = modal_damping(truth, closed_loop=Acl, open_loop=True)
    residual = damp[damp["mode"] > n_design_modes]
    worst = residual["zeta_closed"].idxmin() if len(residual) else None
    design_margin = float(-np.linalg.eigvals(_loop_matrix(design_plant, design if isinstance(design, Compensator)
                                                            else design.K)).real.max())
    return {"actuator": kind, "controller": controller, "truth_elements": truth_elements,
            "design_margin": design_margin, "truth_margin": margin, "unstable": bool(margin < 0),
            "residual_zeta_min": None if worst is None else float(residual.loc[worst, "zeta_closed"]),
            "residual_mode_min": None if worst is None else int(residual.loc[worst, "mode"]),
            "residual_zeta_open_min": None if worst is None else float(residual["zeta_open"].min()),
            "zeta_1": float(damp.loc[damp["mode"] == 1, "zeta_closed"].iloc[0])}


def spillover_table(scenario: Scenario, truth_elements: int = 40, controllers=("lqr", "lqg", "dvf")) -> pd.DataFrame:
    """:func:`spillover_row` for every study case and controller."""
    rows = [spillover_row(scenario, c.actuator, ctrl, truth_elements, c.nodes)
            for c in scenario.cases() for ctrl in controllers]
    return pd.DataFrame(rows)


def run_truth_case(scenario: Scenario, kind: str, nodes: list[int] | None, initial: str, truth_elements: int, *,
                   controller: str | None = None, **sim_overrides: Any) -> CaseResult:
    """One saturated run of the design on the truth model from the truth's ``initial`` modal state
    (``J`` weighs the design's coordinates: ``T' Q T``)."""
    kw = _sim_kwargs(scenario, sim_overrides)
    design_plant, design = prepare(scenario, kind, nodes, controller=controller)
    ratio = _ratio(scenario, truth_elements)
    truth = truth_plant(scenario, kind, nodes, truth_elements)
    ctrl = carry_over(design_plant, design, truth, ratio)
    x0 = modal_initial_state(truth, initial, energy=scenario.initial_energy(initial))
    T = state_map(design_plant, truth, ratio)
    c = scenario.control
    kw["J_weights"] = (c.Q.value * T.T @ T, c.R.value * np.eye(truth.n_motors))
    import time

    start = time.perf_counter()
    result = simulate(truth, ctrl, x0, **kw)
    wall = time.perf_counter() - start
    # the row names the design model's nodes (the user's), not the finer truth's
    row = case_row(kind, nodes_used(nodes, design_plant), initial,
                   (controller or c.controller.value) + f" on {truth_elements} elements",
                   result, design, wall)
    comp = ctrl if isinstance(ctrl, Compensator) else None
    return CaseResult(kind, nodes, initial, truth, comp if comp is not None else _Gain(ctrl), x0, result, row)


class _Gain:
    """A carried-over gain as the CLI's damping table reads it (``K``)."""

    def __init__(self, K):
        self.K = K
        self.residual = None
