"""The sampled controller with the amplifier's current limit, exact hold by hold
(:mod:`flexdamp.simulate.sampled_limit`), against independent truth: the exact holds of
:mod:`flexdamp.simulate.sampled` where the limit is never reached, the hold-by-hold Radau path
(:mod:`flexdamp.simulate.sampled_ode`, a second method: the hardware ODE with its window clip,
integrated with tight tolerances) where it binds, and the energy audit computed from the indices."""

import numpy as np
import pytest

from flexdamp.actuators import DCMotor, PlanarTruss, ProofMass
from flexdamp.control import lqr
from flexdamp.metrics import energy_audit
from flexdamp.plant import assemble, modal_initial_state
from flexdamp.simulate import ClosedLoop, Hardware, RadauOptions, simulate
from flexdamp.simulate.sampled_limit import run_sampled_limited
from flexdamp.simulate.sampled_ode import run_sampled_ode
from flexdamp.structure import Beam

MOTOR = DCMotor(0.4237, 0.4237, 2.3)
KEYS = ("J", "J_P_net", "J_P_abs", "J_P_drawn", "J_D", "J_R")


def _case(kind):
    act = ProofMass(1, MOTOR) if kind == "proof_mass" else PlanarTruss(motor=MOTOR)
    p = assemble(Beam(20.16, 1.339e7, 34.3, 1), [act])
    d = lqr(p.A, p.B, 1e4, 1.0)
    return p, d, modal_initial_state(p, 1, energy=100.0 if kind == "proof_mass" else 20.0)


@pytest.mark.parametrize("delay", [False, True])
def test_an_unreached_current_limit_is_the_exact_holds(delay):
    """With ``I_max`` far above any current, the run (and its exact remainder) is that of the exact holds."""
    p, d, x0 = _case("proof_mass")
    kw = dict(t_max=4.0, sample_rate=50.0, delay=delay)
    ref = simulate(p, d, x0, **kw)
    r = simulate(p, d, x0, hardware={"current_limit": 1e6}, **kw)  # hands over to the plain blocks at once
    loop = ClosedLoop(p, d.K, d.Q, d.R, S=d.S, hardware=Hardware(current_limit=1e6))
    by_hold = run_sampled_limited(loop, x0, 50.0, delay, t_max=4.0, energy_tol=kw.get("energy_tol", 1e-6),
                                  blocks=False)  # the limited holds all the way
    for run in (r, by_hold):
        assert run.integrator == "sampled exact (current limit)" and run.n_switches == 0
        assert ref.tail_added and run.tail_added and run.t_end == ref.t_end
        for k in KEYS:
            assert getattr(run.indices, k) == pytest.approx(getattr(ref.indices, k), rel=1e-10), k
        np.testing.assert_allclose(run.x[-1], ref.x[-1], rtol=0, atol=1e-10 * np.abs(ref.x[-1]).max())


@pytest.mark.slow
@pytest.mark.parametrize("kind, I_max, delay, V_max", [("proof_mass", 4.0, False, None), ("proof_mass", 4.0, True, None),
                                                       ("planar_truss", 8.0, True, None),
                                                       ("planar_truss", 1.0, True, 5.0)])
def test_a_binding_current_limit_matches_the_hold_by_hold_radau_run(kind, I_max, delay, V_max):
    """The limit binds (the free run's current passes it), on one motor and on the planar truss's
    three links; at V_max = 5 V the held command is clipped to the supply (an edge of the window
    empty) and the links are back-driven past V_max + R_a I_max (the supply wins: the current
    passes the limit, regenerating): every one of the five laws is visited."""
    p, d, x0 = _case(kind)
    T = 0.2
    free = simulate(p, d, x0, t_max=T, sample_rate=50.0, delay=delay, out_dt=1e-3, V_max=V_max)
    loop = ClosedLoop(p, d.K, d.Q, d.R, S=d.S, V_max=V_max, hardware=Hardware(current_limit=I_max))
    ref = run_sampled_ode(loop, x0, 50.0, delay, "radau", RadauOptions(rtol=1e-10), t_max=T, energy_tol=1e-9)
    r = run_sampled_limited(loop, x0, 50.0, delay, t_max=T, energy_tol=1e-9)
    assert free.stats.peak_current_A is None and np.abs(free.current).max() > 1.1 * I_max
    assert r.n_switches > 0 and not r.tail_added and not ref.tail_added and r.t_end == pytest.approx(ref.t_end)
    for k in ("J", "J_P_net", "J_D", "J_R"):
        assert getattr(r.indices, k) == pytest.approx(getattr(ref.indices, k), rel=1e-8), k
    # |V i| split on the sub-grid against Radau's direct integral of |V i|
    assert r.indices.J_P_abs == pytest.approx(ref.indices.J_P_abs, rel=1e-7)
    np.testing.assert_allclose(r.x[-1], ref.x[-1], rtol=0, atol=1e-8 * np.abs(x0).max())
    # Radau reads the peak at its steps (a lower bound); here the extrema inside a cell are located
    assert ref.stats.peak_current_A * (1 - 1e-9) <= r.stats.peak_current_A <= ref.stats.peak_current_A * (1 + 1e-5)
    if V_max is None:  # never past the limit beyond rounding
        assert r.stats.peak_current_A <= I_max * (1 + 1e-12) and r.stats.peak_current_A == pytest.approx(I_max)
    else:  # the supply wins: past the limit
        assert r.stats.peak_current_A > 1.5 * I_max


@pytest.mark.parametrize("kind, I_max", [("proof_mass", 4.0), ("planar_truss", 8.0)])
def test_the_energy_audit_closes_under_the_limit(kind, I_max):
    """What the motors put in, net, less the copper loss, is what the structure lost."""
    p, d, x0 = _case(kind)
    r = simulate(p, d, x0, t_max=0.5, sample_rate=50.0, delay=True, hardware={"current_limit": I_max})
    assert r.n_switches > 0
    i = r.indices
    audit = energy_audit(r.E0, float(p.energy(r.x[-1])), i.J_P_net, i.J_R)
    assert abs(audit) < 1e-10 and r.energy_audit == pytest.approx(audit, abs=1e-14)
    assert i.J_P_abs >= abs(i.J_P_net) and i.J_P_drawn >= 0


def test_end_stops_stay_on_the_ode_path():
    p, d, x0 = _case("proof_mass")
    with pytest.raises(ValueError, match="^method: the exact engine does not model hardware limits"):
        simulate(p, d, x0, sample_rate=50.0, hardware={"current_limit": 4.0, "stroke_limit": 0.01})
