"""``flexdamp simulate`` with hardware limits under a compensator, sampled and on a truth model, and a
truth model sampled (issue 17): each run checked through the result the command made (a spy on
``simulate``) against the limit, a conservation law or a second method."""

import numpy as np
import pytest

import flexdamp.study.cases as cases
import flexdamp.study.spillover as spillover
from flexdamp.cli import main
from flexdamp.scenario import load_scenario
from flexdamp.simulate import simulate

SHORT = ["-a", "proof_mass", "--nodes", "1,2", "--quiet", "--t-end", "0.05"]


@pytest.fixture
def runs(monkeypatch):
    """Every (kwargs, result) ``simulate`` gave the command."""
    seen = []

    def spy(plant, controller, x0, **kw):
        res = simulate(plant, controller, x0, **kw)
        seen.append((plant, controller, x0, kw, res))
        return res

    monkeypatch.setattr(cases, "simulate", spy)
    monkeypatch.setattr(spillover, "simulate", spy)
    return seen


def _cli(capsys, toml, *args):
    rc = main(["simulate", "-s", str(toml), *SHORT, *map(str, args)])
    out, err = capsys.readouterr()
    assert rc == 0, err
    return out


def _unlimited_peak(plant, controller, x0, kw):
    free = dict(kw, hardware=None, method="exact", options=None, progress=None)
    if free.get("sample_rate") is not None:
        free.pop("method"), free.pop("options")
    return float(np.abs(simulate(plant, controller, x0, **free).current).max())


@pytest.mark.slow
@pytest.mark.parametrize("controller, limit", [("iff", 0.05), ("lqg", 1.0)])  # unlimited: 0.08 A, 5.5 A
def test_current_limit_under_a_compensator(capsys, small_toml, runs, controller, limit):
    # (a much lower limit lets the freed proof mass back-drive its motor past the supply: the
    # current then exceeds the limit, as the hardware model says)
    out = _cli(capsys, small_toml, "-c", controller, "--current-limit", limit)
    (plant, ctrl, x0, kw, res), = runs
    assert kw["hardware"].current_limit == limit and res.integrator == "radau"
    assert res.compensator_x is not None and res.compensator_x.shape[1] == ctrl.n_c > 0  # the loop z = [x; x_c]
    assert limit * (1 - 1e-3) <= res.stats.peak_current_A <= limit * (1 + 1e-6)  # reached, never passed
    assert _unlimited_peak(plant, ctrl, x0, kw) > 1.5 * limit  # the limit was in force
    assert abs(res.energy_audit) < 1e-7  # E0 - E + J_P - J_R = 0 with the clipped voltages
    # one peak current: the result's (the tables') is the hardware engine's, and the terminal table shows it
    assert res.peak_current == pytest.approx(res.stats.peak_current_A, rel=1e-9)
    assert any(line.startswith("│ peak current (any motor)") and f"{limit:.4g}" in line for line in out.splitlines())


@pytest.mark.slow
def test_current_limit_sampled(capsys, small_toml, runs):
    """Sampled with the current limit alone: exact hold by hold by default, checked against the same run
    integrated hold by hold by Radau (a second method)."""
    _cli(capsys, small_toml, "--sample-rate", 200, "--current-limit", 1.0)
    (plant, ctrl, x0, kw, res), = runs
    assert kw["sample_rate"] == 200 and res.integrator == "sampled exact (current limit)"
    assert 1.0 * (1 - 1e-3) <= res.stats.peak_current_A <= 1.0 * (1 + 1e-6) < _unlimited_peak(plant, ctrl, x0, kw)
    assert abs(res.energy_audit) < 1e-7
    runs.clear()
    _cli(capsys, small_toml, "--sample-rate", 200, "--current-limit", 1.0, "--integrator", "radau")
    *_, rad = runs[0]
    assert rad.integrator == "sampled radau"
    for name in ("J", "J_P_net", "J_D"):
        assert getattr(res.indices, name) == pytest.approx(getattr(rad.indices, name), rel=1e-5)
    # the rate honoured: with a limit it never reaches, the run is the exact holds without hardware
    runs.clear()
    _cli(capsys, small_toml, "--sample-rate", 200, "--current-limit", 1e3)
    _, _, _, kw, res = runs[0]
    exact = simulate(plant, ctrl, x0, **dict(kw, hardware=None, method="exact", options=None, progress=None))
    assert exact.integrator == "sampled"
    assert res.indices.J == pytest.approx(exact.indices.J, rel=1e-9)
    assert res.indices.J_P_net == pytest.approx(exact.indices.J_P_net, rel=1e-9)
    assert res.indices.J_P_abs == pytest.approx(exact.indices.J_P_abs, rel=1e-8)
    other = simulate(plant, ctrl, x0, **dict(kw, hardware=None, method="exact", options=None, progress=None,
                                             sample_rate=400))
    assert abs(other.indices.J / res.indices.J - 1) > 1e-4  # and another rate is another run


@pytest.mark.slow
def test_current_limit_on_a_truth_model(capsys, small_toml, runs):
    out = _cli(capsys, small_toml, "--truth-elements", 4, "--current-limit", 1.0)
    (plant, ctrl, x0, kw, res), = runs
    sc = load_scenario(small_toml)
    truth = spillover.truth_plant(sc, "proof_mass", [1, 2], 4)
    assert plant.n_states == truth.n_states and plant.structural_C is not None  # the finer, damped model
    assert 1.0 * (1 - 1e-3) <= res.stats.peak_current_A <= 1.0 * (1 + 1e-6) < _unlimited_peak(plant, ctrl, x0, kw)
    assert abs(res.energy_audit) < 1e-7  # with the structural dissipation J_S
    assert "on 4 elements" in out


def test_truth_model_sampled(capsys, small_toml, runs):
    _cli(capsys, small_toml, "--truth-elements", 4, "--sample-rate", 20000)
    (plant, ctrl, x0, kw, res), = runs
    assert res.integrator == "sampled" and kw["sample_rate"] == 20000
    assert plant.n_states == spillover.truth_plant(load_scenario(small_toml), "proof_mass", [1, 2], 4).n_states
    # a fast zero-order hold tends to the continuous loop (error O(1 / rate))
    cont = simulate(plant, ctrl, x0, **dict(kw, sample_rate=None, delay=False, progress=None))
    assert res.indices.J == pytest.approx(cont.indices.J, rel=2e-3)
    assert res.indices.J != pytest.approx(cont.indices.J, rel=1e-9)


@pytest.mark.slow
def test_handover_reported(capsys, tmp_path, runs):
    toml = tmp_path / "s.toml"
    toml.write_text('[beam]\nn_elements = 2\n[simulation]\nt_max = 3.0\nout_dt = 0.01\n'
                    '[[study.cases]]\nactuator = "planar_truss"\n')
    rc = main(["simulate", "-s", str(toml), "-a", "planar_truss", "--quiet", "--current-limit", "20"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    (_, _, _, _, res), = runs
    assert res.handover_time is not None and 0 < res.handover_time < res.t_end
    assert f"handed over to the exact engine at t = {res.handover_time:.4g} s" in out
