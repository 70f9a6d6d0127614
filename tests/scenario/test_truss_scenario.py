"""``structure.model = "truss"``: the scenario builds the bar-by-bar truss, the study's units attach at its
bay levels, the plants conserve mass and energy, and the default scenario is untouched."""

import numpy as np
import pytest

from flexdamp.plant import controllable_families
from flexdamp.scenario import ScenarioBuilder, load_scenario
from flexdamp.scenario.params import ScenarioError
from flexdamp.structure import Beam, TrussBeam, TrussBeam3D
from flexdamp.study.cases import run_case

TRUSS = {"structure": {"model": "truss"}}
SMALL = {"structure": {"model": "truss", "truss_bays": 4}}  # four 5.04 m bays: fast plants


def test_the_default_scenario_is_the_beam_and_lists_no_truss_field():
    sc = load_scenario()
    assert isinstance(ScenarioBuilder(sc).structure(), Beam)
    assert not any(p.startswith("structure.") for p in sc.provenance().parameter)
    rows = load_scenario(overrides=TRUSS).provenance()
    listed = set(rows.parameter)
    assert {"structure.model", "structure.joint_mass", "structure.longeron_EA"} <= listed


def test_members_are_derived_from_the_beam_and_weigh_what_it_weighs():
    sc = load_scenario(overrides=TRUSS)
    t = ScenarioBuilder(sc).truss()
    R = 2 * 0.606 / np.sqrt(3)
    assert t.n_bays == 18 and np.isclose(t.bay_height, 1.12)
    assert np.isclose(t.longeron_EA, 2 * 1.339e7 / (3 * t.radius**2)) and np.isclose(t.radius, R, rtol=1e-4)
    assert t.batten_EA == t.diagonal_EA == t.longeron_EA
    assert np.isclose(t.longeron_rho, t.longeron_EA / 7.5e7)
    # every bay (its members and its top level's joints) weighs beam.mass_per_length x h
    per_bay = (t.total_mass - 3 * (t.batten_rho * t.member_length("batten") + t.joint_mass)) / 18
    assert np.isclose(per_bay, 34.3 * 1.12)
    # given values are kept
    t2 = ScenarioBuilder(load_scenario(overrides={"structure": {"model": "truss", "joint_mass": 5.0,
                                                                "diagonal_EA": 1e6}})).truss()
    assert t2.joint_mass == 5.0 and t2.diagonal_EA == 1e6


def test_the_study_units_sit_at_the_nearest_bay_levels():
    b = ScenarioBuilder(load_scenario(overrides=TRUSS))
    assert [b.structure_node(k) for k in (1, 2, 3, 4)] == [5, 9, 14, 18]
    units = b.actuators("proof_mass")
    assert [u.node for u in units] == [9, 14, 18]
    assert b.actuators("planar_truss_proof_mass")[0].node_on(b.structure()) == 18
    assert [u.node for u in b.spatial_actuators("reaction_wheel_3d", [2, 4], "z")] == [9, 18]


def test_bad_truss_input_is_one_line_naming_the_field():
    for over, field in (({"model": "frame"}, "structure.model"),
                        ({"model": "truss", "truss_bays": 0}, "structure.truss_bays"),
                        ({"model": "truss", "diagonal_pattern": "x"}, "structure.diagonal_pattern"),
                        ({"model": "truss", "member_specific_modulus": 1e5}, "structure.joint_mass")):
        with pytest.raises(ScenarioError, match=rf"^{field}:"):
            load_scenario(overrides={"structure": over})


@pytest.mark.slow
def test_a_planar_truss_plant_conserves_mass_and_closes_its_energy_audit():
    sc = load_scenario(overrides=SMALL)
    b = ScenarioBuilder(sc)
    plant = b.plant("proof_mass")
    assert isinstance(plant.beam, TrussBeam) and plant.beam.n_elements == 4
    # the structure's mass under a lateral translation of every level but the clamped root: all of it but
    # the root level's, and 2/3 of the first bay's longerons and diagonals (consistent mass: their lower
    # ends stay, 1/2 m/3 v^2 for a bar whose one end moves at v)
    t = b.truss()
    root = 3 * (t.batten_rho * t.member_length("batten") + t.joint_mass)
    first = 3 * (t.longeron_rho * t.member_length("longeron") + t.diagonal_rho * t.member_length("diagonal"))
    y = np.zeros(plant.n_q)
    y[[plant.index(f"beam.y{k}") for k in range(1, 5)]] = 1.0
    assert np.isclose(y @ plant.mass_parts["beam"] @ y, t.total_mass - root - 2 / 3 * first)
    r = run_case(sc, "proof_mass", None, "mode1")
    assert abs(r.row["energy_audit"]) < 1e-8
    assert r.row["J_D"] > 0 and np.isfinite(r.row["J"])


