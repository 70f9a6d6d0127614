"""The truss beside the beam (``flexdamp truss``) and the 3-D response GIF."""

import numpy as np
import pandas as pd
import pytest

from flexdamp.cli import main
from flexdamp.scenario import ScenarioBuilder, load_scenario
from flexdamp.simulate import simulate
from flexdamp.study.animation import response_gif
from flexdamp.study.cases import design_controller
from flexdamp.study.spatial import _reduced
from flexdamp.study.truss import equivalent_table, frequency_table


@pytest.mark.slow
def test_the_tables_put_the_truss_beside_the_beam(tmp_path, capsys):
    sc = load_scenario()
    eq = equivalent_table(sc).set_index("quantity")
    assert np.isclose(eq.loc["EI_y", "ratio"], 1.0) and np.isclose(eq.loc["mass_per_length", "ratio"], 1.0)
    assert np.isinf(eq.loc["GA_y", "beam_model"]) and eq.loc["GA_y", "truss"] > 0
    f = frequency_table(sc).set_index(["motion", "mode"])
    # the equivalent Timoshenko beam (with the tip level's mass) follows the truss; the study's beam does not
    for j in (1, 2):
        assert abs(f.loc[("bending_y", j), "timoshenko"] / f.loc[("bending_y", j), "truss"] - 1) < 6e-3
        assert f.loc[("bending_y", j), "miss"] < -0.05
    # each effect lowers the frequency, and the planar model (plates held in the plane) is stiffer than the truss
    row = f.loc[("bending_y", 2)]
    assert row.euler_bernoulli > row.with_tip_level > row.with_shear > row.timoshenko
    assert row.truss_planar > row.truss
    assert f.loc[("local", 1), "truss"] > 10 * f.loc[("bending_y", 3), "truss"]
    rc = main(["truss", "-o", str(tmp_path)])
    assert rc == 0, capsys.readouterr().err
    written = pd.read_csv(tmp_path / "truss_frequencies.csv")
    assert len(written) == len(f) and "| bending_y | 1 |" in (tmp_path / "truss.md").read_text()


@pytest.mark.slow
def test_a_response_gif_has_its_frames(tmp_path):
    from PIL import Image

    sc = load_scenario(overrides={"structure": {"dimensions": 3}})
    b = ScenarioBuilder(sc)
    plant = _reduced(b.spatial_plant(b.spatial_actuators("reaction_wheel_3d", [4], "xz")))[0]  # y-bending, torsion
    x0 = np.zeros(plant.n_states)
    x0[plant.index("beam.y4")] = 0.05
    x0[plant.index("beam.phi4")] = 0.01
    res = simulate(plant, design_controller(sc, plant), x0, t_max=2.0, out_dt=0.05)
    path = response_gif(plant, res, tmp_path / "a.gif", seconds=1.0, frames=4)
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 4


