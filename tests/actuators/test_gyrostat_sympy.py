"""The 3-D reaction wheel's mass and gyroscopic matrices against an independent SymPy derivation.

A carrier oriented by Euler angles ``R = Rx(a1) Ry(a2) Rz(a3)`` (to second order in the angles) carries a stator and an
axisymmetric wheel spinning about a body-fixed axis at ``Omega + thetadot``. Kinetic energy from the
body angular velocity ``omega = vee(R' Rdot)``; Lagrange's equations linearised about rest give
``M q'' + G q' + K q = 0``, compared with the wheel's bodies (mass and gyroscopic matrices) at a free
node, where the node's rotation vector is ``(phi, -gamma, beta)`` and so ``(a1, a2, a3) = (phi, -gamma, beta)``
to first order.
"""

import numpy as np
import pytest
import sympy as sp

from flexdamp.actuators import DCMotor, Kinematics3D, ReactionWheel3D
from flexdamp.structure import Beam3D

t = sp.Symbol("t")
MOTOR = DCMotor(0.4237, 0.4237, 2.3)


def euler(a1, a2, a3):
    """``Rx Ry Rz`` with cos and sin to second order: exact to the order the linearisation sees."""
    c = lambda a: 1 - a**2 / 2
    s = lambda a: a
    Rx = sp.Matrix([[1, 0, 0], [0, c(a1), -s(a1)], [0, s(a1), c(a1)]])
    Ry = sp.Matrix([[c(a2), 0, s(a2)], [0, 1, 0], [-s(a2), 0, c(a2)]])
    Rz = sp.Matrix([[c(a3), -s(a3), 0], [s(a3), c(a3), 0], [0, 0, 1]])
    return Rx * Ry * Rz


EPS = sp.Symbol("eps")


def truncated(expr, small, order):
    """``expr`` to total degree ``order`` in the ``small`` symbols."""
    e = sp.expand(expr.subs({v: EPS * v for v in small}, simultaneous=True))
    return sum(e.coeff(EPS, k) for k in range(order + 1))


def sympy_linear(axis, I1, I2, It, spin):
    """``M, G, K`` of Lagrange's equations about rest, from the kinetic energy's second derivatives:
    ``M = T_{qd qd}``, ``G = T_{qd q} - T_{q qd}`` and ``K = -T_{q q}`` (no potential energy); every
    expression is kept to second order in the small angles and rates (all the linearisation sees)."""
    q = sp.symbols("a1 a2 a3 th")
    qd = sp.symbols("a1d a2d a3d thd")
    small = q + qd
    I1, I2, It, spin = (sp.nsimplify(v) for v in (I1, I2, It, spin))
    R = euler(*q[:3]).applyfunc(lambda e: truncated(e, small, 2))
    W = (R.T * sum((R.diff(q[k]) * qd[k] for k in range(3)), sp.zeros(3, 3))).applyfunc(
        lambda e: truncated(e, small, 2))  # R' Rdot
    omega = sp.Matrix([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2  # vee of the skew part
    a = sp.Matrix(axis)
    Jw = I2 * a * a.T + It * (sp.eye(3) - a * a.T)
    w_wheel = omega + (spin + qd[3]) * a
    T = truncated(sp.Rational(1, 2) * I1 * omega.dot(omega) + sp.Rational(1, 2) * (w_wheel.T * Jw * w_wheel)[0],
                  small, 2)

    def second(u, v):
        return np.array([[float(sp.diff(T, ui, vj)) for vj in v] for ui in u])  # T is quadratic: constants

    T_dd, T_dq, T_qq = second(qd, qd), second(qd, q), second(q, q)
    return T_dd, T_dq - T_dq.T, -T_qq


def code_matrices(axis, I1, I2, It, spin):
    beam = Beam3D(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, n_elements=1)
    names = tuple(f"beam.{d}{k}" for k in (0, 1) for d in ("u", "y", "z", "phi", "beta", "gamma"))
    wheel = ReactionWheel3D(0, MOTOR, axis=axis, stator_mass=0.0, stator_inertia=I1, wheel_mass=0.0,
                            wheel_inertia=I2, wheel_transverse_inertia=It, spin_rate=spin)
    coords = names + ("reaction_wheel_3d[1].theta",)
    kin = Kinematics3D(beam, coords, {id(wheel): "reaction_wheel_3d[1]"}, boundary="free")
    bodies = wheel.bodies(kin)
    M = sum(b.mass_matrix() for b in bodies)
    G = sum(g for g in (b.gyroscopic_matrix() for b in bodies) if g is not None)
    # (a1, a2, a3, theta) = (phi0, -gamma0, beta0, theta)
    P = np.zeros((len(coords), 4))
    for j, (name, sign) in enumerate((("beam.phi0", 1), ("beam.gamma0", -1), ("beam.beta0", 1),
                                      ("reaction_wheel_3d[1].theta", 1))):
        P[coords.index(name), j] = sign
    return P.T @ M @ P, P.T @ G @ P


@pytest.mark.parametrize("axis", [pytest.param((1, 0, 0), marks=pytest.mark.slow),
                                  pytest.param((0, 0, 1), marks=pytest.mark.slow), (0, 1, 0)])
def test_wheel_matrices_match_lagrange(axis):
    I1, I2, It, spin = 8.0, 12.0, 5.0, 30.0
    Ms, Gs, Ks = sympy_linear(axis, I1, I2, It, spin)
    Mc, Gc = code_matrices(axis, I1, I2, It, spin)
    np.testing.assert_allclose(Mc, Ms, atol=1e-12)
    np.testing.assert_allclose(Gc, Gs, atol=1e-12)
    assert np.abs(Gs).max() == pytest.approx(I2 * spin)  # the gyroscopic coupling is there, and is h
    assert np.abs(Ks).max() < 1e-12  # steady spin: no stiffness
