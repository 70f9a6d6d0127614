"""The bar-by-bar truss against independent truth: a bar's stiffness and mass against the analytic rod,
statically determinate trusses by the force method (method of joints and virtual work, no stiffness
matrix), the equivalent beam against the Timoshenko cantilever, the low modes against the
equivalent beam as the truss gets slender, and conservation of mass and energy."""

from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.structure import SpaceTruss, TrussBeam, TrussBeam3D, equivalent_beam
from flexdamp.structure.truss import (bar_mass, bar_stiffness, classify_modes, plate_rows,
                                      timoshenko_cantilever_frequencies)

R, H = 2 * 0.606 / np.sqrt(3), 1.12
EA_L = 2 * 1.339e7 / (3 * R**2)
RHO_M = EA_L / 7.5e7


def mini_mast(n=18, pattern="alternating", joint=11.8373):
    return SpaceTruss(n, H, R, EA_L, EA_L, EA_L, RHO_M, RHO_M, RHO_M, joint, pattern)


# ---- one bar ---------------------------------------------------------------------------------------
def test_a_bar_is_a_spring_along_its_axis_and_carries_its_mass_rigidly():
    a, b = np.array([0.3, -0.2, 0.5]), np.array([1.1, 0.7, -0.4])
    L = np.linalg.norm(b - a)
    e = (b - a) / L
    K = bar_stiffness(2.0e7, a, b)
    # stretching it by d along its axis takes EA/L d; moving an end across it takes nothing
    assert np.allclose(K @ np.r_[np.zeros(3), 1e-3 * e], 2.0e7 / L * 1e-3 * np.r_[-e, e])
    n = np.cross(e, [1.0, 0, 0])
    n /= np.linalg.norm(n)
    assert np.allclose(K @ np.r_[np.zeros(3), n], 0, atol=1e-6)
    # six rigid-body motions... a bar has five zero modes and one of stiffness 2 EA/L
    lam = np.linalg.eigvalsh(K)
    assert np.allclose(lam[:5], 0, atol=1e-6) and np.isclose(lam[5], 2 * 2.0e7 / L)
    # consistent mass: total mass in every direction, and the rigid rotation's kinetic energy m L^2 / 12
    m = 3.7
    Mb = bar_mass(m)
    for d in np.eye(3):
        assert np.isclose(np.r_[d, d] @ Mb @ np.r_[d, d], m)
    v = np.r_[-0.5 * L * n, 0.5 * L * n]  # angular velocity 1 about the centre
    assert np.isclose(0.5 * v @ Mb @ v, 0.5 * m * L**2 / 12)


def test_a_chain_of_bars_converges_to_the_analytic_rod():
    """A clamped-free rod of bars along an oblique line: (2j - 1) pi / (2 L) sqrt(EA / rho), consistent
    mass an upper bound, error falling as h^2."""
    EA, rho, L = 3.0e7, 0.8, 5.0
    e = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    exact = (2 * np.arange(1, 4) - 1) * np.pi / (2 * L) * np.sqrt(EA / rho)
    errs = []
    for n in (8, 16, 32):
        size = 3 * (n + 1)
        K, M = np.zeros((size, size)), np.zeros((size, size))
        for i in range(n):
            idx = np.arange(3 * i, 3 * i + 6)
            K[np.ix_(idx, idx)] += bar_stiffness(EA, i * L / n * e, (i + 1) * L / n * e)
            M[np.ix_(idx, idx)] += bar_mass(rho * L / n)
        # axial motion only (across the line a chain of bars is a mechanism)
        T = np.kron(np.eye(n + 1), e[:, None])[:, 1:]
        w = np.sqrt(sla.eigh(T[3:].T @ K[3:, 3:] @ T[3:], T[3:].T @ M[3:, 3:] @ T[3:], eigvals_only=True))[:3]
        errs.append(w / exact - 1)
    errs = np.array(errs)
    assert np.all(errs > 0) and np.all(errs[-1] < 3e-3)  # 32 bars: the first three within 0.3 %
    assert np.all(errs[1:, 0] < errs[:-1, 0] / 3.5)


