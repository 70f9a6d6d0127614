"""The Taylor piece that closes in on a switch, against independent truth: the matrix
exponential (state, first exit), the region's exact integral matrices (indices), an
analytic positive part, and a dense quadrature of the motor power along the exact flow."""

import math

import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.actuators import ProofMass
from flexdamp.control import lqr
from flexdamp.plant import assemble
from flexdamp.simulate import ClosedLoop, modal_initial_state, simulate
from flexdamp.simulate.exact.switch import region_bounds
from flexdamp.simulate.exact.regions import RegionCache
from flexdamp.simulate.exact.taylor import (MAX_THETA, TaylorPiece, positive_integral, positive_integrals,
                                           row_powers, terms_for)

from flexdamp.structure import Beam

from support import MOTOR, study_proof_masses


@pytest.fixture(scope="module")
def setting():
    p, d, x0 = study_proof_masses()
    loop = ClosedLoop(p, d.K, d.Q, d.R, S=d.S)
    forms = {k: loop.forms[k] for k in ("J", "J_D", "J_R", "P0", "P1", "P2")}
    h = 1e-4
    cache = RegionCache(p.A, p.B, d.K, loop.V_max, forms, loop.current_matrix, h, 16)
    return p, loop, cache, np.append(x0, 1.0), h


@pytest.mark.parametrize("pattern", [(0, 0, 0), (1, 0, -1), (1, 1, 1)])
def test_state_and_integrals_match_the_exponential(setting, pattern):
    p, loop, cache, z, h = setting
    region = cache[pattern]
    j = math.ceil(math.log2(region.balanced_norm * h / MAX_THETA))  # the coarsest level a piece may span
    piece = TaylorPiece(region, z, h * 2.0**-j)
    for sigma, level in ((1.0, j), (0.5, j + 1), (0.25, j + 2)):
        ref = sla.expm(region.Ahat * h * 2.0**-level) @ z
        np.testing.assert_allclose(piece.states(np.array([sigma]))[0], ref, rtol=1e-12, atol=1e-13 * np.abs(z).max())
        np.testing.assert_allclose(piece.integrals(sigma), region.integrals.step(level, z), rtol=1e-11)


def test_first_exit_is_the_first_sub_step_outside(setting):
    p, loop, cache, z, h = setting
    region = cache[(0, 0, 0)]
    m = p.n_motors
    tau = 0.5 / region.balanced_norm
    units = 1000
    Phi = sla.expm(region.Ahat * tau / units)
    # the command along the exact flow, sub-step by sub-step
    zk, cmd = z.copy(), []
    for _ in range(units):
        zk = Phi @ zk
        cmd.append(region.probe[region.layout.command] @ zk)
    cmd = np.array(cmd)
    piece = TaylorPiece(region, z, tau)
    for k in (3, 200, 731, 999):  # a limit crossed first at sub-step k
        mot = int(np.argmax(np.abs(cmd[k] - cmd[0])))
        lo, hi = np.full(m, -np.inf), np.full(m, np.inf)
        level = 0.5 * (cmd[k - 1, mot] + cmd[k, mot])
        rising = cmd[k, mot] > cmd[k - 1, mot]
        outside = cmd[:, mot] > level if rising else cmd[:, mot] < level
        first = int(np.argmax(outside)) + 1  # 1-based sub-step
        (hi if rising else lo)[mot] = level
        assert piece.first_exit((lo, hi), units) == first
    assert piece.first_exit(region_bounds(np.zeros(m), np.full(m, 1e9), np.ones(m, bool)), units) == units


def test_terms_meet_the_truncation_bound():
    for theta in (1e-3, 0.1, 0.5, 1.0, 2.0):
        K = terms_for(theta)
        bound = lambda k: theta ** (k + 1) / math.factorial(k + 1) * math.exp(theta)  # noqa: E731
        assert bound(K) <= 1e-17 < bound(K - 1)


def test_positive_integral_is_analytic():
    # p(x) = -(x - 0.2)(x - 0.5)(x - 0.9): positive below 0.2 and between 0.5 and 0.9
    c = -np.polynomial.polynomial.polyfromroots([0.2, 0.5, 0.9])
    P = np.polynomial.polynomial.polyint(c)
    val = lambda x: np.polynomial.polynomial.polyval(x, P)  # noqa: E731
    exact = (val(0.2) - val(0.0)) + (val(0.9) - val(0.5))
    assert positive_integral(c, 1.0) == pytest.approx(exact, rel=1e-13)
    assert positive_integral(c, 0.7) == pytest.approx((val(0.2) - val(0.0)) + (val(0.7) - val(0.5)), rel=1e-13)
    assert positive_integral(-c, 1.0) == pytest.approx((val(0.2) - val(0.5)) + (val(0.9) - val(1.0)), rel=1e-13)
    assert positive_integral(np.array([2.0, 1.0]), 0.5) == pytest.approx(2 * 0.5 + 0.5**2 / 2, rel=1e-15)
    assert positive_integral(np.array([-2.0, 1.0]), 1.0) == 0.0


