"""What the CLI, the scenario and the reports read from an actuator class instead of its kind."""

from flexdamp.actuators import Actuator, PlanarTruss, PlanarTrussProofMass, ProofMass, ReactionWheel, display_name


def test_display_names_through_the_registry():
    assert {k: display_name(k) for k in Actuator.registry} == {
        "proof_mass": "proof mass", "reaction_wheel": "reaction wheel", "planar_truss": "planar truss",
        "planar_truss_proof_mass": "planar truss proof mass"}


def test_a_new_kind_gets_its_own_display_name(fifth_type):
    assert fifth_type.display_name == "soft proof mass"  # not its parent's
    assert display_name(fifth_type.kind) == "soft proof mass"  # the reports' name for it, by its kind
    assert fifth_type.study_units == 3 and fifth_type.node_rule() == "required"


def test_node_rules_and_candidates():
    assert [c.node_rule() for c in (ProofMass, ReactionWheel, PlanarTruss, PlanarTrussProofMass)] == [
        "required", "required", "optional", "optional"]
    assert ProofMass.candidate_nodes(4) == [1, 2, 3, 4] and ProofMass.candidate_nodes(4, "free") == [0, 1, 2, 3, 4]
    assert PlanarTruss.candidate_nodes(4) == [0, 1, 2, 3] and PlanarTruss.candidate_nodes(4, "free") == [1, 2, 3]
    assert PlanarTrussProofMass.candidate_nodes(4, "free") == [1, 2, 3, 4]


def test_study_placements():
    assert ReactionWheel.study_units == 3 and ReactionWheel.study_nodes(4) == (2, 3, 4)
    assert ProofMass.study_nodes(20) == (10, 15, 20) and ProofMass.study_nodes(6) == (3, 4, 6)
    assert (PlanarTruss.study_units, PlanarTruss.study_nodes(8)) == (1, (0,))
    assert (PlanarTrussProofMass.study_units, PlanarTrussProofMass.study_nodes(8)) == (1, (8,))