# ---- statically determinate trusses: the force method ---------------------------------------------------
def force_method(truss: SpaceTruss, load: np.ndarray) -> np.ndarray:
    """Joint displacements (levels 1..n) of the clamped truss by the method of joints (equilibrium
    ``A N = f`` of every free joint, square for a determinate truss) and virtual work
    (``u = sum N n L / EA`` with ``n`` the forces of a unit load at each DOF): no stiffness matrix."""
    free = 9 * truss.n_bays
    A = np.zeros((free, len(truss.members)))
    flex = np.zeros(len(truss.members))
    for m, (kind, a, b) in enumerate(truss.members):
        pa, pb = truss.joint(*a), truss.joint(*b)
        L = np.linalg.norm(pb - pa)
        e = (pb - pa) / L
        flex[m] = L / truss.EA(kind)
        for (k, j), sign in ((a, 1.0), (b, -1.0)):  # a tension N pulls joint a toward b
            if k > 0:
                s = truss.dof(k, j)
                A[s.start - 9:s.stop - 9, m] += sign * e
    assert np.linalg.matrix_rank(A) == free == len(truss.members) - 3  # determinate (level 0's battens idle)
    idle = [m for m, (kind, a, _) in enumerate(truss.members) if kind == "batten" and a[0] == 0]
    keep = np.setdiff1d(np.arange(len(truss.members)), idle)
    Ak = A[:, keep]
    N = np.linalg.solve(Ak, -load)  # member forces balancing the applied joint loads
    unit = np.linalg.solve(Ak, -np.eye(free))  # forces under a unit load at each DOF
    return unit.T @ (flex[keep] * N)


def test_a_tripod_deflects_as_by_hand():
    """Three bars from the ground to an apex, vertical load P: each carries P / (3 cos a), and the apex
    sinks P L / (3 EA cos^2 a) (virtual work), against the stiffness matrix of the bars."""
    EA, P, r, h = 1.0e6, 500.0, 0.8, 1.5
    apex = np.array([h, 0.0, 0.0])
    feet = [np.array([0.0, r * np.cos(a), r * np.sin(a)]) for a in 2 * np.pi * np.arange(3) / 3]
    K = sum(bar_stiffness(EA, f, apex)[3:, 3:] for f in feet)
    L = np.hypot(h, r)
    cos_a = h / L
    u = np.linalg.solve(K, [-P, 0.0, 0.0])
    assert np.isclose(u[0], -P * L / (3 * EA * cos_a**2), rtol=1e-12)
    assert np.allclose(u[1:], 0, atol=1e-15)


@pytest.mark.parametrize("pattern", ["alternating", "helical"])
@pytest.mark.parametrize("n", [1, 18])
def test_the_mini_mast_deflects_as_the_force_method_says(pattern, n):
    truss = mini_mast(n, pattern)
    assert len(truss.members) - 3 == 9 * n  # nine members a bay, nine DOFs a bay: statically determinate
    rng = np.random.default_rng(3)
    f = np.zeros(9 * n)
    f[-9:] = rng.normal(size=9) * 1e3  # any load on the tip joints
    f[:9] += rng.normal(size=9) * 1e3
    _, K = truss.clamped_matrices()
    np.testing.assert_allclose(np.linalg.solve(K, f), force_method(truss, f), rtol=1e-9, atol=1e-15)


