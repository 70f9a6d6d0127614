"""Simulation against matrix exponentials, Van Loan integrals, LQR theory, Lyapunov values,
a second integrator (Radau), RK2 convergence, and modal initial conditions against beam theory."""

import math

import control
import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.actuators import DCMotor, ProofMass, ReactionWheel
from flexdamp.control import lqr
from flexdamp.metrics import lyapunov_indices
from flexdamp.plant import assemble
from flexdamp.simulate import RadauOptions, RK2Options, modal_initial_state, simulate
from flexdamp.structure import Beam

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")  # inf - inf in the region check when V_max = inf

L, EI, RHO = 20.16, 1.339e7, 34.3
K_T, K_B, R_A, G = 0.4237, 0.4237, 2.3, 8.0851e-4
MOTOR = DCMotor(K_T, K_B, R_A)


def beam(n):
    return Beam(L, EI, RHO, n)


def hand_energy_matrix(p):
    n = p.n_q
    W = np.zeros((2 * n, 2 * n))
    W[:n, :n] = 0.5 * p.K
    W[n:, n:] = 0.5 * p.M
    return W


def van_loan_integral(A, W, T):
    """int_0^T e^{A't} W e^{At} dt from Van Loan's block exponential over one piece h = T / pieces,
    summed as X += Phi_k' Y Phi_k (one exponential over all of T would overflow: the motor pole is ~1e4 1/s)."""
    n = A.shape[0]
    pieces = int(np.ceil(T * np.abs(np.linalg.eigvals(A)).max()))  # |lambda| h <= 1: no cancellation
    h = T / pieces
    E = sla.expm(np.block([[-A.T, W], [np.zeros((n, n)), A]]) * h)
    step = E[n:, n:]  # e^{A h}
    Y = step.T @ E[:n, n:]  # int_0^h e^{A's} W e^{As} ds
    X = np.zeros((n, n))
    Phi = np.eye(n)
    for _ in range(pieces):
        X += Phi.T @ Y @ Phi
        Phi = step @ Phi
    return X


# ---- open loop -------------------------------------------------------------------


def test_undamped_bare_beam_conserves_energy_and_matches_expm():
    p = assemble(beam(2), [])
    x0 = modal_initial_state(p, "all")
    rng = np.random.default_rng(0)
    x0[p.n_q :] = 0.05 * rng.normal(size=p.n_q)  # some velocity too
    T = 5.0
    r = simulate(p, None, x0, t_max=T, out_dt=0.01)
    E0 = x0 @ hand_energy_matrix(p) @ x0
    assert r.E0 == pytest.approx(E0, rel=1e-13)
    assert r.ended_by == "time_limit"
    assert r.t[-1] == pytest.approx(T)
    np.testing.assert_allclose(r.t, np.arange(len(r.t)) * 0.01, atol=1e-12)
    E = np.einsum("ti,ij,tj->t", r.x, hand_energy_matrix(p), r.x)
    assert np.max(np.abs(E / E0 - 1)) < 1e-10
    assert abs(r.E_end / E0 - 1) < 1e-10
    expected = np.array([sla.expm(p.A * t) @ x0 for t in r.t[::25]])
    np.testing.assert_allclose(r.x[::25], expected, rtol=0, atol=1e-9 * np.abs(x0).max())
    # energy is constant, so int E dt = E0 T
    assert r.indices.J_D == pytest.approx(E0 * T, rel=1e-10)


