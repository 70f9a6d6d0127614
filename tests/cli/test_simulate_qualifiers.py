"""``flexdamp simulate`` says what qualifies its numbers: whether the indices run to t = inf or stop at
t_end, the structural dissipation it balances, the truth model's damping, an unstable sampled loop."""

import numpy as np
import pandas as pd
import pytest
import scipy.signal

from flexdamp.cli import main


def _summary(path):
    return pd.read_csv(path / "summary.csv").iloc[0]


def test_a_cut_run_says_whether_its_indices_include_the_exact_tail(tmp_path, capsys):
    # at 0.5 s the exact engine's loop can no longer saturate: it adds the tail to t = inf; at 0.05 s it still
    # could, and with an inductance (a state the tail cannot carry) no tail is added: both stop at t_end
    assert main(["simulate", "-a", "proof_mass", "--t-end", "0.5", "-q", "-o", str(tmp_path / "e")]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "time_limit + exact tail" in out and "indices are truncated" not in out
    full = _summary(tmp_path / "e")
    assert full["ended_by"] == "time_limit" and bool(full["ended_with_tail"]) is True
    assert main(["simulate", "-a", "proof_mass", "--t-end", "0.05", "--inductance", "0.005", "-q",
                 "-o", str(tmp_path / "L")]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "time_limit (indices to t_end)" in out
    assert "stopped at t = 0.05 s by time_limit: no exact tail" in out
    cut = _summary(tmp_path / "L")
    assert bool(cut["ended_with_tail"]) is False and "indices are truncated" in cut["notes"]
    assert cut["peak_current"] > 0  # the hardware run's peak current, as the terminal prints it
    assert cut["J_D"] < 0.2 * full["J_D"]  # 0.05 s of a 100 J decay against the whole of it
    assert "damping.csv" in out  # every file written is listed
    assert main(["simulate", "-a", "proof_mass", "--t-end", "0.05", "-q"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "About these numbers: stopped at t = 0.05 s by time_limit while the loop could still saturate: " \
           "indices are truncated there" in out


def test_a_damped_run_shows_its_structural_dissipation_and_balances_it(tmp_path, capsys):
    sc = tmp_path / "damped.toml"
    sc.write_text("[beam]\ndamping_ratio = 0.01\n")
    assert main(["simulate", "-a", "proof_mass", "-s", str(sc), "-q", "-o", str(tmp_path / "d")]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "J_S (structural dissipation)" in out and "energy audit (E0-E+J_P_net-J_R-J_S)/E0" in out
    r = _summary(tmp_path / "d")
    # to t = inf the energy balance closes on J_S: what the motors took out net, plus J_S, is E0
    assert r["J_S"] > 0
    assert r["E0"] + r["J_P_net"] - r["J_R"] - r["J_S"] == pytest.approx(0.0, abs=1e-6 * r["E0"])


def test_the_truth_models_damping_is_said_when_the_scenario_has_none(tmp_path, capsys):
    args = ["simulate", "-a", "proof_mass", "--truth-elements", "8", "--t-end", "0.05", "-q"]
    assert main(args) == 0
    assert "the truth model carries 1 % structural damping" in " ".join(capsys.readouterr().err.split())
    sc = tmp_path / "damped.toml"
    sc.write_text("[beam]\ndamping_ratio = 0.02\n")
    assert main(args + ["-s", str(sc)]) == 0
    assert "structural damping in every mode" not in capsys.readouterr().err


def test_an_unstable_sampled_loop_is_said_before_it_runs(capsys):
    """Against SciPy's zero-order-hold discretisation: warned exactly when the sampled loop's spectral radius
    exceeds 1."""
    from flexdamp.scenario import load_scenario
    from flexdamp.study.cases import prepare

    plant, design = prepare(load_scenario(None), "proof_mass")
    seen = {}
    for rate in (100.0, 1000.0):
        Phi, Gam, *_ = scipy.signal.cont2discrete((plant.A, plant.B, np.eye(plant.A.shape[0]), 0), 1 / rate, "zoh")
        seen[rate] = unstable = bool(np.abs(np.linalg.eigvals(Phi - Gam @ design.K)).max() > 1)
        assert main(["simulate", "-a", "proof_mass", "--sample-rate", f"{rate:g}", "--t-end", "0.05", "-q"]) == 0
        err = capsys.readouterr().err
        assert ("is unstable" in err) == unstable, rate
    assert seen == {100.0: True, 1000.0: False}  # both answers were checked


def test_compare_and_simulate_write_what_each_column_is(tmp_path, capsys):
    assert main(["compare", "-a", "proof_mass", "-i", "mode1", "-q", "-o", str(tmp_path / "c")]) == 0
    assert main(["simulate", "-a", "proof_mass", "--inductance", "0.005", "--t-end", "0.02", "-q",
                 "-o", str(tmp_path / "s")]) == 0
    for table, cols in ((tmp_path / "c" / "compare.csv", tmp_path / "c" / "compare_columns.csv"),
                        (tmp_path / "s" / "summary.csv", tmp_path / "s" / "summary_columns.csv")):
        got = pd.read_csv(cols, keep_default_na=False)
        assert list(got["column"]) == list(pd.read_csv(table).columns)
        assert not got["description"].str.startswith("a scenario parameter").any(), table
    assert dict(zip(got["column"], got["unit"]))["peak_current"] == "A"


def test_a_one_sided_remainder_of_the_absolute_power_is_said_to_be_a_lower_bound(tmp_path, capsys):
    """J_P_drawn and J_P_abs have no closed-form remainder: cut at 20 s with 86 % of E0 left, each motor's net
    remainder counted on its side is below what the whole run draws (int |p| >= |int p|), and the run says so."""
    assert main(["simulate", "-a", "reaction_wheel", "-i", "mode1", "--t-end", "20", "-q", "-o", str(tmp_path / "a")]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "J_P_drawn and J_P_abs: the remainder from t = 20 s" in out and "a lower bound" in out
    assert main(["simulate", "-a", "reaction_wheel", "-i", "mode1", "-q", "-o", str(tmp_path / "b")]) == 0
    cut, whole = _summary(tmp_path / "a"), _summary(tmp_path / "b")
    assert cut["J_P_abs"] < whole["J_P_abs"] and cut["J_P_drawn"] < whole["J_P_drawn"]
    assert cut["J_D"] == pytest.approx(whole["J_D"], rel=1e-6)  # exact either way
