"""The sensitivity section's variations: every other placement of the study's mesh (3 of the proof masses on
4 elements), a bounded neighbourhood on finer meshes, and no variation that moves nothing."""

from itertools import combinations

from flexdamp.scenario import load_scenario
from flexdamp.study.sensitivity import ALL_PLACEMENTS_UP_TO, default_variations


def _nodes(variations, kind):
    return [tuple(v.overrides["study"]["cases"][0 if kind == "proof_mass" else 1]["nodes"]) for v in variations
            if v.parameter == f"study.cases.{kind}.nodes"]


def test_the_study_mesh_varies_every_other_placement():
    got = _nodes(default_variations(load_scenario(None)), "proof_mass")
    assert sorted(got) == [c for c in combinations(range(1, 5), 3) if c != (2, 3, 4)]


def test_a_finer_mesh_moves_each_unit_one_node_and_skips_the_scenarios_own_values():
    # 8 elements: C(8,3) - 1 = 55 other placements, each a run per initial condition; the docs' own example
    sc = load_scenario(None, {"beam": {"n_elements": 8}, "motor": {"V_max": 50.0},
                              "study": {"cases": [{"actuator": "proof_mass", "nodes": [3, 6, 8]}]}})
    variations = default_variations(sc)
    got = _nodes(variations, "proof_mass")
    assert len(got) <= ALL_PLACEMENTS_UP_TO
    assert sorted(got) == [(2, 6, 8), (3, 5, 8), (3, 6, 7), (3, 7, 8), (4, 6, 8)]  # one unit one node over
    for alt in got:  # exactly one unit moved, by one node
        moved = set(alt) ^ {3, 6, 8}
        assert len(moved) == 2 and max(moved) - min(moved) == 1
    labels = [v.label for v in variations]
    assert "V_max = 50 V" not in labels and "V_max = 150 V" in labels  # 50 V is the scenario's own