@pytest.mark.parametrize("cls", [ProofMass, ReactionWheel])
def test_zero_voltage_back_emf_only_dissipates(cls):
    p = assemble(beam(2), [cls(1, MOTOR), cls(2, MOTOR)])
    assert np.linalg.eigvalsh(p.C).min() >= -1e-12 * np.abs(p.C).max()
    x0 = modal_initial_state(p, "all")
    T = 2.0
    r = simulate(p, None, x0, t_max=T, out_dt=0.01)
    E = np.einsum("ti,ij,tj->t", r.x, hand_energy_matrix(p), r.x)
    assert np.all(np.diff(E) <= 1e-12 * E[0])  # never increases
    assert E[-1] < E[0]
    assert abs(r.energy_audit) < 1e-8
    np.testing.assert_array_equal(r.V, 0.0)
    assert r.indices.J_P_net == pytest.approx(0.0, abs=1e-12 * r.E0)
    # the state and int_0^T E dt against the matrix exponential and Van Loan's integral
    np.testing.assert_allclose(r.x[-1], sla.expm(p.A * T) @ x0, atol=1e-9 * np.abs(x0).max())
    W = hand_energy_matrix(p)
    assert r.indices.J_D == pytest.approx(x0 @ van_loan_integral(p.A, W, T) @ x0, rel=1e-8)
    # copper loss = int qdot' C qdot dt = E0 - E(T)
    Cx = np.zeros_like(W)
    Cx[p.n_q :, p.n_q :] = p.C
    assert r.indices.J_R == pytest.approx(x0 @ van_loan_integral(p.A, Cx, T) @ x0, rel=1e-8)
    assert r.indices.J_R == pytest.approx(r.E0 - r.E_end, rel=1e-8)


# ---- closed loop, unsaturated: simulation vs Lyapunov vs LQR theory ---------------


def hand_index_matrices(p, Kgain, Q, R):
    """x0' X x0 for J, J_D, J_P(net) of V = -K x, each from a Lyapunov equation built here."""
    n = p.n_q
    Acl = p.A - p.B @ Kgain
    Sx = np.hstack([np.zeros((p.n_motors, n)), np.eye(p.n_motors)[:, :] @ p.shaft_speed])  # omega = Sx x
    Vx = -Kgain
    Ix = (Vx - K_B * Sx) / R_A  # current i = (V - K_B omega) / R_a
    forms = {
        "J": 0.5 * (Q + Kgain.T @ R @ Kgain),
        "J_D": hand_energy_matrix(p),
        "J_P": 0.5 * (Vx.T @ Ix + Ix.T @ Vx),
    }
    return {k: sla.solve_continuous_lyapunov(Acl.T, -W) for k, W in forms.items()}


UNSAT_CASES = {
    "proof_mass": lambda: assemble(beam(2), [ProofMass(2, MOTOR)]),
    "reaction_wheel": lambda: assemble(beam(2), [ReactionWheel(2, MOTOR)]),
    "two_proof_masses": lambda: assemble(beam(2), [ProofMass(1, MOTOR), ProofMass(2, MOTOR)]),
}


@pytest.mark.parametrize("case", list(UNSAT_CASES))
def test_unsaturated_simulation_matches_lyapunov_and_lqr_theory(case):
    p = UNSAT_CASES[case]()
    d = lqr(p.A, p.B)
    x0 = modal_initial_state(p, 1)
    r = simulate(p, d, x0, V_max=np.inf, energy_tol=1e-10, power_split=False)
    assert r.saturated_time_any == 0.0
    assert abs(r.energy_audit) < 1e-8
    ly = lyapunov_indices(p, d.K, x0, d.Q, d.R)
    for sim, key in ((r.indices.J, "J"), (r.indices.J_P_net, "J_P"), (r.indices.J_D, "J_D"), (r.indices.J_R, "J_R")):
        assert sim == pytest.approx(ly[key], rel=1e-6), key
    # independent: python-control's Riccati solution, and Lyapunov equations built in this test
    Kc, Sc, _ = control.lqr(p.A, p.B, 1e4 * np.eye(p.n_states), np.eye(p.n_motors))
    assert r.indices.J == pytest.approx(0.5 * x0 @ Sc @ x0, rel=1e-6)
    X = hand_index_matrices(p, Kc, 1e4 * np.eye(p.n_states), np.eye(p.n_motors))
    assert r.indices.J == pytest.approx(x0 @ X["J"] @ x0, rel=1e-6)
    assert r.indices.J_D == pytest.approx(x0 @ X["J_D"] @ x0, rel=1e-6)
    assert r.indices.J_P_net == pytest.approx(x0 @ X["J_P"] @ x0, rel=1e-6)


