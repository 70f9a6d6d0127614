"""The hardware limits on the combinations they were once refused: under a compensator (LQG, IFF) and
with a sampled controller, each against an independent method: the exact engine (or the exact holds)
where the limit never binds, RK2 against Radau where it does, and the energy audit."""

import numpy as np
import pytest

from flexdamp.actuators import DCMotor, ProofMass
from flexdamp.control import iff, lqg, lqr
from flexdamp.plant import assemble, modal_initial_state
from flexdamp.plant.sensors import location_sensors
from flexdamp.simulate import ClosedLoop, RadauOptions, RK2Options, simulate
from flexdamp.simulate.sampled_ode import run_sampled_ode
from flexdamp.structure import Beam

MOTOR = DCMotor(0.4237, 0.4237, 2.3)


@pytest.fixture(scope="module")
def case():
    p = assemble(Beam(20.16, 1.339e7, 34.3, 1), [ProofMass(1, MOTOR)])
    d = lqr(p.A, p.B, 1e4, 1.0)
    return p, d, modal_initial_state(p, 1, energy=100.0)


def _close(a, b, rel, keys=("J", "J_D", "J_R", "J_P_abs")):
    for k in keys:
        assert getattr(a.indices, k) == pytest.approx(getattr(b.indices, k), rel=rel), k
    # the net electrical energy is a small difference of drawn and returned: held to the absolute
    assert a.indices.J_P_net == pytest.approx(b.indices.J_P_net, abs=rel * b.indices.J_P_abs)


@pytest.mark.slow
def test_lqg_with_an_idle_current_limit_is_the_exact_engines_run(case):
    p, d, x0 = case
    comp = lqg(p, d, location_sensors(p), 1.0, voltage_noise=1e-2)
    ref = simulate(p, comp, x0, t_max=0.1)
    r = simulate(p, comp, x0, "radau", RadauOptions(rtol=1e-10), t_max=0.1, hardware={"current_limit": 1e6})
    assert r.stats.peak_current_A < 1e6 and ref.tail_added == r.tail_added
    _close(r, ref, 1e-6)
    np.testing.assert_allclose(r.compensator_x[-1], ref.compensator_x[-1], atol=1e-6 * np.abs(ref.compensator_x).max())


@pytest.mark.slow
@pytest.mark.parametrize("law", ["lqg", "iff"])
def test_compensator_under_a_binding_current_limit_rk2_matches_radau_and_the_audit_closes(case, law):
    p, d, x0 = case
    comp = lqg(p, d, location_sensors(p), 1.0, voltage_noise=1e-2) if law == "lqg" else iff(p, 50.0)
    T = 0.02
    free = simulate(p, comp, x0, "radau", RadauOptions(rtol=1e-9), t_max=T, out_dt=1e-4)
    I_max = 0.5 * np.abs(free.current).max()  # without the limit the current passes it twice over
    hw = {"current_limit": I_max}
    a = simulate(p, comp, x0, "radau", RadauOptions(rtol=1e-9), t_max=T, hardware=hw)
    b = simulate(p, comp, x0, "rk2", RK2Options(step=5e-6), t_max=T, hardware=hw)
    assert a.stats.peak_current_A == pytest.approx(I_max, rel=1e-9)
    assert np.abs(a.current).max() <= I_max * (1 + 1e-9)
    assert abs(a.energy_audit) < 1e-7 and abs(b.energy_audit) < 1e-5
    _close(b, a, 1e-4)


def test_compensator_refuses_the_inductance(case):
    p, d, x0 = case
    with pytest.raises(ValueError, match="^hardware.inductance: not modelled under the compensator"):
        simulate(p, iff(p, 50.0), x0, "radau", hardware={"inductance": 1e-3})


@pytest.mark.slow
def test_sampled_ode_without_limits_is_the_exact_holds(case):
    """The hold-by-hold ODE path with no limit acting against the exact holds of the same sampled loop
    (a low V_max keeps both saturated to t_max, so neither adds a remainder: the same interval)."""
    p, d, x0 = case
    kw = dict(t_max=0.3, V_max=20.0, sample_rate=50.0, delay=True)
    ref = simulate(p, d, x0, **kw)
    loop = ClosedLoop(p, d.K, d.Q, d.R, V_max=20.0, S=d.S)
    r = run_sampled_ode(loop, x0, 50.0, True, "radau", RadauOptions(rtol=1e-10), t_max=0.3, energy_tol=1e-6)
    assert not ref.tail_added and not r.tail_added and ref.t_end == pytest.approx(r.t_end)
    _close(r, ref, 1e-6, keys=("J", "J_D", "J_R"))
    # the ODE path integrates |V i| directly: the holds' split (sub-intervals graded from the motor
    # pole at each hold's start, a cell whose power changes sign halved until the split converges)
    # agrees; on uniform sub-intervals it gave J_P_abs 0.405 J, below its own |J_P_net| = 0.4065 J,
    # which cannot be; without the halving it agreed to 7e-7
    assert ref.indices.J_P_abs == pytest.approx(r.indices.J_P_abs, rel=1e-9)
    assert ref.indices.J_P_drawn == pytest.approx(r.indices.J_P_drawn, rel=1e-8)
    assert ref.indices.J_P_drawn > 0.03 * ref.indices.J_P_abs  # the split is not trivial here
    assert ref.indices.J_P_abs >= abs(ref.indices.J_P_net) and r.indices.J_P_abs >= abs(r.indices.J_P_net)
    np.testing.assert_allclose(r.x[-1], ref.x[-1], atol=1e-7 * np.abs(x0).max())


@pytest.mark.slow
def test_sampled_with_a_binding_current_limit_rk2_matches_radau(case):
    p, d, x0 = case
    kw = dict(t_max=0.06, sample_rate=50.0, delay=False, hardware={"current_limit": 4.0})
    a = simulate(p, d, x0, "radau", RadauOptions(rtol=1e-9), **kw)
    b = simulate(p, d, x0, "rk2", RK2Options(step=5e-6), **kw)
    free = simulate(p, d, x0, t_max=0.06, sample_rate=50.0)
    assert np.abs(free.current).max() > 4.5
    assert a.stats.peak_current_A == pytest.approx(4.0, rel=1e-9) and b.stats.peak_current_A <= 4.0 * (1 + 1e-9)
    assert abs(a.energy_audit) < 1e-7 and abs(b.energy_audit) < 1e-5
    assert a.integrator == "sampled radau" and not a.tail_added
    _close(b, a, 1e-4)


def test_sampled_refuses_the_exact_method_with_end_stops_and_the_slew_rate(case):
    p, d, x0 = case
    with pytest.raises(ValueError, match="^method: the exact engine does not model hardware limits"):
        simulate(p, d, x0, sample_rate=50.0, hardware={"current_limit": 4.0, "stroke_limit": 0.01})
    with pytest.raises(ValueError, match="^sample_rate: a sampled controller models the current limit"):
        simulate(p, d, x0, "radau", sample_rate=50.0, hardware={"slew_rate": 1e4})
