"""Every CSV of ``calibrate``, ``truss``, ``simulate -o`` (its switches) and the 3-D study's tables
(:data:`flexdamp.study.spatial.SPATIAL_COLUMNS`) comes with its ``<stem>_columns.csv``: each column's
unit and meaning, the results tables' shared names in their one definition."""

import numpy as np

from flexdamp.cli import main
from flexdamp.study.calib_columns import calibration_columns
from flexdamp.study.calibrate import PARAMS, READINGS
from flexdamp.study.cases import COLUMNS, columns_frame
from support import assert_columns_file

CALIBRATION_CSVS = {"calibration_cells.csv", "calibration_downweighted_cells.csv", "reading_switches.csv",
                    "superposition.csv", "energy.csv", "bounds.csv", "unreproducible.csv", "profile.csv"}


def test_calibrate_describes_every_column_of_its_csvs(tmp_path, capsys):
    # the fast run (Lyapunov only, one start, no refits under the other readings: about 6 s)
    out = tmp_path / "cal"
    assert main(["calibrate", "-p", "rho", "--starts", "0", "--no-readings", "--no-confirm", "--profile", "2",
                 "-q", "-o", str(out)]) == 0
    csvs = [p for p in out.glob("*.csv") if not p.stem.endswith("_columns")]
    assert {p.name for p in csvs} == CALIBRATION_CSVS
    unit = {p.name: assert_columns_file(p)["unit"] for p in csvs}
    b = unit["bounds.csv"]
    assert (b["J_D_bound"], b["J_D_bound_strict"], b["J_D_study"], b["c"], b["omega"]) == (
        "J s", "J s", "J s", "W/sqrt(J)", "rad/s")
    assert (unit["energy.csv"]["E0"], unit["energy.csv"]["J_P_table1"], unit["energy.csv"]["copper_ratio"]) == (
        "J", "J", "-")
    assert unit["reading_switches.csv"]["rho"] == "kg/m" and unit["profile.csv"]["rms_J_D"] == "-"
    assert "<name>_columns.csv" in capsys.readouterr().out


def test_the_calibration_columns_a_fast_run_leaves_out_are_described_too():
    """The saturated cells (``--no-confirm`` skips them), every reading's figures of merit and every fitted
    constant (``reading_switches.csv``, ``profile.csv``)."""
    cells = ["actuator", "initial", "index", "ours_index", "study", "ours", "ratio", "log10_ratio", "weight",
             "default", "default_ratio"]
    sat = calibration_columns("calibration_saturated.csv", cells).set_index("column")
    assert "saturated" in sat.loc["ours", "description"] and sat.loc["study", "unit"] == "-, J or J s (by index)"
    ours = sorted({n for r in READINGS for saturated in (False, True) for n in r.ours(saturated).values()})
    assert {"J_full", "J_P_abs", "J_D_beam"} <= set(ours)
    switches = ["reading", "key", "fom_unsaturated", "fom_saturated", *(f"fom_{n}" for n in ours), *PARAMS]
    profile = ["parameter", "value", "unit", "at_optimum", "rms", *(f"rms_{n}" for n in ours),
               *(f"refit_{n}" for n in PARAMS)]
    for name, columns in (("reading_switches.csv", switches), ("profile.csv", profile),
                          ("calibration_saturated.csv", cells)):
        got = calibration_columns(name, columns).set_index("column")
        assert list(got.index) == columns
        assert not got["description"].str.startswith("a scenario parameter").any(), name
        text = {"reading", "key", "parameter", "unit", "at_optimum", "actuator", "initial", "index", "ours_index"}
        assert all((got.loc[c, "unit"] == "") == (c in text) for c in columns), name
    got = calibration_columns("profile.csv", profile).set_index("column")
    assert all(got.loc[f"refit_{n}", "unit"] == p.unit for n, p in PARAMS.items())
    assert calibration_columns("reading_switches.csv", ["V_max"]).loc[0, "unit"] == "V"


def test_truss_describes_every_column_of_its_csvs(monkeypatch, tmp_path):
    """The three tables of ``truss --indices`` (its ten runs stood in for: the table's columns are the
    builder's own)."""
    from types import SimpleNamespace

    import flexdamp.study.truss as truss_mod

    row = {"J": 1.0, "J_P_abs": 1.0, "J_D": 1.0, "energy_audit": 0.0, "wall_time": 0.0}
    modes = SimpleNamespace(frequencies_hz=np.array([1.0]))
    monkeypatch.setattr(truss_mod, "run_case", lambda *a, **kw: SimpleNamespace(
        plant=SimpleNamespace(locked_modes=lambda: modes), row=row))
    monkeypatch.setattr(truss_mod, "_run_cell", lambda *a: dict(row))
    assert main(["truss", "--indices", "-q", "-o", str(tmp_path)]) == 0
    for name in ("truss_equivalent.csv", "truss_frequencies.csv", "truss_indices.csv"):
        unit = assert_columns_file(tmp_path / name)["unit"]
        if name == "truss_frequencies.csv":  # every model's frequency in Hz
            assert {unit[c] for c in unit.index if c not in ("motion", "mode", "miss")} == {"Hz"}
    assert (unit["f1_locked_hz"], unit["J_D"]) == ("Hz", "J s")


def test_simulate_describes_its_switches_and_damping(small_toml, tmp_path):
    out = tmp_path / "run"
    assert main(["simulate", "-a", "proof_mass", "-s", str(small_toml), "--vmax", "5", "-q", "-o", str(out)]) == 0
    unit = assert_columns_file(out / "switches.csv")["unit"]
    assert unit["t"] == "s" and len(unit) > 1 and all(unit[c] == "-" for c in unit.index if c.endswith(".limit"))
    damping = assert_columns_file(out / "damping.csv")["unit"]
    assert damping["f_closed_hz"] == "Hz" and damping["zeta_closed"] == "-"


def test_the_3d_tables_columns_are_each_defined():
    """The 3-D table's fixed columns (its CSV is checked whole by the slow 3-D study test); the shared ones
    keep the results tables' units."""
    from flexdamp.study.spatial import SPATIAL_COLUMNS, TABLE_COLUMNS

    got = columns_frame(TABLE_COLUMNS, own=SPATIAL_COLUMNS).set_index("column")
    assert not got["description"].str.startswith("a scenario parameter").any()
    assert all(got.loc[c, "unit"] == COLUMNS[c][0] for c in TABLE_COLUMNS if c in COLUMNS and c not in SPATIAL_COLUMNS)
    assert not set(SPATIAL_COLUMNS) & set(COLUMNS)  # the 3-D tables' own names are their own, not a copy
    assert SPATIAL_COLUMNS["J_D_3d"][0] == "J s" and SPATIAL_COLUMNS["momentum_per_wheel"][0] == "N m s"