# ---- the equivalent beam ----------------------------------------------------------------------------
def test_the_equivalent_beam_has_the_closed_form_bending_axial_and_shear_constants():
    eq = equivalent_beam(mini_mast())
    # three longerons at R: EI = 3/2 EA_l R^2 (both planes, the section's symmetry), EA = 3 EA_l
    assert np.isclose(eq.EI_y, 1.5 * EA_L * R**2, rtol=1e-9) and np.isclose(eq.EI_z, eq.EI_y, rtol=1e-9)
    assert np.isclose(eq.EA, 3 * EA_L, rtol=1e-3)  # (diagonals add a little: 3e-4)
    assert eq.coupling < 1e-9  # whole periods of the alternating pattern: no cross responses
    assert np.isclose(eq.GA_y, eq.GA_z, rtol=1e-9)
    # shear by hand: each face's diagonal (length L_d over a batten b and a bay h) stretches by delta b / L_d
    # when the face slips by delta across the bay, and pushes back EA_d b^2 / L_d^3 delta across it: GA of a
    # face is EA_d b^2 h / L_d^3, and the three faces at 120 degrees add it with cos^2 summing to 3/2
    b = np.sqrt(3) * R
    L_d = np.hypot(b, H)
    assert np.isclose(eq.GA_y, 1.5 * EA_L * b**2 * H / L_d**3, rtol=1e-9)
    assert equivalent_beam(mini_mast(pattern="helical")).coupling > 0.1  # one handedness: twist under load


@pytest.mark.parametrize("pattern", ["alternating", "helical"])
@pytest.mark.parametrize("batten, diagonal", [(1.0, 1.0), (0.3, 2.0)])
def test_the_torsion_constant_is_the_statics_of_one_bay(pattern, batten, diagonal):
    """GJ by hand: a cut through a bay meets three longerons and three diagonals, equal by the threefold
    symmetry. Torque: each diagonal's horizontal part F_d b / L_d at the face's distance R/2 from the axis,
    so f_d = 2 L_d / (3 b R) per unit torque; no axial force: f_l = -f_d h / L_d. Battens, by a joint's
    equilibrium: the helical pattern turns both diagonals at a joint the same way (their pull, inward,
    is the battens' push: f_b = -f_d b / L_d); the alternating one meets the two diagonals of one face
    in opposite senses, cancelling (f_b = 0). Unit load: twist per bay = sum f^2 L / EA, so
    GJ = h / (3 sum f^2 L / EA) = 3 b^2 R^2 h / (4 (L_d^3 / EA_d + h^3 / EA_l [+ b^3 / EA_b]))."""
    truss = replace(mini_mast(pattern=pattern), batten_EA=batten * EA_L, diagonal_EA=diagonal * EA_L)
    b = np.sqrt(3) * R
    L_d = np.hypot(b, H)
    compliance = L_d**3 / truss.diagonal_EA + H**3 / truss.longeron_EA
    if pattern == "helical":
        compliance += b**3 / truss.batten_EA
    assert np.isclose(equivalent_beam(truss).GJ, 3 * b**2 * R**2 * H / (4 * compliance), rtol=1e-9)


@pytest.mark.parametrize("pattern", ["alternating", "helical"])
def test_tip_deflection_is_the_timoshenko_beams(pattern):
    """The 18-bay truss under a tip shear: V L^3 / (3 EI) + V L / GA with the equivalent beam's constants
    (found on cantilevers of 4 and 12 bays, not this one), where Euler-Bernoulli misses the shear."""
    truss = mini_mast(pattern=pattern)
    eq = equivalent_beam(truss)
    _, K = truss.clamped_matrices()
    f = np.zeros(K.shape[0])
    f[-9:] = truss.plate_map @ np.linalg.solve(truss.plate_map.T @ truss.plate_map, [0, 1.0, 0, 0, 0, 0])
    tip = truss.plate_fit() @ np.linalg.solve(K, f)[-9:]
    L = truss.length
    timoshenko = L**3 / (3 * eq.EI_y) + L / eq.GA_y
    bernoulli = L**3 / (3 * eq.EI_y)
    assert abs(tip[1] / timoshenko - 1) < 2e-4
    assert abs(tip[1] / bernoulli - 1) > 0.005  # shear: 1 % of the tip deflection on the Mini-Mast
    # the tip rotation is the bending's alone, V L^2 / (2 EI)
    assert np.isclose(tip[4], L**2 / (2 * eq.EI_y), rtol=2e-4)


