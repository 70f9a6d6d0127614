"""Structural damping (modal ratios, Rayleigh): the eigenvalues it gives, the energy it removes,
the exact engine beside Radau on a damped saturated run, and the energy audit with ``J_S``."""

import numpy as np
import pytest
import scipy.integrate as si
from flexdamp.actuators import DCMotor, ProofMass
from flexdamp.control import lqr
from flexdamp.plant import assemble, modal_initial_state
from flexdamp.simulate import RadauOptions, simulate
from flexdamp.structure import Beam

MOTOR = DCMotor(0.4237, 0.4237, 2.3, V_max=100.0)
BEAM = Beam(20.16, 1.339e7, 34.3, 4)


def _zeta(lam):
    lam = lam[lam.imag > 0]
    order = np.argsort(np.abs(lam))
    lam = lam[order]
    return -lam.real / np.abs(lam), np.abs(lam)


def test_undamped_by_default():
    p = assemble(BEAM)
    assert p.structural_C is None and not np.any(p.C)


def test_beam_only_eigenvalues_have_the_requested_ratios():
    p0 = assemble(BEAM)
    omega = p0.locked_modes().omega
    for ratios in (0.01, [0.01, 0.02, 0.05, 0.1]):
        p = assemble(BEAM, structural_damping=ratios)
        zeta, wn = _zeta(np.linalg.eigvals(p.A))
        want = np.broadcast_to(np.concatenate([np.atleast_1d(ratios), np.full(8, np.atleast_1d(ratios)[-1])])[:8], (8,))
        np.testing.assert_allclose(zeta, want, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(wn, omega, rtol=1e-9)  # |lambda| = omega_n: the undamped frequency


def test_locked_actuator_modes_have_the_ratio():
    # the ratios are applied to the modes with the actuators locked: lock them and check
    p = assemble(BEAM, [ProofMass(k, MOTOR) for k in (2, 4)], structural_damping=0.02)
    b = p.beam_coordinates
    M, C, K = (X[np.ix_(b, b)] for X in (p.M, p.structural_C, p.K))
    n = len(b)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    zeta, _ = _zeta(np.linalg.eigvals(A))
    np.testing.assert_allclose(zeta, 0.02, rtol=1e-9)


def test_rayleigh_ratios():
    alpha, beta = 0.05, 1e-4
    p = assemble(BEAM, rayleigh=(alpha, beta))
    omega = assemble(BEAM).locked_modes().omega
    zeta, _ = _zeta(np.linalg.eigvals(p.A))
    np.testing.assert_allclose(zeta, alpha / (2 * omega) + beta * omega / 2, rtol=1e-9)


def test_energy_of_one_mode_decays_at_twice_zeta_omega():
    zeta = 0.01
    p = assemble(BEAM, structural_damping=zeta)
    m = p.locked_modes()
    x0 = np.concatenate([m.shapes[:, 0], np.zeros(p.n_q)])
    w = m.omega[0]
    # E(t) envelope: exp(-2 zeta w t); at whole periods of the damped motion the ratio is exact up to O(zeta)
    wd = w * np.sqrt(1 - zeta**2)
    sol = si.solve_ivp(lambda t, x: p.A @ x, (0, 20 * 2 * np.pi / wd), x0, method="Radau", rtol=1e-11, atol=1e-13)
    E = p.energy(sol.y[:, [0, -1]])
    assert E[1] / E[0] == pytest.approx(np.exp(-2 * zeta * w * 20 * 2 * np.pi / wd), rel=1e-6)


def test_bad_ratios():
    for bad in (-0.1, 1.0, [0.01, np.nan], []):
        with pytest.raises(ValueError, match="structural_damping"):
            assemble(BEAM, structural_damping=bad)


@pytest.mark.slow
def test_damped_saturated_exact_agrees_with_radau_and_audit_closes():
    p = assemble(Beam(20.16, 1.339e7, 34.3, 2), [ProofMass(2, MOTOR)], structural_damping=0.02)
    d = lqr(p.A, p.B)
    x0 = modal_initial_state(p, "all", energy=1000.0)
    T = 0.5
    ex = simulate(p, d, x0, "exact", t_max=T)
    ra = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), t_max=T)
    assert ex.saturated_time_any > 0.02
    for key in ("J", "J_P_net", "J_D", "J_R", "J_S"):
        assert getattr(ex.indices, key) == pytest.approx(getattr(ra.indices, key), rel=1e-6), key
    assert ra.indices.J_S > 0.01 * ra.E0  # the structure takes a visible share
    assert abs(ra.energy_audit) < 1e-8
    assert abs(ex.energy_audit) < 1e-9  # the exact engine tallies J_S too: its balance closes
    # without J_S the balance would not close
    assert abs((ra.E0 - ra.E_end + ra.indices.J_P_net - ra.indices.J_R) / ra.E0) > 1e-3
    np.testing.assert_allclose(ex.x[-1], ra.x[-1], atol=1e-6 * np.abs(x0).max())


def test_scenario_damping_ratio_reaches_the_plant():
    from flexdamp.scenario import ScenarioBuilder, load_scenario
    from flexdamp.scenario.params import ScenarioError

    assert ScenarioBuilder(load_scenario()).plant("proof_mass").structural_C is None  # off by default
    sc = load_scenario(overrides={"beam": {"damping_ratio": {"value": 0.01}}})
    p = ScenarioBuilder(sc).plant("proof_mass")
    b = p.beam_coordinates
    n = len(b)
    M, C, K = (X[np.ix_(b, b)] for X in (p.M, p.structural_C, p.K))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    np.testing.assert_allclose(_zeta(np.linalg.eigvals(A))[0], 0.01, rtol=1e-9)
    for bad in (1.0, -0.01, "x"):
        with pytest.raises((ScenarioError, ValueError), match="beam.damping_ratio"):
            load_scenario(overrides={"beam": {"damping_ratio": {"value": bad}}})
