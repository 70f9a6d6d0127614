"""The electrical indices as forms of the motor outputs ``y = [V; i]``, against independent
truth: the quadratic forms they replace, a 40-digit Taylor integration of the exact flow,
and the energy balance of a 206-state saturated run (electrical energy drawn = change of
mechanical energy + copper loss, the beam being undamped)."""

import mpmath as mp
import numpy as np
import pytest

from flexdamp.actuators import ProofMass
from flexdamp.control import lqr
from flexdamp.metrics import output_forms, quadratic_forms
from flexdamp.plant import assemble
from flexdamp.simulate import ClosedLoop, modal_initial_state, simulate
from flexdamp.simulate.exact.regions import RegionCache
from flexdamp.structure import Beam

from support import MOTOR, study_proof_masses


def test_output_forms_are_the_quadratic_forms():
    p, d, _ = study_proof_masses()
    n, m = p.n_states, p.n_motors
    W = quadratic_forms(p, d.Q, d.R)
    G = ClosedLoop(p, d.K, d.Q, d.R).current_matrix  # i = G [x; V]
    Y = np.vstack([np.hstack([np.zeros((m, n)), np.eye(m)]), G])  # y = [V; i] = Y w
    S = output_forms(p)
    assert set(S) == {"J_P", "J_R"} | {f"P{k}" for k in range(m)}
    for name, Sf in S.items():
        np.testing.assert_allclose(Sf, Sf.T)
        np.testing.assert_allclose(Y.T @ Sf @ Y, W[name], rtol=0, atol=1e-14 * np.abs(W[name]).max())


@pytest.fixture(scope="module")
def beam_206():
    """50 elements, three proof masses: the benchmark's large model (206 states)."""
    p = assemble(Beam(20.16, 1.339e7, 34.3, 50), [ProofMass(k, MOTOR) for k in (25, 38, 50)])
    d = lqr(p.A, p.B, 1e4, 1.0)
    return p, d, modal_initial_state(p, "1,2,3,4,5,6,7,8")


def _reference(region, z, tau, Vrow, Irow, R_a, panels=1, terms=45):
    """``int V_k i_k`` and ``int R_a i^2`` over ``[0, tau]`` from ``z``, in ``panels`` equal panels:
    on each, the flow's Taylor series (``terms`` terms, enough for ``||Ahat|| tau / panels``)
    and 20-point Gauss-Legendre, all in 40 digits."""
    mp.mp.dps = 40
    A = mp.matrix(region.Ahat.tolist())
    h = mp.mpf(tau) / panels
    Vm, Im = mp.matrix(Vrow.tolist()), mp.matrix(Irow.tolist())
    m = Vrow.shape[0]
    P, JR = [mp.mpf(0)] * m, mp.mpf(0)
    z0 = mp.matrix(z.tolist())
    for _ in range(panels):
        a = [z0]
        for k in range(terms):
            a.append(A * a[-1] * (h / (k + 1)))
        for s, w in zip(*np.polynomial.legendre.leggauss(20)):
            t, zt, pw = mp.mpf((s + 1) / 2), a[0].copy(), mp.mpf(1)
            for ak in a[1:]:
                pw *= t
                zt += ak * pw
            V, i = Vm * zt, Im * zt
            P = [P[k] + mp.mpf(w / 2) * V[k] * i[k] for k in range(m)]
            JR += mp.mpf(w / 2) * sum(mp.mpf(float(R_a[k])) * i[k] ** 2 for k in range(m))
        z0 = a[0].copy()
        for ak in a[1:]:
            z0 += ak
    return np.array([float(x * h) for x in P]), float(JR * h)


