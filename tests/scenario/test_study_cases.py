"""Which actuator systems a scenario compares (``Scenario.cases``): a file's ``[[study.cases]]`` replace
the default's whole; only the built-in list gets a case for a type registered beyond it."""

from pathlib import Path

from flexdamp.scenario import ScenarioBuilder, load_scenario, read_toml

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def kinds(sc):
    return [(c.actuator, c.nodes) for c in sc.cases()]


def test_the_default_compares_its_four_listed_cases():
    listed = [(c["actuator"], c.get("nodes")) for c in read_toml(None)["study"]["cases"]]  # the file itself
    assert kinds(load_scenario()) == listed and len(listed) == 4


def test_a_files_cases_are_the_cases(write_toml):
    # the scenario how-to's example: "only the proof masses"
    sc = load_scenario(write_toml('[beam]\nn_elements = 8\n[[study.cases]]\nactuator = "proof_mass"\n'
                                  'nodes = [4, 6, 8]\n'))
    assert kinds(sc) == [("proof_mass", [4, 6, 8])]
    # a file that changes other sections keeps the default's cases
    assert kinds(load_scenario(write_toml('[motor]\nV_max = 50.0\n'))) == kinds(load_scenario())


def test_the_free_floating_example_has_its_own_three_cases_on_a_free_beam():
    """No root truss is merged back in (it would react against a ground the free beam does not have)."""
    sc = load_scenario(EXAMPLES / "free_floating.toml")
    assert kinds(sc) == [("proof_mass", [0, 2, 4]), ("reaction_wheel", [0, 2, 4]), ("planar_truss_proof_mass", None)]
    build = ScenarioBuilder(sc)
    for c in sc.cases():
        plant = build.plant(c.actuator, c.nodes)
        assert plant.boundary == "free"
        # free-free: three rigid-body motions of the whole (lateral, rotation, axial) in the locked modes
        assert (plant.locked_modes().frequencies_hz < 1e-3).sum() == 3


def test_a_new_type_joins_the_default_list_but_not_a_files_own(fifth_type, write_toml):
    assert [c.actuator for c in load_scenario().cases()][-1] == "soft_proof_mass"
    assert ("soft_proof_mass", [4]) in kinds(load_scenario())  # one unit at the tip (node_rule "required")
    sc = load_scenario(write_toml('[[study.cases]]\nactuator = "reaction_wheel"\nnodes = [2]\n'))
    assert kinds(sc) == [("reaction_wheel", [2])]
