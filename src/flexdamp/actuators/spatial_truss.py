"""Spatial truss actuator: the Mini-Mast's triangular bay with its six links active, carrying the beam.

:class:`SpatialTrussBay` holds what both spatial truss actuators share (parameters, the bay's
bodies and drives on a given base frame); :class:`SpatialTruss` puts the base on the ground (or
on a node) and clamps the beam above to the plate. The 3-D sibling of :mod:`.planar_truss`; the
geometry is :class:`~.spatial_truss_geometry.SpatialBayGeometry`.
"""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._checks import bay_parameters, positive
from .base import Drive
from .motor import DCMotor
from .spatial import Frame3D, Kinematics3D, RigidBody3D, SpatialActuator
from .spatial_truss_geometry import SpatialBayGeometry

__all__ = ["SpatialTruss", "SpatialTrussBay"]


@dataclass(frozen=True)
class SpatialTrussBay(SpatialActuator):
    """One triangular truss bay on a base frame: top plate, six extensible links, six motors.

    Coordinates ``t_x, t_y, t_z, r_x, r_y, r_z``: the plate's translation (m, along the beam's
    axes: x the beam axis) and small rotation (rad, about them) from its nominal place relative to
    the base, one bay (``h``) above it on the beam axis. Links (:class:`SpatialBayGeometry`): three
    longerons and one diagonal per face; links 1-3 are the planar bay's three (the face ``z = -a``).

    Kinetic energy, linearised at the nominal configuration (the planar bay's model, in space):

    * plate: mass ``M_SM``, inertia ``diag(J_polar, J_SM, J_SM)`` about its centre (x the beam axis);
    * link ``i``: a point mass ``m`` on the link at the nominal distance ``l_i - r`` from its
      pivot, turning with the link's absolute angular velocity ``w_i`` (the base's plus
      :meth:`SpatialBayGeometry.T_w` ``Zdot``), an inertia ``J_phi`` about every axis across the
      link (none about the link itself: its spin is not defined by its two ball joints), and the
      extension inertia ``1/2 J_l ldot_i^2`` (a body of mass ``J_l`` moving along the link with its
      extension, ``ldot = T_l Zdot`` relative to the base). Restricted to a plane, links 1-3 are the
      planar bay's links (Eq. 4.12 on a moving base).

    Each link's motor turns at ``ldot_i / G_p``.

    Parameters
    ----------
    motor : DCMotor
        The motor of each of the six links.
    d : float
        Half the side of the triangular section (m), > 0 (the planar bay's half-width).
    h : float
        Bay height (m), > 0.
    plate_mass : float
        ``M_SM`` (kg), > 0.
    plate_inertia : float
        ``J_SM``: plate inertia about an axis across the beam (kg m^2), > 0 (the planar ``J_SM``).
    plate_polar_inertia : float or None
        Plate inertia about the beam axis (kg m^2); ``None``: ``2 J_SM`` (derived: a thin plate in the
        section plane, perpendicular axis theorem, isotropic in its plane by the triangle's symmetry).
    link_moving_mass, link_offset, link_pivot_inertia, link_extension_inertia : float
        ``m_i`` (kg), ``r_i`` (m, in ``[0, h)``), ``J_i_phi`` (kg m^2), ``J_i_l`` (kg), each link's
        (the planar bay's per-link values).
    lead : float
        Ballscrew gain ``G_p`` (m/rad), > 0.
    """

    motor: DCMotor
    d: float = 0.606
    h: float = 1.12
    plate_mass: float = 20.0
    plate_inertia: float = 20.0
    plate_polar_inertia: float | None = None
    link_moving_mass: float = 2.0
    link_offset: float = 0.3
    link_pivot_inertia: float = 0.5
    link_extension_inertia: float = 2.0
    lead: float = 8.0851e-4

    def __post_init__(self) -> None:
        bay_parameters(self)
        if self.plate_polar_inertia is not None:
            positive(self.kind, plate_polar_inertia=self.plate_polar_inertia)

    @property
    def geometry(self) -> SpatialBayGeometry:
        return SpatialBayGeometry(self.d, self.h, owner=self.kind)

    @property
    def plate_inertia_tensor(self) -> NDArray[np.float64]:
        """``diag(J_polar, J_SM, J_SM)`` (kg m^2)."""
        polar = 2.0 * self.plate_inertia if self.plate_polar_inertia is None else self.plate_polar_inertia
        return np.diag([polar, self.plate_inertia, self.plate_inertia])

    def coordinate_names(self) -> tuple[str, ...]:
        return ("t_x", "t_y", "t_z", "r_x", "r_y", "r_z")

    def placement_key(self, beam) -> tuple[tuple, str]:
        """One truss bay per node (a root or inserted bay, or one hanging on the node)."""
        k = self.node_on(beam)
        return ("truss_bay", k), f"node {k} already carries a truss bay (one per node)"

    @abstractmethod
    def base_frame(self, kin: Kinematics3D) -> Frame3D:
        """The frame the bay's base moves with (origin on the beam axis at the base)."""

    def _plate_rows(self, kin: Kinematics3D) -> NDArray[np.float64]:
        """``(6, n_q)``: rows selecting the plate's six coordinates."""
        return np.array([kin.coordinate(self, c) for c in self.coordinate_names()])

    def plate_frame(self, kin: Kinematics3D) -> Frame3D:
        """Absolute motion of the plate centre."""
        Z = self._plate_rows(kin)
        return self.base_frame(kin).at((self.h, 0.0, 0.0)).moved(translation=Z[:3], rotation=Z[3:])

    def link_rate_rows(self, kin: Kinematics3D) -> NDArray[np.float64]:
        """``(6, n_q)``: link extension rates ``ldot = T_l Zdot`` (m/s) per unit ``qdot``."""
        return self.geometry.T_l() @ self._plate_rows(kin)

    def bodies(self, kin: Kinematics3D) -> list[RigidBody3D]:
        g = self.geometry
        base, Z = self.base_frame(kin), self._plate_rows(kin)
        e, arms, w = g.directions(), g.lengths() - self.link_offset, g.T_w()
        ldot = self.link_rate_rows(kin)
        zero = np.zeros((3, kin.n_q))
        bodies = [RigidBody3D("plate", self.plate_mass, self.plate_inertia_tensor, self.plate_frame(kin))]
        for i in range(6):
            pivot = base.at(g.pivots[i])
            link = Frame3D(pivot.translation, base.rotation + w[i] @ Z)
            across = self.link_pivot_inertia * (np.eye(3) - np.outer(e[i], e[i]))
            bodies.append(RigidBody3D(f"link{i + 1}", self.link_moving_mass, across, link.at(arms[i] * e[i])))
            bodies.append(RigidBody3D(f"link{i + 1}.extension", self.link_extension_inertia, np.zeros((3, 3)),
                                      Frame3D(np.outer(e[i], ldot[i]), zero)))
        return bodies

    def outputs(self, kin: Kinematics3D) -> dict[str, NDArray[np.float64]]:
        """``link{i}.length_change`` (m): each link's length minus its nominal one, linearised
        (``T_l Z``, the plate's motion relative to the base), as the planar bay's."""
        return {f"link{i + 1}.length_change": row for i, row in enumerate(self.link_rate_rows(kin))}

    def drives(self, kin: Kinematics3D) -> list[Drive]:
        return [Drive(f"link{i + 1}", self.motor, row / self.lead) for i, row in enumerate(self.link_rate_rows(kin))]


