"""``flexdamp frequency`` end to end: the CSV's schema, its closed loop against python-control,
its open-loop peaks at `flexdamp modes`' frequencies, and the PNG."""

import control
import numpy as np
import pandas as pd
import pytest

from flexdamp.cli import main
from flexdamp.plant import disturbance_matrix
from flexdamp.scenario import load_scenario
from flexdamp.study.cases import prepare
from flexdamp.study.frequency import FREQUENCY_COLUMNS
from support import assert_columns_file


def test_frequency_writes_csv_and_png_that_python_control_confirms(tmp_path, capsys):
    rc = main(["frequency", "-a", "reaction_wheel", "-c", "lqr", "--points", "80", "-o", str(tmp_path), "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    df = pd.read_csv(tmp_path / "frequency.csv", keep_default_na=False)
    assert tuple(df.columns) == FREQUENCY_COLUMNS
    for name in ("frequency.csv", "mode_peaks.csv"):  # each with its units, as every command's CSVs
        assert_columns_file(tmp_path / name)
    assert set(df["loop"]) == {"open", "closed"} and set(df["unit"]) == {"m/N"}
    png = (tmp_path / "frequency.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    plant, design = prepare(load_scenario(None), "reaction_wheel", None, controller="lqr")
    c = df[df["loop"] == "closed"]
    w = 2 * np.pi * c["frequency_hz"].to_numpy()
    sys = control.ss(plant.A - plant.B @ design.K, disturbance_matrix(plant, plant.tip_row),
                     np.concatenate([plant.tip_row, np.zeros(plant.n_q)])[None], 0)
    fr = control.frequency_response(sys, w)
    np.testing.assert_allclose(c["magnitude"], np.squeeze(fr.magnitude), rtol=1e-8)
    o = df[df["loop"] == "open"]
    k = o["magnitude"].to_numpy().argmax()
    assert o["frequency_hz"].iloc[k] == pytest.approx(plant.locked_modes().frequencies_hz[0], rel=1e-4)
    assert "wrote" in out and "Peak of each curve" in out
    # each mode's peaks: the study's one definition (mode_peaks) on the same plant and gain
    from flexdamp.study.frequency import FrequencySpec, mode_peaks

    peaks = pd.read_csv(tmp_path / "mode_peaks.csv", keep_default_na=False)
    ref = mode_peaks(plant, {"lqr": design}, FrequencySpec(points=80), "reaction_wheel")
    np.testing.assert_allclose(peaks["peak_reduction_dB"], ref["peak_reduction_dB"], rtol=1e-12)
    assert "Peak reduction of each open-loop mode" in out


@pytest.mark.slow
def test_simulate_with_an_impulse_starts_from_rest_and_matches_its_velocity_jump(tmp_path, capsys, small_toml):
    """The impulse I through load d is the only motion: integrating ``M q'' = d I delta(t)`` over an
    instant, the first sample has q = 0 and q' = M^-1 d I, and E0 = I^2 d' M^-1 d / 2 (kinetic only);
    both from the plant's M and d here, not from the code that builds the run's start."""
    rc = main(["simulate", "-a", "proof_mass", "-s", str(small_toml), "-d", "impulse", "--disturbance-amplitude", "2",
               "--disturbance-node", "1", "--quiet", "-o", str(tmp_path)])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "initial rest, impulse force at 1" in out
    summary = pd.read_csv(tmp_path / "summary.csv").iloc[0]
    assert summary["initial"] == "rest"
    plant, _ = prepare(load_scenario(small_toml), "proof_mass", None)
    d = plant.disturbance_input(1)
    v = np.linalg.solve(plant.M, d) * 2.0
    assert summary["E0"] == pytest.approx(0.5 * 2.0**2 * d @ np.linalg.solve(plant.M, d), rel=1e-12)
    first = pd.read_csv(tmp_path / "timeseries.csv").iloc[0]
    names = list(plant.coordinates)
    assert first["t"] == 0.0
    np.testing.assert_allclose([first[c] for c in names], 0.0, atol=0)
    np.testing.assert_allclose([first[f"d({c})/dt"] for c in names], v, rtol=1e-12, atol=1e-15)
    assert np.abs(v).max() > 0  # the load moves the beam


def test_frequency_reads_the_scenarios_disturbance_section(tmp_path, capsys, small_toml):
    """Without --disturbance-node/--disturbance-load, the load is where the scenario's [disturbance]
    puts it (here a moment at node 1): the open loop against python-control with that load vector."""
    toml = tmp_path / "moment.toml"
    toml.write_text(small_toml.read_text() + '\n[disturbance]\nnode = 1\nload = "moment"\n')
    rc = main(["frequency", "-s", str(toml), "-a", "proof_mass", "-c", "lqr", "--points", "40", "-o", str(tmp_path),
               "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    df = pd.read_csv(tmp_path / "frequency.csv", keep_default_na=False)
    assert set(df["unit"]) == {"m/(N m)"}
    plant, _ = prepare(load_scenario(toml), "proof_mass", None, controller="lqr")
    # virtual work: a unit moment at node 1 does work on its rotation beta_1 ([y_0, beta_0, y_1, beta_1, ...])
    d = plant.nodal_map[plant.beam.lateral_row(1) + 1]
    o = df[df["loop"] == "open"]
    w = 2 * np.pi * o["frequency_hz"].to_numpy()
    sys = control.ss(plant.A, disturbance_matrix(plant, d), np.concatenate([plant.tip_row, np.zeros(plant.n_q)])[None], 0)
    np.testing.assert_allclose(o["magnitude"], np.squeeze(control.frequency_response(sys, w).magnitude), rtol=1e-8)
    # an option still overrides the section
    assert main(["frequency", "-s", str(toml), "-a", "proof_mass", "-c", "lqr", "--points", "40", "-o", str(tmp_path),
                 "--quiet", "--disturbance-load", "force"]) == 0
    assert set(pd.read_csv(tmp_path / "frequency.csv")["unit"]) == {"m/N"}
