"""Deferred state forms (integrated once per region from Gram matrices) against composite
Gauss-Legendre quadrature of the exact flow (``expm``), an independent route to
``int_0^tau z(s)' M z(s) ds``."""

import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.simulate import ClosedLoop
from flexdamp.simulate.exact.gram import deferred_totals
from flexdamp.simulate.exact.regions import RegionCache

from support import study_proof_masses

RNG = np.random.default_rng(3)


def _quadrature(Ahat, M, tau, Z):
    """``sum_r int_0^tau z_r(s)' M z_r(s) ds``, ``z_r(s) = expm(Ahat s) z_r``: 8-point Gauss-Legendre
    on panels with ``||Ahat||_1 delta <= 1/2``."""
    panels = 2 ** int(np.ceil(np.log2(max(np.abs(Ahat).sum(axis=0).max() * tau / 0.5, 1))))
    delta = tau / panels
    x, w = np.polynomial.legendre.leggauss(8)
    step = sla.expm(Ahat * delta)
    at_nodes = [sla.expm(Ahat * delta * (xi + 1) / 2) for xi in x]
    total, Zk = 0.0, Z.copy()
    for _ in range(panels):
        for Pn, wi in zip(at_nodes, w):
            Y = Zk @ Pn.T
            total += wi / 2 * delta * np.einsum("ri,ij,rj->", Y, M, Y)
        Zk = Zk @ step.T
    return total


@pytest.mark.parametrize("pattern", [(0, 0, 0), (1, 0, -1)])
def test_deferred_totals_match_quadrature_of_the_flow(pattern):
    p, d, x0 = study_proof_masses()
    loop = ClosedLoop(p, d.K, d.Q, d.R)
    forms = {k: loop.forms[k] for k in ("J", "J_D", "J_R")}
    h = 1e-4
    cache = RegionCache(p.A, p.B, d.K, loop.V_max, forms, loop.current_matrix, h, 12)
    region = cache[pattern]
    z0 = np.append(x0, 1.0)
    # steps on three levels, one of them finer than the series level, from states along the flow
    levels = (-2, 0, region.series_level + 1)
    expect = np.zeros(len(forms))
    for j in levels:
        Z = np.array([sla.expm(region.Ahat * t) @ z0 for t in RNG.uniform(0, 0.01, 5)])
        region.grams.add(j, Z.T @ Z)
        tau = h * 2.0**-j
        for f, W in enumerate(region.forms.W):
            expect[f] += _quadrature(region.Ahat, region.L.T @ W @ region.L, tau, Z)
    got = deferred_totals(region)
    # J_R (the copper loss) as a state form is a small current from large terms: looser
    np.testing.assert_allclose(got[:2], expect[:2], rtol=1e-11)
    assert got[2] == pytest.approx(expect[2], rel=1e-10)
    np.testing.assert_array_equal(cache.deferred_totals(), got)  # what the engine adds (all state forms here)


def test_many_gram_additions_are_compensated():
    # a fixed fine step adds thousands of blocks to one level: past the first plain additions the
    # sum is compensated, so its error does not grow with their number (math.fsum: exact)
    import math

    p, d, _ = study_proof_masses()
    loop = ClosedLoop(p, d.K, d.Q, d.R)
    cache = RegionCache(p.A, p.B, d.K, loop.V_max, {"J": loop.forms["J"]}, loop.current_matrix, 1e-3, 12)
    region = cache[(0, 0, 0)]
    parts = RNG.uniform(0.0, 1.0, size=(20000, 3, 3)) * np.array([1.0, 1e-3, 1e3])
    for G in parts:
        region.grams.add(5, G)
    exact = np.array([[math.fsum(parts[:, i, j]) for j in range(3)] for i in range(3)])
    plain = np.zeros((3, 3))
    for G in parts:
        plain += G
    err, plain_err = np.abs(region.grams.by_level[5] - exact) / exact, np.abs(plain - exact) / exact
    assert err.max() < 4e-16 < plain_err.max()
