"""Hardware limits (:class:`flexdamp.simulate.Hardware`) against independent truth: a hand-written
ODE of the same physics integrated by SciPy's DOP853 (nothing of the package's right-hand side),
the exact engine where a limit never binds, the energy audit with the stops' and the inductance's
energies, RK2 against Radau, and the limits' own bounds (current, stroke, slew rate)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexdamp.actuators import DCMotor, ProofMass, ReactionWheel
from flexdamp.control import lqr
from flexdamp.metrics import energy_audit
from flexdamp.plant import assemble, modal_initial_state
from flexdamp.simulate import Disturbance, Hardware, RadauOptions, simulate
from flexdamp.structure import Beam

K_T = K_B = 0.4237
R_A = 2.3
MOTOR = DCMotor(K_T, K_B, R_A)
T = 0.2


def case(kind=ProofMass, energy=20.0):
    p = assemble(Beam(20.16, 1.339e7, 34.3, 1), [kind(1, MOTOR)])
    return p, lqr(p.A, p.B, 1e4, 1.0), modal_initial_state(p, 1, energy=energy)


def by_hand(p, K, x0, t_end, I_max=np.inf, stroke=None, k_stop=1e8, zeta=0.5, force=None):
    """The current-limited, end-stopped loop written out from the plant's M, C, K, F and motor
    constants (no package right-hand side), for any number of motors, with an optional constant
    nodal load ``force`` (N, N m per coordinate); returns the final state and int R_a i^2, int V i,
    the stops' take, int E dt and the load's work int force' v dt."""
    f_ext = np.zeros(p.n_q) if force is None else np.asarray(force, float)
    n = p.n_q
    j = p.index("proof_mass[1].x") if stroke is not None else None
    S = p.shaft_speed
    c_stop = 2 * zeta * np.sqrt(k_stop * p.M[j, j]) if j is not None else 0.0
    Minv = np.linalg.inv(p.M)

    def parts(x):
        q, v = x[:n], x[n:]
        w = S @ v
        u = -K @ x
        V = np.clip(np.clip(u, K_B * w - R_A * I_max, K_B * w + R_A * I_max), -100.0, 100.0)
        i = (V - K_B * w) / R_A
        f = np.zeros(n)
        if j is not None and abs(q[j]) > stroke:
            f[j] = -k_stop * np.sign(q[j]) * (abs(q[j]) - stroke) - c_stop * v[j]
        return q, v, V, i, f

    def rhs(t, y):
        x = y[:2 * n]
        q, v, V, i, f = parts(x)
        acc = Minv @ (-p.K @ q - p.C @ v + p.F @ V + f + f_ext)
        E = 0.5 * v @ p.M @ v + 0.5 * q @ p.K @ q
        return np.concatenate([v, acc, [R_A * i @ i, V @ i, -f @ v, E, f_ext @ v]])

    sol = solve_ivp(rhs, (0, t_end), np.concatenate([x0, np.zeros(5)]), method="DOP853", rtol=1e-10,
                    atol=np.concatenate([1e-10 * np.abs(x0).max() * np.ones(2 * n), 1e-12 * np.ones(5)]))
    y = sol.y[:, -1]
    return y[:2 * n], {"J_R": y[-5], "J_P_net": y[-4], "J_stop": y[-3], "J_D": y[-2], "W": y[-1]}


def with_tail(r, p, d, x_end, ref):
    """``ref`` plus the unsaturated loop's remainder from ``x_end`` where the run added its exact tail
    (Lyapunov equations of the linear loop, solved here by SciPy)."""
    if not r.tail_added:
        return ref
    import scipy.linalg as sla

    Acl = p.A - p.B @ d.K
    out = dict(ref)
    G = p.current_matrix
    Gx = G[:, : p.n_states] + G[:, p.n_states:] @ (-d.K)  # i = Gx x on the linear loop
    for k, W in (("J_R", R_A * Gx.T @ Gx), ("J_P_net", 0.5 * ((-d.K).T @ Gx + Gx.T @ (-d.K))),
                 ("J_D", p.energy_matrix)):
        X = sla.solve_continuous_lyapunov(Acl.T, -W)
        out[k] += x_end @ X @ x_end
    return out


@pytest.mark.slow
def test_current_limit_matches_a_hand_written_ode():
    p, d, x0 = case()
    r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), t_max=T, hardware=Hardware(current_limit=8.0),
                 energy_tol=1e-12)
    x_end, ref = by_hand(p, d.K, x0, T, I_max=8.0)
    ref = with_tail(r, p, d, x_end, ref)
    assert r.stats.peak_current_A == pytest.approx(8.0, rel=1e-9)
    np.testing.assert_allclose(r.x[-1], x_end, atol=1e-6 * np.abs(x0).max())
    for k in ("J_R", "J_P_net", "J_D"):
        assert getattr(r.indices, k) == pytest.approx(ref[k], rel=1e-6), k


