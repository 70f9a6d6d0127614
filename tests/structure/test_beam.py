"""Beam finite elements against analytic cantilever theory and numerical quadrature.

Truths used here: the Bernoulli-Euler cantilever roots ``beta_n L``; the root of the
tip-mass cantilever's transcendental frequency equation (scipy brentq); Gauss-Legendre
quadrature of the Hermite interpolants; rigid-body kinematics of the free beam.
"""

import math
from functools import lru_cache

import numpy as np
import pytest
from numpy.polynomial.legendre import leggauss
from scipy.optimize import brentq

from flexdamp.actuators import DCMotor, ProofMass
from flexdamp.plant import assemble
from flexdamp.structure import (Beam, bending_cantilever_frequencies, element_mass, element_stiffness,
                                hermite_shape_functions, normal_modes)

L, EI, RHO = 20.16, 1.339e7, 34.3
BETA_L = np.array([1.8751040687119611, 4.6940911329741745, 7.8547574382376126, 10.995540734875467])
MOTOR = DCMotor(0.4237, 0.4237, 2.3)


def analytic_omega(beta_l, length=L, EI=EI, rho=RHO):
    return np.asarray(beta_l) ** 2 * math.sqrt(EI / (rho * length**4))


@lru_cache(maxsize=None)
def clamped_omega(n_elements, length=L, EI=EI, rho=RHO):
    """Cantilever frequencies straight from the free-free matrices, root DOFs removed."""
    M, K = Beam(length, EI, rho, n_elements).free_free_matrices()
    return normal_modes(M[2:, 2:], K[2:, 2:]).omega


# ---- cantilever frequencies ------------------------------------------------------


def test_tabulated_roots_solve_the_cantilever_equation():
    # the reference values themselves: roots of 1 + cos(b) cosh(b) = 0
    f = lambda b: 1 + math.cos(b) * math.cosh(b)
    roots = [brentq(f, lo, hi, xtol=1e-14) for lo, hi in ((1, 3), (4, 6), (7, 9), (10, 12))]
    np.testing.assert_allclose(roots, BETA_L, rtol=1e-12)


def test_cantilever_frequencies_match_analytic():
    # discretisation error of the cubic element grows like (beta_n h)^4: looser for higher modes
    omega = clamped_omega(40)
    np.testing.assert_allclose(omega[:2], analytic_omega(BETA_L[:2]), rtol=1e-6)
    np.testing.assert_allclose(omega[2:4], analytic_omega(BETA_L[2:4]), rtol=1e-5)
    omega = clamped_omega(80)
    np.testing.assert_allclose(omega[:4], analytic_omega(BETA_L), rtol=1e-6)


def test_bending_cantilever_frequencies_are_the_continuum_the_elements_converge_to():
    # the package's closed form against the 80-element model and this file's tabulated roots (checked above)
    np.testing.assert_allclose(bending_cantilever_frequencies(EI, RHO, L, 4), clamped_omega(80)[:4], rtol=1e-6)
    np.testing.assert_allclose(bending_cantilever_frequencies(EI, 2 * RHO, L, 2), analytic_omega(BETA_L[:2], rho=2 * RHO),
                               rtol=1e-13)
    with pytest.raises(ValueError, match="n: must be an integer in 1..4"):
        bending_cantilever_frequencies(EI, RHO, L, 5)


@pytest.mark.parametrize("mode", [0, 1, 2, 3])
def test_cantilever_frequency_converges_from_above(mode):
    exact = analytic_omega(BETA_L[mode])
    ns = [n for n in range(1, 41) if 2 * n > mode]  # enough DOFs for the mode to exist
    errs = np.array([clamped_omega(n)[mode] / exact - 1 for n in ns])
    # consistent-mass Rayleigh-Ritz: every estimate is an upper bound (up to round-off, ~1e-8) ...
    assert np.all(errs > -2e-8)
    # ... that falls monotonically as elements are added, while above the round-off floor
    resolved = errs > 1e-7
    assert np.all(np.diff(errs[resolved]) < 0), errs
    if mode == 0:
        assert errs[-1] < 1e-6  # 40 elements
    # h^4 convergence of the frequency error for the cubic element when h halves
    n0 = 5 if mode == 0 else 10
    e1, e2, e3 = (clamped_omega(n)[mode] / exact - 1 for n in (n0, 2 * n0, 4 * n0))
    assert 12 < e1 / e2 < 17 and 12 < e2 / e3 < 17