@pytest.mark.slow
@pytest.mark.parametrize("pattern", [(0, 0, 0), (1, 0, -1)])
def test_power_integrals_from_nodes_keep_the_small_current(beam_206, pattern):
    # a state decayed for 10^4 steps: the currents are then small differences of large terms
    p, d, x0 = beam_206
    loop = ClosedLoop(p, d.K, d.Q, d.R)
    names = ["J", "J_D", "J_R"] + [f"P{k}" for k in range(3)]
    forms = {k: loop.forms[k] for k in names}
    h = 0.01 / 4096  # the base step of the saturated run (theta ~ 0.9)
    cache = RegionCache(p.A, p.B, d.K, loop.V_max, forms, loop.current_matrix, h, 16,
                        outputs={k: S for k, S in output_forms(p).items() if k in forms})
    lin = cache[(0, 0, 0)]
    z = np.linalg.matrix_power(lin.flow.phi(0), 10_000) @ np.append(x0, 1.0)
    region = cache[pattern]
    assert region.integrals.uses_nodes(0)
    m = 3
    V, i = region.probe[region.layout.voltage], region.probe[region.layout.current]
    P_ref, JR_ref = _reference(region, z, h, V, i, p.R_a)
    got = region.integrals.step(0, z)
    np.testing.assert_allclose(got[3:6], P_ref, rtol=1e-8)
    np.testing.assert_allclose(got[2], JR_ref, rtol=1e-8)
    # the block path the same per step (to the rounding of a small current: BLAS sums differ)
    totals, rows = region.integrals.block(0, np.vstack([z, z]), per_row=True)
    np.testing.assert_allclose(rows[0, 3:6], got[3:6], rtol=1e-9)
    np.testing.assert_allclose(totals, 2 * got, rtol=1e-9)


def test_saturated_run_of_206_states_balances_its_energy(beam_206):
    """Electrical energy in = change of mechanical energy + copper loss (undamped beam); with
    ``z' X z`` for the currents this balance was off by 2.4e-8 of E0 after 0.02 s."""
    p, d, x0 = beam_206
    r = simulate(p, d, x0, power_split=False, t_max=0.02)
    assert r.n_switches > 10 and r.saturated_time_any > 0.01
    assert abs(r.energy_audit) < 1e-9


@pytest.mark.slow
def test_composite_panels_against_40_digit_truth():
    """A step longer than one Gauss rule reaches (large models): 2 and 4 panels, each with the
    rule, against the 40-digit flow, at a decayed state of an 86-state model."""
    p = assemble(Beam(20.16, 1.339e7, 34.3, 20), [ProofMass(k, MOTOR) for k in (10, 15, 20)])
    d = lqr(p.A, p.B, 1e4, 1.0)
    loop = ClosedLoop(p, d.K, d.Q, d.R)
    names = ["J", "J_D", "J_R"] + [f"P{k}" for k in range(3)]
    forms = {k: loop.forms[k] for k in names}
    outputs = {k: S for k, S in output_forms(p).items() if k in forms}
    probe = RegionCache(p.A, p.B, d.K, loop.V_max, forms, loop.current_matrix, 1.0, 16, outputs=outputs)
    h = 3.0 / probe[(1, 0, -1)].balanced_norm  # level 0: one rule (theta 3); level -1: 2 panels, -2: 4
    cache = RegionCache(p.A, p.B, d.K, loop.V_max, forms, loop.current_matrix, h, 16, outputs=outputs)
    x0 = modal_initial_state(p, "1,2,3,4,5,6,7,8")
    z = np.linalg.matrix_power(cache[(0, 0, 0)].flow.phi(0), 3000) @ np.append(x0, 1.0)
    region = cache[(1, 0, -1)]
    assert not region.small and region.integrals.coarsest_node_level == -2 and region.integrals.uses_nodes(-2)
    m = 3
    for j, panels in ((-1, 2), (-2, 4)):
        assert region.integrals.node_rows(j)[0].shape[0] == panels * 16 * 2 * m
        V, i = region.probe[region.layout.voltage], region.probe[region.layout.current]
        P_ref, JR_ref = _reference(region, z, h * 2.0**-j, V, i, p.R_a, panels=panels, terms=70)
        got = region.integrals.step(j, z)
        np.testing.assert_allclose(got[3:6], P_ref, rtol=1e-8)
        np.testing.assert_allclose(got[2], JR_ref, rtol=1e-8)
