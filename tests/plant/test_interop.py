"""Interoperability against independent truth: python-control's own solvers, the Lyapunov
indices, and a run of the exported script in real GNU Octave."""

import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from flexdamp.control import lqr
from flexdamp.plant import (assemble, available_signals, export_plant, modal_initial_state, read_export,
                            signal_rows, to_nonlinear_iosystem, to_statespace)
from flexdamp.plant.octave import octave_script
from flexdamp.simulate import simulate
from flexdamp.study import load_scenario


@pytest.fixture(scope="module")
def small():
    sc = load_scenario(None, {"beam": {"n_elements": 2}, "study": {"cases": []}})
    plant = assemble(sc.beam(), sc.actuators("proof_mass", [1, 2]))
    return plant, lqr(plant.A, plant.B, 1e4, 1.0), modal_initial_state(plant, "mode1")


def test_signals_are_the_physical_quantities(small):
    plant, d, x0 = small
    names = available_signals(plant)
    assert {"tip", "beam.y1", "beam.beta2", "proof_mass[1].x", "d(proof_mass[1].x)/dt"} <= set(names)
    motor = plant.drive_names[0]
    sig = signal_rows(plant, ["tip", f"{motor}.V", f"{motor}.i", f"{motor}.omega", "beam.y2"])
    assert sig.units == ("m", "V", "A", "rad/s", "m")
    x, V = x0 + 0.1, np.array([3.0, -2.0])
    y = sig.C @ x + sig.D @ V
    n = plant.n_q
    assert y[0] == pytest.approx(plant.tip_row @ x[:n]) and y[4] == pytest.approx(y[0])  # node 2 is the tip
    assert y[1] == 3.0
    assert y[2] == pytest.approx(plant.currents(x, V)[0])
    assert y[3] == pytest.approx((plant.motor_speed_matrix @ x)[0])
    with pytest.raises(KeyError, match=r"outputs: no signal 'nope'; available: .*tip"):
        signal_rows(plant, ["nope"])


def test_statespace_outputs_match_simulate_unsaturated(small):
    control = pytest.importorskip("control")
    plant, d, x0 = small
    motor = plant.drive_names[0]
    res = simulate(plant, d, x0, V_max=np.inf, t_max=2.0, t_record=2.0, out_dt=0.01)
    sys = to_statespace(plant, d, outputs=["tip", f"{motor}.V", f"{motor}.i"])
    assert list(sys.output_labels) == ["tip", "proof_mass1_motor_V", "proof_mass1_motor_i"]
    t = res.t[res.t <= 2.0]
    y = np.asarray(control.initial_response(sys, T=t, X0=x0).outputs).T
    tip = res.x[: len(t), : plant.n_q] @ plant.tip_row
    np.testing.assert_allclose(y[:, 0], tip, atol=1e-7 * np.abs(tip).max())
    np.testing.assert_allclose(y[:, 1], res.V[: len(t), 0], atol=1e-6 * np.abs(res.V).max())
    np.testing.assert_allclose(y[:, 2], res.current[: len(t), 0], atol=1e-6 * np.abs(res.current).max())
    with pytest.raises(ValueError, match="controller: gain must have shape"):
        to_statespace(plant, np.zeros((1, 1)))


def test_statespace_gramian_gives_the_lyapunov_J_D(small):
    """J_D of the unsaturated loop = x0' P x0 with P from python-control's Lyapunov solver on
    the closed-loop system's energy output (independent of flexdamp's tail)."""
    control = pytest.importorskip("control")
    plant, d, x0 = small
    sys = to_statespace(plant, d)
    P = control.lyap(sys.A.T, plant.energy_matrix)  # A' P + P A + W_E = 0
    res = simulate(plant, d, x0, V_max=np.inf)
    assert res.indices.J_D == pytest.approx(x0 @ P @ x0, rel=1e-9)


@pytest.mark.slow
def test_nonlinear_iosystem_reproduces_the_saturated_run(small):
    control = pytest.importorskip("control")
    plant, d, x0 = small
    motor = plant.drive_names[0]
    sys = to_nonlinear_iosystem(plant, d, outputs=["tip", f"{motor}.V"])
    res = simulate(plant, d, x0, t_max=1.0, t_record=1.0, out_dt=0.01)
    assert res.saturated_time_any > 0  # the limit is reached in this run
    t = res.t[res.t <= 1.0]
    resp = control.input_output_response(sys, T=t, U=np.zeros((plant.n_motors, len(t))), X0=x0,
                                         solve_ivp_method="Radau", solve_ivp_kwargs=dict(rtol=1e-9, atol=1e-12))
    x = np.asarray(resp.states).T
    np.testing.assert_allclose(x, res.x[: len(t)], atol=1e-6 * np.abs(res.x).max())
    y = np.asarray(resp.outputs).T
    np.testing.assert_allclose(y[:, 1], res.V[: len(t), 0], atol=1e-5 * plant.V_max[0])
    assert np.abs(y[:, 1]).max() <= plant.V_max[0]
    with pytest.raises(ValueError, match="V_max: must be > 0"):
        to_nonlinear_iosystem(plant, d, V_max=-1.0)


