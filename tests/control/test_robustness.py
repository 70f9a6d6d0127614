"""Numerical robustness: stiff low-resistance motors, large models, no NaN anywhere."""

import numpy as np
import pytest

from flexdamp.actuators import DCMotor, ProofMass
from flexdamp.control import lqr
from flexdamp.control.lqr import uncontrollable_modes
from flexdamp.metrics import lyapunov_indices
from flexdamp.plant import assemble
from flexdamp.simulate import modal_initial_state, simulate
from flexdamp.structure import Beam
from flexdamp.study import load_scenario

STIFF = 0.1  # R_a (Ohm): motor poles near 1e6 1/s


def _study_plants(R_a):
    """The four study plants of the default scenario with armature resistance ``R_a``."""
    sc = load_scenario(None, {"motor": {"R_a": R_a}})
    return {c.actuator: assemble(sc.beam(), sc.actuators(c.actuator, c.nodes)) for c in sc.cases()}


@pytest.mark.parametrize("method", ["scipy", "hamiltonian"])
@pytest.mark.parametrize("kind", list(_study_plants(STIFF)))
def test_low_resistance_plants_solve(kind, method):
    plant = _study_plants(STIFF)[kind]
    design = lqr(plant.A, plant.B, 1e4, 1.0, method=method)
    assert design.residual <= 1e-8
    assert design.stability_margin > 0
    x0 = modal_initial_state(plant, "all")
    idx = lyapunov_indices(plant, design.K, x0, design.Q, design.R)
    assert all(np.isfinite(v) for v in idx.values())
    result = simulate(plant, design, x0, power_split=False, t_max=60)
    values = [v for v in result.indices.as_dict().values() if v is not None]
    assert np.all(np.isfinite(values)) and np.all(np.isfinite(result.x))


def test_methods_agree_on_a_study_plant():
    plant = _study_plants(2.3)["proof_mass"]
    a = lqr(plant.A, plant.B, 1e4, 1.0, method="scipy")
    b = lqr(plant.A, plant.B, 1e4, 1.0, method="hamiltonian")
    np.testing.assert_allclose(b.K, a.K, rtol=1e-7, atol=1e-9 * np.abs(a.K).max())


# about 400 states in the full benchmark; a 40-element beam (166 states) keeps this file fast
@pytest.mark.parametrize("n_elements", [40])
def test_large_model_riccati_residual(n_elements):
    beam = Beam(20.16, 1.339e7, 34.3, n_elements)
    nodes = (n_elements // 2, 3 * n_elements // 4, n_elements)
    plant = assemble(beam, [ProofMass(k, DCMotor(0.4237, 0.4237, 2.3)) for k in nodes])
    design = lqr(plant.A, plant.B, 1e4, 1.0)
    assert design.residual <= 1e-8 and design.stability_margin > 0
    x0 = modal_initial_state(plant, 1)
    idx = lyapunov_indices(plant, design.K, x0, design.Q, design.R)
    assert all(np.isfinite(v) and v > 0 for k, v in idx.items() if k in ("J", "J_D", "J_R"))


def test_pbh_test_scales_with_fine_meshes():
    """Proof-mass positions (eigenvalue 0) are controllable however large ||A|| gets."""
    plant = assemble(Beam(20.16, 1.339e7, 34.3, 50), [ProofMass(k, DCMotor(0.4237, 0.4237, 2.3)) for k in (25, 38, 50)])
    assert np.linalg.norm(plant.A, 2) > 1e10
    assert uncontrollable_modes(plant.A, plant.B) == []


@pytest.mark.parametrize(
    "A, B, expect",
    [
        (np.diag([1.0, -1.0]), [[0.0], [1.0]], 1),  # unstable mode the input cannot reach
        (np.diag([1.0, -1.0]), [[1.0], [0.0]], 0),
        (np.zeros((2, 2)), [[1.0], [1.0]], 2),  # two integrators, one input
        ([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], 0),  # double integrator (defective): controllable
        ([[0.0, 1.0], [0.0, 0.0]], [[1.0], [0.0]], 2),
    ],
)
def test_pbh_small_cases(A, B, expect):
    assert len(uncontrollable_modes(np.asarray(A, float), np.asarray(B, float))) == expect
