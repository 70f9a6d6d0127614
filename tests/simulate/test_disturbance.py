"""External disturbances in a run (impulse, step, band-limited noise) against independent truth:
scipy.signal's impulse response, the closed-form step response, the exact (matrix-exponential)
discretisation of the held noise, a second integrator with saturation, a Monte Carlo ensemble
against the Lyapunov RMS, and the H2 norm against the integral of |G|^2 over frequency."""

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as ss
from support import MOTOR

from flexdamp.actuators import ProofMass
from flexdamp.control import lqr
from flexdamp.plant import (
    assemble,
    disturbance_matrix,
    frequency_response,
    impulse_state,
    white_noise_rms,
)
from flexdamp.simulate import Disturbance, simulate
from flexdamp.structure import Beam

P = assemble(Beam(20.16, 1.339e7, 34.3, 2), [ProofMass(2, MOTOR)])
DESIGN = lqr(P.A, P.B, 1e4, 1.0)
ACL = P.A - P.B @ DESIGN.K
TIP = np.concatenate([P.tip_row, np.zeros(P.n_q)])
REST = np.zeros(P.n_states)


def _tip(run):
    return run.x @ TIP


def test_impulse_state_is_the_limit_of_a_short_pulse():
    # the derivation: a pulse I / tau over tau from rest ends at int_0^tau e^{A s} ds E I / tau -> E I
    d = P.disturbance_input(1, "moment")
    E = disturbance_matrix(P, d)[:, 0]
    n = P.n_states
    M = np.block([[P.A, E[:, None]], [np.zeros((1, n + 1))]])

    def after(tau):  # Van Loan: the input integral over the pulse
        return sla.expm(M * tau)[:n, n] * 2.5 / tau

    # the error is O(|lambda| tau), lambda the motor pole (1.3e4 1/s); Richardson removes its first order
    limit = 2 * after(5e-9) - after(1e-8)
    np.testing.assert_allclose(limit, impulse_state(P, d, 2.5), rtol=0, atol=1e-7 * np.abs(limit).max())
    assert np.all(impulse_state(P, d, 2.5)[: P.n_q] == 0)  # positions do not jump


@pytest.mark.parametrize("node, load", [("tip", "force"), (1, "moment")])
def test_impulse_run_equals_scipy_impulse_response(node, load):
    dist = Disturbance("impulse", node, load, amplitude=3.0)
    run = simulate(P, DESIGN, REST, disturbance=dist, V_max=np.inf, t_max=1.0, t_record=1.0, out_dt=0.01)
    E = disturbance_matrix(P, P.disturbance_input(node, load))
    _, y = ss.impulse((ACL, E, TIP[None], np.zeros((1, 1))), T=run.t)
    np.testing.assert_allclose(_tip(run), 3.0 * y, rtol=0, atol=1e-8 * np.abs(y).max() * 3.0)
    assert abs(run.energy_audit) < 1e-9


def _step_closed_form(t, w0):
    """``x(t) = A^-1 (e^{A t} - I) e w0`` of ``x' = A x + e w0`` from rest."""
    e = disturbance_matrix(P, P.tip_row)[:, 0] * w0
    return np.array([np.linalg.solve(ACL, sla.expm(ACL * s) @ e - e) for s in t])


@pytest.mark.parametrize("method, options, tol", [("radau", {"rtol": 1e-7}, 2e-5), ("rk2", {"step": 5e-5}, 1e-3)])
def test_step_run_equals_the_closed_form(method, options, tol):
    run = simulate(P, DESIGN, REST, method, options, disturbance=Disturbance("step", amplitude=50.0),
                   V_max=np.inf, t_max=0.12, out_dt=0.01)
    exact = _step_closed_form(run.t, 50.0)
    scale = np.abs(exact).max(axis=0)  # per state
    np.testing.assert_allclose(run.x / scale, exact / scale, rtol=0, atol=tol)
    assert run.ended_by == "time_limit" and run.t_end == pytest.approx(0.12) and not run.tail_added
    # the energy balance closes with the disturbance's work (no E0: the run starts from rest)
    assert run.E0 == 0 and run.disturbance_work > 0 and abs(run.energy_audit) < 10 * tol
    # a constant force's work is the force times its point's displacement
    assert run.disturbance_work == pytest.approx(50.0 * _tip(run)[-1], rel=10 * tol)


