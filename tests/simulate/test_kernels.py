"""The kernels, compiled (numba, optional) and NumPy's, against independent truth: a saturated run
with the compiled ones is the run with NumPy's, to rounding; without numba the engine loads NumPy's."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import quad

from flexdamp.simulate import simulate
from flexdamp.simulate.exact import kernels
from support import study_proof_masses

needs_numba = pytest.mark.skipif(not kernels.ENABLED, reason="numba not installed (the kernels are optional)")

RNG = np.random.default_rng(7)


@pytest.fixture(params=[pytest.param("compiled", marks=needs_numba), "numpy"])
def ks(request):
    """Each set of routines: the one the engine loaded (the compiled one, here) and NumPy's."""
    return kernels if request.param == "compiled" else kernels.NUMPY


def _indices(r):
    i = r.indices
    return np.array([i.J, i.J_P_net, i.J_P_drawn, i.J_P_abs, i.J_D, i.J_R])


@needs_numba
def test_saturated_run_is_the_same_without_the_kernels():
    p, d, x0 = study_proof_masses()
    fast = simulate(p, d, x0, t_max=1.0)
    assert kernels.COMPILED
    with kernels.numpy_only():
        assert not kernels.COMPILED and kernels.poly_first_exit is kernels.NUMPY.poly_first_exit
        slow = simulate(p, d, x0, t_max=1.0)
    assert kernels.COMPILED and kernels.poly_first_exit is not kernels.NUMPY.poly_first_exit
    assert fast.n_switches == slow.n_switches > 50
    np.testing.assert_array_equal(fast.t, slow.t)
    np.testing.assert_allclose(_indices(fast), _indices(slow), rtol=1e-11)
    np.testing.assert_allclose(fast.x, slow.x, rtol=0, atol=1e-11 * np.abs(slow.x).max())
    assert abs(fast.energy_audit) < 1e-10


def test_without_numba_the_engine_loads_the_numpy_routines():
    code = "\n".join([
        "import sys; sys.modules['numba'] = None",  # as if numba were not installed
        "from flexdamp.simulate import simulate",
        "from flexdamp.simulate.exact import kernels",
        "from support import study_proof_masses",
        "r = simulate(*study_proof_masses(), t_max=0.2)",
        "assert not kernels.ENABLED and not kernels.COMPILED",
        "assert all(getattr(kernels, k) is getattr(kernels.NUMPY, k) for k in kernels.NAMES)",
        "assert r.n_switches > 10, r.n_switches",
    ])
    path = os.pathsep.join([str(Path(__file__).resolve().parents[1]), *sys.path])
    env = {**os.environ, "PYTHONPATH": path}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert run.returncode == 0, run.stderr


def test_poly_first_exit_against_every_sub_step(ks):
    # a polynomial command crossing its upper bound: brute force at every sub-step end
    for _ in range(20):
        cmd = RNG.normal(size=(12, 3)) / np.arange(1, 13)[:, None] ** 2
        lo, hi = np.full(3, -np.inf), np.abs(cmd[0]) + RNG.uniform(0.01, 0.5, 3)
        units = int(RNG.integers(50, 5000))
        s = np.arange(1, units + 1) / units
        vals = np.polynomial.polynomial.polyval(s, cmd).T  # (units, m)
        out = np.nonzero(((vals < lo) | (vals > hi)).any(axis=1))[0]
        expect = int(out[0]) + 1 if out.size else units
        # (the sampled search could miss an excursion narrower than its samples; these
        # polynomials are smooth over [0, 1])
        assert ks.poly_first_exit(np.ascontiguousarray(cmd), lo, hi, units, 32) == expect


