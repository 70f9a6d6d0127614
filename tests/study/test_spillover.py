"""Spillover: the design's gain read on a finer truth model, against the design model itself."""

import numpy as np
import pytest

from flexdamp.scenario import load_scenario
from flexdamp.scenario.params import ScenarioError
from flexdamp.study.cases import prepare
from flexdamp.study.spillover import carry_over, spillover_row, state_map, truth_plant


def _scenario():
    return load_scenario(None, {"beam": {"n_elements": 2},
                               "study": {"cases": [{"actuator": "proof_mass", "nodes": [1, 2]}]}})


def test_state_map_reads_the_design_coordinates_on_the_truth():
    sc = _scenario()
    design, _ = prepare(sc, "proof_mass", [1, 2])
    truth = truth_plant(sc, "proof_mass", [1, 2], 6)
    T = state_map(design, truth, 3)
    x = np.arange(truth.n_states, dtype=float)
    got = dict(zip(design.state_names, T @ x))
    for k in (1, 2):
        assert got[f"beam.y{k}"] == x[truth.index(f"beam.y{3 * k}")]
        assert got[f"d(beam.beta{k})/dt"] == x[truth.n_q + truth.index(f"beam.beta{3 * k}")]
    assert got["proof_mass[2].x"] == x[truth.index("proof_mass[2].x")]
    assert truth.structural_C is not None  # the truth model is damped (1 % where the scenario has none)


def test_truth_modes_of_the_design_are_close_and_the_design_carries_over():
    """The truth's lowest beam mode matches the design's (the same beam, finer mesh), and the design's
    LQR gain on the truth gives the loop whose eigenvalues the row reports."""
    sc = _scenario()
    design_plant, design = prepare(sc, "proof_mass", [1, 2])
    truth = truth_plant(sc, "proof_mass", [1, 2], 8)
    f_d, f_t = design_plant.locked_modes().omega[0], truth.locked_modes().omega[0]
    assert f_t == pytest.approx(f_d, rel=1e-3)  # cubic Hermite elements: mode 1 converged on 2 elements
    K = carry_over(design_plant, design, truth, 4)
    row = spillover_row(sc, "proof_mass", "lqr", 8, [1, 2])
    assert row["truth_margin"] == pytest.approx(-np.linalg.eigvals(truth.A - truth.B @ K).real.max(), rel=1e-9)
    assert row["residual_mode_min"] > len(design_plant.locked_modes().omega)


def test_truth_elements_must_refine_the_design_mesh():
    with pytest.raises(ScenarioError, match="^truth-elements: must be a multiple"):
        truth_plant(_scenario(), "proof_mass", [1, 2], 5)


def test_a_truth_run_names_the_design_models_nodes():
    # a run on a truth model 3x finer: its row names nodes in the design's numbering (the scenario's 1,2),
    # not the truth's (3,6), whether the nodes are given or taken from the scenario's case
    from flexdamp.study.spillover import run_truth_case

    sc = _scenario()
    for nodes in (None, [1, 2]):
        res = run_truth_case(sc, "proof_mass", nodes, "mode1", 6, t_max=0.05)
        assert res.row["nodes"] == "1,2" and tuple(res.plant.actuator_nodes) == (3, 6)