def test_a_3d_truss_plant_labels_its_coupled_motions_and_aligns_the_bending_pair():
    sc = load_scenario(overrides={"structure": {"model": "truss", "dimensions": 3, "truss_bays": 6}})
    b = ScenarioBuilder(sc)
    plant = b.spatial_plant(b.spatial_actuators("reaction_wheel_3d", [4], "xyz", spin_rate=50.0))
    assert isinstance(plant.beam, TrussBeam3D)
    fams = plant.locked_families()
    modes = plant.locked_modes()
    assert set(fams[:2]) == {"bending_y", "bending_z"} and fams[2] == "torsion"
    assert np.isclose(modes.omega[0], modes.omega[1], rtol=1e-8)  # the section's threefold symmetry
    tip = plant.nodal_map[6 * 6:6 * 7] @ modes.shapes[:, :2]  # the tip's u, y, z, ... in each of the pair
    y_mode = list(fams[:2]).index("bending_y")
    # turned within the pair for the largest y share: its tip moves along y (the chiral bays' wobble leaves
    # 0.3 % across)
    assert abs(tip[2, y_mode]) < 1e-2 * abs(tip[1, y_mode])
    assert all(controllable_families(plant).values())
    # the gyroscopic matrix stays skew on the truss, and is the spinning wheel's alone: h = I2 spin along x
    # couples its level's rotations about z (beta) and about -y (gamma), as on the beam (test_spatial_plant.py)
    assert plant.G is not None and np.allclose(plant.G, -plant.G.T)
    level = b.structure_node(4)
    i, j = plant.index(f"beam.beta{level}"), plant.index(f"beam.gamma{level}")
    h = sc.actuator_values("reaction_wheel")["wheel_inertia"] * 50.0
    expected = np.zeros_like(plant.G)
    expected[i, j], expected[j, i] = h, -h
    np.testing.assert_allclose(plant.G, expected, rtol=0, atol=1e-12 * h)


@pytest.mark.slow
def test_a_3d_truss_run_closes_its_energy_audit():
    from flexdamp.study.truss import _run_cell

    sc = load_scenario(overrides={"structure": {"model": "truss", "dimensions": 3, "truss_bays": 4}})
    b = ScenarioBuilder(sc)
    plant = b.spatial_plant(b.spatial_actuators("reaction_wheel_3d", [4], "xyz", spin_rate=100.0))
    cell = _run_cell(sc, plant, "bending_y")
    assert abs(cell["energy_audit"]) < 1e-8


def test_the_modal_cutoff_reduces_the_truss_plants_and_is_checked():
    from flexdamp.plant import ReducedPlant

    b = ScenarioBuilder(load_scenario(overrides={"structure": {"model": "truss", "truss_modal_cutoff": 150.0}}))
    p = b.plant("proof_mass")
    full = ScenarioBuilder(load_scenario(overrides=TRUSS)).plant("proof_mass")
    assert isinstance(p, ReducedPlant) and not isinstance(full, ReducedPlant)
    f = full.locked_modes().omega / (2 * np.pi)
    assert p.n_modes == np.count_nonzero(f < 150.0) < len(full.beam_coordinates)
    # off on the beam model whatever the field says
    beam = ScenarioBuilder(load_scenario(overrides={"structure": {"truss_modal_cutoff": 150.0}})).plant("proof_mass")
    assert not isinstance(beam, ReducedPlant)
    # a cut-off below the modes "all" starts (8 on the study's 4-element mesh) is a field error
    low = ScenarioBuilder(load_scenario(overrides={"structure": {"model": "truss", "truss_modal_cutoff": 20.0}}))
    with pytest.raises(ScenarioError, match=r"^structure.truss_modal_cutoff: 20 Hz keeps 3 modes"):
        low.plant("proof_mass")