@dataclass(frozen=True)
class SpatialTruss(SpatialTrussBay):
    """Spatial truss carrying the beam: at the root (bottom plate on the ground) or inserted at a node.

    At the root (``node = 0``, a clamped beam) the base is the ground and the beam is clamped to
    the plate centre: the plate's six coordinates move the whole beam (six rigid-body freedoms
    held only by the motors' back-emf when unpowered). At a node ``k`` in ``1..n-1`` the bay joins
    two beam segments: its base moves with node ``k``, the elements above ``k`` are clamped to its
    plate, and the plate's coordinates are relative to the base. The nodal coordinates above the
    bay are relative to its plate (:class:`~.spatial.Kinematics3D`). Other parameters as
    :class:`SpatialTrussBay`.

    Parameters
    ----------
    node : int
        Node the bay sits on, ``0 <= node < n`` (default 0, the root; inner nodes only on a free beam).
    """

    kind = "spatial_truss"
    display_name = "spatial truss"
    planar_kind = "planar_truss"

    node: int = 0

    def check_fits(self, beam, boundary: str = "clamped") -> None:
        low, n = (0 if boundary == "clamped" else 1), beam.n_elements
        if isinstance(self.node, bool) or not isinstance(self.node, (int, np.integer)) or not low <= self.node < n:
            raise ValueError(f"{self.kind}.node: must be an integer in [{low}, {n - 1}] on a {boundary} "
                             f"{n}-element beam (the root only when clamped), got {self.node!r}")

    def base_frame(self, kin: Kinematics3D) -> Frame3D:
        return kin.node(self.node)  # the ground at a clamped root

    def carries_beam_from(self, beam) -> int:
        return self.node

    def carrier_frame(self, kin: Kinematics3D) -> Frame3D:
        return self.plate_frame(kin)
