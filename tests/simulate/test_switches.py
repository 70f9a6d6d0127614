"""The exact engine's switch record: its saturated stretches add up to the tally's saturation
time, and its switch times are where a dense Radau run's command crosses the limit."""

import numpy as np
import pytest

from flexdamp.actuators import DCMotor, ProofMass
from flexdamp.control import lqr
from flexdamp.plant import assemble
from flexdamp.simulate import modal_initial_state, simulate
from flexdamp.structure import Beam

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

V_MAX = 5.0


@pytest.fixture(scope="module")
def runs():
    p = assemble(Beam(20.16, 1.339e7, 34.3, 2), [ProofMass(2, DCMotor(0.4237, 0.4237, 2.3))])
    d = lqr(p.A, p.B)
    x0 = modal_initial_state(p, 1)
    kw = dict(V_max=V_MAX, t_max=0.5, out_dt=1e-4)
    return p, d, simulate(p, d, x0, "exact", None, **kw), simulate(p, d, x0, "radau", {"rtol": 1e-10}, **kw)


def test_stretches_add_up_to_the_saturation_time(runs):
    p, d, exact, _ = runs
    assert exact.n_switches >= 2 and exact.switch_times[0] == 0.0
    assert len(exact.switch_times) == exact.n_switches + 1  # the start's pattern, then each switch
    assert np.all(np.diff(exact.switch_times) > 0)
    for k in range(p.n_motors):
        iv = exact.saturated_intervals(k)
        assert np.all(iv[:, 1] > iv[:, 0])
        np.testing.assert_allclose(np.sum(iv[:, 1] - iv[:, 0]), exact.saturation_time[k], rtol=1e-9)


def test_switch_times_are_where_the_dense_command_crosses_the_limit(runs):
    p, d, exact, radau = runs
    cmd = -(radau.x @ d.K.T)[:, 0]  # the commanded voltage on Radau's dense output grid
    sat = np.abs(cmd) > V_MAX
    cross = np.nonzero(sat[1:] != sat[:-1])[0]
    # linear interpolation of |cmd| - V_max between the samples around each crossing
    f0, f1 = np.abs(cmd[cross]) - V_MAX, np.abs(cmd[cross + 1]) - V_MAX
    t_ref = radau.t[cross] + f0 / (f0 - f1) * (radau.t[cross + 1] - radau.t[cross])
    ours = exact.switch_times[1:]
    ours = ours[ours < radau.t[-1] - 1e-3]
    assert len(ours) == len(t_ref[t_ref < radau.t[-1] - 1e-3]) >= 2
    np.testing.assert_allclose(ours, t_ref[: len(ours)], atol=2e-6)


def test_the_table_names_each_motor(runs):
    p, _, exact, radau = runs
    df = exact.switches_dataframe()
    assert list(df.columns) == ["t"] + [f"{name}.limit" for name in p.drive_names]
    assert set(np.unique(df.iloc[:, 1:].to_numpy())) <= {-1, 0, 1}
    assert radau.switches_dataframe().empty