def test_timoshenko_frequencies_reach_euler_bernoulli_and_converge():
    """Shear stiff and no rotary inertia: the Euler-Bernoulli roots; error falling as h^2."""
    EI, rho, L = 1.339e7, 34.3, 20.16
    beta = np.array([1.875104068711961, 4.694091132974175])
    eb = beta**2 * np.sqrt(EI / (rho * L**4))
    errs = np.array([np.abs(timoshenko_cantilever_frequencies(EI, 1e11, rho, 0.0, L, 2, n_elements=n) / eb - 1)
                     for n in (50, 100, 200)])  # GA L^2 / EI = 3e6: shear adds ~3e-7
    assert np.all(errs[-1] < 2e-5)
    assert np.all(errs[1:, 0] < errs[:-1, 0] / 3.5) and np.all(np.diff(errs[:, 1]) < 0)
    # shear flexibility and rotary inertia only lower them
    w = timoshenko_cantilever_frequencies(EI, 1e7, rho, 8.0, L, 2, n_elements=200)
    assert np.all(w < eb)


def test_low_modes_converge_to_the_equivalent_beams_as_the_truss_gets_slender():
    """The first two bending modes against the Timoshenko equivalent beam (shear, rotary inertia, and the
    tip level's half bay of mass), and against Euler-Bernoulli, whose miss shrinks with slenderness."""
    base = mini_mast()
    eq = equivalent_beam(base)
    beta = np.array([1.875104068711961, 4.694091132974175])
    eb_err, timo_err = [], []
    for n in (6, 12, 24):
        t = replace(base, n_bays=n)
        M, K = t.clamped_matrices()
        w = np.sqrt(sla.eigh(K, M, eigvals_only=True, subset_by_index=[0, 7]))
        modes = sla.eigh(K, M, subset_by_index=[0, 7])[1]
        cls = classify_modes(t, modes, M)
        bend = [w[i] for i, (f, _) in enumerate(cls) if f == "bending_y"][:2]
        L = t.length
        wt = timoshenko_cantilever_frequencies(eq.EI_y, eq.GA_y, eq.rho, eq.rho_rotary, L, 2,
                                               tip_mass=eq.rho * H / 2, tip_rotary=eq.rho_rotary * H / 2)
        timo_err.append(np.abs(np.array(bend) / wt - 1))
        eb_err.append(abs(bend[0] / (beta[0] ** 2 * np.sqrt(eq.EI_y / (eq.rho * L**4))) - 1))
    timo_err = np.array(timo_err)
    assert np.all(timo_err[1:] < 6e-3)  # 12 bays and more: the first two within 0.6 %
    # Euler-Bernoulli misses by the tip level's half bay of mass (and the shear): as 1 / n
    assert np.all(np.array(eb_err[1:]) < 0.55 * np.array(eb_err[:-1])) and eb_err[-1] < 0.05


# ---- conservation ------------------------------------------------------------------------------------
def test_mass_is_conserved_by_every_view_of_the_truss():
    truss = mini_mast(6)
    per_bay = 3 * (RHO_M * (truss.member_length("longeron") + truss.member_length("batten")
                            + truss.member_length("diagonal")) + truss.joint_mass)
    root = 3 * (RHO_M * truss.member_length("batten") + truss.joint_mass)
    assert np.isclose(truss.total_mass, 6 * per_bay + root)
    M, K = truss.free_free_matrices()
    for d in range(3):  # a rigid translation moves the whole mass and strains nothing
        v = np.zeros(M.shape[0])
        v[d::3] = 1.0
        assert np.isclose(v @ M @ v, truss.total_mass) and np.allclose(K @ v, 0, atol=1e-6)
    # six rigid-body modes free-free (the three battens of a level make it a triangle: no mechanism)
    lam = sla.eigh(K, M, eigvals_only=True)
    assert np.all(np.abs(lam[:6]) < 1e-6 * lam[6]) and lam[6] > 1.0
    # the rigid-plate views keep the mass: translations, and the polar inertia of the whole
    b3 = TrussBeam3D(truss)
    M3, K3 = b3.free_free_matrices()
    for d in (0, 1, 2):
        v = np.zeros(M3.shape[0])
        v[d::6] = 1.0
        assert np.isclose(v @ M3 @ v, truss.total_mass) and np.allclose(K3 @ v, 0, atol=1e-6)
    spin = np.zeros(M3.shape[0])
    spin[3::6] = 1.0  # every plate turned about x by 1 rad: the truss's polar inertia
    v = np.zeros(M.shape[0])
    for k in range(7):
        v[9 * k:9 * k + 9] = truss.plate_map[:, 3]
    assert np.isclose(spin @ M3 @ spin, v @ M @ v)
    Mp, _ = TrussBeam(truss).free_free_matrices()
    y = np.zeros(Mp.shape[0])
    y[0::2] = 1.0
    assert np.isclose(y @ Mp @ y, truss.total_mass)
    assert np.isclose(sum(TrussBeam(truss).element_mass_total(e) for e in range(6)), truss.total_mass)


