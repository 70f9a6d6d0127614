"""The second study table (:mod:`flexdamp.study.practical`): its findings computed from the table, the
digital loop's stability margin against SciPy's discretisation, and (slow) a small table end to end."""

import numpy as np
import pandas as pd
import pytest
from scipy.signal import cont2discrete

from flexdamp.scenario import load_scenario
from flexdamp.study.cases import prepare
from flexdamp.simulate.sampled import sampled_margin
from flexdamp.study.practical import (CONTROLLERS, collocated_law, practical_findings,
                                      practical_results, practical_table, report_blocks)
from flexdamp.study.spillover import carry_over, truth_plant

KINDS = ("proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass")
CASES = [{"actuator": "proof_mass", "nodes": [1]}, {"actuator": "planar_truss"}]


def _table(jd: dict[str, list[float | None]]) -> pd.DataFrame:
    rows = []
    for c, vals in jd.items():
        for k, v in zip(KINDS, vals):
            rows.append({"actuator": k, "controller": c, "J_D": v, "unstable": v is None})
    return pd.DataFrame(rows)


def test_findings_rank_by_the_table_and_put_an_unstable_loop_last():
    t = _table({"ideal": [4.0, 3.0, 1.0, 2.0], "lqr": [4.0, 3.0, None, 2.0], "lqg": [4.0, 3.0, 1.0, 2.0],
                "collocated": [4.0, 3.0, 1.0, 2.0], "digital": [1.0, 3.0, 2.0, 4.0]})
    f = {x["id"]: x for x in practical_findings(t)}
    assert f["ranking_lqg"]["ranking_survives"] and f["ranking_collocated"]["ranking_survives"]
    assert f["ranking_lqr"]["ranking"] == ["planar_truss_proof_mass", "reaction_wheel", "proof_mass", "planar_truss"]
    assert f["ranking_lqr"]["unstable"] == ["planar_truss"] and not f["ranking_lqr"]["ranking_survives"]
    assert f["ranking_digital"]["best"] == "proof_mass"
    assert not f["ranking_survives"]["ranking_survives"]
    assert f["best_realistic"]["best"] == {"lqr": "planar_truss_proof_mass", "lqg": "planar_truss",
                                           "collocated": "planar_truss", "digital": "proof_mass"}
    assert "2 of the 4" in f["ranking_survives"]["text"]


def test_collocated_law_is_dvf_for_the_inertial_and_iff_for_the_truss():
    assert [collocated_law(k) for k in KINDS] == ["dvf", "dvf", "iff", "iff"]


def test_digital_margin_is_the_sample_maps_decay_rate():
    """-ln(rho) f_s of the delayed sample map built from SciPy's zero-order hold (an independent
    discretisation), on a 2-element truth of a 1-element design."""
    sc = load_scenario(None, {"beam": {"n_elements": 1}, "study": {"initials": ["mode1"], "cases": CASES}})
    dp, d = prepare(sc, "proof_mass", [1])
    truth = truth_plant(sc, "proof_mass", [1], 2)
    K = carry_over(dp, d, truth, 2)
    f = 100.0
    Phi, Gam, *_ = cont2discrete((truth.A, truth.B, np.eye(truth.n_states), np.zeros((truth.n_states, 1))),
                                 1 / f, method="zoh")
    M = np.block([[Phi, Gam], [-K, np.zeros((1, 1))]])
    want = -np.log(np.abs(np.linalg.eigvals(M)).max()) * f
    assert sampled_margin(truth.A, truth.B, K, f, True) == pytest.approx(want, rel=1e-8)


@pytest.mark.slow
def test_small_table_end_to_end():
    """Two cases of a 1-element design on a 2-element truth, a short run: the proof mass's current-limited
    rows hold the limit (a back-driven truss link may pass it, the supply clip winning: docs/hardware.md), the
    audits close, the report section lists every row and the findings name every controller."""
    sc = load_scenario(None, {"beam": {"n_elements": 1}, "simulation": {"t_max": 0.2},
                              "study": {"initials": ["mode1"], "cases": CASES}})
    t = practical_table(sc, truth_elements=2)
    assert set(t["controller"]) == {"ideal", *CONTROLLERS}
    run = t[~t["unstable"].astype(bool)]
    # the proof mass's limited rows hold the limit (a truss link back-driven past V_max + R_a I_max passes it:
    # the supply clip wins, docs/hardware.md)
    limited = run[run["controller"].isin(CONTROLLERS) & (run["actuator"] == "proof_mass")]
    assert len(limited) == 4 and np.all(limited["peak_current_A"] <= 100.0 / (4 * 2.3) * (1 + 1e-9))
    assert np.all(np.abs(run["energy_audit"].astype(float)) < 1e-6)
    tree = practical_results(t, sc, 2)
    blocks = report_blocks(tree)
    assert len(blocks[2][2]) == len(t)
    assert {f["id"] for f in tree["findings"]} >= {f"ranking_{c}" for c in CONTROLLERS}