def test_power_split_matches_a_dense_quadrature(setting):
    p, loop, cache, z, h = setting
    region = cache[(1, 0, -1)]
    m = p.n_motors
    tau = MAX_THETA / region.balanced_norm
    # move the state so that motor k's current crosses zero at sigma = 0.2, 0.4, 0.6 of the piece
    current = region.probe[region.layout.current]
    rows = np.array([current[k] @ sla.expm(region.Ahat * s * tau) for k, s in enumerate((0.2, 0.4, 0.6))])
    D = np.vstack([rows[:, :-1].T, np.zeros(m)])  # directions that keep z[-1] = 1
    z = z - D @ np.linalg.solve(rows @ D, rows @ z)
    piece = TaylorPiece(region, z, tau)
    sigma = 0.8
    totals = piece.integrals(sigma)[3:6]
    # as the engine splits a piece (PowerSplit.add_powers): the powers over [0, 1], scaled to sigma
    drawn = sigma * tau * positive_integrals(piece.powers(sigma), 1.0)
    returned = totals - drawn
    s = np.linspace(0.0, sigma * tau, 20001)
    V = lambda zz: zz @ region.probe[region.layout.voltage].T  # noqa: E731
    i = lambda zz: zz @ region.probe[region.layout.current].T  # noqa: E731
    # the power on a fine grid along the exact flow (repeated exact small steps)
    Phi = sla.expm(region.Ahat * (s[1] - s[0]))
    zk, P = z.copy(), []
    for _ in s:
        P.append(V(zk) * i(zk))
        zk = Phi @ zk
    P = np.array(P)
    ref_drawn = np.trapezoid(np.maximum(P, 0.0), s, axis=0)
    ref_total = np.trapezoid(P, s, axis=0)
    scale = np.trapezoid(np.abs(P), s, axis=0)
    assert np.all(np.abs(totals - ref_total) <= 1e-7 * scale)
    assert np.all(np.abs(drawn - ref_drawn) <= 1e-7 * scale)
    assert np.all((ref_drawn > 1e-3 * scale) & (ref_total - ref_drawn < -1e-3 * scale))  # the power changes sign
    np.testing.assert_allclose(drawn + returned, totals, rtol=1e-14)
    assert (drawn >= 0).all() and (returned <= 1e-15 * scale).all()


@pytest.mark.parametrize("theta", [MAX_THETA, 4.5])  # the kept series A^k / k!, and a longer piece's own
def test_row_powers_are_the_pieces_powers_and_their_split_the_dense_quadratures(setting, theta):
    # the split's short steps take every row's power polynomial at once (row_powers): the same
    # polynomials as one TaylorPiece per row, and (scaled to sigma) the dense quadrature above
    p, loop, cache, z, h = setting
    region = cache[(1, 0, -1)]
    tau = theta / region.balanced_norm
    rng = np.random.default_rng(3)
    Z = z + np.hstack([rng.normal(scale=0.3 * np.abs(z[:-1]).max(), size=(5, z.size - 1)), np.zeros((5, 1))])
    batch = row_powers(region, Z, tau)
    for row, got in zip(Z, batch):
        want = TaylorPiece(region, row, tau).powers()
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    # the sigma-scaled polynomial over [0, 1] integrates to the unscaled one over [0, sigma]
    piece = TaylorPiece(region, Z[0], tau)
    for c, c_scaled in zip(piece.powers(), piece.powers(0.8)):
        assert 0.8 * positive_integral(c_scaled, 1.0) == pytest.approx(positive_integral(c, 0.8), rel=1e-12)


@pytest.mark.slow
def test_a_run_whose_switches_are_all_taylor_pieces_agrees_with_radau():
    # a base step short enough for the series: every failed step is closed in on by one piece
    p = assemble(Beam(20.16, 1.339e7, 34.3, 8), [ProofMass(k, MOTOR) for k in (4, 6, 8)])
    d = lqr(p.A, p.B, 1e4, 1.0)
    x0 = modal_initial_state(p, "1,2,3,4,5,6,7,8")
    loop = ClosedLoop(p, d.K, d.Q, d.R, S=d.S)
    dt = 0.5 / loop.fastest_rate / 4
    cache = RegionCache(p.A, p.B, d.K, loop.V_max, loop.forms, loop.current_matrix, dt, 16)
    assert max(cache[pat].balanced_norm for pat in ((0, 0, 0), (1, 1, 1), (-1, 0, 1))) * dt <= MAX_THETA
    T = 0.05
    ex = simulate(p, d, x0, options={"switch_step": dt}, t_max=T)
    ra = simulate(p, d, x0, "radau", {"rtol": 1e-10}, t_max=T)
    assert ex.n_switches > 10
    for key in ("J", "J_P_net", "J_D", "J_R", "J_P_drawn", "J_P_abs"):
        assert getattr(ex.indices, key) == pytest.approx(getattr(ra.indices, key), rel=1e-7), key
    np.testing.assert_allclose(ex.x[-1], ra.x[-1], atol=1e-7 * np.abs(x0).max())
    assert abs(ex.energy_audit) < 1e-10
