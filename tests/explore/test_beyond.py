"""Sec. 7 extensions: energy-optimal LQR, in-span truss, free-floating beam, export, python-control."""

import numpy as np
import pytest

from flexdamp.actuators import PlanarTruss
from flexdamp.control import NotStabilizableError, energy_lqr, lqr
from flexdamp.plant import assemble, deflate_rigid_body, export_plant, read_export, rigid_body_modes, to_statespace
from flexdamp.simulate import modal_initial_state, simulate
from flexdamp.structure import Beam
from flexdamp.study import load_scenario


def _eq72_cost(plant, design, x0, V_max):
    """``int (E + P) dt = J_D + J_P_net`` (Eq. 7.2) by simulation."""
    res = simulate(plant, design, x0, V_max=V_max, t_max=400.0, energy_tol=1e-9)
    i = res.indices
    return i.J_D + i.J_P_net, res


@pytest.mark.parametrize("kind,nodes", [("proof_mass", [1, 2]), ("reaction_wheel", [1, 2])])
def test_energy_lqr_minimises_eq72(kind, nodes):
    sc = load_scenario(None, {"beam": {"n_elements": 2}, "study": {"cases": []}})
    plant = assemble(sc.beam(), sc.actuators(kind, nodes))
    x0 = modal_initial_state(plant, "all", energy=20.0)
    d_lqr = lqr(plant.A, plant.B, 1e4, 1.0)
    d_e = energy_lqr(plant, weight=0.5, stroke_weight=1e-3)
    c_lqr, r_lqr = _eq72_cost(plant, d_lqr, x0, np.inf)
    c_e, r_e = _eq72_cost(plant, d_e, x0, np.inf)
    assert abs(r_e.energy_audit) < 1e-8 and abs(r_lqr.energy_audit) < 1e-8
    assert c_e < c_lqr
    # the energy balance: int P dt = J_R - E0 when the energy decays to zero
    assert r_e.indices.J_P_net == pytest.approx(r_e.indices.J_R - r_e.E0, rel=1e-6, abs=1e-6)


def test_energy_lqr_with_saturation_reported():
    """With the 100 V limit the LQR optimality argument no longer holds; we record what happens."""
    sc = load_scenario(None, {"beam": {"n_elements": 2}, "study": {"cases": []}})
    plant = assemble(sc.beam(), sc.actuators("proof_mass", [1, 2]))
    x0 = modal_initial_state(plant, "all", energy=20.0)
    c_lqr, _ = _eq72_cost(plant, lqr(plant.A, plant.B, 1e4, 1.0), x0, 100.0)
    c_e, r = _eq72_cost(plant, energy_lqr(plant, weight=0.5, stroke_weight=1e-3), x0, 100.0)
    assert np.isfinite(c_e) and np.isfinite(c_lqr)
    assert c_e < c_lqr  # holds on this case (checked; not a theorem once saturated)


def _composite_frequencies(EI, rho, h, n, k):
    """Clamped beam of n flexible elements with a rigid, massless segment of length h after node k.

    Built independently of the plant: Hermite elements assembled by hand on n + 2 nodes
    (the rigid segment joins nodes k and k+1, carrying no mass or stiffness), then the
    constraint y_{k+1} = y_k + h beta_k, beta_{k+1} = beta_k and the clamp y_0 = beta_0 = 0.
    """
    import scipy.linalg as sla

    from flexdamp.structure.beam import element_mass, element_stiffness

    size = 2 * (n + 2)
    M, K = np.zeros((size, size)), np.zeros((size, size))
    for e in range(n + 1):
        if e == k:
            continue
        sl = slice(2 * e, 2 * e + 4)
        M[sl, sl] += element_mass(rho, h)
        K[sl, sl] += element_stiffness(EI, h)
    free = [i for i in range(2, size) if i not in (2 * (k + 1), 2 * (k + 1) + 1)]
    T = np.zeros((size, len(free)))
    for j, i in enumerate(free):
        T[i, j] = 1.0
    if k > 0:
        jy, jb = free.index(2 * k), free.index(2 * k + 1)
        T[2 * (k + 1), jy], T[2 * (k + 1), jb], T[2 * (k + 1) + 1, jb] = 1.0, h, 1.0
    w2 = sla.eigh(T.T @ K @ T, T.T @ M @ T, eigvals_only=True)
    return np.sqrt(np.abs(w2)) / (2 * np.pi)