@pytest.mark.slow
def test_saturated_step_agrees_between_radau_and_rk2():
    dist = Disturbance("step", amplitude=200.0)
    a = simulate(P, DESIGN, REST, "radau", {"rtol": 1e-9}, disturbance=dist, V_max=4.0, t_max=0.2)
    b = simulate(P, DESIGN, REST, "rk2", {"step": 2.5e-5}, disturbance=dist, V_max=4.0, t_max=0.2)
    assert a.saturated_time_any > 0.05  # the motor sits at its limit for a while
    assert b.indices.J == pytest.approx(a.indices.J, rel=1e-4)
    assert b.disturbance_work == pytest.approx(a.disturbance_work, rel=1e-4)
    np.testing.assert_allclose(_tip(b), _tip(a), rtol=0, atol=1e-4 * np.abs(_tip(a)).max())
    assert abs(a.energy_audit) < 1e-7


def _held_noise_steps(hold, plant=P, Acl=ACL):
    """``Phi, Gamma`` of ``x' = A x + e w`` with ``w`` constant over ``hold`` (exact: Van Loan)."""
    n = plant.n_states
    e = disturbance_matrix(plant, plant.tip_row)
    Z = sla.expm(np.block([[Acl, e], [np.zeros((1, n + 1))]]) * hold)
    return Z[:n, :n], Z[:n, n]


def test_noise_run_equals_the_exact_discretisation_of_its_held_values():
    dist = Disturbance("noise", amplitude=40.0, bandwidth=25.0, seed=3)
    run = simulate(P, DESIGN, REST, "radau", {"rtol": 1e-7}, disturbance=dist, V_max=np.inf, t_max=0.1, out_dt=0.02)
    w = dist.forcing(P, 0.1).values  # the realisation the run saw (the same seed)
    Phi, Gam = _held_noise_steps(dist.hold)
    x, ref = REST.copy(), [REST.copy()]
    for k in range(len(run.t) - 1):
        x = Phi @ x + Gam * w[k]
        ref.append(x)
    ref = np.array(ref)
    scale = np.abs(ref).max(axis=0)
    np.testing.assert_allclose(run.x / scale, ref / scale, rtol=0, atol=1e-5)
    # the same seed, the same run; another seed, another
    assert np.array_equal(dist.forcing(P, 0.2).values, Disturbance("noise", amplitude=40.0, bandwidth=25.0,
                                                                      seed=3).forcing(P, 0.2).values)
    assert not np.array_equal(w, Disturbance("noise", amplitude=40.0, bandwidth=25.0).forcing(P, 0.2).values)


def test_held_noise_rms_agrees_with_lyapunov_monte_carlo():
    # N independent realisations of the run's own noise (held values of std sigma over
    # 1 / (2 B) s), propagated exactly to a time T where the start is forgotten: the sample
    # variance of the tip over the ensemble estimates c X c' with A X + X A' + e W e' = 0,
    # W = sigma^2 / (2 B). With N Gaussian samples its relative standard deviation is sqrt(2 / N);
    # the tolerance is 4.5 of those (a false alarm about once in 10^5 runs). The held noise's
    # spectrum falls off as sinc^2(pi f / (2 B)): at the tip's dominant mode (0.8 Hz, B = 20 Hz)
    # that biases the variance by ~1e-3, well inside. A 5 % damped beam forgets its start soon.
    sigma, B, N = 30.0, 20.0, 4000
    plant = assemble(Beam(20.16, 1.339e7, 34.3, 2), [ProofMass(2, MOTOR)], structural_damping=0.05)
    K = lqr(plant.A, plant.B, 1e4, 1.0).K
    Acl = plant.A - plant.B @ K
    dist = Disturbance("noise", amplitude=sigma, bandwidth=B)
    slowest = -np.max(np.linalg.eigvals(Acl).real)
    T = 6.0 / slowest  # e^{-2 slowest T} = 6e-6 of the variance still missing
    steps = int(np.ceil(T / dist.hold))
    Phi, Gam = _held_noise_steps(dist.hold, plant, Acl)
    W = sigma * np.random.default_rng(7).standard_normal((steps, N))  # each column: one realisation
    X = np.zeros((plant.n_states, N))
    for k in range(steps):
        X = Phi @ X + np.outer(Gam, W[k])
    var = np.var(np.concatenate([plant.tip_row, np.zeros(plant.n_q)]) @ X, ddof=1)
    rms = white_noise_rms(plant, plant.tip_row, dist.intensity, K=K)
    assert var / rms**2 == pytest.approx(1.0, abs=4.5 * np.sqrt(2.0 / N))


