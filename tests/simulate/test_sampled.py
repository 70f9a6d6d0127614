"""The sampled (digital) controller: its zero-order hold against python-control's c2d and SciPy's
cont2discrete, its exact hold integrals against quadrature, and its convergence to the continuous
loop as the rate grows."""

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.signal import cont2discrete

from flexdamp.actuators import ProofMass
from flexdamp.control import lqr
from flexdamp.metrics import quadratic_forms
from flexdamp.plant import assemble, modal_initial_state
from flexdamp.simulate import simulate
from flexdamp.simulate.sampled import hold_integrals, zoh
from flexdamp.structure import Beam
from support import MOTOR


def _small():
    p = assemble(Beam(20.16, 1.339e7, 34.3, 2), [ProofMass(k, MOTOR) for k in (1, 2)])
    return p, lqr(p.A, p.B, 1e4, 1.0)


def test_zoh_against_cont2discrete():
    p, _ = _small()
    h = 0.004
    Phi, Gam = zoh(p.A, p.B, h)
    Ad, Bd, *_ = cont2discrete((p.A, p.B, np.eye(p.n_states), np.zeros((p.n_states, p.n_motors))), h, "zoh")
    np.testing.assert_allclose(Phi, Ad, atol=1e-10)
    np.testing.assert_allclose(Gam, Bd, atol=1e-10 * np.abs(Gam).max())


@pytest.mark.slow  # importing python-control takes seconds
def test_zoh_against_python_control_c2d():
    control = pytest.importorskip("control")
    p, _ = _small()
    h = 0.004
    Phi, Gam = zoh(p.A, p.B, h)
    sysd = control.c2d(control.ss(p.A, p.B, np.eye(p.n_states), 0), h, method="zoh")
    np.testing.assert_allclose(Phi, sysd.A, atol=1e-10)
    np.testing.assert_allclose(Gam, sysd.B, atol=1e-10 * np.abs(Gam).max())


def test_hold_integrals_against_quadrature():
    """X(h) = int_0^h e^{F't} W e^{Ft} dt over a hold 50x longer than the motor's time constant
    (the doubling path), against composite Gauss-Legendre on a graded grid."""
    p, d = _small()
    h = 0.004
    forms = quadratic_forms(p, d.Q, d.R)
    names = ["J", "J_D", "J_P", "J_R"]
    E, X = hold_integrals(p.A, p.B, [forms[k] for k in names], h)
    n, m = p.n_states, p.n_motors
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = p.A, p.B
    np.testing.assert_allclose(E, sla.expm(F * h), atol=1e-12)
    # graded cells: the motor pole (|lambda| ~ 1e4 1/s) decays within the first 1e-3 s
    edges = np.concatenate([[0.0], np.geomspace(1e-6, h, 40)])
    g, wts = np.polynomial.legendre.leggauss(10)
    w0 = np.concatenate([modal_initial_state(p, "mode1"), [3.0, -2.0]])
    totals = dict.fromkeys(names, 0.0)
    for a, b in zip(edges[:-1], edges[1:]):
        for gi, wi in zip(g, wts):
            w = sla.expm(F * (0.5 * (b - a) * gi + 0.5 * (a + b))) @ w0
            for name in names:
                totals[name] += 0.5 * (b - a) * wi * (w @ forms[name] @ w)
    for name, Xk in zip(names, X):
        assert w0 @ Xk @ w0 == pytest.approx(totals[name], rel=1e-8, abs=1e-12), name


@pytest.mark.slow
@pytest.mark.parametrize("delay", [False, True])
def test_fast_sampling_approaches_the_continuous_loop(delay):
    p, d = _small()
    x0 = modal_initial_state(p, "mode1", energy=100.0)
    kw = dict(t_max=5.0, J_weights=(d.Q, d.R))
    cont = simulate(p, d, x0, **kw)
    fast = simulate(p, d, x0, sample_rate=2000.0, delay=delay, **kw)
    slow = simulate(p, d, x0, sample_rate=500.0, delay=delay, **kw)
    assert fast.integrator == "sampled" and fast.tail_added and cont.tail_added
    assert abs(fast.energy_audit) < 1e-9
    for k in ("J", "J_D", "J_P_net"):
        a, b, c = getattr(fast.indices, k), getattr(cont.indices, k), getattr(slow.indices, k)
        assert abs(a / b - 1) < 5e-3, k
        assert abs(a / b - 1) < abs(c / b - 1) + 1e-9, k  # closer at the higher rate


def test_sampled_needs_a_full_state_gain():
    from flexdamp.control import dvf

    p, _ = _small()
    with pytest.raises(ValueError, match="^sample_rate: a sampled controller needs a full-state gain"):
        simulate(p, dvf(p, 0.1), modal_initial_state(p, "mode1"), sample_rate=100.0)
    with pytest.raises(ValueError, match="^delay: "):
        simulate(p, np.zeros((2, p.n_states)), modal_initial_state(p, "mode1"), delay=True)


def test_discrete_lyapunov_is_the_series_sum_on_a_badly_scaled_map():
    """``sum_k (M')^k X M^k`` summed term by term (an independent truth), for a stable map whose states
    differ in scale by 1e4 (volts beside metres, as the delayed sample map)."""
    from flexdamp.simulate.sampled import discrete_lyapunov

    rng = np.random.default_rng(7)
    M0 = rng.standard_normal((5, 5))
    M0 *= 0.9 / np.abs(np.linalg.eigvals(M0)).max()
    D = np.diag([1e-2, 1.0, 1e2, 1.0, 1e2])
    M = D @ M0 @ np.linalg.inv(D)
    X = np.diag([1.0, 2.0, 0.0, 1.0, 3.0])
    Y, T = np.zeros_like(X), X.copy()
    for _ in range(2000):
        Y += T
        T = M.T @ T @ M
    np.testing.assert_allclose(discrete_lyapunov(M, X), Y, rtol=1e-9, atol=1e-12 * np.abs(Y).max())