def test_inspan_truss_locked_massless_equals_composite_beam():
    from flexdamp.actuators import DCMotor

    n, L = 4, 8.0
    h = L / n
    EI, rho = 1e6, 10.0
    beam = Beam(L, EI, rho, n)
    motor = DCMotor(0.4237, 0.4237, 2.3)
    for k in (1, 2, 3):
        bay = PlanarTruss(motor=motor, node=k, d=0.5, h=h, plate_mass=1e-12, plate_inertia=1e-12,
                          link_moving_mass=0.0, link_offset=0.0, link_pivot_inertia=0.0,
                          link_extension_inertia=0.0)
        f_truss = assemble(beam, [bay]).locked_modes().frequencies_hz[:6]
        np.testing.assert_allclose(f_truss, _composite_frequencies(EI, rho, h, n, k)[:6], rtol=1e-9)


def test_free_free_beam_frequencies():
    EI, rho, L, n = 1.339e7, 34.3, 20.16, 24
    plant = assemble(Beam(L, EI, rho, n), [], boundary="free")
    w = np.sort(plant.modes().omega)
    rigid = w < 1e-6 * w.max()
    assert rigid.sum() == 3  # lateral, rotation, axial
    beta_L = np.sqrt(w[~rigid][:3] / np.sqrt(EI / (rho * L**4)))
    np.testing.assert_allclose(beta_L, [4.7300, 7.8532, 10.9956], rtol=1e-4)


@pytest.mark.slow
def test_free_floating_deflated_conserves_momentum_and_undeflated_not_stabilizable():
    sc = load_scenario(None, {"beam": {"n_elements": 4, "boundary": "free"}, "study": {"cases": []}})
    plant = assemble(sc.beam(), sc.actuators("proof_mass", [0, 2, 4]), boundary="free")
    with pytest.raises(NotStabilizableError):
        lqr(plant.A, plant.B, 1e4, 1.0)
    red, T = deflate_rigid_body(plant)
    d = lqr(red.A, red.B, 1e4, 1.0)
    x0 = modal_initial_state(red, "all")
    res = simulate(red, d, x0, V_max=100.0, t_max=5.0, out_dt=0.01)
    nr = red.n_q
    qdot = res.x[:, nr:] @ T.T  # q = T r
    # lateral translation of the whole system, built independently: every absolute nodal
    # displacement 1, slopes 0, actuator strokes 0 (relative coordinates)
    u = np.zeros(plant.n_q)
    u[plant.index("beam.y0")] = 1.0
    assert np.allclose(plant.K @ u, 0) and np.allclose(plant.shaft_speed @ u, 0)
    p_lat = qdot @ (plant.M @ u)
    scale = np.sqrt(2 * plant.M[np.ix_(*(2 * [plant.beam_coordinates]))].trace() * res.E0)
    assert np.max(np.abs(p_lat)) < 1e-9 * scale
    Psi = rigid_body_modes(plant)
    assert np.max(np.abs(qdot @ (plant.M @ Psi))) < 1e-9 * scale
    assert res.energy[-1] < res.E0  # and the vibration is controlled


@pytest.mark.parametrize("fmt", ["mat", "npz", "json"])
def test_export_round_trip(tmp_path, fmt):
    sc = load_scenario()
    plant = assemble(sc.beam(), sc.actuators("proof_mass", [2, 3, 4]))
    d = lqr(plant.A, plant.B, 1e4, 1.0)
    path = export_plant(plant, tmp_path / f"plant.{fmt}", K=d.K)
    back = read_export(path)
    for k in ("M", "C", "K", "F", "A", "B"):
        np.testing.assert_allclose(np.asarray(back[k]).reshape(getattr(plant, k).shape), getattr(plant, k),
                                   rtol=1e-14, atol=0)
    np.testing.assert_allclose(np.asarray(back["gain"]).reshape(d.K.shape), d.K, rtol=1e-14)
    assert list(back["coordinates"]) == list(plant.coordinates)
    assert list(back["motors"]) == list(plant.drive_names)
    assert list(back["states"]) == list(plant.state_names)


def test_to_statespace_matches_simulate():
    control = pytest.importorskip("control")
    sc = load_scenario(None, {"beam": {"n_elements": 2}, "study": {"cases": []}})
    plant = assemble(sc.beam(), sc.actuators("proof_mass", [1, 2]))
    d = lqr(plant.A, plant.B, 1e4, 1.0)
    x0 = modal_initial_state(plant, "mode1")
    res = simulate(plant, d, x0, V_max=np.inf, t_max=2.0, t_record=2.0, out_dt=0.01)
    sys = to_statespace(plant, d.K)
    assert sys.nstates == plant.n_states and list(sys.input_labels) == ["proof_mass1_motor_u", "proof_mass2_motor_u"]
    t = res.t[res.t <= 2.0]
    resp = control.initial_response(sys, T=t, X0=x0)
    y = np.asarray(resp.outputs)
    np.testing.assert_allclose(y.T, res.x[: len(t)], rtol=1e-6, atol=1e-7 * np.abs(res.x).max())
