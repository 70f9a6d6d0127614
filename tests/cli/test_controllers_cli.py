"""The new controllers and controller realisations end to end on the command line (issue 17)."""

import pandas as pd
import pytest

from flexdamp.cli import main


def run(capsys, *args):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.slow  # the saturated runs write their plots
@pytest.mark.parametrize("controller", ["dvf", "lqg"])
def test_simulate_with_an_output_feedback_controller(capsys, small_toml, tmp_path, controller):
    out = tmp_path / "run"
    rc, stdout, err = run(capsys, "simulate", "-a", "proof_mass", "--nodes", "1,2", "-c", controller, "-s",
                          small_toml, "--quiet", "-o", out)
    assert rc == 0, err
    assert controller in stdout and "zeta closed" in stdout
    row = pd.read_csv(out / "summary.csv").iloc[0]
    assert row["controller"] == controller and abs(row["energy_audit"]) < 1e-8


def test_simulate_sampled_and_on_a_truth_model(capsys, small_toml):
    rc, stdout, err = run(capsys, "simulate", "-a", "proof_mass", "--nodes", "1,2", "--sample-rate", "500",
                          "--delay", "-s", small_toml, "--quiet")
    assert rc == 0, err
    assert "sampled" in stdout
    rc, stdout, err = run(capsys, "simulate", "-a", "proof_mass", "--nodes", "1,2", "--truth-elements", "4",
                          "-s", small_toml, "--quiet")
    assert rc == 0, err
    assert "on 4 elements" in stdout