@pytest.mark.slow
def test_three_motor_current_limit_matches_a_hand_written_ode_even_back_driven():
    """The planar truss's three links: back-driven past V_max + R_a I_max, the supply bounds the
    voltage and the current passes the limit (regenerating), in both implementations."""
    from flexdamp.actuators import PlanarTruss

    p = assemble(Beam(20.16, 1.339e7, 34.3, 1), [PlanarTruss(motor=MOTOR)])
    d = lqr(p.A, p.B, 1e4, 1.0)
    x0 = modal_initial_state(p, 1, energy=20.0)
    t_end = 0.01
    r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), t_max=t_end, hardware={"current_limit": 8.0},
                 energy_tol=1e-12)
    x_end, ref = by_hand(p, d.K, x0, t_end, I_max=8.0)
    ref = with_tail(r, p, d, x_end, ref)
    np.testing.assert_allclose(r.x[-1], x_end, atol=1e-6 * np.abs(x0).max())
    for k in ("J_R", "J_P_net", "J_D"):
        assert getattr(r.indices, k) == pytest.approx(ref[k], rel=1e-6), k


def test_current_limit_bounds_the_current_and_closes_the_audit():
    p, d, x0 = case()
    ideal = simulate(p, d, x0, t_max=0.05)
    r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-7), t_max=0.05, hardware={"current_limit": 8.0})
    assert np.abs(ideal.current).max() > 15.0  # the limit binds
    assert np.abs(r.current).max() <= 8.0 * (1 + 1e-9)
    assert r.stats.peak_current_A == pytest.approx(8.0, rel=1e-9)
    assert abs(r.energy_audit) < 1e-7
    assert r.indices.J_R < ideal.indices.J_R


def test_current_limit_with_a_step_disturbance_closes_the_audit_with_the_disturbances_work():
    """Both a hardware state machine and an external input on radau: the balance
    E0 - E + J_P_net + W - J_R closes only with the step's work W counted."""
    p, d, x0 = case()
    step = Disturbance("step", "tip", "force", amplitude=200.0)
    r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-7), t_max=0.05, hardware={"current_limit": 8.0},
                 disturbance=step)
    assert r.stats.peak_current_A == pytest.approx(8.0, rel=1e-9)  # the limit binds
    assert r.ended_by == "time_limit" and not r.tail_added  # the step goes on: no free-decay tail
    assert abs(r.energy_audit) < 1e-6
    i = r.indices
    without = energy_audit(r.E0, r.E_end, i.J_P_net, i.J_R)  # the same run, the step's work left out
    assert abs(without) > 1e3 * abs(r.energy_audit)


@pytest.mark.slow
def test_current_limit_with_a_step_disturbance_matches_a_hand_written_ode():
    p, d, x0 = case()
    step = Disturbance("step", "tip", "force", amplitude=200.0)
    t_end = 0.05
    r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), t_max=t_end, hardware={"current_limit": 8.0},
                 disturbance=step)
    x_end, ref = by_hand(p, d.K, x0, t_end, I_max=8.0, force=step.amplitude * step.load_vector(p))
    np.testing.assert_allclose(r.x[-1], x_end, atol=1e-6 * np.abs(x0).max())
    assert r.disturbance_work == pytest.approx(ref["W"], rel=1e-6)
    for k in ("J_R", "J_P_net", "J_D"):
        assert getattr(r.indices, k) == pytest.approx(ref[k], rel=1e-6), k


@pytest.mark.slow
def test_a_current_limit_that_never_binds_gives_the_exact_engines_numbers():
    p, d, x0 = case()
    ex = simulate(p, d, x0, t_max=T)
    r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-10), t_max=T, hardware={"current_limit": 1e3})
    assert r.stats.peak_current_A == pytest.approx(np.abs(ex.current).max(), rel=1e-3)
    for k in ("J", "J_P_net", "J_P_abs", "J_D", "J_R"):
        assert getattr(r.indices, k) == pytest.approx(getattr(ex.indices, k), rel=1e-6), k


@pytest.mark.slow
def test_end_stops_match_a_hand_written_ode_and_the_audit_counts_them():
    p, d, x0 = case()
    s = 0.004  # the ideal run's stroke reaches 0.017 m
    r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), t_max=T, hardware={"stroke_limit": s},
                 energy_tol=1e-12)
    x_end, ref = by_hand(p, d.K, x0, T, stroke=s)
    ref = with_tail(r, p, d, x_end, ref)
    np.testing.assert_allclose(r.x[-1], x_end, atol=1e-6 * np.abs(x0).max())
    for k in ("J_R", "J_P_net", "J_D", "J_stop"):
        assert getattr(r.indices, k) == pytest.approx(ref[k], rel=1e-5), k


def test_end_stops_hold_the_stroke_and_the_audit_closes_only_with_J_stop():
    p, d, x0 = case()
    s, k = 0.004, 1e8
    r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-7), t_max=0.1, hardware={"stroke_limit": s, "stop_stiffness": k})
    assert r.indices.J_stop > 0
    # the stall thrust K_T V_max / (R_a G_p) compresses the stop by at most its force over k
    thrust = K_T * 100.0 / R_A / 8.0851e-4
    assert s < r.stats.peak_stroke_m <= s + 1.05 * thrust / k
    assert abs(r.energy_audit) < 1e-7
    without = (r.E0 - r.E_end + r.indices.J_P_net - r.indices.J_R) / r.E0
    assert abs(without) > 1e3 * abs(r.energy_audit)  # the stops' take is what closes it


