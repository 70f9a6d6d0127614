"""``flexdamp study --dimensions 3`` end to end on a small scenario: its files and findings."""

import json

import pytest

from flexdamp.cli import main
from support import assert_columns_file

SMALL_3D = """
[beam]
n_elements = 2
[simulation]
t_max = 0.3
out_dt = 0.05
[structure]
spin_rates = [0.0, 1000.0]
[[study.cases]]
actuator = "proof_mass"
nodes = [1, 2]
[[study.cases]]
actuator = "reaction_wheel"
nodes = [1, 2]
"""


@pytest.mark.slow
def test_study_in_three_dimensions_writes_its_files(tmp_path, capsys):
    sc = tmp_path / "small.toml"
    sc.write_text(SMALL_3D)
    out = tmp_path / "out"
    rc = main(["study", "--dimensions", "3", "-s", str(sc), "-o", str(out), "--quiet", "--jobs", "1"])
    assert rc in (0, None)
    for name in ("spatial.md", "spatial.json", "spatial_table.csv", "spin_sweep.csv", "planar_check.csv",
                 "bay_check.csv", "modes3d.png"):
        assert (out / name).exists(), name
    doc = json.loads((out / "spatial.json").read_text())
    assert doc["reached"]["proof_mass_3d"]["torsion"] is False
    assert max(r["J_rel_diff"] for r in doc["planar_check"]) < 1e-9
    assert doc["reached"]["spatial_truss"]["torsion"] is True
    assert [r["spatial"] for r in doc["bay_check"]] == ["spatial_truss", "spatial_truss_proof_mass"]
    for r in doc["bay_check"]:  # 3-D / planar, under the X_vs_planar names (not table1.csv's *_ratio)
        assert not {"J_ratio", "J_P_abs_ratio", "J_D_ratio"} & set(r)
        for k in ("J", "J_P_abs", "J_D"):
            assert r[f"{k}_vs_planar"] == pytest.approx(r[f"{k}_3d"] / r[f"{k}_planar"], rel=1e-9)
    header = (out / "bay_check.csv").read_text().splitlines()[0].split(",")
    assert {"J_vs_planar", "J_P_abs_vs_planar", "J_D_vs_planar"} <= set(header) and "J_ratio" not in header
    assert "J_vs_planar: J of the 3-D model / J of the planar model" in (out / "spatial.md").read_text()
    assert "3-D study" in capsys.readouterr().out
    for name in ("spatial_table.csv", "spin_sweep.csv", "planar_check.csv", "bay_check.csv"):
        unit = assert_columns_file(out / name)["unit"]  # every column with its unit and meaning
    assert (unit["J_D_3d"], unit["peak_link_stroke_3d"], unit["J_D_vs_planar"]) == ("J s", "m", "-")
    sweep = assert_columns_file(out / "spin_sweep.csv")["unit"]
    assert (sweep["spin_rate"], sweep["momentum_per_wheel"], sweep["splitting_hz"]) == ("rad/s", "N m s", "Hz")
