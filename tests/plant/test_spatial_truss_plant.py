"""Plants with a spatial truss bay: the planar bay as its in-plane special case, the locked bay a
clamped cantilever, six independent links, passivity, a saturated run's energy audit and Radau.

What is comparable with the planar truss, restricted to the x-y plane: the geometry of links 1-3
(the face ``z = -a`` is the planar bay, exactly, at any in-plane configuration), and with massless
links the whole in-plane ``M`` and ``K`` and the three face motors' input columns. What is not:
the spatial bay has six links and six motors (links 4-6 add damping, input and, with mass, inertia
in the plane too), so its in-plane ``C`` exceeds the planar one by the other three links' share.
"""

import numpy as np
import pytest
from support import MOTOR

from flexdamp.actuators import (
    DCMotor,
    PlanarTruss,
    PlanarTrussProofMass,
    ProofMass3D,
    SpatialTruss,
    SpatialTrussProofMass,
)
from flexdamp.actuators.spatial_truss_geometry import SpatialBayGeometry
from flexdamp.actuators.truss_geometry import BayGeometry
from flexdamp.control import lqr
from flexdamp.plant import assemble, assemble_spatial, controllable_families, modal_initial_state
from flexdamp.simulate import simulate
from flexdamp.structure import Beam3D

D, H = 0.606, 1.12
MOTOR_100V = DCMotor(0.4237, 0.4237, 2.3, V_max=100.0)  # the study's motor with the assumed 100 V limit
MASSLESS = dict(link_moving_mass=0.0, link_pivot_inertia=0.0, link_extension_inertia=0.0)
#: planar coordinate -> (spatial coordinate, sign): Z_x lateral = t_y, Z_y axial = t_x, theta (CCW) = -r_z
IN_PLANE = {"Z_x": ("t_y", 1.0), "Z_y": ("t_x", 1.0), "theta": ("r_z", -1.0)}


def beam3d(n=4):
    return Beam3D(20.16, 1.339e7, 34.3, 5.47e7, 2.02e6, 16.8, n_elements=n)


def to_plane(p3, pp):
    """``p3`` restricted to the planar plant's coordinates (every other coordinate held at zero)."""
    T = np.zeros((p3.n_q, pp.n_q))
    for j, c in enumerate(pp.coordinates):
        lab, _, local = c.rpartition(".")
        if lab.startswith("beam"):
            T[p3.index(c), j] = 1.0
        else:
            name, sign = IN_PLANE[local]
            T[p3.index(lab.replace("planar_", "spatial_") + "." + name), j] = sign
    return p3.transformed(T, pp.coordinates)


@pytest.mark.parametrize("Z", [(0.0, 0.0, 0.0), (0.04, -0.07, 0.12), (-0.1, 0.05, -0.2)])
def test_face_links_are_the_planar_bay_at_any_in_plane_configuration(Z):
    planar, spatial = BayGeometry(D, H), SpatialBayGeometry(D, H)
    Zp = planar.nominal + np.array(Z)  # (Z_x lateral, Z_y axial, theta CCW)
    Zs = np.array([Zp[1], Zp[0] - D, 0.0, 0.0, 0.0, -Zp[2]])  # centre (x, y, z), angles (r_x, r_y, r_z)
    np.testing.assert_allclose(spatial.lengths(Zs)[:3], planar.lengths(Zp), rtol=1e-14)
    Ts = spatial.T_l(Zs)[:3][:, [1, 0, 5]] * [1.0, 1.0, -1.0]
    np.testing.assert_allclose(Ts, planar.T_l(Zp), atol=1e-14)


