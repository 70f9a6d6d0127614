"""The search design (design_fast): the same gain as the reference LQR, with and without a cross term."""

import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.actuators import ProofMass
from flexdamp.control import design_fast, energy_lqr, energy_weights, lqr
from flexdamp.plant import assemble
from flexdamp.structure import Beam
from support import MOTOR


def _plant():
    return assemble(Beam(20.16, 1.339e7, 34.3, 4), [ProofMass(k, MOTOR) for k in (2, 4)])


def test_design_fast_matches_reference():
    plant = _plant()
    a = design_fast(plant.A, plant.B, 1e4 * np.eye(plant.n_states), np.eye(2))
    b = lqr(plant.A, plant.B, 1e4, 1.0)
    np.testing.assert_allclose(a.K, b.K, rtol=1e-6, atol=1e-9 * np.abs(b.K).max())
    assert a.residual <= 1e-8 and a.stability_margin > 0


def test_design_fast_with_cross_term_matches_energy_lqr():
    plant = _plant()
    Q, R, N = energy_weights(plant)
    c = design_fast(plant.A, plant.B, Q, R, N)
    d = energy_lqr(plant)
    np.testing.assert_allclose(c.K, d.K, rtol=1e-6, atol=1e-8 * np.abs(d.K).max())


def _readme_plant():
    # the README example's plant: 20 elements, proof masses at 10, 15, 20 (86 states, ||A|| ~ 4e8)
    return assemble(Beam(20.16, 1.339e7, 34.3, 20), [ProofMass(k, MOTOR) for k in (10, 15, 20)])


def test_design_fast_on_a_search_plant_against_scipys_care():
    plant = _readme_plant()
    Q, R = plant.state_weight(1e4), np.eye(3)
    d = design_fast(plant.A, plant.B, Q, R)
    S = sla.solve_continuous_are(plant.A, plant.B, Q, R, balanced=True)  # QZ of the extended pencil
    np.testing.assert_allclose(d.S, S, rtol=0, atol=1e-7 * np.abs(S).max())
    np.testing.assert_allclose(d.K, np.linalg.solve(R, plant.B.T @ S), rtol=0, atol=1e-7 * np.abs(d.K).max())
    # the reported residual is the Riccati equation's, recomputed here term by term
    terms = [plant.A.T @ d.S, d.S @ plant.A, d.S @ plant.B @ d.K, Q]
    rel = np.linalg.norm(terms[0] + terms[1] - terms[2] + terms[3]) / max(np.linalg.norm(t) for t in terms)
    assert d.residual == rel and rel <= 1e-8
    # the closed-loop eigenvalues (from the shared Schur form) are dgeev's, all stable
    Acl = plant.A - plant.B @ d.K
    assert np.array_equal(d.closed_loop_schur.matrix, Acl)
    ref = np.sort_complex(np.linalg.eigvals(Acl))
    np.testing.assert_allclose(np.sort_complex(d.closed_loop_eigenvalues), ref, rtol=1e-12)
    assert d.stability_margin > 0


def test_newton_refined_design_keeps_the_schur_of_its_final_gain():
    plant = _readme_plant()
    Q, R = plant.state_weight(1e4), np.eye(3)
    first = design_fast(plant.A, plant.B, Q, R)
    tol = 0.5 * first.residual  # forces at least one Newton (Kleinman) step
    d = design_fast(plant.A, plant.B, Q, R, residual_tol=tol)
    assert d.residual <= tol < first.residual
    assert d.closed_loop_schur is not None
    assert np.array_equal(d.closed_loop_schur.matrix, plant.A - plant.B @ d.K)
    np.testing.assert_allclose(d.K, first.K, rtol=0, atol=1e-8 * np.abs(first.K).max())


def test_lqr_refines_scipys_solution_where_its_residual_misses_the_tolerance():
    # proof masses at the root of the 20-element beam: SciPy's balanced CARE lands at 1.8e-6 (was refused
    # by `simulate`, while `place` scored the same design); Newton steps from it meet 1e-8
    plant = assemble(Beam(20.16, 1.339e7, 34.3, 20), [ProofMass(k, MOTOR) for k in (1, 2, 3)])
    Q, R = plant.state_weight(1e4), np.eye(3)

    def residual(S):  # the Riccati equation's, term by term, here
        K = np.linalg.solve(R, plant.B.T @ S)
        terms = [plant.A.T @ S, S @ plant.A, S @ plant.B @ K, Q]
        return np.linalg.norm(terms[0] + terms[1] - terms[2] + terms[3]) / max(np.linalg.norm(t) for t in terms)

    raw = sla.solve_continuous_are(plant.A, plant.B, Q, R, balanced=True)
    if residual(raw) <= 1e-8:
        pytest.skip("this SciPy's solution already meets the tolerance: nothing to refine")
    d = lqr(plant.A, plant.B, Q, R)
    assert residual(d.S) <= 1e-8 and np.isclose(d.residual, residual(d.S), rtol=1e-6)
    assert np.max(np.linalg.eigvals(plant.A - plant.B @ d.K).real) < 0
    # the second method: the Hamiltonian's ordered Schur form (design_fast)
    np.testing.assert_allclose(d.S, design_fast(plant.A, plant.B, Q, R).S, rtol=0, atol=1e-9 * np.abs(d.S).max())


def test_newton_steps_with_a_cross_term_reach_scipys_solution():
    # the energy LQR's cross term N: the Kleinman steps work on the shifted problem (A - B R^-1 N', Q - N R^-1 N');
    # forced here by half the first residual, against SciPy's CARE with s = N
    plant = _readme_plant()
    Q, R, N = energy_weights(plant)
    first = design_fast(plant.A, plant.B, Q, R, N)
    d = design_fast(plant.A, plant.B, Q, R, N, residual_tol=0.5 * first.residual)
    assert d.residual <= 0.5 * first.residual
    S = sla.solve_continuous_are(plant.A, plant.B, Q, R, s=N, balanced=True)
    np.testing.assert_allclose(d.S, S, rtol=0, atol=1e-9 * np.abs(S).max())
    np.testing.assert_allclose(d.K, np.linalg.solve(R, (S @ plant.B + N).T), rtol=0, atol=1e-8 * np.abs(d.K).max())
