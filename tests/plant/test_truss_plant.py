"""Plants with a truss actuator: locked-link frequencies, passivity, input matrix, bad input."""

import math

import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.actuators import DCMotor, PlanarTruss, PlanarTrussProofMass, ProofMass
from flexdamp.plant import assemble
from flexdamp.structure import Beam

MOTOR = DCMotor(K_T=0.4237, K_B=0.4237, R_a=2.3)
D, H, LEAD = 0.606, 1.12, 8.0851e-4
COORDS = ("Z_x", "Z_y", "theta")


def beam(n=4):
    return Beam(length=20.16, EI=1.339e7, mass_per_length=34.3, n_elements=n)


def plants():
    return [assemble(beam(), [PlanarTruss(MOTOR)]), assemble(beam(), [PlanarTrussProofMass(MOTOR)])]


def truss_index(plant):
    return [plant.index(f"{plant.labels[0]}.{c}") for c in COORDS]


def nominal_T_l():
    """Link-length gradients at Z = (d, h, 0), by hand: links 1 and 3 vertical, link 2 the diagonal."""
    l2 = math.hypot(2 * D, H)
    return np.array([[0, 1, -D], [2 * D / l2, H / l2, H * D / l2], [0, 1, D]])


def test_locked_links_give_clamped_cantilever():
    b = beam(60)  # Hermite cubics: frequency error ~ h^4, 2e-7 on mode 3 here
    omega = assemble(b, [PlanarTruss(MOTOR)]).locked_modes().omega
    analytic = np.array([1.8751040687, 4.6940911330, 7.8547574382]) ** 2 * math.sqrt(
        1.339e7 / (34.3 * 20.16**4)
    )
    np.testing.assert_allclose(omega[:3], analytic, rtol=5e-7)
    for n in (4, 60):
        locked = assemble(beam(n), [PlanarTruss(MOTOR)]).locked_modes().omega
        bare = assemble(beam(n), []).locked_modes().omega
        np.testing.assert_allclose(locked, bare, rtol=1e-10)


@pytest.mark.parametrize("plant", plants(), ids=["root", "tip"])
def test_mass_symmetric_positive_definite(plant):
    np.testing.assert_array_equal(plant.M, plant.M.T)
    assert np.linalg.eigvalsh(plant.M).min() > 0


@pytest.mark.parametrize("plant", plants(), ids=["root", "tip"])
def test_input_and_damping_from_T_l(plant):
    idx = truss_index(plant)
    T_l = nominal_T_l()
    F = np.zeros_like(plant.F)
    F[idx] = MOTOR.K_T / (LEAD * MOTOR.R_a) * T_l.T
    np.testing.assert_allclose(plant.F, F, rtol=1e-12, atol=1e-12 * np.abs(F).max())
    C = np.zeros_like(plant.C)
    C[np.ix_(idx, idx)] = MOTOR.K_T * MOTOR.K_B / (LEAD**2 * MOTOR.R_a) * T_l.T @ T_l
    np.testing.assert_allclose(plant.C, C, rtol=1e-12, atol=1e-12 * np.abs(C).max())
    np.testing.assert_allclose(plant.shaft_speed[:, idx], T_l / LEAD, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("plant", plants(), ids=["root", "tip"])
def test_unpowered_motion_is_only_damped(plant):
    A, C, W = plant.A, plant.C, plant.energy_matrix
    n = plant.n_q
    lam = np.linalg.eigvals(A)
    assert lam.real.max() <= 1e-9 * np.abs(lam).max()
    assert np.linalg.eigvalsh(C).min() >= -1e-12 * np.abs(C).max()
    # dE/dt = x' (W A + A' W) x must be exactly -qdot' C qdot
    Q = np.zeros((2 * n, 2 * n))
    Q[n:, n:] = C
    np.testing.assert_allclose(W @ A + A.T @ W, -Q, atol=1e-9 * np.abs(A.T @ W).max())

    # free response: first locked mode plus a kick of the truss; energy audit by Van Loan's integral
    x0 = np.zeros(2 * n)
    x0[:n] = 0.1 * plant.locked_modes().shapes[:, 0] / np.abs(plant.locked_modes().shapes[:, 0]).max()
    x0[n + np.array(truss_index(plant))] = [0.02, -0.01, 0.005]
    # e^{-A' dt} must stay well conditioned against the fastest (motor) pole, ~ -1.7e4 /s
    dt, steps = 2e-4, 5000
    vl = sla.expm(np.block([[-A.T, Q], [np.zeros_like(A), A]]) * dt)
    Phi = vl[2 * n :, 2 * n :]
    dissipated_per_step = Phi.T @ vl[: 2 * n, 2 * n :]  # int_0^dt e^{A's} Q e^{As} ds
    x, dissipated, energies = x0.copy(), 0.0, [plant.energy(x0)]
    for _ in range(steps):
        dissipated += x @ dissipated_per_step @ x
        x = Phi @ x
        energies.append(plant.energy(x))
        assert abs(energies[-1] + dissipated - energies[0]) <= 1e-8 * energies[0]
    assert np.all(np.diff(energies) <= 1e-12 * energies[0])
    assert energies[-1] < energies[0]


def test_free_response_is_the_second_order_model_s():
    """The open loop (motors at V = 0) as the exact engine runs it, against the matrix exponential of
    ``[[0, I], [-M^-1 K, -M^-1 C]]`` built here from the plant's M, C and K (a wrong C or K in A fails)."""
    from flexdamp.simulate import simulate

    plant = assemble(beam(), [PlanarTrussProofMass(MOTOR)])
    n = plant.n_q
    x0 = np.zeros(2 * n)
    x0[:n] = plant.locked_modes().shapes[:, 0] * 0.05
    Minv = np.linalg.inv(plant.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ plant.K, -Minv @ plant.C]])
    assert np.abs(plant.C).max() > 0  # the back-emf damps the truss: the check sees C
    run = simulate(plant, None, x0, t_max=2.0, energy_tol=1e-12, out_dt=0.01)
    assert run.t[-1] == pytest.approx(2.0)
    for k in (50, 100, len(run.t) - 1):
        want = sla.expm(A * run.t[k]) @ x0
        np.testing.assert_allclose(run.x[k], want, atol=1e-8 * np.abs(x0).max())
    E = plant.energy(run.x.T)
    assert np.all(np.diff(E) <= 1e-9 * E[0]) and E[-1] < E[0]


