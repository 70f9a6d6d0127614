"""The Radau -> exact hand-over of a run with hardware limits (:class:`flexdamp.simulate.ode._Handover`):
once no voltage, current or stroke limit can act again, the exact engine finishes the run. Checked
against the same run on Radau to the end (``RadauOptions(handover=False)``), with the current limit
active early (half the free run's peak current)."""

import numpy as np
import pytest

from flexdamp.scenario import load_scenario
from flexdamp.study.cases import run_case

SCENARIO = """
[beam]
n_elements = 2
[simulation]
t_max = 3.0
out_dt = 0.01
[[study.cases]]
actuator = "proof_mass"
nodes = [1, 2]
[[study.cases]]
actuator = "planar_truss"
"""
INDICES = ("J", "J_P_net", "J_P_drawn", "J_P_abs", "J_D", "J_R")


@pytest.fixture(scope="module")
def sc(tmp_path_factory):
    path = tmp_path_factory.mktemp("handover") / "s.toml"
    path.write_text(SCENARIO)
    return load_scenario(path)


def _half_peak(sc, kind, controller=None):
    free = run_case(sc, kind, None, "mode1", controller=controller, out_dt=0.001).result
    return 0.5 * float(np.abs(free.current).max())


@pytest.mark.slow
@pytest.mark.parametrize("kind, controller", [("proof_mass", None), ("planar_truss", None)])
def test_handover_equals_radau_to_the_end(sc, kind, controller):
    limit = _half_peak(sc, kind, controller)
    hw = {"current_limit": limit}
    runs = {ho: run_case(sc, kind, None, "mode1", controller=controller, method="radau", options={"handover": ho},
                         hardware=hw).result for ho in (True, False)}
    handed, full = runs[True], runs[False]
    assert full.handover_time is None
    assert handed.handover_time is not None and 0 < handed.handover_time < handed.t_end
    assert any("handed over to the exact engine" in n for n in handed.notes)
    # the limit acted before the hand-over, never after
    assert handed.stats.peak_current_A == pytest.approx(limit, rel=1e-6)
    after = handed.t > handed.handover_time
    assert np.abs(handed.current[after]).max() < limit
    assert handed.saturated_time_any == pytest.approx(full.saturated_time_any, rel=1e-6)
    for k in INDICES:
        assert getattr(handed.indices, k) == pytest.approx(getattr(full.indices, k), rel=1e-8, abs=1e-9 * full.E0), k
    assert handed.tail_added == full.tail_added
    assert abs(handed.energy_audit) < 1e-9 and abs(full.energy_audit) < 1e-9


@pytest.mark.slow
def test_handover_before_the_first_output_time(sc):
    """The truss enters the invariant set (at ~0.18 s) before the first output time (out_dt 0.25 s):
    the event ends Radau's first solve before any sample of its own; Radau goes on to 0.25 s, the
    exact engine from there (its run ends on its output grid, so it must start on it to end at t_max)."""
    limit = _half_peak(sc, "planar_truss")
    runs = {ho: run_case(sc, "planar_truss", None, "mode1", method="radau", options={"handover": ho}, t_max=0.5,
                         out_dt=0.25, hardware={"current_limit": limit}).result for ho in (True, False)}
    handed, full = runs[True], runs[False]
    assert handed.handover_time == pytest.approx(0.25, abs=1e-12)
    assert handed.stats.peak_current_A == pytest.approx(limit, rel=1e-6)
    assert handed.t_end == full.t_end == 0.5
    for k in INDICES:
        assert getattr(handed.indices, k) == pytest.approx(getattr(full.indices, k), rel=1e-8, abs=1e-9 * full.E0), k
    assert np.all(np.diff(handed.t) > 0)


@pytest.mark.slow
def test_handover_without_the_power_split(sc):
    """``power_split=False``: the exact part ends at once on the invariant set (indices only) and its
    net power goes to the sum; the same J, J_P_net, J_D, J_R as with the split."""
    limit = _half_peak(sc, "planar_truss")
    runs = {split: run_case(sc, "planar_truss", None, "mode1", method="radau", t_max=0.5, out_dt=0.25,
                            power_split=split, hardware={"current_limit": limit}).result for split in (True, False)}
    assert runs[False].handover_time == runs[True].handover_time == pytest.approx(0.25)
    assert runs[False].indices.J_P_drawn is None
    for k in ("J", "J_P_net", "J_D", "J_R"):
        assert getattr(runs[False].indices, k) == pytest.approx(getattr(runs[True].indices, k), rel=1e-9), k
