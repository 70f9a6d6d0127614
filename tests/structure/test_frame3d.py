"""The 3-D frame beam against analytic truth: clamped-free rod frequencies in torsion and axial motion
(converging with elements), the planar model in each bending plane, and the element's rigid-body modes."""

import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.structure import (
    Beam,
    Beam3D,
    cantilever_frequencies,
    frame_element_mass,
    frame_element_stiffness,
)
from flexdamp.structure.frame3d import FAMILIES

L, EI, RHO = 20.16, 1.339e7, 34.3
EA, GJ, RHO_P = 5.47e7, 2.02e6, 16.8


def clamped_family(beam, family):
    """Frequencies (rad/s) of one motion of the clamped beam, by direct elimination of node 0."""
    M, K = beam.free_free_matrices()
    dofs = [("u", "y", "z", "phi", "beta", "gamma").index(d) for d in FAMILIES[family]]
    idx = [6 * k + d for k in range(1, beam.n_nodes) for d in dofs]
    lam = sla.eigh(K[np.ix_(idx, idx)], M[np.ix_(idx, idx)], eigvals_only=True)
    return np.sqrt(lam)


@pytest.mark.parametrize("family,stiff,inertia", [("torsion", GJ, RHO_P), ("axial", EA, RHO)])
def test_rod_frequencies_converge_to_the_analytic_cantilever(family, stiff, inertia):
    exact = cantilever_frequencies(stiff, inertia, L, 3)
    errs = []
    for n in (4, 8, 16, 32):
        w = clamped_family(Beam3D(L, EI, RHO, EA, GJ, RHO_P, n_elements=n), family)[:3]
        errs.append(np.abs(w / exact - 1))
    errs = np.array(errs)
    assert np.all(errs[-1] < 3e-3)  # 32 elements: the first three within 0.3 %
    assert np.all(errs[1:, 0] < errs[:-1, 0] / 3.5)  # linear elements, consistent mass: error ~ h^2
    assert np.all(errs > 0)  # consistent mass is an upper bound


def test_each_bending_plane_is_the_planar_model():
    b3 = Beam3D(L, EI, RHO, EA, GJ, RHO_P, EI_z=2 * EI, n_elements=5)
    Mp, Kp = Beam(L, EI, RHO, 5).free_free_matrices()
    Mz, Kz = Beam(L, 2 * EI, RHO, 5).free_free_matrices()
    M, K = b3.free_free_matrices()
    y = [6 * k + d for k in range(6) for d in (1, 4)]
    z = [6 * k + d for k in range(6) for d in (2, 5)]
    assert np.array_equal(M[np.ix_(y, y)], Mp) and np.array_equal(K[np.ix_(y, y)], Kp)
    assert np.array_equal(M[np.ix_(z, z)], Mz) and np.array_equal(K[np.ix_(z, z)], Kz)
    # and the planes do not couple to each other or to torsion/axial
    other = np.setdiff1d(np.arange(36), y)
    assert not np.any(M[np.ix_(y, other)]) and not np.any(K[np.ix_(y, other)])
    # the clamped bending frequencies of the planar model (which tests/structure/test_beam.py checks
    # against the Euler-Bernoulli roots), plane by plane
    wy = clamped_family(b3, "bending_y")
    wz = clamped_family(b3, "bending_z")
    np.testing.assert_allclose(wz, np.sqrt(2) * wy, rtol=1e-12)


def test_cantilever_bending_first_frequency_against_euler_bernoulli():
    w = clamped_family(Beam3D(L, EI, RHO, EA, GJ, RHO_P, n_elements=16), "bending_z")[0]
    exact = 1.8751040687**2 * np.sqrt(EI / (RHO * L**4))
    assert w == pytest.approx(exact, rel=1e-6)


def test_element_symmetric_psd_with_six_rigid_body_modes():
    h = 1.3
    K = frame_element_stiffness(EA, GJ, EI, 1.7 * EI, h)
    M = frame_element_mass(RHO, RHO_P, h)
    assert np.array_equal(K, K.T) and np.array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0
    lam = np.linalg.eigvalsh(K)
    assert lam.min() > -1e-9 * lam.max()
    assert np.sum(lam < 1e-9 * lam.max()) == 6
    # the six rigid motions: three translations, and rotations about x, y, z (rotation vector (phi, -gamma, beta))
    rigid = np.zeros((12, 6))
    for node, x in ((0, 0.0), (1, h)):
        o = 6 * node
        rigid[o + 0, 0] = rigid[o + 1, 1] = rigid[o + 2, 2] = 1.0
        rigid[o + 3, 3] = 1.0  # about x: torsion
        rigid[o + 2, 4], rigid[o + 5, 4] = -x, -1.0  # about +y: z = -theta x, gamma = -theta
        rigid[o + 1, 5], rigid[o + 4, 5] = x, 1.0  # about +z: y = theta x, beta = theta
    assert np.abs(K @ rigid).max() < 1e-9 * np.abs(K).max()


def test_free_free_beam_has_six_rigid_body_modes():
    M, K = Beam3D(L, EI, RHO, EA, GJ, RHO_P, n_elements=4).free_free_matrices()
    w = np.sqrt(np.clip(sla.eigh(K, M, eigvals_only=True), 0, None))
    assert np.sum(w < 1e-4 * w.max()) == 6 and w[6] > 1.0


def test_bad_inputs_name_the_field():
    with pytest.raises(ValueError, match="GJ"):
        Beam3D(L, EI, RHO, EA, -1.0, RHO_P)
    with pytest.raises(ValueError, match="EI_z"):
        Beam3D(L, EI, RHO, EA, GJ, RHO_P, EI_z=(1.0, 2.0), n_elements=4)
