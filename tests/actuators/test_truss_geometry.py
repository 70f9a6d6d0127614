"""Truss bay geometry: nominal lengths and the Jacobians against finite differences.

The reference geometry is written out again here (independently of the package)
from parameters.md: pivots (0, 0), (0, 0), (2d, 0); plate ends C -+ R(theta)(d, 0).
"""

import math

import numpy as np
import pytest

from flexdamp.actuators.truss_geometry import BayGeometry

D, H = 0.606, 1.12


def exact(Z, d=D):
    """Link lengths and CCW angles from +X of the exact geometry."""
    zx, zy, th = Z
    left = (zx - d * math.cos(th), zy - d * math.sin(th))
    right = (zx + d * math.cos(th), zy + d * math.sin(th))
    ends = [left, right, right]
    pivots = [(0.0, 0.0), (0.0, 0.0), (2 * d, 0.0)]
    u = [(a[0] - p[0], a[1] - p[1]) for a, p in zip(ends, pivots)]
    return np.array([math.hypot(*v) for v in u]), np.array([math.atan2(v[1], v[0]) for v in u])


def central_difference(f, Z, step=1e-6):
    J = np.zeros((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = step
        J[:, j] = (f(np.asarray(Z) + e) - f(np.asarray(Z) - e)) / (2 * step)
    return J


def test_nominal_lengths_and_angles():
    g = BayGeometry(D, H)
    np.testing.assert_allclose(g.nominal, [D, H, 0.0])
    np.testing.assert_allclose(g.lengths(), [H, math.sqrt(4 * D**2 + H**2), H], rtol=1e-14)
    np.testing.assert_allclose(g.angles(), [math.pi / 2, math.atan2(H, 2 * D), math.pi / 2], rtol=1e-14)


def test_nominal_jacobians_closed_form():
    # hand derivation at Z = (d, h, 0): rows e_i . dA_i/dZ and n_i . dA_i/dZ / l_i
    g = BayGeometry(D, H)
    l2 = math.hypot(2 * D, H)
    np.testing.assert_allclose(
        g.T_l(), [[0, 1, -D], [2 * D / l2, H / l2, H * D / l2], [0, 1, D]], rtol=1e-13, atol=1e-15
    )
    np.testing.assert_allclose(
        g.T_phi(), [[-1 / H, 0, 0], [-H / l2**2, 2 * D / l2**2, 2 * D**2 / l2**2], [-1 / H, 0, 0]],
        rtol=1e-13, atol=1e-15,
    )


@pytest.mark.parametrize("dZ", [(0.0, 0.0, 0.0), (0.07, -0.11, 0.13), (-0.2, 0.3, -0.25)])
def test_jacobians_match_finite_differences(dZ):
    g = BayGeometry(D, H)
    Z = g.nominal + np.array(dZ)
    lengths, angles = exact(Z)
    np.testing.assert_allclose(g.lengths(Z), lengths, rtol=1e-14)
    np.testing.assert_allclose(g.angles(Z), angles, rtol=1e-14)
    for analytic, index in ((g.T_l(Z), 0), (g.T_phi(Z), 1)):
        fd = central_difference(lambda z: exact(z)[index], Z)
        np.testing.assert_allclose(analytic, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("field, kwargs, bad", [
    ("d", dict(d=-1.0, h=H), "-1"), ("d", dict(d=0.0, h=H), "0"),
    ("h", dict(d=D, h=0.0), "0"), ("h", dict(d=D, h=float("nan")), "nan"),
])
def test_bad_geometry(field, kwargs, bad):
    with pytest.raises(ValueError, match=rf"^planar_truss\.{field}: must be finite and > 0, got {bad}"):
        BayGeometry(**kwargs)


def test_the_root_plates_theta_turns_the_beam_against_the_slope_convention():
    # the README's one exception to its rotation convention: theta is counter-clockwise in the bay's own frame
    # (x lateral, y axial), so the tip of the beam the root plate carries moves by Z_x - L theta (+ its own y)
    from flexdamp.scenario import ScenarioBuilder, load_scenario

    plant = ScenarioBuilder(load_scenario(None)).plant("planar_truss")
    names = list(plant.coordinates)
    row = dict(zip(names, plant.tip_row))
    n = plant.beam.n_elements
    assert row["planar_truss[1].Z_x"] == 1.0 and row[f"beam.y{n}"] == 1.0
    assert row["planar_truss[1].theta"] == -plant.beam.length