def test_h2_norm_is_the_integral_of_the_squared_frequency_response():
    # ||G||_2^2 = (1/pi) int_0^inf |G(j w)|^2 dw (Parseval), on a grid dense around each mode
    from flexdamp.plant import frequency_grid

    f = frequency_grid([ACL], 1e-4, 1e4, 40_000)
    G = frequency_response(P, 2 * np.pi * f, P.tip_row, K=DESIGN.K)
    h2 = np.sqrt(np.trapezoid(np.abs(G) ** 2, 2 * np.pi * f) / np.pi)
    assert h2 == pytest.approx(white_noise_rms(P, P.tip_row, 1.0, K=DESIGN.K), rel=2e-3)


def test_exact_engine_refuses_an_external_input_and_bad_disturbances_name_their_field():
    with pytest.raises(ValueError, match=r"^method: a step disturbance needs a method that integrates"):
        simulate(P, DESIGN, REST, disturbance=Disturbance("step"))
    for kw, field in [({"kind": "gust"}, "disturbance"), ({"kind": "step", "amplitude": 0.0}, "disturbance.amplitude"),
                      ({"kind": "noise", "amplitude": -1.0}, "disturbance.amplitude"),
                      ({"kind": "noise", "bandwidth": 0.0}, "disturbance.bandwidth"),
                      ({"kind": "step", "load": "torque"}, "disturbance.load"),
                      ({"kind": "noise", "seed": -1}, "disturbance.seed")]:
        with pytest.raises(ValueError, match=rf"^{field}: "):
            Disturbance(**kw)
    with pytest.raises(ValueError, match=r"^disturbance.node: "):
        simulate(P, DESIGN, REST, disturbance=Disturbance("impulse", node=7))


def test_step_under_a_compensator_equals_the_closed_form_of_its_loop():
    """A step on the LQG loop ``z = [x; xhat]``: the force acts on the plant's rows only (the
    estimator sees it through the sensors), ``z(t) = A_z^-1 (e^{A_z t} - I) [e; 0] w0`` from rest;
    the energy balance closes with the disturbance's work."""
    from flexdamp.control import lqg
    from flexdamp.plant.sensors import location_sensors

    comp = lqg(P, DESIGN, location_sensors(P), 1.0, voltage_noise=1e-2)
    run = simulate(P, comp, REST, "radau", {"rtol": 1e-7}, disturbance=Disturbance("step", amplitude=50.0),
                   V_max=np.inf, t_max=0.12, out_dt=0.01, J_weights=(DESIGN.Q, DESIGN.R))
    Az = comp.closed_loop_matrix(P)
    e = np.concatenate([disturbance_matrix(P, P.tip_row)[:, 0] * 50.0, np.zeros(comp.n_c)])
    exact = np.array([np.linalg.solve(Az, sla.expm(Az * s) @ e - e) for s in run.t])
    z = np.hstack([run.x, run.compensator_x])
    scale = np.maximum(np.abs(exact).max(axis=0), 1e-12)
    np.testing.assert_allclose(z / scale, exact / scale, rtol=0, atol=2e-5)
    assert run.disturbance_work == pytest.approx(50.0 * _tip(run)[-1], rel=1e-4)
    assert abs(run.energy_audit) < 1e-4