def test_export_carries_the_run(tmp_path, small):
    plant, d, x0 = small
    back = read_export(export_plant(plant, tmp_path / "p.mat", design=d, initial_states={"mode1": x0}))
    for k in ("Q", "R", "gain", "W_E", "S_x", "C_y", "D_y"):
        assert k in back
    np.testing.assert_allclose(np.ravel(back["V_max"]), plant.V_max)
    np.testing.assert_allclose(np.ravel(back["K_T"]), [m.K_T for m in plant.motors])
    np.testing.assert_allclose(np.ravel(back["x0"]), x0, rtol=1e-15)
    assert back["initials"] == ["mode1"] and "tip" in back["outputs"] and back["state_units"][0] == "m"
    with pytest.raises(ValueError, match="format m: the script needs x0"):
        export_plant(plant, tmp_path / "p.m", design=d)


def test_json_export_is_strict_json(tmp_path, small):
    """No bare Infinity (which jq and strict parsers reject): V_max = inf is null, read back as inf."""
    plant, d, x0 = small

    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    path = export_plant(plant, tmp_path / "p.json", design=d, V_max=np.inf, initial_states={"mode1": x0})
    raw = json.loads(path.read_text(), parse_constant=refuse)
    assert raw["V_max"] == [None] * plant.n_motors
    back = read_export(path)
    np.testing.assert_array_equal(back["V_max"], np.full(plant.n_motors, np.inf))
    np.testing.assert_allclose(back["gain"], d.K, rtol=1e-15)
    limited = read_export(export_plant(plant, tmp_path / "q.json", design=d, V_max=[50.0, np.inf]))
    np.testing.assert_array_equal(limited["V_max"], [50.0, np.inf])
    with pytest.raises(ValueError, match="JSON"):  # a NaN has no JSON spelling either
        export_plant(plant, tmp_path / "r.json", design=d, V_max=np.nan)


def _octave_indices(text):
    return {k: float(v) for k, v in re.findall(r"^(J|J_P_net|J_P_abs|J_D|peak_current) = (\S+)", text, re.M)}


def _run_octave(path):
    exe = shutil.which("octave-cli") or shutil.which("octave")
    return subprocess.run([exe, "--no-gui", "-q", str(path)] if exe.endswith("octave") else [exe, "-q", str(path)],
                          capture_output=True, text=True, timeout=600, cwd=path.parent)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("octave-cli") is None and shutil.which("octave") is None, reason="GNU Octave not installed")
def test_octave_script_reproduces_J_D(tmp_path, small):
    """The exported .m script, run in GNU Octave (ode15s), against flexdamp's exact engine.

    5 s of the saturated run integrated by ode15s, then the exact Lyapunov remainder (the
    loop provably no longer saturates there), as the script prints."""
    plant, d, x0 = small
    res = simulate(plant, d, x0, t_max=5.0)
    assert res.tail_added and res.saturated_time_any > 0
    path = export_plant(plant, tmp_path / "small_pm.m", design=d, initial_states={"mode1": x0}, t_final=5.0,
                        reference=res.indices.as_dict() | {"peak_current": res.peak_current})
    out = _run_octave(path)
    assert "IDASolve failed" not in out.stderr, out.stderr
    got = _octave_indices(out.stdout)
    assert "warning" not in out.stdout, out.stdout
    assert got["J_D"] == pytest.approx(res.indices.J_D, rel=1e-4)
    assert got["J"] == pytest.approx(res.indices.J, rel=1e-4)
    assert got["J_P_net"] == pytest.approx(res.indices.J_P_net, rel=1e-4)
    # J_P_abs: the integral to t_final plus each motor's net remainder on its side, the same rule as flexdamp's
    assert got["J_P_abs"] == pytest.approx(res.indices.J_P_abs, rel=1e-4)
    # the peak current at ode15s's steps against the exact engine's steps (both to the run's largest |i|)
    assert got["peak_current"] == pytest.approx(res.peak_current, rel=1e-3)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("octave-cli") is None and shutil.which("octave") is None, reason="GNU Octave not installed")
def test_octave_script_runs_the_planar_truss(tmp_path):
    """The study's planar truss (its fast closed-loop modes, starting unsaturated) from the CLI:
    the script runs in GNU Octave and prints flexdamp's indices. A fixed 1e-6 s first step and
    ode15s's default zero initial slope made IDA give up at t = 0."""
    from flexdamp.cli import main

    path = tmp_path / "truss_lqr.m"
    assert main(["export", "-a", "planar_truss", "-i", "mode1", "-c", "lqr", "--t-final", "0.5", "-q",
                 "--out", str(path)]) == 0
    out = _run_octave(path)
    assert out.returncode == 0 and "IDASolve" not in out.stderr, out.stderr
    pairs = dict((k, (float(a), float(b))) for k, a, b in
                 re.findall(r"^(J|J_P_net|J_P_abs|J_D) = (\S+)\s+\(flexdamp: (\S+)\)", out.stdout, re.M))
    assert sorted(pairs) == ["J", "J_D", "J_P_abs", "J_P_net"], out.stdout
    for k, (octave, flexdamp) in pairs.items():
        assert octave == pytest.approx(flexdamp, rel=1e-5), k


def test_octave_script_text(small):
    plant, d, x0 = small
    from flexdamp.plant.export import plant_arrays

    data = plant_arrays(plant, d.K, Q=d.Q, R=d.R, initial_states={"mode1": x0, "all": x0})
    text = octave_script(data, initial="all", t_final=3.0, reference={"J_D": 1.5})
    assert "ode15s" in text and "x_start = x0(:, 2)" in text and "J_D, 1.5)" in text
    with pytest.raises(ValueError, match="initial: must be one of mode1, all"):
        octave_script(data, initial="mode2")