@pytest.mark.parametrize("make", [
    lambda kw: (PlanarTruss(MOTOR, **kw), SpatialTruss(MOTOR, **kw)),
    lambda kw: (PlanarTruss(MOTOR, node=2, **kw), SpatialTruss(MOTOR, node=2, **kw)),
    lambda kw: (PlanarTrussProofMass(MOTOR, **kw), SpatialTrussProofMass(MOTOR, **kw)),
], ids=["root", "inserted", "tip"])
def test_restricted_to_the_plane_with_massless_links_it_is_the_planar_plant(make):
    planar_bay, spatial_bay = make(MASSLESS)
    p3 = assemble_spatial(beam3d(), [spatial_bay])
    pp = assemble(beam3d().planar(), [planar_bay])
    r = to_plane(p3, pp)
    for X in ("M", "K"):
        a, b = getattr(r, X), getattr(pp, X)
        assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max(), X
    np.testing.assert_allclose(r.F[:, :3], pp.F, rtol=1e-12, atol=1e-12 * np.abs(pp.F).max())  # the face's motors
    extra = r.C - pp.C  # the other three links' back-emf: positive semidefinite, their share exactly
    S = r.shaft_speed[3:]
    np.testing.assert_allclose(extra, MOTOR.damping * S.T @ S, atol=1e-9 * np.abs(pp.C).max())
    assert np.linalg.eigvalsh(extra).min() > -1e-9 * np.abs(pp.C).max()


def test_locked_root_bay_is_the_clamped_cantilever():
    locked = assemble_spatial(beam3d(), [SpatialTruss(MOTOR)]).locked_modes()
    bare = assemble_spatial(beam3d()).locked_modes()
    np.testing.assert_allclose(locked.omega, bare.omega, rtol=1e-10)


@pytest.mark.parametrize("bay", [SpatialTruss(MOTOR), SpatialTrussProofMass(MOTOR)], ids=["root", "tip"])
def test_six_links_control_all_six_plate_motions(bay):
    g = bay.geometry
    assert np.linalg.matrix_rank(g.T_l()) == 6
    p = assemble_spatial(beam3d(), [bay])
    plate = [p.index(f"{p.labels[0]}.{c}") for c in bay.coordinate_names()]
    assert np.linalg.matrix_rank(p.F[plate]) == 6
    assert controllable_families(p) == {"bending_y": True, "bending_z": True, "torsion": True, "axial": True}
    # a 3-D proof mass on the axis reaches no torsion: the bay does (the diagonals twist the plate)
    assert not controllable_families(assemble_spatial(beam3d(), [ProofMass3D(4, MOTOR, axis="z")]))["torsion"]


@pytest.mark.parametrize("bay", [SpatialTruss(MOTOR), SpatialTruss(MOTOR, node=1), SpatialTrussProofMass(MOTOR)],
                         ids=["root", "inserted", "tip"])
def test_unpowered_motion_is_only_damped(bay):
    p = assemble_spatial(beam3d(2), [bay])
    n, W, A = p.n_q, p.energy_matrix, p.A
    assert np.linalg.eigvalsh(p.M).min() > 0
    Q = np.zeros((2 * n, 2 * n))
    Q[n:, n:] = p.C
    # dE/dt = x' (W A + A' W) x = -qdot' C qdot: the links' motors only dissipate
    np.testing.assert_allclose(W @ A + A.T @ W, -Q, atol=1e-9 * np.abs(A.T @ W).max())
    assert np.linalg.eigvals(A).real.max() <= 1e-9 * np.abs(np.linalg.eigvals(A)).max()


def saturated_run(bay, method="exact", t_max=0.6):
    """The study's LQR on a 2-element beam with the bay, 2 kJ in the first y-bending mode (the
    motors saturate), the study's 100 V limit."""
    p = assemble_spatial(beam3d(2), [bay])
    x0 = modal_initial_state(p, 1, energy=2000.0, family="bending_y")
    return simulate(p, lqr(p.A, p.B, 1e4, 1.0), x0, method=method, t_max=t_max, energy_tol=1e-3)


@pytest.mark.parametrize("cls", [SpatialTruss, SpatialTrussProofMass])
def test_energy_audit_of_a_saturated_run_closes(cls):
    res = saturated_run(cls(MOTOR_100V))
    assert res.saturated_time_any > 0
    assert abs(res.energy_audit) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("cls", [SpatialTruss, SpatialTrussProofMass])
def test_saturated_run_agrees_with_radau(cls):
    exact = saturated_run(cls(MOTOR_100V), t_max=0.3)
    radau = saturated_run(cls(MOTOR_100V), "radau", t_max=0.3)
    assert exact.saturated_time_any > 0
    assert abs(radau.energy_audit) < 1e-6
    for name in ("J", "J_D", "J_P_net"):
        assert getattr(radau.indices, name) == pytest.approx(getattr(exact.indices, name), rel=1e-7), name