def test_plant_locked_modes_of_bare_beam_are_the_cantilever():
    plant = assemble(Beam(L, EI, RHO, 80), [])
    np.testing.assert_allclose(plant.locked_modes().omega[:4], analytic_omega(BETA_L), rtol=1e-6)
    np.testing.assert_allclose(plant.modes().frequencies_hz[:4], analytic_omega(BETA_L) / (2 * np.pi), rtol=1e-6)


def test_mode_shapes_mass_normalised():
    beam = Beam(L, EI, RHO, 6)
    M, K = beam.free_free_matrices()
    modes = normal_modes(M[2:, 2:], K[2:, 2:])
    np.testing.assert_allclose(modes.shapes.T @ M[2:, 2:] @ modes.shapes, np.eye(12), atol=1e-10)
    np.testing.assert_allclose(modes.shapes.T @ K[2:, 2:] @ modes.shapes, np.diag(modes.omega**2), rtol=1e-9,
                               atol=1e-9 * modes.omega[-1] ** 2)


def _tip_mass_roots(mu, count):
    """Roots of 1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0, mu = Mt / (rho L)."""
    f = lambda b: 1 + math.cos(b) * math.cosh(b) + mu * b * (math.cos(b) * math.sinh(b) - math.sin(b) * math.cosh(b))
    grid = np.linspace(0.05, 14.0, 4000)
    vals = np.array([f(b) for b in grid])
    brackets = np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0][:count]
    assert len(brackets) == count
    return np.array([brentq(f, grid[i], grid[i + 1], xtol=1e-14) for i in brackets])


@pytest.mark.parametrize("Mt", [20.0, 0.5 * RHO * L, 2.0 * RHO * L])
def test_tip_mass_cantilever_via_locked_proof_mass(Mt):
    b = _tip_mass_roots(Mt / (RHO * L), 3)
    beam = Beam(L, EI, RHO, 60)
    pm = ProofMass(60, MOTOR, stator_mass=0.25 * Mt, stator_inertia=0.0, secondary_mass=0.75 * Mt,
                   secondary_inertia=0.0)
    omega = assemble(beam, [pm]).locked_modes().omega
    np.testing.assert_allclose(omega[:3], analytic_omega(b), rtol=1e-6)


def test_tip_mass_cantilever_via_mass_matrix():
    Mt = 0.7 * RHO * L
    b = _tip_mass_roots(Mt / (RHO * L), 3)
    plant = assemble(Beam(L, EI, RHO, 60), [])
    M = plant.M.copy()
    M[plant.index("beam.y60"), plant.index("beam.y60")] += Mt
    omega = normal_modes(M, plant.K).omega
    np.testing.assert_allclose(omega[:3], analytic_omega(b), rtol=1e-6)


# ---- element matrices -----------------------------------------------------------


