"""The Kalman filter and LQG: the filter Riccati solution against SciPy and python-control, the
separation principle, the padded index forms, the saturated LQG loop in the exact engine
against Radau, and the cheap-sensor limits: the stroke poles pinned by the sensors' noise ratio
(one-state filter of an integrator), LQG -> LQR once every estimator pole speeds up."""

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


def _every_state_sensors(plant, rate_scale: float, position_scale: float):
    """Every state sensed: displacement, slope and their rates at every free beam node, each
    actuator's stroke and its motor's shaft speed; the rate sensors' noise ``rate_scale`` times
    their default, the position sensors' ``position_scale`` times theirs."""
    specs = [f"{k}@{j}" for j in range(1, plant.beam.n_nodes) for k in ("displacement", "slope")]
    specs += [f"stroke@{c}" for c in plant.coordinates if not c.startswith("beam.")]
    rates = [f"{k}@{j}" for j in range(1, plant.beam.n_nodes) for k in ("velocity", "slope_rate")]
    rates += [f"shaft_speed@{m}" for m in plant.drive_names]
    out = [make_sensor(s, make_sensor(s).noise * position_scale) for s in specs]
    out += [make_sensor(s, make_sensor(s).noise * rate_scale) for s in rates]
    assert np.linalg.matrix_rank(measurement(plant, out).C) == plant.n_states
    return out


def _gap(plant, design, comp, x0) -> dict[str, float]:
    """``index_LQG / index_LQR - 1`` from ``x0`` with the estimate starting at zero (unsaturated)."""
    want = lyapunov_indices(plant, design.K, x0, design.Q, design.R)
    z0 = np.concatenate([x0, np.zeros(comp.n_c)])
    got = augmented_indices(plant, *comp.loop(plant.A, plant.B), z0, design.Q, design.R)
    return {k: got[k] / want[k] - 1 for k in ("J", "J_D", "J_P", "J_R")}


def test_stroke_estimator_poles_stay_at_the_rate_to_stroke_noise_ratio():
    """Every state sensed, every sensor's noise scaled down together, voltage noise on: no process
    noise enters a stroke's own row (``x' = v``), so its estimation error is driven by the
    tachometer's measurement noise alone and the filter corrects it at ``sqrt(N_v / N_x)`` (``N_v``
    the tachometer's noise in stroke-rate units, ``N_x`` the stroke sensor's: the one-state filter
    of an integrator fed a measured rate), whatever the scale, while the other poles go to
    infinity. The estimate starting at zero then decays slowly there and LQG stays a few per cent
    from LQR (0.0808 1/s; J 4.6 %, 5.3 % at scales 1e6, 1e4)."""
    plant, design, x0 = study_proof_masses()
    nq, S = plant.n_q, plant.motor_speed_matrix
    pinned = []
    for k, drive in enumerate(plant.drive_names):
        j = plant.index(f"proof_mass[{k + 1}].x")
        N_v = make_sensor(f"shaft_speed@{drive}").noise / S[k, nq + j] ** 2
        pinned.append(np.sqrt(N_v / make_sensor(f"stroke@proof_mass[{k + 1}].x").noise))
    fastest = []
    for scale in (1e6, 1e4):
        comp = lqg(plant, design, _every_state_sensors(plant, scale, scale), 1.0, voltage_noise=1.0)
        rates = np.sort(-comp.parts["kalman"].eigenvalues.real)
        np.testing.assert_allclose(rates[:3], np.sort(pinned), rtol=0.02)
        assert rates[3] > 10 * rates[2]
        fastest.append(rates[-1])
        assert _gap(plant, design, comp, x0)["J"] > 0.03
    assert fastest[1] > 5 * fastest[0]


def test_lqg_tends_to_lqr_as_every_estimator_pole_speeds_up():
    """Doyle-Stein's limit on the indices: with process noise on the modal forces and the motor
    voltages and every state sensed, LQG from a zero estimate tends to LQR once every estimator
    pole goes to infinity. By the test above, that needs the position sensors to improve faster
    than the rate sensors: rate noise ``eps`` times its default, position noise ``1e-6 eps^2`` (the
    pinned stroke poles ``sqrt(N_v / N_x)`` then grow as ``eps^-1/2`` like the rest). Measured,
    from eps = 1e4 to 10 (the smallest whose filter Riccati passes its residual check with margin):
    slowest pole 0.81 -> 21 1/s, J_LQG/J_LQR - 1 = 1.7e-2, 1.3e-2, 9.8e-3, 4.7e-3; J_D 2.9e-2 ->
    9.4e-3. J_R and J_P stay ~12 % and ~1.4 % off there: the motors' current transient at the
    start needs estimator poles faster than a conditioned filter reaches."""
    plant, design, x0 = study_proof_masses()
    gaps, slowest = [], []
    for eps in (1e4, 1e3, 1e2, 1e1):
        comp = lqg(plant, design, _every_state_sensors(plant, eps, 1e-6 * eps**2), 1.0, voltage_noise=1e-2)
        kf = comp.parts["kalman"]
        assert kf.residual < 1e-8
        slowest.append(np.min(-kf.eigenvalues.real))
        g = _gap(plant, design, comp, x0)
        gaps.append((g["J"], g["J_D"]))
    J, J_D = np.array(gaps).T
    assert np.all(np.diff(slowest) > 0) and slowest[-1] > 20 * slowest[0]
    assert np.all(J > 0) and np.all(np.diff(J) < 0) and J[-1] < 5e-3
    assert np.all(np.diff(J_D) < 0) and J_D[-1] < 1e-2