def test_unsaturated_states_follow_closed_loop_exponential():
    p = UNSAT_CASES["two_proof_masses"]()
    d = lqr(p.A, p.B)
    x0 = modal_initial_state(p, "all")
    T = 1.0
    r = simulate(p, d, x0, V_max=np.inf, t_max=T, t_record=T, out_dt=0.05)
    Acl = p.A - p.B @ d.K
    for t, x in zip(r.t[::4], r.x[::4]):
        np.testing.assert_allclose(x, sla.expm(Acl * t) @ x0, atol=1e-9 * np.abs(x0).max())
    np.testing.assert_allclose(r.V, -(r.x @ d.K.T), atol=1e-9 * np.abs(r.V).max())
    i = (r.V - K_B * (r.x[:, p.n_q :] @ p.shaft_speed.T)) / R_A
    np.testing.assert_allclose(r.current, i, atol=1e-9 * np.abs(i).max())


# ---- closed loop, saturated --------------------------------------------------------


def saturating_case():
    p = assemble(beam(2), [ProofMass(2, MOTOR)])
    return p, lqr(p.A, p.B), modal_initial_state(p, "all", energy=100.0)


def test_saturated_energy_audit_and_limits():
    p, d, x0 = saturating_case()
    r = simulate(p, d, x0)
    assert r.saturated_time_any > 0
    assert np.all(np.abs(r.V) <= 100.0 * (1 + 1e-12))
    assert r.peak_command.max() > 100.0
    assert abs(r.energy_audit) < 1e-8
    # the saturated loop cannot beat the optimal (unsaturated) cost
    assert r.indices.J > 0.5 * x0 @ d.S @ x0


@pytest.mark.slow
def test_saturated_exact_agrees_with_radau():
    p, d, x0 = saturating_case()
    T = 0.5
    ex = simulate(p, d, x0, "exact", t_max=T)
    ra = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), t_max=T)
    assert ex.saturated_time_any > 0.1
    assert ex.ended_by == ra.ended_by == "time_limit"
    assert ex.saturated_time_any == pytest.approx(ra.saturated_time_any, rel=1e-5)
    for key in ("J", "J_P_net", "J_D", "J_R"):
        assert getattr(ex.indices, key) == pytest.approx(getattr(ra.indices, key), rel=1e-6), key
    assert ex.indices.J_P_drawn == pytest.approx(ra.indices.J_P_drawn, rel=1e-6)
    assert ex.indices.J_P_abs == pytest.approx(ra.indices.J_P_abs, rel=1e-6)
    np.testing.assert_allclose(ex.x[-1], ra.x[-1], atol=1e-6 * np.abs(x0).max())
    assert abs(ex.energy_audit) < 1e-8 and abs(ra.energy_audit) < 1e-8


# ---- RK2 ---------------------------------------------------------------------------


def tiny_case():
    p = assemble(beam(1), [ProofMass(1, MOTOR)])
    d = lqr(p.A, p.B)
    return p, d, modal_initial_state(p, 1)


@pytest.mark.parametrize("V_max", [np.inf, 30.0])
def test_rk2_converges_at_second_order(V_max):
    p, d, x0 = tiny_case()
    T = 0.5
    lam_max = max(np.abs(np.linalg.eigvals(p.A - p.B @ d.K)).max(), np.abs(np.linalg.eigvals(p.A)).max())
    ref = simulate(p, d, x0, t_max=T, V_max=V_max, energy_tol=1e-12)
    if np.isinf(V_max):
        np.testing.assert_allclose(ref.x[-1], sla.expm((p.A - p.B @ d.K) * T) @ x0, atol=1e-10 * np.abs(x0).max())
    else:
        assert ref.saturated_time_any > 0.1
    errs, jerrs = [], []
    for N in (6000, 12000):
        dt = T / N
        assert dt < 2 / lam_max  # inside the stability limit
        r = simulate(p, d, x0, "rk2", RK2Options(step=dt), t_max=T, V_max=V_max, energy_tol=1e-12)
        assert r.t[-1] == pytest.approx(T)
        errs.append(np.abs(r.x[-1] - ref.x[-1]).max() / np.abs(ref.x[-1]).max())
        jerrs.append(abs(r.indices.J_D / ref.indices.J_D - 1))
    assert 3.5 < errs[0] / errs[1] < 4.5, errs
    assert jerrs[0] / jerrs[1] > 3.5, jerrs
    assert errs[1] < 1e-6 and jerrs[1] < 1e-7