def test_shape_functions_reproduce_rigid_motions_and_cubics():
    h = 1.7
    s = np.linspace(0, 1, 11)
    Ls = hermite_shape_functions(s, h)
    assert Ls.shape == (11, 4)
    # rigid translation and rigid rotation about the left end (w = x, slope 1)
    np.testing.assert_allclose(Ls @ [1, 0, 1, 0], 1.0, atol=1e-14)
    np.testing.assert_allclose(Ls @ [0, 1, h, 1], s * h, atol=1e-14)
    # any cubic w(x) = a + b x + c x^2 + d x^3 is interpolated exactly from its end values and slopes
    a, bb, c, d = 0.3, -1.2, 0.7, 0.45
    w = lambda x: a + bb * x + c * x**2 + d * x**3
    dw = lambda x: bb + 2 * c * x + 3 * d * x**2
    np.testing.assert_allclose(Ls @ [w(0), dw(0), w(h), dw(h)], w(s * h), rtol=1e-13, atol=1e-13)
    # nodal interpolation property
    np.testing.assert_allclose(hermite_shape_functions(0.0, h), [1, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(hermite_shape_functions(1.0, h), [0, 0, 1, 0], atol=1e-15)


def _cubic_coeffs(h):
    """Polynomial coefficients (in s) of the engine's four shape functions, fitted exactly from 4 samples."""
    s = np.array([0.0, 1 / 3, 2 / 3, 1.0])
    vals = hermite_shape_functions(s, h)
    return [np.polyfit(s, vals[:, k], 3) for k in range(4)]


@pytest.mark.parametrize("h", [0.5, 1.0, 5.04])
def test_element_mass_equals_quadrature(h):
    rho = 34.3
    nodes, weights = leggauss(5)  # exact to degree 9; L L^T is degree 6
    s = 0.5 * (nodes + 1)
    Ls = hermite_shape_functions(s, h)
    M = rho * h * 0.5 * np.einsum("q,qi,qj->ij", weights, Ls, Ls)
    np.testing.assert_allclose(element_mass(rho, h), M, rtol=1e-13, atol=1e-13 * np.abs(M).max())


@pytest.mark.parametrize("h", [0.5, 1.0, 5.04])
def test_element_stiffness_equals_quadrature(h):
    EI_ = 1.339e7
    nodes, weights = leggauss(4)
    s = 0.5 * (nodes + 1)
    coeffs = _cubic_coeffs(h)
    # d^2/dx^2 = h^-2 d^2/ds^2, dx = h ds
    d2 = np.stack([np.polyval(np.polyder(c, 2), s) for c in coeffs], axis=1) / h**2
    K = EI_ * h * 0.5 * np.einsum("q,qi,qj->ij", weights, d2, d2)
    np.testing.assert_allclose(element_stiffness(EI_, h), K, rtol=1e-10, atol=1e-10 * np.abs(K).max())


def test_free_free_rigid_motions():
    beam = Beam(L, EI, RHO, 5)
    M, K = beam.free_free_matrices()
    x = beam.node_positions
    translation = np.zeros(M.shape[0])
    translation[0::2] = 1.0
    rotation = np.zeros(M.shape[0])
    rotation[0::2] = x
    rotation[1::2] = 1.0
    assert translation @ M @ translation == pytest.approx(RHO * L, rel=1e-13)
    assert beam.total_mass == pytest.approx(RHO * L, rel=1e-13)
    assert rotation @ M @ rotation == pytest.approx(RHO * L**3 / 3, rel=1e-12)  # inertia about the root
    np.testing.assert_allclose(K @ translation, 0, atol=1e-9 * np.abs(K).max())
    np.testing.assert_allclose(K @ rotation, 0, atol=1e-9 * np.abs(K).max() * L)


def test_free_free_matrices_are_assembled_once_and_handed_out_as_copies():
    beam = Beam(L, EI, RHO, 5)
    M, K = beam.free_free_matrices()
    M[0, 0], K[:] = -1.0, 0.0  # a caller's edits stay its own
    M2, K2 = beam.free_free_matrices()
    assert M2[0, 0] > 0 and np.abs(K2).max() > 0
    M3, K3 = Beam(L, EI, RHO, 5).free_free_matrices()  # a new, equal beam assembles its own
    np.testing.assert_array_equal(M2, M3)
    np.testing.assert_array_equal(K2, K3)
    assert Beam(L, EI, RHO, 5) == beam and hash(Beam(L, EI, RHO, 5)) == hash(beam)


def test_per_element_properties_assemble_like_separate_elements():
    EIs, rhos = (1e7, 2e7, 3e7), (30.0, 35.0, 40.0)
    beam = Beam(6.0, EIs, rhos, 3)
    M, K = beam.free_free_matrices()
    Me, Ke = np.zeros_like(M), np.zeros_like(K)
    for e in range(3):
        Me[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += element_mass(rhos[e], 2.0)
        Ke[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += element_stiffness(EIs[e], 2.0)
    np.testing.assert_allclose(M, Me, rtol=1e-14)
    np.testing.assert_allclose(K, Ke, rtol=1e-14)
    assert beam.total_mass == pytest.approx(2.0 * sum(rhos))


def test_deflection_interpolates_a_cubic_exactly():
    beam = Beam(L, EI, RHO, 4)
    w = lambda x: 0.01 * x**2 - 2e-4 * x**3
    dw = lambda x: 0.02 * x - 6e-4 * x**2
    x = beam.node_positions
    nodal = np.ravel(np.column_stack([w(x), dw(x)]))
    xs = np.linspace(0, L, 37)
    np.testing.assert_allclose(beam.deflection(nodal, xs), w(xs), rtol=1e-12, atol=1e-14)
