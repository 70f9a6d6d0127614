"""``--integrator`` and ``--dt`` of ``flexdamp simulate`` and ``flexdamp study`` become
``simulate``'s method and options: ``--dt`` is the exact engine's switch-detection step or
RK2's fixed step, never both."""

import pytest

import flexdamp.study
from flexdamp.cli import main
from flexdamp.study import results as results_mod

from support import TINY


def run(capsys, *args):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def spy(monkeypatch):
    """The keywords ``run_case`` (simulate command) and ``plan_study`` (study command) get; stops there."""
    seen = {}

    def stop(*args, **kwargs):
        seen.update(kwargs)
        raise ValueError("spy: stopped")

    monkeypatch.setattr(flexdamp.study, "run_case", stop)
    monkeypatch.setattr(results_mod, "plan_study", stop)
    return seen


@pytest.mark.parametrize("command", ["simulate", "study"])
@pytest.mark.parametrize("args, method, options", [
    ([], None, None),
    (["--dt", "1e-3"], None, {"switch_step": 1e-3}),
    (["--integrator", "exact", "--dt", "1e-3"], "exact", {"switch_step": 1e-3}),
    (["--integrator", "rk2", "--dt", "1e-4"], "rk2", {"step": 1e-4}),
    (["--integrator", "radau"], "radau", None),
])
def test_dt_is_the_step_of_the_method_run(capsys, tmp_path, spy, command, args, method, options):
    sc = tmp_path / "tiny.toml"
    sc.write_text(TINY)
    extra = ["--actuator", "proof_mass"] if command == "simulate" else ["--quiet", "--out", tmp_path / "o"]
    rc, _, err = run(capsys, command, "--scenario", sc, *extra, *args)
    assert err.strip() == "error: spy: stopped"
    assert spy["method"] == method and spy["options"] == options


def test_dt_follows_the_scenarios_integrator(capsys, tmp_path, spy):
    sc = tmp_path / "rk2.toml"
    sc.write_text(TINY.replace("[simulation]\n", '[simulation]\nintegrator = "rk2"\ndt = 5e-5\n'))
    rc, _, err = run(capsys, "simulate", "--scenario", sc, "--actuator", "proof_mass", "--dt", "2e-5")
    assert spy["method"] is None and spy["options"] == {"step": 2e-5}
    rc, _, err = run(capsys, "simulate", "--scenario", sc, "--actuator", "proof_mass")  # the scenario's own step
    assert err.strip() == "error: spy: stopped" and spy["options"] is None


@pytest.mark.parametrize("command", ["simulate", "study"])
@pytest.mark.parametrize("args, message", [
    (["--integrator", "radau", "--dt", "1e-3"], "dt: the radau integrator has no step"),
    (["--integrator", "rk2"], "dt: the rk2 integrator needs --dt (s)"),
    (["--integrator", "euler"], "integrator: must be one of exact, rk2, radau"),
    (["--dt", "0"], "dt: must be a finite number > 0"),
])
def test_bad_integrator_or_dt_is_one_line(capsys, tmp_path, spy, command, args, message):
    sc = tmp_path / "tiny.toml"
    sc.write_text(TINY)
    extra = ["--actuator", "proof_mass"] if command == "simulate" else ["--quiet", "--out", tmp_path / "o"]
    rc, _, err = run(capsys, command, "--scenario", sc, *extra, *args)
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert err.startswith(f"error: {message}"), err
    assert not spy  # nothing ran


def test_rk2_on_the_scenarios_exact_step_needs_its_own_dt(capsys, tmp_path, spy):
    """A scenario's dt is its own integrator's step: switching to rk2 does not reuse an exact switch step."""
    sc = tmp_path / "exact_dt.toml"
    sc.write_text(TINY.replace("[simulation]\n", "[simulation]\ndt = 1e-3\n"))
    rc, _, err = run(capsys, "simulate", "--scenario", sc, "--actuator", "proof_mass", "--integrator", "rk2")
    assert rc == 2 and err.startswith("error: dt: the rk2 integrator needs --dt (s)"), err


def test_simulate_command_runs_rk2_with_its_step(capsys, tmp_path):
    sc = tmp_path / "tiny.toml"
    sc.write_text(TINY.replace("t_max = 0.3", "t_max = 0.02"))
    rc, out, err = run(capsys, "simulate", "--scenario", sc, "--actuator", "proof_mass", "--integrator", "rk2",
                       "--dt", "2e-5")
    assert rc == 0, err
    rc, out, err = run(capsys, "simulate", "--scenario", sc, "--actuator", "proof_mass", "--integrator", "rk2",
                       "--dt", "1e-2")
    assert rc == 2 and err.startswith("error: dt: RK2 is unstable for this plant above"), err
