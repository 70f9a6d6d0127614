"""The 3-D plant: restricted to the x-y plane it is the planar plant (beam and every 3-D actuator), its
gyroscopic matrix does no work (the energy audit of a spinning-wheel run closes) and splits a bending
pair as the two-degree-of-freedom gyroscope does."""

import numpy as np
import pytest
from support import MOTOR

from flexdamp.actuators import ProofMass, ProofMass3D, ReactionWheel, ReactionWheel3D
from flexdamp.control import lqr
from flexdamp.plant import (
    assemble,
    assemble_spatial,
    controllable_families,
    modal_initial_state,
    planar_restriction,
)
from flexdamp.simulate import simulate
from flexdamp.structure import Beam3D

L, EI, RHO, EA, GJ, RHO_P = 20.16, 1.339e7, 34.3, 5.47e7, 2.02e6, 16.8


def beam3d(n=4):
    return Beam3D(L, EI, RHO, EA, GJ, RHO_P, n_elements=n)


def planar_names(plant):
    """The planar plant's coordinates in the 3-D plant's labels."""
    return [c.replace("proof_mass[", "proof_mass_3d[").replace("reaction_wheel[", "reaction_wheel_3d[")
            for c in plant.coordinates]


def residuals(p3, pp):
    r = planar_restriction(p3, planar_names(pp))
    return {X: np.abs(getattr(r, X) - getattr(pp, X)).max() / max(np.abs(getattr(pp, X)).max(), 1e-300)
            for X in ("M", "C", "K", "F") if getattr(pp, X).size}


@pytest.mark.parametrize("units", [
    [],
    [ProofMass3D(k, MOTOR, axis="y") for k in (2, 3, 4)],
    [ReactionWheel3D(k, MOTOR, axis="z") for k in (2, 3, 4)],
    [ProofMass3D(3, MOTOR, axis="y"), ReactionWheel3D(4, MOTOR, axis="z", wheel_transverse_inertia=3.0)],
], ids=["beam", "proof_masses", "wheels", "mixed"])
def test_restricted_to_the_plane_it_is_the_planar_plant(units):
    planar_kind = {"proof_mass_3d": ProofMass, "reaction_wheel_3d": ReactionWheel}
    pp = assemble(beam3d().planar(), [planar_kind[u.kind](u.node, MOTOR) for u in units])
    res = residuals(assemble_spatial(beam3d(), units), pp)
    assert max(res.values()) < 1e-14, res


def test_out_of_plane_units_leave_the_plane_alone_and_reach_their_own_motion():
    p = assemble_spatial(beam3d(), [ProofMass3D(4, MOTOR, axis="z"), ReactionWheel3D(4, MOTOR, axis="x")])
    reach = controllable_families(p)
    assert reach == {"bending_y": False, "bending_z": True, "torsion": True, "axial": False}
    p = assemble_spatial(beam3d(), [ProofMass3D(k, MOTOR, axis=a) for k in (2, 4) for a in "yz"])
    assert not controllable_families(p)["torsion"]  # a proof mass on the axis exerts no torque about it


def test_locked_modes_come_plane_by_plane():
    p = assemble_spatial(beam3d(), [ReactionWheel3D(4, MOTOR, axis="x")])
    fams = p.locked_families()
    assert fams[:3] == ("bending_y", "bending_z", "torsion")
    f = p.locked_modes().frequencies_hz
    assert f[0] == pytest.approx(f[1], rel=1e-12)  # the wheel about x is symmetric about it
    bare = assemble_spatial(beam3d())
    f_torsion = bare.locked_modes().frequencies_hz[np.array(bare.locked_families()) == "torsion"]
    assert 4.2 < f_torsion[0] < 4.4  # the Mini-Mast's reported first torsion mode (defaults chosen so)
    assert f[2] < f_torsion[0]  # the units' polar inertia at the tip lowers it


def gyro_pair(p):
    """Frequencies (rad/s) of the locked structure (actuator coordinates held) with its G."""
    b = p.beam_coordinates
    M, K, G = (X[np.ix_(b, b)] for X in (p.M, p.K, p.G))
    n = len(b)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, G)]])
    lam = np.linalg.eigvals(A)
    w = np.sort(lam.imag[lam.imag > 0])
    assert np.abs(lam.real).max() < 1e-9 * np.abs(lam).max()  # G is conservative: no damping
    return w


@pytest.mark.parametrize("spin", [0.05, 5.0, 50.0])
def test_gyroscopic_splitting_of_the_first_bending_pair_as_a_two_dof_gyroscope(spin):
    """A wheel spinning about the beam axis at the tip: the pair (w0, w0) becomes
    sqrt(w0^2 + g^2/4) -+ g/2 with g = h s^2, s the tip slope of the mass-normalised mode."""
    still = assemble_spatial(beam3d(), [ReactionWheel3D(4, MOTOR, axis="x")])
    w0 = still.locked_modes().omega[0]
    phi = still.locked_modes().shapes[:, 0]
    s = phi[still.index("beam.beta4")]
    g = 12.0 * spin * s**2  # I2 = 12 kg m^2
    two_dof = np.sqrt(w0**2 + g**2 / 4) + np.array([-g / 2, g / 2])
    spun = assemble_spatial(beam3d(), [ReactionWheel3D(4, MOTOR, axis="x", spin_rate=spin)])
    assert np.allclose(spun.G, -spun.G.T) and np.any(spun.G)
    w = gyro_pair(spun)[:2]
    # the pair couples weakly to the higher pairs too: the two-mode model holds to their frequency gap
    assert w == pytest.approx(two_dof, rel=1e-12 + 0.5 * (g / w0) ** 2)
    assert (w[1] - w[0]) == pytest.approx(two_dof[1] - two_dof[0], rel=1e-4)


