"""A scenario choosing ``integrator = "rk2"`` without its step is one clear input error (exit 2) before any
run, in every command that runs it, instead of the run's internal ``options.step: required``."""

import pandas as pd
import pytest

from flexdamp.cli import main
from flexdamp.study import cases as cases_mod

from support import TINY


@pytest.mark.parametrize("argv", [["compare", "-q"], ["simulate", "-a", "proof_mass", "-q"], ["study", "-q"]])
def test_rk2_without_dt_is_an_input_error_before_any_run(argv, capsys, tmp_path, monkeypatch):
    sc = tmp_path / "rk2.toml"
    sc.write_text(TINY.replace("[simulation]\n", '[simulation]\nintegrator = "rk2"\n'))
    monkeypatch.setattr(cases_mod, "prepare", lambda *a, **k: pytest.fail("built a plant before the check"))
    monkeypatch.chdir(tmp_path)
    rc = main(argv + ["-s", str(sc), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1, err
    assert err.startswith("error: simulation.dt: required by the rk2 integrator (its fixed step)"), err
    assert not (tmp_path / "out").exists()


def test_rk2_with_dt_compares(capsys, tmp_path):
    sc = tmp_path / "rk2.toml"
    sc.write_text(TINY.replace("[simulation]\n", '[simulation]\nintegrator = "rk2"\ndt = 5e-5\n'))
    assert main(["compare", "-s", str(sc), "-a", "proof_mass", "-i", "mode1", "-j", "1", "-q",
                 "-o", str(tmp_path / "out")]) == 0, capsys.readouterr().err
    assert list(pd.read_csv(tmp_path / "out" / "compare.csv")["integrator"]) == ["rk2"]


@pytest.mark.parametrize("given, integrator", [(["--dt", "5e-5"], "rk2"), (["--integrator", "exact"], "exact")])
def test_the_command_line_supplies_the_step_a_file_lacks(given, integrator, capsys, tmp_path):
    # a file choosing rk2 without its step runs when --dt gives it (or --integrator picks another method)
    sc = tmp_path / "rk2.toml"
    sc.write_text(TINY.replace("[simulation]\n", '[simulation]\nintegrator = "rk2"\n'))
    assert main(["simulate", "-s", str(sc), "-a", "proof_mass", "--t-end", "0.05", "-q", *given,
                 "-o", str(tmp_path / "out")]) == 0, capsys.readouterr().err
    assert pd.read_csv(tmp_path / "out" / "summary.csv")["integrator"].iloc[0] == integrator