def test_plate_rows_are_a_small_rigid_motion():
    p = np.array([[0.1, 0.5, -0.3]])
    motion = np.array([0.01, -0.02, 0.03, 0.002, -0.001, 0.004])  # u, y, z, phi, beta, gamma
    r = np.array([motion[3], -motion[5], motion[4]])
    np.testing.assert_allclose(plate_rows(p) @ motion, motion[:3] + np.cross(r, p[0]), rtol=1e-14)


def test_rigid_plates_only_stiffen():
    """Holding every level's triangle rigid is a constraint: frequencies rise (Rayleigh-Ritz), the
    battens' stretch the only motion lost; the planar view holds more and rises more."""
    truss = mini_mast()
    M, K = truss.clamped_matrices()
    full = np.sqrt(sla.eigh(K, M, eigvals_only=True))
    Mr, Kr = truss.rigid_plate_matrices()
    rigid = np.sqrt(sla.eigh(Kr, Mr, eigvals_only=True))
    assert np.all(rigid >= full[:len(rigid)] * (1 - 1e-12))
    assert rigid[0] / full[0] - 1 < 1e-4  # the first bending pair barely feels it
    Mp, Kp = TrussBeam(truss).free_free_matrices()
    planar = np.sqrt(sla.eigh(Kp[2:, 2:], Mp[2:, 2:], eigvals_only=True))
    assert planar[0] > rigid[0]


@pytest.mark.parametrize("pattern", ["alternating", "helical"])
def test_the_truss_beams_are_the_whole_truss_on_rigid_plates(pattern):
    """The chains of bays the plants run on (``TrussBeam3D``, ``TrussBeam``), assembled bay by bay, against
    the whole bar-by-bar truss projected on rigid-plate motions (``rigid_plate_matrices``, whose truss the
    force method checks above): the same M and K, and the planar view their (y, beta) block, exactly."""
    truss = mini_mast(6, pattern)
    M3, K3 = TrussBeam3D(truss).free_free_matrices()
    Mr, Kr = truss.rigid_plate_matrices()  # levels 1..n, root clamped: the 3-D chain's root plate left out
    np.testing.assert_allclose(K3[6:, 6:], Kr, rtol=0, atol=1e-12 * np.abs(Kr).max())
    np.testing.assert_allclose(M3[6:, 6:], Mr, rtol=0, atol=1e-12 * np.abs(Mr).max())
    Mp, Kp = TrussBeam(truss).free_free_matrices()
    yb = [6 * k + d for k in range(truss.n_bays + 1) for d in (1, 4)]  # each level's y and beta
    np.testing.assert_allclose(Kp, K3[np.ix_(yb, yb)], rtol=0, atol=1e-12 * np.abs(Kp).max())
    np.testing.assert_allclose(Mp, M3[np.ix_(yb, yb)], rtol=0, atol=1e-12 * np.abs(Mp).max())


def test_bad_truss_input_names_the_field():
    with pytest.raises(ValueError, match="n_bays"):
        replace(mini_mast(), n_bays=0)
    with pytest.raises(ValueError, match="pattern"):
        replace(mini_mast(), pattern="braided")
    with pytest.raises(ValueError, match="joint_mass"):
        replace(mini_mast(), joint_mass=-1.0)
