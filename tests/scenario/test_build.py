"""The builder: the same objects as written by hand, built only on request."""

from pathlib import Path

import numpy as np
import pytest

from flexdamp.actuators import DCMotor, PlanarTruss, PlanarTrussProofMass, ProofMass, ReactionWheel
from flexdamp.control import ControlSettings
from flexdamp.plant import assemble
from flexdamp.scenario import ScenarioBuilder, ScenarioError, load_scenario
from flexdamp.scenario import build as build_mod
from flexdamp.structure import Beam

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
# the default scenario's values, written out (parameters.md)
BEAM = Beam(20.16, 1.339e7, 34.3, 4)
MOTOR = DCMotor(0.4237, 0.4237, 2.3, 0.0, 100.0)

BY_HAND = {
    "proof_mass": [ProofMass(k, MOTOR) for k in (2, 3, 4)],
    "reaction_wheel": [ReactionWheel(k, MOTOR) for k in (2, 3, 4)],
    "planar_truss": [PlanarTruss(MOTOR)],
    "planar_truss_proof_mass": [PlanarTrussProofMass(MOTOR)],
}


@pytest.mark.parametrize("kind", list(BY_HAND))
def test_builds_the_same_plant_as_by_hand(kind):
    built = ScenarioBuilder(load_scenario()).plant(kind)
    ref = assemble(BEAM, BY_HAND[kind])
    assert built.coordinates == ref.coordinates
    for name in ("M", "C", "K", "F", "A", "B"):
        np.testing.assert_array_equal(getattr(built, name), getattr(ref, name), err_msg=name)


def test_shortcuts_are_the_builder():
    sc = load_scenario()
    b = ScenarioBuilder(sc)
    assert sc.beam() == b.beam() == BEAM
    assert sc.motor() == b.motor() == MOTOR and sc.motor(float("inf")).V_max is None
    assert sc.actuators("proof_mass") == b.actuators("proof_mass") == BY_HAND["proof_mass"]
    assert b.control_settings() == ControlSettings(1e4, 1.0, 0.5, 1.0)


def test_free_boundary_and_nodes_from_the_scenario():
    sc = load_scenario(EXAMPLES / "free_floating.toml")
    plant = ScenarioBuilder(sc).plant("proof_mass")
    assert plant.boundary == "free" and [a.node for a in sc.actuators("proof_mass")] == [0, 2, 4]


def test_validation_assembles_no_plant(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("a plant was assembled")

    monkeypatch.setattr(build_mod, "assemble", refuse)
    sc = load_scenario()  # every study case checked, none assembled
    with pytest.raises(AssertionError, match="assembled"):
        ScenarioBuilder(sc).plant("proof_mass")


def test_node_errors_name_the_field():
    b = ScenarioBuilder(load_scenario())
    with pytest.raises(ScenarioError, match=r"^cases\[3\]: node 2 already carries a proof_mass"):
        b.actuators("proof_mass", [2, 2], where="cases[3]")
    with pytest.raises(ScenarioError, match=r"^nodes: proof_mass needs one or more beam nodes in \[1, 4\]"):
        b.actuators("proof_mass", [])