@pytest.mark.parametrize("cls", [PlanarTruss, PlanarTrussProofMass])
@pytest.mark.parametrize("field, value", [
    ("d", -1.0), ("d", 0.0), ("h", 0.0), ("h", float("inf")), ("plate_mass", 0.0), ("plate_inertia", -2.0),
    ("lead", 0.0), ("link_moving_mass", -1.0), ("link_extension_inertia", float("nan")),
    ("link_offset", -0.1), ("link_offset", H),
])
def test_bad_parameters_name_the_field(cls, field, value):
    with pytest.raises(ValueError, match=rf"^{cls.kind}\.{field}: must be"):
        cls(MOTOR, **{field: value})


def test_bad_nodes():
    with pytest.raises(ValueError, match=r"^planar_truss_proof_mass\.node: node 0 is the clamped root"):
        PlanarTrussProofMass(MOTOR, node=0)
    with pytest.raises(ValueError, match=r"^planar_truss_proof_mass\.node: must be an integer in \[1, 4\].*got 7"):
        assemble(beam(), [PlanarTrussProofMass(MOTOR, node=7)])
    with pytest.raises(ValueError, match=r"^planar_truss_proof_mass\.node: node 4 already carries"):
        assemble(beam(), [PlanarTrussProofMass(MOTOR), PlanarTrussProofMass(MOTOR, node=4)])
    with pytest.raises(ValueError, match=r"^planar_truss\.node: node 0 already carries a planar_truss"):
        assemble(beam(), [PlanarTruss(MOTOR), PlanarTruss(MOTOR)])
    with pytest.raises(ValueError, match=r"^planar_truss\.motor: expected a DCMotor"):
        PlanarTruss(None)


def test_trusses_combine_with_other_actuators():
    plant = assemble(beam(), [PlanarTrussProofMass(MOTOR, node=3), ProofMass(3, MOTOR), PlanarTruss(MOTOR)])
    assert plant.coordinates[:3] == tuple(f"planar_truss[1].{c}" for c in COORDS)
    assert plant.n_motors == 7
    assert np.linalg.eigvalsh(plant.M).min() > 0


def test_link_length_outputs_match_the_exact_geometry_to_first_order():
    """The recorded link length changes are T_l Z: compare with the exact lengths at a small Z."""
    from flexdamp.actuators.truss_geometry import BayGeometry

    truss = PlanarTruss(MOTOR)
    plant = assemble(beam(), [truss])
    g = BayGeometry(truss.d, truss.h)
    dz = np.array([1e-6, -2e-6, 3e-6])
    q = np.zeros(plant.n_q)
    q[[plant.index(f"planar_truss[1].{c}") for c in ("Z_x", "Z_y", "theta")]] = dz
    exact = g.lengths(g.nominal + dz) - g.lengths(g.nominal)
    linear = np.array([plant.outputs[f"planar_truss[1].link{i}.length_change"] @ q for i in (1, 2, 3)])
    assert linear == pytest.approx(exact, rel=1e-4, abs=1e-12)
