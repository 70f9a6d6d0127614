"""The search design (design_fast): the same gain as the reference LQR, with and without a cross term."""

import numpy as np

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
