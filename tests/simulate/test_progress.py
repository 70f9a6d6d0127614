"""``simulate(progress=...)``: increasing simulated time, ending at ``t_end``, results unchanged."""

import time

import numpy as np
import pytest

import flexdamp.simulate.api as api
from flexdamp.actuators import DCMotor, ProofMass
from flexdamp.control import lqr
from flexdamp.plant import assemble
from flexdamp.simulate import modal_initial_state, simulate
from flexdamp.structure import Beam

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")


def case():
    p = assemble(Beam(20.16, 1.339e7, 34.3, 2), [ProofMass(2, DCMotor(0.4237, 0.4237, 2.3))])
    x0 = modal_initial_state(p, 1)
    return p, lqr(p.A, p.B), x0


@pytest.mark.parametrize("method,options", [("exact", None), ("rk2", {"step": 2e-5}), ("radau", {"rtol": 1e-6})])
def test_progress_increasing_ends_at_t_end_and_results_identical(monkeypatch, method, options):
    p, d, x0 = case()
    kw = dict(V_max=5.0, t_max=0.3, out_dt=0.01)
    plain = simulate(p, d, x0, method, options, **kw)
    monkeypatch.setattr(api._Every.__init__, "__defaults__", (0.0,))  # report at every chance
    calls: list[tuple[float, float]] = []
    seen = simulate(p, d, x0, method, options, progress=lambda t, T: calls.append((t, T)), **kw)
    ts = [t for t, _ in calls]
    assert len(ts) >= 3
    assert all(b > a for a, b in zip(ts[:-2], ts[1:-1]))  # increasing (the end may repeat the last)
    assert ts[-1] >= max(ts[:-1]) and ts[-1] == seen.t_end
    assert {T for _, T in calls} == {0.3}
    assert seen.indices.as_dict() == plain.indices.as_dict()
    assert seen.t_end == plain.t_end and seen.ended_by == plain.ended_by
    np.testing.assert_array_equal(seen.x, plain.x)


def test_progress_is_throttled():
    p, d, x0 = case()
    calls = []
    start = time.monotonic()
    simulate(p, d, x0, "rk2", {"step": 2e-5}, V_max=5.0, t_max=0.05, progress=lambda t, T: calls.append(t))
    wall = time.monotonic() - start
    # at most one call per 0.2 s of wall time, and the final one (however loaded the machine)
    assert 1 <= len(calls) <= wall / 0.2 + 1