def test_hermite_checks_against_the_hermite_formula(ks):
    m, tau = 3, 1e-3
    for _ in range(50):
        PR = RNG.normal(size=(9, 2 * m)) * [1, 1, 1, 300, 300, 300]
        lo, hi = -np.full(m, 1.5), np.full(m, 1.5)
        x = np.array([0.25, 0.5, 0.75, 1.0])
        H = np.stack([2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x, -2 * x**3 + 3 * x**2, x**3 - x**2], axis=1)
        bad = []
        for s in range(8):
            g = np.array([PR[s, :m], tau * PR[s, m:], PR[s + 1, :m], tau * PR[s + 1, m:]])
            v = H @ g
            bad.append(bool(((v < lo) | (v > hi)).any()))
        expect = bad.index(True) if any(bad) else -1
        assert ks.hermite_first_exit(PR, m, tau, lo, hi) == expect
        assert (ks.hermite_first_sample(PR[0], PR[1], m, tau, lo, hi, 4) < 0) == (not bad[0])
        assert ks.hermite_stays(PR[0], PR[1], m, tau, lo, hi) == (not bad[0])


def test_series_kernels_against_expm_and_quadrature(ks):
    n1, m = 9, 2
    A = RNG.normal(size=(n1, n1))
    A[-1] = 0.0  # an augmented affine system
    z = RNG.normal(size=n1)
    tau = 0.7 / np.abs(A).sum(axis=0).max()
    K1 = 21
    S = np.empty((K1, n1, n1))
    S[0] = np.eye(n1)
    for k in range(1, K1):
        S[k] = A @ S[k - 1] / k
    cmdT = np.ascontiguousarray(RNG.normal(size=(n1, m)))
    a, cmd = ks.series_coeffs(S, z, tau, K1, cmdT)
    sig = np.array([0.0, 0.3, 1.0])
    Z = ks.poly_states(a, sig)
    for sg, row in zip(sig, Z):
        np.testing.assert_allclose(row, sla.expm(A * tau * sg) @ z, rtol=1e-13, atol=1e-13 * np.abs(z).max())
    np.testing.assert_allclose(cmd, a @ cmdT, rtol=1e-14)
    CT = np.ascontiguousarray(RNG.normal(size=(n1, 4)))
    W = RNG.normal(size=(2, 4, 4))
    W = W + W.transpose(0, 2, 1)
    got = ks.series_forms(a, CT, W, 0.6, tau)
    for f in range(2):
        def integrand(s):
            c = (sla.expm(A * s) @ z) @ CT
            return c @ W[f] @ c
        ref = quad(integrand, 0.0, 0.6 * tau, epsabs=0, epsrel=1e-13)[0]
        assert got[f] == pytest.approx(ref, rel=1e-11)


def test_block_and_packed_kernels_against_numpy(ks):
    n1 = 7
    P = sla.expm(RNG.normal(size=(n1, n1)) * 0.1)
    z = RNG.normal(size=n1)
    PT = np.ascontiguousarray(np.stack([np.linalg.matrix_power(P, 2**k).T for k in range(5)]))
    Z = ks.block_states(z, PT, 19)
    for k in (0, 1, 7, 19):
        np.testing.assert_allclose(Z[k], np.linalg.matrix_power(P, k) @ z, rtol=1e-12, atol=1e-14)
    iu = np.triu_indices(n1)
    w = np.where(iu[0] == iu[1], 1.0, 2.0)
    X = RNG.normal(size=(n1, n1))
    X = X + X.T
    assert ks.packed_outer(z) @ X[iu] == pytest.approx(z @ X @ z, rel=1e-13)
    assert ks.gram_packed(Z) @ X[iu] == pytest.approx(np.einsum("ri,ij,rj->", Z, X, Z), rel=1e-12)
    np.testing.assert_array_equal(ks.gram_packed(Z), (Z.T @ Z)[iu] * w)
    WE = X @ X.T
    np.testing.assert_allclose(ks.row_energies(Z, WE[:5, :5].copy(), 5),
                               np.einsum("ri,ij,rj->r", Z[:, :5], WE[:5, :5], Z[:, :5]), rtol=1e-13)
