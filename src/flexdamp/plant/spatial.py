"""Assemble ``M q'' + (C + G) q' + K q = F V`` of a 3-D beam and 3-D actuators.

The same :class:`~.assembly.Plant` as the planar assembly, on the coordinates of
:class:`~flexdamp.structure.Beam3D` (``beam.u{k}, beam.y{k}, beam.z{k}, beam.phi{k}, beam.beta{k},
beam.gamma{k}``) and each actuator's own; ``G`` is the sum of the spinning bodies'
gyroscopic matrices (``None`` when nothing spins). A unit that carries the beam (a spatial truss
bay) makes the elements above its node hang on its plate (:class:`~flexdamp.actuators.Kinematics3D`).
The x-y plane's coordinates carry the planar
names (``beam.y{k}``, ``beam.beta{k}``), so :func:`planar_restriction` can compare a 3-D plant
with the planar one coordinate by coordinate.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ..actuators.base import Drive
from ..actuators.spatial import Kinematics3D, SpatialActuator
from ..structure import Beam3D
from .assembly import Plant, _add_drives, _labels, structural_damping_matrix

__all__ = ["assemble_spatial", "check_spatial_placement", "controllable_families", "family_coordinates", "planar_restriction"]

_DOFS = ("u", "y", "z", "phi", "beta", "gamma")


def assemble_spatial(beam: Beam3D, actuators: Sequence[SpatialActuator] = (), *, boundary: str = "clamped",
                     structural_damping=None) -> Plant:
    """The plant of a 3-D ``beam`` carrying 3-D ``actuators``.

    Parameters
    ----------
    beam : Beam3D
    actuators : sequence of SpatialActuator
    boundary : {"clamped", "free"}
        Clamped: node 0 fixed. Free: node 0's six DOFs are coordinates too (six rigid-body modes).
    structural_damping : float or sequence of float, optional
        Modal damping ratio(s) of the locked structure (see
        :func:`~.assembly.structural_damping_matrix`); default none.
    """
    if boundary not in ("clamped", "free"):
        raise ValueError(f"boundary: must be 'clamped' or 'free', got {boundary!r}")
    actuators = tuple(actuators)
    carriers = check_spatial_placement(beam, actuators, boundary)
    labels = _labels(actuators)
    label_of = {id(a): lab for a, lab in zip(actuators, labels)}
    names = [f"beam.{d}{k}" for k in range(0 if boundary == "free" else 1, beam.n_nodes) for d in _DOFS]
    for a, lab in zip(actuators, labels):
        names += [f"{lab}.{c}" for c in a.coordinate_names()]
    kin = Kinematics3D(beam=beam, coordinates=tuple(names), labels=label_of, boundary=boundary, carriers=carriers)
    n_q = kin.n_q

    E = kin.element_map()
    M = np.zeros((n_q, n_q))
    K = np.zeros((n_q, n_q))
    for e in range(beam.n_elements):
        me, ke = beam.element_matrices(e)
        M += E[e].T @ me @ E[e]
        K += E[e].T @ ke @ E[e]
    mass_parts = {"beam": M.copy()}
    frames = {f"beam.node{k}": kin.node(k) for k in range(beam.n_nodes)}
    C = np.zeros((n_q, n_q))
    G = np.zeros((n_q, n_q))
    drives: list[Drive] = []
    drive_names: list[str] = []
    outputs: dict[str, NDArray[np.float64]] = {}
    for a, lab in zip(actuators, labels):
        Ma = np.zeros((n_q, n_q))
        for body in a.bodies(kin):
            Ma += body.mass_matrix()
            g = body.gyroscopic_matrix()
            if g is not None:
                G += g
            frames[f"{lab}.{body.name}"] = body.frame
        _add_drives(a.drives(kin), lab, Ma, C, drives, drive_names)
        mass_parts[lab] = Ma
        outputs.update({f"{lab}.{name}": row for name, row in a.outputs(kin).items()})
        M += Ma
    M = 0.5 * (M + M.T)
    K = 0.5 * (K + K.T)
    C_s = None
    if structural_damping is not None:
        b = np.array([i for i, c in enumerate(names) if c.startswith("beam.")], dtype=np.intp)
        C_s = np.zeros((n_q, n_q))
        C_s[np.ix_(b, b)] = structural_damping_matrix(M[np.ix_(b, b)], K[np.ix_(b, b)], structural_damping)
        C = C + C_s
    S = np.array([d.shaft_speed for d in drives]).reshape(len(drives), n_q)
    F = np.array([d.motor.torque_per_volt * d.shaft_speed for d in drives]).reshape(len(drives), n_q).T
    return Plant(
        beam=beam, actuators=actuators, labels=tuple(labels), coordinates=kin.coordinates,
        M=M, C=0.5 * (C + C.T), K=K, F=F, shaft_speed=S, drive_names=tuple(drive_names),
        motors=tuple(d.motor for d in drives), nodal_map=kin.nodal_map(), element_map=E,
        mass_parts=mass_parts, frames=frames, boundary=boundary, outputs=outputs, structural_C=C_s,
        G=None if not np.any(G) else 0.5 * (G - G.T),
    )


def check_spatial_placement(beam: Beam3D, actuators: Sequence[SpatialActuator],
                            boundary: str = "clamped") -> dict[int, SpatialActuator]:
    """Every fit and clash check of :func:`assemble_spatial`, without building a matrix; returns the
    actuators that carry the beam (truss bays), by node. ``ValueError`` naming ``kind.node``."""
    taken: dict[tuple, str] = {}
    carriers: dict[int, SpatialActuator] = {}
    for a in actuators:
        if not isinstance(a, SpatialActuator):
            raise TypeError(f"actuators: expected SpatialActuator instances, got {type(a).__name__}")
        a.check_fits(beam, boundary)
        key, clash = a.placement_key(beam)
        if key in taken:
            raise ValueError(f"{a.kind}.node: {clash}")
        taken[key] = a.kind
        k = a.carries_beam_from(beam)
        if k is None:
            continue
        if k == 0 and boundary == "free":
            raise ValueError(f"{a.kind}.node: a bay at the root reacts against the ground; a free-floating beam has none")
        if k in carriers:
            raise ValueError(f"{a.kind}.node: node {k} already carries a {carriers[k].kind} (one per node)")
        carriers[k] = a
    return carriers


def planar_restriction(plant: Plant, coordinates: Sequence[str]) -> Plant:
    """``plant`` with every coordinate outside ``coordinates`` held at zero, in that order.

    With a planar plant's coordinates (``beam.y{k}, beam.beta{k}`` and the actuators' own, named
    by the 3-D labels) this is the 3-D model restricted to the x-y plane.
    """
    missing = [c for c in coordinates if c not in plant.coordinates]
    if missing:
        raise KeyError(f"coordinate: the 3-D plant has no {missing[0]!r}")
    T = np.zeros((plant.n_q, len(coordinates)))
    for j, c in enumerate(coordinates):
        T[plant.coordinates.index(c), j] = 1.0
    return plant.transformed(T, coordinates)


def controllable_families(plant: Plant, tol: float = 1e-8) -> dict[str, bool]:
    """Whether the actuators reach each locked-mode family at all (PBH test, mode by mode).

    A locked mode ``phi`` (actuators held) is reached if the motors' input ``F`` or the actuators'
    coupling moves it: ``phi' [F, M_{b,a}, K_{b,a}, G_{b,a}]`` (the rows coupling beam and actuator
    coordinates) is not zero. A family none of whose modes is reached cannot be controlled by any
    gain: its energy stays.
    """
    modes = plant.locked_modes()
    fams = plant.locked_families()
    a = plant.actuator_coordinates
    G = plant.G if plant.G is not None else np.zeros_like(plant.M)
    coupling = np.hstack([plant.F, plant.M[:, a], plant.K[:, a], G[:, a]])
    scale = max(np.abs(coupling).max(), 1e-300)
    out: dict[str, bool] = {}
    for j, fam in enumerate(fams):
        phi = modes.shapes[:, j]
        reach = np.abs(phi @ coupling).max() / (scale * max(np.abs(phi).max(), 1e-300))
        out[fam] = out.get(fam, False) or bool(reach > tol)
    return out


def family_coordinates(plant: Plant, families: Sequence[str]) -> list[str]:
    """The beam coordinates of ``families`` and every actuator coordinate, in plant order."""
    from ..structure.frame3d import family_of

    keep = []
    for c in plant.coordinates:
        if not c.startswith("beam.") or family_of(c.removeprefix("beam.").rstrip("0123456789")) in families:
            keep.append(c)
    return keep

