"""The collocated laws: DVF's passivity on a finer, damped model, the root-locus search against a
brute-force scan, and the search on a tuned mass damper's analytic optimum."""

import numpy as np
import pytest

from flexdamp.actuators import ProofMass, ReactionWheel
from flexdamp.control import dvf, tune_gain
from flexdamp.control.collocated import free_drives, mode_damping, tuned
from flexdamp.plant import assemble
from flexdamp.structure import Beam
from support import MOTOR, study_proof_masses


@pytest.mark.parametrize("kind", [ProofMass, ReactionWheel])
def test_dvf_is_stable_for_every_passive_gain_on_a_finer_model(kind):
    """Shaft-speed feedback adds ``(K_T (K_B + g)/R_a) S'S`` to a passive structure's damping: stable
    for every ``g > -K_B`` (here a 16-element beam with 0.1 % structural damping)."""
    p = assemble(Beam(20.16, 1.339e7, 34.3, 16), [kind(k, MOTOR) for k in (8, 12, 16)], structural_damping=1e-3)
    K_B = MOTOR.K_B
    assert free_drives(p).all()  # the moving parts are free: the centering loop is on
    for g in (-0.999 * K_B, -0.5 * K_B, 0.0, K_B, 1e2 * K_B, 1e5 * K_B):
        lam = dvf(p, g).closed_loop_eigenvalues(p)
        assert lam.real.max() < 0, g
    # and past the passive range the loop can leave the left half-plane: the bound is not vacuous
    assert dvf(p, -1.5 * K_B).closed_loop_eigenvalues(p).real.max() > 0


def test_root_locus_optimum_against_a_brute_force_scan():
    plant, _, _ = study_proof_masses()
    K_B = MOTOR.K_B
    best = tuned(plant, "dvf")
    got = mode_damping(plant, best)
    a = np.logspace(-4.5, 4.5, 721)
    scan = np.array([mode_damping(plant, dvf(plant, K_B * (v - 1))) for v in a])
    assert got >= scan.max() - 1e-6
    assert got > 10 * mode_damping(plant, dvf(plant, 0.0))  # far better than the motors' own back-emf


@pytest.mark.parametrize("mu", [0.02, 0.1])
def test_search_finds_the_analytic_optimum_of_a_tuned_mass_damper(mu):
    """A primary mass-spring (m = k = 1) with an absorber of mass ratio ``mu`` tuned to
    ``w_a = 1/(1 + mu)`` on a spring and a damper ``c`` (a scalar gain on a collocated relative
    velocity). On the root locus in ``c`` the two modes' branches meet at the largest least damping:
    ``zeta* = sqrt(mu)/2`` at ``c* = 2 (mu/(1 + mu))^{3/2}`` (the pole-placement optimum of a tuned
    mass damper, e.g. Krenk, J. Appl. Mech. 72, 2005). The optimum is a cusp a grid scan misses."""
    wa = 1.0 / (1.0 + mu)
    ka = mu * wa**2
    M = np.diag([1.0, mu])
    K = np.array([[1.0 + ka, -ka], [-ka, ka]])

    def least_damping(c):
        C = np.array([[c, -c], [-c, c]])
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
        lam = np.linalg.eigvals(A)
        lam = lam[lam.imag > 1e-12]
        return float(np.min(-lam.real / np.abs(lam))) if lam.size == 2 else -np.inf

    c, z = tune_gain(least_damping, 2 * mu * 0.1, decades=2.0, refine=60)
    assert z == pytest.approx(np.sqrt(mu) / 2, rel=1e-8)
    assert c == pytest.approx(2 * (mu / (1 + mu)) ** 1.5, rel=1e-6)