@pytest.mark.slow
def test_stiffer_stops_penetrate_less():
    p, d, x0 = case()
    over = []
    for k in (1e7, 1e8):
        r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-7), t_max=0.05, hardware={"stroke_limit": 0.004,
                                                                                       "stop_stiffness": k})
        over.append(r.stats.peak_stroke_m - 0.004)
    assert over[1] < 0.5 * over[0]  # a stiffer stop is closer to a rigid one


def test_slew_rate_bounds_the_voltage_rate():
    p, d, x0 = case()
    S = 5e3
    r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-8), t_max=0.05, out_dt=1e-4, hardware={"slew_rate": S})
    rate = np.abs(np.diff(r.V[:, 0]) / np.diff(r.t))
    assert rate.max() <= S * (1 + 1e-6)
    assert rate.max() > 0.9 * S  # it binds: the ideal voltage jumps at t = 0
    assert r.V[0, 0] == 0.0
    assert abs(r.energy_audit) < 1e-8
    # the slew rate holds the motor off its command while the voltage is below V_max: saturated time counts it
    assert r.saturated_time_any > 0 and np.abs(r.V).max() < 100.0
    why = " ".join(r.notes)
    assert "slew amplifier's states" in why and "(slew rate)" in why and "inductance" not in why  # only those on


@pytest.mark.slow
def test_a_fast_slew_rate_approaches_the_ideal_loop():
    p, d, x0 = case()
    ex = simulate(p, d, x0, t_max=T)
    errs = []
    for S in (1e6, 1e7):
        r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), t_max=T,
                     hardware={"slew_rate": S, "slew_tau": 1e-7})
        errs.append(np.abs(r.x[-1] - ex.x[-1]).max() / np.abs(ex.x[-1]).max())
    assert errs[1] < 0.3 * errs[0] and errs[1] < 1e-3, errs


@pytest.mark.parametrize("kind", [ProofMass, ReactionWheel])
@pytest.mark.slow
def test_inductance_converges_to_the_ideal_motor(kind):
    p, d, x0 = case(kind)
    ex = simulate(p, d, x0, t_max=T)
    errs = []
    for L in (1e-4, 1e-5):
        r = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), t_max=T, hardware={"inductance": L})
        assert abs(r.energy_audit) < 1e-8  # magnetic energy counted
        assert "no exact tail" in r.notes[0]
        errs.append(np.abs(r.x[-1] - ex.x[-1]).max() / np.abs(ex.x[-1]).max())
    assert 5 < errs[0] / errs[1] < 20, errs  # first order in L_a
    assert errs[1] < 1e-3


@pytest.mark.slow
def test_rk2_agrees_with_radau_on_every_limit():
    p, d, x0 = case()
    hw = {"current_limit": 8.0, "stroke_limit": 0.006, "stop_stiffness": 1e6, "slew_rate": 2e4, "slew_tau": 1e-4,
          "inductance": 1e-3}
    ra = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), t_max=0.05, hardware=hw)
    rk = simulate(p, d, x0, "rk2", {"step": 5e-6}, t_max=0.05, hardware=hw)
    np.testing.assert_allclose(rk.x[-1], ra.x[-1], atol=1e-5 * np.abs(x0).max())
    for k in ("J", "J_P_net", "J_R", "J_D"):
        assert getattr(rk.indices, k) == pytest.approx(getattr(ra.indices, k), rel=1e-4), k
    assert rk.stats.peak_current_A == pytest.approx(ra.stats.peak_current_A, rel=1e-3)


def test_bad_hardware_is_one_line_naming_the_field():
    p, d, x0 = case()
    with pytest.raises(ValueError, match="method: the exact engine does not model hardware limits"):
        simulate(p, d, x0, hardware={"current_limit": 5.0})
    with pytest.raises(ValueError, match=r"hardware.current_limit: must be a finite number > 0"):
        Hardware(current_limit=-1.0)
    with pytest.raises(ValueError, match=r"hardware.stop_damping_ratio: must be a number in \(0, 1\)"):
        Hardware(stop_damping_ratio=1.5)
    with pytest.raises(ValueError, match="hardware.volts: not a hardware field"):
        simulate(p, d, x0, "radau", hardware={"volts": 1})
    # a plant without proof masses has no end stops: the limit leaves it as it is
    pw = assemble(Beam(20.16, 1.339e7, 34.3, 1), [ReactionWheel(1, MOTOR)])
    dw, xw = lqr(pw.A, pw.B), modal_initial_state(pw, 1)
    a = simulate(pw, dw, xw, "radau", t_max=0.01, hardware={"stroke_limit": 0.01})
    b = simulate(pw, dw, xw, "radau", t_max=0.01)
    assert a.indices.J == pytest.approx(b.indices.J, rel=1e-9) and a.indices.J_stop is None
    # off is off: the ideal loop, on the exact engine
    assert simulate(p, d, x0, t_max=0.01, hardware=Hardware()).integrator == "exact"