@pytest.mark.parametrize("make, match", [
    (lambda: assemble_spatial(beam3d(), [SpatialTruss(MOTOR, node=4)]), r"^spatial_truss\.node: must be an integer in \[0, 3\]"),
    (lambda: assemble_spatial(beam3d(), [SpatialTruss(MOTOR)], boundary="free"), r"^spatial_truss\.node: must be an integer in \[1, 3\]"),
    (lambda: assemble_spatial(beam3d(), [SpatialTrussProofMass(MOTOR, node=0)]), r"^spatial_truss_proof_mass\.node"),
    (lambda: assemble_spatial(beam3d(), [SpatialTruss(MOTOR, node=2), SpatialTrussProofMass(MOTOR, node=2)]),
     r"^spatial_truss_proof_mass\.node: node 2 already carries a truss bay"),
    (lambda: SpatialTruss(MOTOR, plate_polar_inertia=-1.0), r"^spatial_truss\.plate_polar_inertia: must be"),
    (lambda: SpatialTrussProofMass(MOTOR, link_offset=H), r"^spatial_truss_proof_mass\.link_offset: must be < h"),
    (lambda: SpatialTruss(MOTOR, d=0.0), r"^spatial_truss\.d: must be"),
])
def test_bad_input_names_the_field(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize("bay", [SpatialTruss(MOTOR), SpatialTruss(MOTOR, node=2), SpatialTrussProofMass(MOTOR)],
                         ids=["root", "inserted", "tip"])
def test_link_length_outputs_are_the_exact_geometry_linearised(bay):
    """The six ``link{i}.length_change`` rows against the bay's exact link lengths
    (:meth:`SpatialBayGeometry.lengths` at the moved plate): first-order agreement, the error falling
    as the square of the motion; the beam's own motion (plate held on its base) stretches no link."""
    p = assemble_spatial(beam3d(), [bay])
    lab = p.labels[0]
    names = [f"{lab}.link{i}.length_change" for i in range(1, 7)]
    assert set(names) <= set(p.outputs)
    rows = np.array([p.outputs[n] for n in names])
    plate = [p.index(f"{lab}.{c}") for c in bay.coordinate_names()]
    g = bay.geometry
    rng = np.random.default_rng(7)
    direction = rng.normal(size=6) * np.array([1, 1, 1, 0.5, 0.5, 0.5])
    errors = []
    for scale in (1e-3, 1e-4):
        q = np.zeros(p.n_q)
        q[plate] = scale * direction
        exact = g.lengths(g.nominal + q[plate]) - g.lengths()
        linear = rows @ q
        assert np.abs(linear - exact).max() < 1e-2 * np.abs(exact).max()
        errors.append(np.abs(linear - exact).max())
    assert 50 < errors[0] / errors[1] < 200  # second order: 100 for a tenth of the motion
    beam_only = np.setdiff1d(np.arange(p.n_q), plate)
    assert np.abs(rows[:, beam_only]).max() == 0.0


def test_face_link_outputs_are_the_planar_bays_in_the_plane():
    p3 = assemble_spatial(beam3d(), [SpatialTruss(MOTOR, **MASSLESS)])
    pp = assemble(beam3d().planar(), [PlanarTruss(MOTOR, **MASSLESS)])
    r = to_plane(p3, pp)
    for i in (1, 2, 3):
        np.testing.assert_allclose(r.outputs[f"spatial_truss[1].link{i}.length_change"],
                                   pp.outputs[f"planar_truss[1].link{i}.length_change"], atol=1e-14)


def test_a_runs_peak_link_strokes():
    res = saturated_run(SpatialTrussProofMass(MOTOR_100V))
    peaks = res.peak_outputs()
    assert len(peaks) == 6 and all(v > 0 for v in peaks.values())
    df = res.to_dataframe()
    for name, v in peaks.items():
        assert v == pytest.approx(np.abs(df[name]).max(), rel=1e-12)
