"""The probe's named blocks against the quantities they name: commands, voltages, currents and
their derivatives, from a region's probe matrix and from the loop and the region's flow."""

import numpy as np
import pytest

from flexdamp.simulate import ClosedLoop
from flexdamp.simulate.exact.probe import ProbeLayout, probe_layout
from flexdamp.simulate.exact.regions import RegionCache
from support import study_proof_masses


def test_layout_blocks_tile_the_probe():
    lay = ProbeLayout(3)
    blocks = [getattr(lay, name) for name in ProbeLayout.ROWS]
    assert [(b.start, b.stop) for b in blocks] == [(3 * k, 3 * k + 3) for k in range(8)]
    assert lay.size == 24 and lay.outputs == slice(6, 12) and probe_layout(3) is probe_layout(3)
    with pytest.raises(ValueError, match="rows"):
        lay.stack(command=np.zeros((3, 2)))


@pytest.mark.parametrize("pattern", [(0, 0, 0), (1, 0, -1)])
def test_named_blocks_are_the_loop_quantities(pattern):
    p, d, x0 = study_proof_masses()
    loop = ClosedLoop(p, d.K, d.Q, d.R)
    region = RegionCache(p.A, p.B, d.K, loop.V_max, {"J": loop.forms["J"]}, loop.current_matrix, 1e-4, 4)[pattern]
    lay, z = region.layout, np.append(x0, 1.0)
    pr = region.probe @ z
    V = np.where(np.array(pattern) == 0, loop.command(x0), np.array(pattern) * loop.V_max)
    np.testing.assert_allclose(pr[lay.command], loop.command(x0), rtol=1e-14)
    np.testing.assert_allclose(pr[lay.voltage], V, rtol=1e-14)
    i = p.currents(x0, V)
    np.testing.assert_allclose(pr[lay.current], i, rtol=1e-10, atol=1e-12 * np.abs(i).max())
    np.testing.assert_array_equal(pr[lay.outputs], np.concatenate([pr[lay.voltage], pr[lay.current]]))
    # the rates: each block of the probe at z' = Ahat z is the next one (the region's flow)
    dz = region.Ahat @ z
    for value, rate in (("command", "command_rate"), ("voltage", "voltage_rate"), ("current", "current_rate"),
                        ("voltage_rate", "voltage_accel"), ("current_rate", "current_accel")):
        ahead = (region.probe @ dz)[getattr(lay, value)]
        np.testing.assert_allclose(pr[getattr(lay, rate)], ahead, rtol=1e-12, atol=1e-9)