def test_rk2_step_above_stability_limit_raises():
    p, d, x0 = tiny_case()
    lam_max = max(np.abs(np.linalg.eigvals(p.A - p.B @ d.K)).max(), np.abs(np.linalg.eigvals(p.A)).max())
    with pytest.raises(ValueError, match="options.step: RK2 is unstable"):
        simulate(p, d, x0, "rk2", {"step": 3.0 / lam_max}, t_max=0.1)
    with pytest.raises(ValueError, match="options.step: required by method 'rk2'"):
        simulate(p, d, x0, "rk2", t_max=0.1)  # no step given


# ---- modal initial conditions --------------------------------------------------------


@pytest.mark.parametrize("kind", ["bare", "proof_mass", "reaction_wheel"])
def test_modal_initial_state_energy_velocity_sign(kind):
    b = beam(4)
    acts = {"bare": [], "proof_mass": [ProofMass(k, MOTOR) for k in (2, 3, 4)],
            "reaction_wheel": [ReactionWheel(k, MOTOR) for k in (2, 3, 4)]}[kind]
    p = assemble(b, acts)
    n = p.n_q
    tip = p.index("beam.y4")
    beam_idx = [p.index(f"beam.{s}{k}") for k in range(1, 5) for s in ("y", "beta")]
    for mode in (1, 2, 3):
        x0 = modal_initial_state(p, mode)
        q = x0[:n]
        assert 0.5 * q @ p.K @ q == pytest.approx(100.0, rel=1e-12)
        np.testing.assert_array_equal(x0[n:], 0.0)
        assert q[tip] > 0
        np.testing.assert_array_equal(np.delete(q, beam_idx), 0.0)  # actuators locked
        # it is an eigenvector of the locked structure
        Mb, Kb = p.M[np.ix_(beam_idx, beam_idx)], p.K[np.ix_(beam_idx, beam_idx)]
        qb = q[beam_idx]
        lam = (qb @ Kb @ qb) / (qb @ Mb @ qb)
        np.testing.assert_allclose(Kb @ qb, lam * Mb @ qb, atol=1e-8 * np.abs(Kb @ qb).max())
    # all 8 modes, 20 J each: per-mode strain energy by projection on the locked modes
    x0 = modal_initial_state(p, "all")
    q = x0[:n][beam_idx]
    Mb, Kb = p.M[np.ix_(beam_idx, beam_idx)], p.K[np.ix_(beam_idx, beam_idx)]
    w2, phi = sla.eigh(Kb, Mb)
    c = phi.T @ Mb @ q
    np.testing.assert_allclose(0.5 * w2 * c**2, 20.0, rtol=1e-9)
    assert 0.5 * q @ Kb @ q == pytest.approx(20.0 * 8, rel=1e-12)
    # a custom energy
    x0 = modal_initial_state(p, [1, 3], energy=[5.0, 7.0])
    assert 0.5 * x0[:n] @ p.K @ x0[:n] == pytest.approx(12.0, rel=1e-12)


def test_first_mode_20J_tip_deflection_is_the_studys_0089m():
    """Sec. 6.2: a first-mode shape with 20 J of strain energy has a 0.089 m tip deflection.

    For a uniform cantilever int phi^2 dx = L phi(L)^2 / 4, so U = EI (beta L)^4 w_tip^2 / (8 L^3).
    """
    p = assemble(beam(4), [])
    x0 = modal_initial_state(p, 1, energy=20.0)
    tip = p.tip_row @ x0[: p.n_q]
    analytic = math.sqrt(8 * L**3 * 20.0 / (EI * 1.8751040687**4))
    assert tip == pytest.approx(analytic, rel=2e-3)  # 4 elements
    assert tip == pytest.approx(0.089, rel=0.01)
    fine = assemble(beam(40), [])
    tip40 = fine.tip_row @ modal_initial_state(fine, 1, energy=20.0)[: fine.n_q]
    assert tip40 == pytest.approx(analytic, rel=1e-6)
