"""The Kalman filter and LQG: the filter Riccati solution against SciPy and python-control, the
separation principle, the padded index forms, and the saturated LQG loop in the exact
engine against Radau."""

import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.actuators import ProofMass
from flexdamp.control import Compensator, NotDetectableError, kalman, lqg, lqr
from flexdamp.metrics import augmented_indices, lyapunov_indices
from flexdamp.plant import assemble, modal_initial_state
from flexdamp.plant.sensors import location_sensors, make_sensor, measurement
from flexdamp.simulate import simulate
from flexdamp.structure import Beam
from support import MOTOR, study_proof_masses


@pytest.mark.slow  # importing python-control takes seconds
def test_error_covariance_against_python_control():
    control = pytest.importorskip("control")
    plant, _, _ = study_proof_masses()
    sensors = location_sensors(plant)
    kf = kalman(plant, sensors, process_noise=1.0, voltage_noise=1e-2)
    N = np.diag(kf.sensors.noise)
    Gs = kf.G * np.sqrt(np.diag(kf.W))  # python-control checks G W G' for exact symmetry: W = I
    L, P2, E = control.lqe(plant.A, Gs, kf.sensors.C, np.eye(Gs.shape[1]), N)
    np.testing.assert_allclose(kf.P, P2, atol=1e-6 * np.abs(P2).max())
    np.testing.assert_allclose(kf.L, L, rtol=1e-5, atol=1e-6 * np.abs(L).max())
    np.testing.assert_allclose(np.sort_complex(kf.eigenvalues), np.sort_complex(E), rtol=1e-6)


def test_error_covariance_against_scipy():
    plant, _, _ = study_proof_masses()
    sensors = location_sensors(plant)
    kf = kalman(plant, sensors, process_noise=1.0, voltage_noise=1e-2)
    meas = measurement(plant, sensors)
    N = np.diag(meas.noise)
    P = sla.solve_continuous_are(plant.A.T, meas.C.T, kf.G @ kf.W @ kf.G.T, N)
    scale = np.abs(P).max()
    np.testing.assert_allclose(kf.P, P, atol=1e-7 * scale)
    np.testing.assert_allclose(kf.L, P @ meas.C.T @ np.linalg.inv(N), rtol=1e-5, atol=1e-6 * np.abs(kf.L).max())
    # the filter Riccati equation's residual, computed here
    C = meas.C
    res = plant.A @ kf.P + kf.P @ plant.A.T - kf.P @ C.T @ np.linalg.solve(N, C @ kf.P) + kf.G @ kf.W @ kf.G.T
    assert np.linalg.norm(res) <= 1e-6 * np.linalg.norm(plant.A @ kf.P)
    assert np.max(kf.eigenvalues.real) < 0


def test_separation_principle():
    plant, design, _ = study_proof_masses()
    comp = lqg(plant, design, location_sensors(plant), 1.0, voltage_noise=1e-2)
    kf = comp.parts["kalman"]
    got = np.sort_complex(comp.closed_loop_eigenvalues(plant))
    want = np.sort_complex(np.concatenate([design.closed_loop_eigenvalues, kf.eigenvalues]))
    # pair each wanted eigenvalue with its nearest (the spectra are well separated)
    d = np.abs(got[:, None] - want[None, :])
    assert np.max(d.min(axis=0) / np.maximum(np.abs(want), 1.0)) < 1e-6
    assert np.max(d.min(axis=1) / np.maximum(np.abs(got), 1.0)) < 1e-6


def test_velocity_alone_does_not_see_the_stroke():
    plant, _, _ = study_proof_masses()
    with pytest.raises(NotDetectableError, match="^sensors: .*not detectable"):
        kalman(plant, [make_sensor(f"velocity@{k}") for k in (2, 3, 4)])


def test_padded_forms_give_the_full_state_indices():
    """A static compensator reading every state (C = I, K_y = K) is the LQR loop: the padded forms
    must give lyapunov_indices' numbers."""
    plant, design, x0 = study_proof_masses()
    n, m = plant.n_states, plant.n_motors
    comp = Compensator("state", np.eye(n), np.zeros((n, m)), np.zeros((0, 0)), np.zeros((0, n)), np.zeros((0, m)),
                       np.zeros((m, 0)), design.K)
    got = augmented_indices(plant, *comp.loop(plant.A, plant.B), x0, design.Q, design.R)
    want = lyapunov_indices(plant, design.K, x0, design.Q, design.R)
    for k in want:
        assert got[k] == pytest.approx(want[k], rel=1e-9, abs=1e-9 * abs(want["J"]))


@pytest.mark.slow
def test_saturated_lqg_exact_against_radau():
    plant = assemble(Beam(20.16, 1.339e7, 34.3, 2), [ProofMass(k, MOTOR) for k in (1, 2)])
    design = lqr(plant.A, plant.B, 1e4, 1.0)
    comp = lqg(plant, design, location_sensors(plant), 1.0, voltage_noise=1e-2)
    x0 = modal_initial_state(plant, "mode1", energy=200.0)
    kw = dict(t_max=1.5, J_weights=(design.Q, design.R))
    ex = simulate(plant, comp, x0, **kw)
    ra = simulate(plant, comp, x0, "radau", {"rtol": 1e-8}, **kw)  # ~35 s: the 24-state loop is stiff
    assert ex.saturated_time_any > 0.5  # the case saturates
    assert ex.ended_by == ra.ended_by == "time_limit"
    assert ex.compensator_x is not None and ex.compensator_x.shape[1] == plant.n_states
    for k in ("J", "J_P_net", "J_P_abs", "J_D", "J_R"):
        a, b = getattr(ex.indices, k), getattr(ra.indices, k)
        assert a == pytest.approx(b, rel=5e-6, abs=1e-8 * ex.E0), k
    assert abs(ex.energy_audit) < 1e-8
