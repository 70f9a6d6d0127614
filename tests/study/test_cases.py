"""Running cases and the comparison on a small scenario."""

import numpy as np
import pandas as pd
import pytest

from flexdamp.control import NotStabilizableError
from flexdamp.study import ScenarioError, compare, load_scenario, run_case, table1
from flexdamp.study import cases as cases_mod
from flexdamp.study.cases import ROW_COLUMNS


def test_run_case_row(small_toml):
    s = load_scenario(small_toml)
    res = run_case(s, "proof_mass", [1, 2], "mode1")
    row = res.row
    assert tuple(row) == ROW_COLUMNS
    assert row["actuator"] == "proof_mass" and row["nodes"] == "1,2" and row["initial"] == "mode1"
    assert row["E0"] == pytest.approx(100.0, rel=1e-12)  # the prescribed strain energy
    assert abs(row["energy_audit"]) < 1e-8
    assert row["riccati_residual"] < 1e-8
    assert row["J"] > 0 and row["J_D"] > 0 and row["J_P_abs"] >= abs(row["J_P_net"])
    assert row["ended_by"] in {"energy_tolerance", "time_limit", "invariant_set"}
    assert res.x0.shape == (res.plant.n_states,)


def test_the_study_tables_name_the_nodes_the_units_sit_on(small_toml):
    # a case without nodes: the class's own place resolved, the root truss at node 0, the tip truss on the tip
    # node; a plain run_case without nodes names the same places (the study case's, or the class's)
    s = load_scenario(small_toml)
    n = s.beam_params.n_elements.value
    got = compare(s, kinds=["planar_truss", "planar_truss_proof_mass"], initials=["mode1"], t_max=0.05)
    assert dict(zip(got["actuator"], got["nodes"])) == {"planar_truss": "0", "planar_truss_proof_mass": str(n)}
    assert run_case(s, "planar_truss", None, "mode1", t_max=0.05).row["nodes"] == "0"
    case = next(c for c in s.cases() if c.actuator == "proof_mass")
    assert run_case(s, "proof_mass", None, "mode1", t_max=0.05).row["nodes"] == ",".join(map(str, case.nodes))


def test_run_case_overrides(small_toml):
    s = load_scenario(small_toml)
    row = run_case(s, "reaction_wheel", None, "all", V_max=np.inf, t_max=0.2).row
    assert row["E0"] == pytest.approx(4 * 20.0)  # 2 elements: 4 modes, 20 J each
    assert row["saturated_time"] == 0.0
    assert row["t_end"] <= 0.2 + 1e-12


def test_compare_every_case_and_initial(small_toml):
    s = load_scenario(small_toml)
    calls = []
    df = compare(s, progress=lambda *a: calls.append(a))
    assert len(df) == 4 * 2
    # the progress callback: at the start, then once per run, counting up to the total, naming the run
    assert [(done, total) for _, done, total in calls] == [(i, 8) for i in range(0, 9)]
    assert [what for what, _, _ in calls[1:]] == [f"{r.actuator} {r.controller} {r.initial}" for r in df.itertuples()]
    assert set(df["actuator"]) == {"proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass"}
    # Table 1 beside ours, joined on (actuator, initial)
    ref = table1().set_index(["actuator", "initial"])
    for _, r in df.iterrows():
        assert r["J_table1"] == ref.loc[(r["actuator"], r["initial"]), "J"]
        assert r["J_ratio"] == pytest.approx(r["J"] / r["J_table1"])
    assert (df["energy_audit"].abs() < 1e-8).all()


def test_compare_on_two_processes_gives_the_same_rows_in_the_same_order(small_toml):
    s = load_scenario(small_toml)
    serial, pooled = compare(s), compare(s, jobs=2)
    cols = [c for c in serial.columns if c != "wall_time"]
    # the same rows in the same order, to rounding: the pool's workers run BLAS single-threaded, this
    # process as the test runner set it (the round-off diagnostics, ~1e-11, by atol)
    pd.testing.assert_frame_equal(serial[cols], pooled[cols], check_exact=False, rtol=1e-9, atol=1e-9)


def test_table1_is_the_studys():
    t = table1().set_index(["actuator", "initial"])
    assert len(t) == 16
    assert t.loc[("proof_mass", "mode1"), "J"] == 103000
    assert t.loc[("reaction_wheel", "mode1"), "J_D"] == 2630
    assert t.loc[("planar_truss_proof_mass", "mode2"), "J_P"] == 778
    assert t.loc[("planar_truss", "all"), "J_D"] == 8.4
    assert set(t["source"]) == {"study"}


def test_compare_filters_and_unknown_kind(small_toml):
    s = load_scenario(small_toml)
    df = compare(s, kinds=["planar_truss"], initials=["mode2"])
    assert list(df["actuator"]) == ["planar_truss"] and list(df["initial"]) == ["mode2"]
    with pytest.raises(ScenarioError, match="^actuator: unknown actuator 'magnet'"):
        compare(s, kinds=["magnet"])


def test_not_stabilizable_is_a_field_error(small_toml, monkeypatch):
    def refuse(*a, **k):
        raise NotStabilizableError("(A, B) is not stabilizable: uncontrollable mode(s) at 0+5j")

    monkeypatch.setattr(cases_mod, "design_controller", refuse)
    with pytest.raises(ScenarioError, match=r"^control: proof_mass plant: \(A, B\) is not stabilizable"):
        run_case(load_scenario(small_toml), "proof_mass", [1], "mode1")
