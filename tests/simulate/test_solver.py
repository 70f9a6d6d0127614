"""The exact engine's solver object stepped by hand: the same run as ``simulate`` (bit for bit),
time never going back, the phases in order, and the run finishing once."""

import numpy as np
import pytest

from flexdamp.simulate import ClosedLoop, simulate
from flexdamp.simulate.exact import ExactSolver
from support import study_proof_masses

DEFAULTS = dict(t_max=600.0, energy_tol=1e-6, t_record=0.0, out_dt=0.01, h=None, levels=16,
                store_bytes=128.0 * 2**20)  # simulate's


def _indices(r):
    i = r.indices
    return np.array([i.J, i.J_P_net, i.J_P_drawn, i.J_P_abs, i.J_D, i.J_R])


@pytest.mark.parametrize("options", [dict(power_split=True), dict(power_split=False),
                                     dict(power_split=True, t_max=0.3)], ids=["linear-phase", "invariant-set", "time-limit"])
def test_stepping_by_hand_is_the_run(options):
    p, d, x0 = study_proof_masses()
    solver = ExactSolver(ClosedLoop(p, d.K, d.Q, d.R, S=d.S), x0, **{**DEFAULTS, **options})
    assert solver.status == "running" and solver.phase == "saturated" and solver.t == 0.0
    np.testing.assert_array_equal(solver.x, x0)
    phases, steps, message = [solver.phase], 0, None
    while solver.status == "running":
        t_before, switches = solver.t_units, solver.tally.n_switches
        message = solver.step()
        steps += 1
        assert solver.t_units >= t_before and solver.t == solver.grid.seconds(solver.t_units)
        assert solver.t_units > t_before or solver.status == "finished"  # every call takes a step
        assert solver.tally.n_switches - switches <= 1
        pr, lay = solver.region.probe @ solver.z, solver.layout  # the probe is the state's, in its region
        for block in (lay.command, lay.command_rate, lay.voltage, lay.current):
            np.testing.assert_allclose(solver.pr[block], pr[block], rtol=0, atol=1e-9 * np.abs(pr[block]).max())
        if solver.phase != phases[-1]:
            phases.append(solver.phase)
    assert message == solver.ended_by and solver.status == "finished"
    with pytest.raises(RuntimeError, match="finished"):
        solver.step()
    result = solver.finish()
    assert solver.finish() is result  # assembled once
    ref = simulate(p, d, x0, t_max=options.get("t_max", 600.0), power_split=options["power_split"])
    np.testing.assert_array_equal(_indices(result), _indices(ref))
    np.testing.assert_array_equal(result.t, ref.t)
    np.testing.assert_array_equal(result.x, ref.x)
    assert (result.ended_by, result.n_switches, result.stats) == (ref.ended_by, ref.n_switches, ref.stats)
    assert steps > result.n_switches > 10
    expect = {"linear-phase": (["saturated", "linear"], "energy_tolerance"),
              "invariant-set": (["saturated"], "invariant_set"),
              "time-limit": (["saturated"], "time_limit")}
    key = "time-limit" if "t_max" in options else "linear-phase" if options["power_split"] else "invariant-set"
    assert (phases, result.ended_by) == expect[key]


def test_finish_needs_a_finished_run():
    p, d, x0 = study_proof_masses()
    solver = ExactSolver(ClosedLoop(p, d.K, d.Q, d.R, S=d.S), x0, **{**DEFAULTS, "power_split": True})
    solver.step()
    assert solver.t > 0 and solver.status == "running"
    with pytest.raises(RuntimeError, match="not finished"):
        solver.finish()
