"""The command line: outputs, files, and one-line errors with exit status 2."""

import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from flexdamp.cli import main
from flexdamp.simulate import SAMPLES_PER_PERIOD
from flexdamp.control import NotStabilizableError
from flexdamp.study import cases as cases_mod


def run(capsys, *args):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_line_error(rc, err, field):
    assert rc == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: {field}"), lines[0]


@pytest.mark.parametrize("args, field", [
    (["simulate", "--actuator", "magnet"], "actuator: unknown type 'magnet'"),
    (["simulate", "--actuator", "proof_mass", "--nodes", "2,9"], "nodes: must be an integer in ["),
    (["simulate", "--actuator", "proof_mass", "--nodes", "0"], "nodes: node 0 is clamped"),
    (["simulate", "--actuator", "proof_mass", "--nodes", "2,x"], "nodes: expected comma-separated integers"),
    (["simulate", "--actuator", "proof_mass", "--dt", "abc"], "dt:"),
    (["simulate", "--actuator", "proof_mass", "--dt", "-1"], "dt: must be a finite number > 0"),
    (["simulate", "--actuator", "proof_mass", "--vmax", "-5"], "vmax:"),
    (["simulate", "--actuator", "proof_mass", "--t-end", "0"], "t-end:"),
    (["simulate", "--actuator", "proof_mass", "--initial", "mode99"], "initial: mode 99 is outside"),
    (["simulate", "--actuator", "proof_mass", "--integrator", "euler"], "integrator:"),
    (["simulate", "--actuator", "planar_truss", "--nodes", "4"], "nodes: must be an integer in [0, 3]"),
    (["simulate"], "actuator: missing"),
    (["simulate", "--actuator", "proof_mass", "--bogus"], "bogus: no such option"),
    (["modes", "--actuator", "magnet"], "actuator:"),
    (["compare", "--actuator", "magnet"], "actuator:"),
    (["nosuchcommand"], "command:"),
    # every command checks controller names against the one registry, with its one message
    (["simulate", "-a", "proof_mass", "-c", "pid"], "controller: must be one of lqr, energy_lqr, lqg, dvf, iff, ppf (got 'pid')"),
    (["compare", "-c", "pid"], "controller: must be one of lqr, energy_lqr, lqg, dvf, iff, ppf (got 'pid')"),
    # the commands that read the gain K itself name the full-state controllers only, for any other name
    (["place", "-c", "pid"], "controller: must be one of lqr, energy_lqr, the full-state controllers (got 'pid')"),
    (["place", "-c", "iff"], "controller: must be one of lqr, energy_lqr, the full-state controllers (got 'iff')"),
    (["export", "-a", "proof_mass", "-c", "pid", "-o", "x.npz"],
     "controller: must be one of lqr, energy_lqr, the full-state controllers (got 'pid')"),
    (["study", "--controllers", "lqr,pid"], "controllers: must be one of lqr, energy_lqr, the full-state controllers (got 'pid')"),
])
def test_bad_cli_input(capsys, args, field):
    rc, out, err = run(capsys, *args)
    assert_one_line_error(rc, err, field)


def test_missing_and_malformed_scenario(capsys, tmp_path, write_toml):
    rc, _, err = run(capsys, "compare", "--scenario", tmp_path / "nope.toml", "--out", tmp_path)
    assert_one_line_error(rc, err, f"scenario {tmp_path / 'nope.toml'}: no such file")
    bad = write_toml("[beam\nlength = 3\n", "bad.toml")
    rc, _, err = run(capsys, "modes", "--scenario", bad, "--out", tmp_path)
    assert_one_line_error(rc, err, f"scenario {bad}: invalid TOML at line 1:")
    neg = write_toml("[beam]\nn_elements = 0\n", "neg.toml")
    rc, _, err = run(capsys, "simulate", "-a", "proof_mass", "--scenario", neg)
    assert_one_line_error(rc, err, "beam.n_elements: must be an integer in [1, 400] (got 0")


def test_scenario_controller_name_is_checked_by_the_registry(capsys, write_toml):
    bad = write_toml('[control]\ncontroller = "pid"\n', "ctrl.toml")
    rc, _, err = run(capsys, "simulate", "-a", "proof_mass", "--scenario", bad)
    assert_one_line_error(rc, err, "control.controller: must be one of lqr, energy_lqr, lqg, dvf, iff, ppf (got 'pid')")


def test_not_stabilizable(capsys, small_toml, monkeypatch):
    def refuse(*a, **k):
        raise NotStabilizableError("(A, B) is not stabilizable: uncontrollable mode(s) at 0+5j")

    monkeypatch.setattr(cases_mod, "design_controller", refuse)
    rc, _, err = run(capsys, "simulate", "-a", "proof_mass", "-s", small_toml)
    assert_one_line_error(rc, err, "control: proof_mass plant: (A, B) is not stabilizable")