def test_spin_about_a_bending_axis_couples_bending_and_torsion():
    spun = assemble_spatial(beam3d(), [ReactionWheel3D(4, MOTOR, axis="y", spin_rate=20.0)])
    b = spun.beam_coordinates
    names = [spun.coordinates[i] for i in b]
    G = spun.G[np.ix_(b, b)]
    i, j = names.index("beam.phi4"), names.index("beam.beta4")
    # h along y: the torque -(r' x h) couples rotation about x (phi) with rotation about z (beta)
    assert G[i, j] == pytest.approx(-12.0 * 20.0) and G[j, i] == pytest.approx(12.0 * 20.0)


def spinning_wheels(spin=30.0):
    """Wheels about x, y, z at node 2 of a 2-element beam, the one about x spinning; axial motion
    (which no wheel reaches) left out; the study's LQR; 100 J in the first y-bending mode."""
    units = [ReactionWheel3D(2, MOTOR, axis=a, spin_rate=spin if a == "x" else 0.0) for a in "xyz"]
    p = assemble_spatial(beam3d(2), units)
    keep = [i for i, c in enumerate(p.coordinates) if not c.startswith("beam.u")]
    p = p.transformed(np.eye(p.n_q)[:, keep], [p.coordinates[i] for i in keep])
    return p, lqr(p.A, p.B, 1e4, 1.0), modal_initial_state(p, 1, energy=100.0, family="bending_y")


def test_energy_audit_closes_on_a_spinning_wheel_run():
    p, design, x0 = spinning_wheels()
    assert p.G is not None
    res = simulate(p, design, x0, t_max=1.0, energy_tol=1e-3)
    assert res.saturated_time_any > 0  # the voltage limit is met: the saturated phase counts too
    assert abs(res.energy_audit) < 1e-9
    p0, design0, _ = spinning_wheels(0.0)
    still = simulate(p0, design0, x0, t_max=1.0, energy_tol=1e-3)
    assert abs(still.indices.J_D / res.indices.J_D - 1) > 1e-6  # the spin changed the run


@pytest.mark.slow
def test_spinning_wheel_run_agrees_with_radau():
    p, design, x0 = spinning_wheels()
    res = simulate(p, design, x0, t_max=0.5, energy_tol=1e-3)
    radau = simulate(p, design, x0, method="radau", t_max=0.5, energy_tol=1e-3)
    assert abs(radau.energy_audit) < 1e-6
    assert radau.indices.J_D == pytest.approx(res.indices.J_D, rel=1e-5)
    assert radau.indices.J_P_net == pytest.approx(res.indices.J_P_net, rel=1e-4)


def test_bad_3d_inputs_name_the_field():
    with pytest.raises(ValueError, match="proof_mass_3d.axis"):
        ProofMass3D(2, MOTOR, axis="w")
    with pytest.raises(ValueError, match="reaction_wheel_3d.axis"):
        ReactionWheel3D(2, MOTOR, axis=(0, 0, 0))
    with pytest.raises(ValueError, match="reaction_wheel_3d.spin_rate"):
        ReactionWheel3D(2, MOTOR, spin_rate=float("inf"))
    with pytest.raises(ValueError, match="proof_mass_3d.node"):
        assemble_spatial(beam3d(), [ProofMass3D(0, MOTOR)])
    with pytest.raises(ValueError, match="one per axis"):
        assemble_spatial(beam3d(), [ProofMass3D(2, MOTOR, axis="y"), ProofMass3D(2, MOTOR, axis=(0, 2, 0))])


def test_oblique_axis_is_the_sum_of_its_components():
    """A proof mass along (0, 1, 1)/sqrt 2: its moving mass couples to the node's y and z by m2 / sqrt 2
    each (kinetic energy 1/2 m2 |t_node + a xdot|^2), to nothing else."""
    p = assemble_spatial(beam3d(), [ProofMass3D(4, MOTOR, axis=(0, 1, 1))])
    b = p.beam_coordinates
    mass_coupling = p.M[b, p.index("proof_mass_3d[1].x")]
    y = p.M[p.index("beam.y4"), p.index("proof_mass_3d[1].x")]
    z = p.M[p.index("beam.z4"), p.index("proof_mass_3d[1].x")]
    assert y == pytest.approx(12.0 / np.sqrt(2)) and z == pytest.approx(12.0 / np.sqrt(2))
    assert np.count_nonzero(mass_coupling) == 2