def test_animation_frames_draw_the_truss_sections_and_the_axial_motion_to_scale():
    """The frames against hand-set nodal motions: the tip's axial motion drawn as it is (not times the
    lateral scale), the largest lateral one at 15 % of the length, the truss's triangle of joints at its
    circumradius from the drawn axis, turned by the torsion times the printed factor."""
    from types import SimpleNamespace

    from flexdamp.plant import assemble_spatial
    from flexdamp.structure import SpaceTruss, TrussBeam3D
    from flexdamp.study.animation import animation_frames

    truss = SpaceTruss(4, 5.04, 0.7, 1.8e7, 1.8e7, 1.8e7, 0.24, 0.24, 0.24, 10.0)
    plant = assemble_spatial(TrussBeam3D(truss), [])
    n = plant.beam.n_nodes
    target = np.zeros((2, n, 6))  # two samples: at rest, then the tip moved
    target[1, -1, :4] = [0.002, 0.05, -0.02, 0.01]  # u (m), y, z (m), phi (rad)
    q = np.linalg.lstsq(plant.nodal_map, target.reshape(2, -1).T, rcond=None)[0].T
    res = SimpleNamespace(t=np.array([0.0, 1.0]), x=np.hstack([q, np.zeros_like(q)]))
    f = animation_frames(plant, res, seconds=2.0, frames=2)
    L = truss.length
    assert f["scale"] == pytest.approx(0.15 * L / 0.05) and f["turn"] == pytest.approx(60.0)
    tip = f["axis"][1, -1]
    np.testing.assert_allclose(tip, [L + 0.002, 0.15 * L, -0.15 * L * 0.4], rtol=1e-10)
    sec = f["section"][1, -1]  # the closed triangle: 4 points
    assert sec.shape == (4, 3)
    np.testing.assert_allclose(np.hypot(sec[:, 1] - tip[1], sec[:, 2] - tip[2]), truss.radius, rtol=1e-12)
    start = truss.section[0, 1:]
    turned = np.arctan2(sec[0, 2] - tip[2], sec[0, 1] - tip[1]) - np.arctan2(start[1], start[0])
    assert turned == pytest.approx(0.6)
    np.testing.assert_allclose(f["section"][0, 2, :3, 1:], truss.section[:, 1:], atol=1e-12)  # at rest


def test_the_index_tables_beam_cells_run_on_the_beam_whatever_model_the_scenario_chose(monkeypatch):
    """examples/minimast_truss.toml chooses the truss: its 'beam' and 'beam@levels' cells must still be the
    beam's (they ran on the truss, equal to truss_planar), so the table is the default scenario's."""
    from types import SimpleNamespace

    import flexdamp.study.truss as truss_mod

    seen = []

    def fake_run_case(sc, kind, nodes, initial, **kw):  # records the model each cell runs on
        seen.append((sc.structure.model.value, sc.beam_params.n_elements.value))
        modes = SimpleNamespace(frequencies_hz=np.array([1.0]))
        row = {"J": 1.0, "J_P_abs": 1.0, "J_D": 1.0, "energy_audit": 0.0, "wall_time": 0.0}
        return SimpleNamespace(plant=SimpleNamespace(locked_modes=lambda: modes), row=row)

    monkeypatch.setattr(truss_mod, "run_case", fake_run_case)
    for model in ("beam", "truss"):
        seen.clear()
        table = truss_mod.index_table(load_scenario(None, {"structure": {"model": model}}), kinds=("proof_mass",),
                                      three_d=False)
        bays = load_scenario(None).structure.truss_bays.value
        assert list(table["model"]) == ["beam", "beam@levels", "truss_planar"]
        assert seen == [("beam", 4), ("beam", bays), ("truss", 4)], (model, seen)
        # each row names where its units sit: the beam's nodes 2,3,4, the truss's levels on both fine models
        assert list(table["nodes"]) == ["2,3,4", "9,14,18", "9,14,18"]


def test_truss_indices_prints_the_cells_it_ran_and_names_its_files(monkeypatch, tmp_path, capsys):
    import flexdamp.study.truss as truss_mod
    from flexdamp.cli import main

    cells = pd.DataFrame({"actuator": ["proof_mass"], "model": ["truss_planar"], "nodes": ["9,14,18"],
                          "f1_locked_hz": [0.7785], "J": [166699.5], "J_P_abs": [102.87], "J_D": [759.26],
                          "energy_audit": [0.0], "wall_time": [1.0]})
    monkeypatch.setattr(truss_mod, "index_table", lambda sc, progress=None: cells)
    monkeypatch.setenv("COLUMNS", "100")
    assert main(["truss", "--indices", "-q", "-o", str(tmp_path)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "truss_planar" in out and "166,700" in out and "759.3" in out and "PM proof mass" in out
    for name in ("truss.md", "truss_equivalent.csv", "truss_frequencies.csv", "truss_indices.csv"):
        assert str(tmp_path / name) in out
