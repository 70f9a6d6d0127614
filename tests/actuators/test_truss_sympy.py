"""Linearised mass matrices of both truss actuators against an independent SymPy derivation.

Every body's absolute position is written from the bay geometry with SymPy
(``sqrt``/``atan2`` of the exact link vectors), differentiated in time, and the
kinetic energy's Hessian with respect to the velocities is taken at the nominal
configuration. Bodies of a link (the study's Eq. 4.12, generalised to a moving
base): a rotating body of inertia ``J_phi`` turning with the link's absolute
angle, a point mass ``m`` fixed on the rotating link at the nominal distance
``l_i - r`` from its pivot, and the extension inertia ``1/2 J_l ldot^2``.
"""

import numpy as np
import pytest
import sympy as sp
from sympy.physics.vector import dynamicsymbols

from flexdamp.actuators import DCMotor, PlanarTruss, PlanarTrussProofMass
from flexdamp.plant import assemble
from flexdamp.structure import Beam

t = sp.Symbol("t")
PARAMS = dict(d=0.606, h=1.12, M=20.0, J=20.0, m=2.0, r=0.3, Jphi=0.5, Jl=2.0)
MOTOR = DCMotor(K_T=0.4237, K_B=0.4237, R_a=2.3)


def rot(a):
    return sp.Matrix([[sp.cos(a), -sp.sin(a)], [sp.sin(a), sp.cos(a)]])


def bay_energy(origin, alpha, zx, zy, th, p):
    """Kinetic energy of a bay whose base origin (on the beam axis) is ``origin`` and CCW angle ``alpha``.

    Positions in (lateral, axial); ``zx, zy, th`` the plate's motion relative to the base.
    """
    d, h = p["d"], p["h"]
    R = rot(alpha)
    pivots = [sp.Matrix([-d, 0]), sp.Matrix([-d, 0]), sp.Matrix([d, 0])]
    centre = sp.Matrix([zx, h + zy])
    ends = [centre + rot(th) * sp.Matrix([-d, 0])] + [centre + rot(th) * sp.Matrix([d, 0])] * 2
    T = 0
    plate = origin + R * centre
    v = plate.diff(t)
    T += sp.Rational(1, 2) * p["M"] * v.dot(v) + sp.Rational(1, 2) * p["J"] * (alpha + th).diff(t) ** 2
    nominal = {zx: 0, zy: 0, th: 0}
    for P, A in zip(pivots, ends):
        u = A - P
        length = sp.sqrt(u[0] ** 2 + u[1] ** 2)
        psi = alpha + sp.atan2(u[1], u[0])  # absolute link angle
        arm = length.subs(nominal) - p["r"]  # the mass rides at the nominal distance l - r
        mass = origin + R * P + arm * sp.Matrix([sp.cos(psi), sp.sin(psi)])
        vm = mass.diff(t)
        T += sp.Rational(1, 2) * (p["m"] * vm.dot(vm) + p["Jphi"] * psi.diff(t) ** 2 + p["Jl"] * length.diff(t) ** 2)
    return T


def velocity_hessian(T, q):
    v = sp.symbols(f"v0:{len(q)}")
    T = T.subs({qi.diff(t): vi for qi, vi in zip(q, v)}).subs({qi: 0 for qi in q})
    return np.array(sp.hessian(T, v).evalf(30).tolist(), dtype=float)


def truss(cls, **kw):
    p = PARAMS
    return cls(MOTOR, d=p["d"], h=p["h"], plate_mass=p["M"], plate_inertia=p["J"], link_moving_mass=p["m"],
               link_offset=p["r"], link_pivot_inertia=p["Jphi"], link_extension_inertia=p["Jl"], **kw)


def test_root_truss_mass_matrix():
    zx, zy, th = q = dynamicsymbols("zx zy th")
    # base on the ground; its origin is the beam axis at the base, truss X = d
    T = bay_energy(sp.Matrix([0, 0]), 0, zx, zy, th, PARAMS)
    expected = velocity_hessian(T, q)

    beam = Beam(length=20.16, EI=1.339e7, mass_per_length=34.3, n_elements=4)
    plant = assemble(beam, [truss(PlanarTruss)])
    idx = [plant.index(f"planar_truss[1].{c}") for c in ("Z_x", "Z_y", "theta")]
    part = plant.mass_parts["planar_truss[1]"]
    np.testing.assert_allclose(part[np.ix_(idx, idx)], expected, rtol=1e-10, atol=1e-12)
    others = np.setdiff1d(np.arange(plant.n_q), idx)
    assert np.all(part[others] == 0) and np.all(part[:, others] == 0)


@pytest.mark.parametrize("node", [None, 2])
def test_tip_truss_mass_matrix(node):
    y, beta, zx, zy, th = q = dynamicsymbols("y beta zx zy th")
    # base moves with the node: lateral y, slope beta (CCW angle -beta); axial motion neglected
    x_node = sp.Float(7.3)  # any constant axial position; it cannot enter the velocities
    T = bay_energy(sp.Matrix([y, x_node]), -beta, zx, zy, th, PARAMS)
    expected = velocity_hessian(T, q)

    beam = Beam(length=20.16, EI=1.339e7, mass_per_length=34.3, n_elements=4)
    plant = assemble(beam, [truss(PlanarTrussProofMass, node=node)])
    k = 4 if node is None else node
    lab = "planar_truss_proof_mass[1]"
    idx = [plant.index(f"beam.y{k}"), plant.index(f"beam.beta{k}")] + [
        plant.index(f"{lab}.{c}") for c in ("Z_x", "Z_y", "theta")
    ]
    part = plant.mass_parts[lab]
    np.testing.assert_allclose(part[np.ix_(idx, idx)], expected, rtol=1e-10, atol=1e-12)
    others = np.setdiff1d(np.arange(plant.n_q), idx)
    assert np.all(part[others] == 0) and np.all(part[:, others] == 0)


@pytest.mark.parametrize("n_elements", [1, 2])
def test_beam_on_moving_plate_mass_matrix(n_elements):
    """Beam kinetic energy with the plate's rigid motion, by integrating Hermite shape functions."""
    length, rho = 20.16, 34.3
    he = length / n_elements
    s = sp.Symbol("s")
    N = [1 - 3 * s**2 + 2 * s**3, he * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3, he * (s**3 - s**2)]
    names = ["Zx", "Zy", "th"] + [f"{a}{k}" for k in range(1, n_elements + 1) for a in ("y", "b")]
    v = sp.symbols(names)  # velocities; the energy is quadratic in them
    Zx, Zy, th = v[:3]
    nodal = [0, 0] + list(v[3:])  # node 0 clamped to the plate
    T = sp.Rational(1, 2) * rho * length * Zy**2  # axial translation of the whole beam
    for e in range(n_elements):
        x = (e + s) * he
        w = Zx - th * x + sum(Ni * qi for Ni, qi in zip(N, nodal[2 * e : 2 * e + 4]))
        T += sp.Rational(1, 2) * rho * he * sp.integrate(sp.expand(w**2), (s, 0, 1))
    expected = np.array(sp.hessian(T, v).evalf(30).tolist(), dtype=float)

    beam = Beam(length=length, EI=1.339e7, mass_per_length=rho, n_elements=n_elements)
    plant = assemble(beam, [truss(PlanarTruss)])
    assert plant.coordinates[:3] == ("planar_truss[1].Z_x", "planar_truss[1].Z_y", "planar_truss[1].theta")
    np.testing.assert_allclose(plant.mass_parts["beam"], expected, rtol=1e-10, atol=1e-9)
