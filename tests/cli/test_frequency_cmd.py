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


def test_frequency_writes_csv_and_png_that_python_control_confirms(tmp_path, capsys):
    rc = main(["frequency", "-a", "reaction_wheel", "-c", "lqr", "--points", "80", "-o", str(tmp_path), "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    df = pd.read_csv(tmp_path / "frequency.csv", keep_default_na=False)
    assert tuple(df.columns) == FREQUENCY_COLUMNS
    assert set(df["loop"]) == {"open", "closed"} and set(df["unit"]) == {"m/N"}
    png = (tmp_path / "frequency.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    plant, design = prepare(load_scenario(None), "reaction_wheel", None, controller="lqr")
    c = df[df["loop"] == "closed"]
    w = 2 * np.pi * c["frequency_Hz"].to_numpy()
    sys = control.ss(plant.A - plant.B @ design.K, disturbance_matrix(plant, plant.tip_row),
                     np.concatenate([plant.tip_row, np.zeros(plant.n_q)])[None], 0)
    fr = control.frequency_response(sys, w)
    np.testing.assert_allclose(c["magnitude"], np.squeeze(fr.magnitude), rtol=1e-8)
    o = df[df["loop"] == "open"]
    k = o["magnitude"].to_numpy().argmax()
    assert o["frequency_Hz"].iloc[k] == pytest.approx(plant.locked_modes().frequencies_hz[0], rel=1e-4)
    assert "wrote" in out and "Peak of each curve" in out