def test_python_dash_m(small_toml):
    p = subprocess.run([sys.executable, "-m", "flexdamp", "simulate", "--actuator", "magnet"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [p.stderr.strip()]
    assert p.stderr.startswith("error: actuator:") and "Traceback" not in p.stderr


def _hermite_K(EI, h):
    # the textbook Bernoulli-Euler element (independent of flexdamp.structure)
    return EI / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                                 [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])


def test_simulate_writes_csv_and_pngs(capsys, small_toml, tmp_path):
    out = tmp_path / "run"
    rc, stdout, err = run(capsys, "simulate", "--actuator", "proof_mass", "--nodes", "1,2", "--initial", "mode1",
                          "--scenario", small_toml, "--out", out)
    assert rc == 0, err
    for word in ("J_P_net", "J_P_drawn", "J_P_abs", "J_D", "peak voltage", "saturated time", "energy audit",
                 "Riccati residual", "run ended by"):
        assert word in stdout
    for name in ("timeseries.csv", "summary.csv", "energy.png", "tip.png", "voltage.png", "actuator_coordinates.png"):
        assert (out / name).stat().st_size > 0, name
    df = pd.read_csv(out / "timeseries.csv")
    assert df["t"].iloc[0] == 0.0
    assert df["E"].iloc[0] == pytest.approx(100.0, rel=1e-9)  # the prescribed strain energy
    # every column's unit beside it, in the same order
    units = pd.read_csv(out / "timeseries_columns.csv", keep_default_na=False)
    assert list(units["column"]) == list(df.columns)
    unit = dict(zip(units["column"], units["unit"]))
    assert (unit["t"], unit["E"], unit["tip"], unit["beam.beta1"], unit["d(beam.y1)/dt"]) == ("s", "J", "m", "rad", "m/s")
    motor = [c for c in df.columns if c.endswith(".motor.V")]
    assert motor and all((unit[c], unit[c[:-1] + "i"], unit[c[:-1] + "omega"]) == ("V", "A", "rad/s") for c in motor)
    # and independently: strain energy of the beam's nodal values at t = 0 (2 elements, clamped root)
    L, EI, n = 20.16, 1.339e7, 2
    h = L / n
    K = np.zeros((2 * (n + 1), 2 * (n + 1)))
    for e in range(n):
        K[2 * e:2 * e + 4, 2 * e:2 * e + 4] += _hermite_K(EI, h)
    q = np.zeros(2 * (n + 1))
    q[2:] = [df[f"beam.{c}{k}"].iloc[0] for k in range(1, n + 1) for c in ("y", "beta")]
    assert 0.5 * q @ K @ q == pytest.approx(100.0, rel=1e-9)
    assert (df[[c for c in df.columns if c.endswith("].x")]].iloc[0] == 0).all()  # actuators start at rest
    assert df["tip"].iloc[0] > 0  # mode signed for a positive tip deflection


def test_simulate_truss_plots_truss_coordinates(capsys, small_toml, tmp_path):
    rc, _, err = run(capsys, "simulate", "-a", "planar_truss", "-i", "mode2", "-s", small_toml, "--vmax", "none",
                     "--t-end", "0.2", "-o", tmp_path)
    assert rc == 0, err
    cols = pd.read_csv(tmp_path / "timeseries.csv").columns
    assert {"planar_truss[1].Z_x", "planar_truss[1].Z_y", "planar_truss[1].theta"} <= set(cols)
    assert (tmp_path / "actuator_coordinates.png").stat().st_size > 0


def test_compare_writes_every_row(capsys, small_toml, tmp_path):
    rc, stdout, err = run(capsys, "compare", "--scenario", small_toml, "--out", tmp_path, "--quiet")
    assert rc == 0, err
    df = pd.read_csv(tmp_path / "compare.csv")
    assert len(df) == 8
    assert {"J", "J_P_net", "J_P_drawn", "J_P_abs", "J_D", "J_table1", "J_P_table1", "J_D_table1",
            "J_ratio", "energy_audit", "riccati_residual", "ended_by", "wall_time"} <= set(df.columns)
    assert df["J_table1"].notna().all()
    assert "Table 1" in stdout
    assert err == ""  # --quiet: no progress bar


def test_compare_keeps_partial_results(capsys, small_toml, tmp_path, monkeypatch):
    real = cases_mod.run_case

    def wheel_fails(sc, kind, *a, **k):
        if kind == "reaction_wheel":
            raise ValueError("the wheel's run failed")
        return real(sc, kind, *a, **k)

    monkeypatch.setattr(cases_mod, "run_case", wheel_fails)
    rc, _, err = run(capsys, "compare", "-s", small_toml, "-o", tmp_path, "-q", "-j", "1")
    # an error naming no field is not the user's: one line, status 1 (an internal error), the rows before it kept
    assert rc == 1 and err.startswith("error: internal: ValueError: the wheel's run failed") and err.count("\n") == 1
    df = pd.read_csv(tmp_path / "compare.csv")
    assert list(df["actuator"]) == ["proof_mass", "proof_mass"]


def test_compare_fails_on_a_bad_design_before_any_run(capsys, small_toml, tmp_path, monkeypatch):
    real = cases_mod.design_controller
    calls = []

    def second_fails(*a, **k):
        calls.append(1)
        if len(calls) == 2:
            raise NotStabilizableError("(A, B) is not stabilizable: uncontrollable mode(s) at 0+5j")
        return real(*a, **k)

    monkeypatch.setattr(cases_mod, "design_controller", second_fails)
    monkeypatch.setattr(cases_mod, "run_case", lambda *a, **k: pytest.fail("ran before every design was built"))
    rc, _, err = run(capsys, "compare", "-s", small_toml, "-o", tmp_path, "-q")
    assert_one_line_error(rc, err, "control: reaction_wheel plant")
    assert not (tmp_path / "compare.csv").exists()


def test_modes_and_params(capsys, small_toml, tmp_path):
    rc, stdout, err = run(capsys, "modes", "--scenario", small_toml, "--actuator", "proof_mass", "--nodes", "1,2",
                          "--out", tmp_path)
    assert rc == 0, err
    assert "bare beam" in stdout and "locked" in stdout and "free" in stdout
    assert (tmp_path / "modes_bare.png").stat().st_size > 0
    assert (tmp_path / "modes_proof_mass.png").stat().st_size > 0
    freq = pd.read_csv(tmp_path / "natural_frequencies.csv")
    assert list(freq.columns) == ["configuration", "mode", "natural_frequency_hz"]
    # the bare beam's first mode against the analytic Euler-Bernoulli cantilever (beta_1 L = 1.8751)
    from flexdamp.scenario import load_scenario

    beam = load_scenario(small_toml).beam()
    EI, rho, L = float(np.atleast_1d(beam.EI)[0]), float(np.atleast_1d(beam.mass_per_length)[0]), beam.length
    f1 = 1.8751040687**2 / (2 * np.pi * L**2) * np.sqrt(EI / rho)
    bare = freq[freq["configuration"] == "bare beam"].set_index("mode")["natural_frequency_hz"]
    assert bare[1] == pytest.approx(f1, rel=2e-3)
    rc, stdout, _ = run(capsys, "params", "--out", tmp_path)
    assert rc == 0 and "derived" in stdout
    assert set(pd.read_csv(tmp_path / "provenance.csv")["source"]) <= {"study", "derived", "assumed"}


@pytest.mark.parametrize("args, field", [(["simulate", "-a", "proof_mass", "-o", ""], "out"),
                                         (["study", "--out="], "out"), (["modes", "-s", " "], "scenario"),
                                         (["study", "--compare-to", ""], "compare-to")])
def test_an_empty_path_is_an_error_not_the_current_folder(args, field, capsys, tmp_path, monkeypatch):
    # an unset shell variable (-o "$OUT") would otherwise write a run's files into the current folder
    monkeypatch.chdir(tmp_path)
    rc, _, err = run(capsys, *args)
    assert_one_line_error(rc, err, f"{field}: an empty path")
    assert list(tmp_path.iterdir()) == []


def test_modes_without_out_prints_the_table_and_writes_nothing(capsys, small_toml, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, stdout, err = run(capsys, "modes", "--scenario", small_toml)
    assert rc == 0, err
    assert "Natural frequencies (Hz)" in stdout and "wrote" not in stdout
    assert list(tmp_path.iterdir()) == [small_toml]


def test_place_a_new_actuator_type_needs_no_cli_change(capsys, tmp_path):
    from dataclasses import dataclass

    from flexdamp.actuators import ReactionWheel
    from support import restored_registry

    with restored_registry():
        @dataclass(frozen=True)
        class LightWheel(ReactionWheel):
            kind = "light_wheel"
            wheel_inertia: float = 6.0

        rc, out, _ = run(capsys, "place", "-a", "light_wheel", "-e", "4", "-q", "-o", tmp_path)
    assert rc == 0
    df = pd.read_csv(tmp_path / "placement.csv")
    assert len(df) == 4 and (df["error"].isna() | (df["error"] == "")).all()  # C(4, 3) placements
    assert re.search(r"study \d+ .*2,3,4", out)  # the class's study placement, ranked


def test_simulate_says_when_its_sampling_aliases_the_modes_that_carry_energy(tmp_path, capsys):
    from flexdamp.scenario import ScenarioBuilder, load_scenario

    # 'all' holds 20 J in each of the 8 locked modes; 10 ms gives fewer than 4 samples a period above 25 Hz
    f = ScenarioBuilder(load_scenario(None)).plant("proof_mass", None).locked_modes().frequencies_hz
    fast = [k + 1 for k in range(len(f)) if f[k] > 25.0]
    assert main(["simulate", "-a", "proof_mass", "-i", "all", "--t-end", "0.3", "-q", "-o", str(tmp_path / "a")]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert f"modes {fast[0]}-{fast[-1]} ({f[fast[0] - 1]:.3g}-{f[-1]:.3g} Hz), which carry energy" in err
    finer = float(err.split("--out-dt ")[1].split()[0])
    assert SAMPLES_PER_PERIOD * 2 * f[-1] * finer <= 1.0  # at least twice the samples a period it asks of 10 ms
    # finer sampling, or a start in mode 1 alone (0.79 Hz): nothing to say
    for args in (["-i", "all", "--out-dt", str(finer)], ["-i", "mode1"]):
        assert main(["simulate", "-a", "proof_mass", *args, "--t-end", "0.3", "-q", "-o", str(tmp_path / "b")]) == 0
        assert "alias" not in capsys.readouterr().err
    rows = len(pd.read_csv(tmp_path / "a" / "timeseries.csv"))
    assert rows == pytest.approx(0.3 / 0.01 + 1, abs=1)
    assert main(["simulate", "-a", "proof_mass", "--out-dt", "0", "-o", str(tmp_path / "c")]) == 2
    assert "out-dt: must be a finite number > 0 s" in capsys.readouterr().err
    assert main(["simulate", "-a", "proof_mass", "--out-dt", "1e12", "-o", str(tmp_path / "c")]) == 2
    assert "out-dt: must be at most the run's time limit, 600 s" in capsys.readouterr().err
    # a sampled controller records once a hold: a finer --out-dt cannot help, and the note does not offer it
    assert main(["simulate", "-a", "proof_mass", "-i", "all", "--sample-rate", "100", "--out-dt", str(finer),
                 "--t-end", "0.3", "-q", "-o", str(tmp_path / "d")]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert "sampled every 0.01 s (this run's step or hold: no finer --out-dt applies)" in err and "resolves" not in err
    # the same at the scenario's own interval (a 100 Hz hold records every 0.01 s, whatever is asked)
    assert main(["simulate", "-a", "proof_mass", "-i", "all", "--sample-rate", "100", "--t-end", "0.3", "-q",
                 "-o", str(tmp_path / "e")]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert "no finer --out-dt applies" in err and "resolves" not in err


def test_every_command_takes_quiet():
    # issue 20: --quiet everywhere, so a script can pass it to any command (the click commands typer builds)
    import typer

    from flexdamp.cli._app import app

    group = typer.main.get_command(app)
    assert len(group.commands) >= 12
    for name, command in group.commands.items():
        flags = {f for p in command.params for f in p.opts}
        assert {"--quiet", "-q"} <= flags, name


def test_modes_on_the_bar_by_bar_truss_places_the_units_at_its_bay_levels(capsys, tmp_path):
    # it stopped with "proof_mass.node: must be an integer in [1, 4] ..., got 9": the units went to the truss's
    # levels but onto the 4-element beam; the numbers are those of the plant simulate builds
    from pathlib import Path

    from flexdamp.scenario import ScenarioBuilder, load_scenario

    spec = Path(__file__).resolve().parents[2] / "examples" / "minimast_truss.toml"
    rc, out, err = run(capsys, "modes", "-s", spec, "-a", "proof_mass", "-o", tmp_path)
    assert rc == 0, err
    assert "18-bay truss" in out and "9,14,18" in out
    df = pd.read_csv(tmp_path / "natural_frequencies.csv")
    locked = df[df["configuration"] == "proof_mass@9,14,18 locked"]["natural_frequency_hz"].to_numpy()
    plant = ScenarioBuilder(load_scenario(spec)).plant("proof_mass")
    want = plant.locked_modes().frequencies_hz
    assert locked[:6] == pytest.approx(want[:6], rel=1e-12)
    bare = df[df["configuration"] == "bare truss"]["natural_frequency_hz"].to_numpy()
    assert locked[0] < bare[0]  # three 30 kg-class masses lower the first bending mode
