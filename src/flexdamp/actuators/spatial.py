"""The kinematics contract in three dimensions: frames, rigid bodies (with spin), and the base of 3-D actuators.

The planar contract (:mod:`.kinematics`, :mod:`.base`) gives each body a lateral, an axial and one
rotation row. Out of the plane a body moves with a translation ``t = T q`` (3 rows: x axial, y, z)
and a small rotation vector ``r = R q`` (3 rows, about x, y, z) of a :class:`Frame3D`; a body adds
kinetic energy ``1/2 (m |T qdot|^2 + (R qdot)' J (R qdot))`` and, if it carries a spinning rotor of
angular momentum ``h`` (fixed in the body), the gyroscopic matrix ``G = -R' [h x] R``: the
carrier's angular momentum ``J r' + h + r x h`` changes at ``J r'' + r' x h = tau``, and
``r' x h = -[h x] r'`` (see :meth:`RigidBody3D.gyroscopic_matrix`). ``G`` is skew-symmetric:
``qdot' G qdot = 0``, it does no work.

Beam nodes are those of :class:`~flexdamp.structure.Beam3D` (``beam.u{k}, beam.y{k}, beam.z{k},
beam.phi{k}, beam.beta{k}, beam.gamma{k}``). As in the planar contract (:mod:`.kinematics`), an
actuator may *carry* the beam from a node ``k`` (a truss bay, :meth:`SpatialActuator.carries_beam_from`):
the elements above ``k`` then hang on its plate (:meth:`SpatialActuator.carrier_frame`) and the
nodal coordinates above ``k`` are relative to that plate (node ``k`` itself stays on the lower
segment: it carries the bay's base). Below the lowest carrier they are absolute. A 3-D actuator
registers in :attr:`SpatialActuator.registry`, apart from the planar
:attr:`~.base.Actuator.registry` (the planar study's cases and scenario sections stay as they are);
it takes its scenario values from the section of its planar sibling (:attr:`SpatialActuator.planar_kind`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field, fields, is_dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..structure import Beam3D
from .base import Drive
from .motor import DCMotor

__all__ = [
    "Frame3D",
    "Kinematics3D",
    "RigidBody3D",
    "SpatialActuator",
    "skew",
    "spatial_actuator_class",
    "unit_axis",
]

#: Named axes of a 3-D actuator (beam axis x, the planar lateral y, the out-of-plane z).
AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def skew(v: ArrayLike) -> NDArray[np.float64]:
    """``[v x]``: the matrix with ``skew(v) @ w = v x w``."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def unit_axis(axis, owner: str) -> NDArray[np.float64]:
    """A unit vector from ``"x"``, ``"y"``, ``"z"`` or three numbers; ``ValueError`` naming ``owner.axis``."""
    if isinstance(axis, str):
        if axis not in AXES:
            raise ValueError(f"{owner}.axis: must be 'x', 'y', 'z' or three numbers, got {axis!r}")
        return np.array(AXES[axis])
    try:
        a = np.asarray(axis, dtype=float)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-12:
        raise ValueError(f"{owner}.axis: must be 'x', 'y', 'z' or three finite numbers, not all zero; got {axis!r}")
    return a / np.linalg.norm(a)


@dataclass(frozen=True)
class Frame3D:
    """Small motion of a frame: translation ``T @ q`` (m) and rotation vector ``R @ q`` (rad), ``(3, n_q)`` each."""

    translation: NDArray[np.float64]
    rotation: NDArray[np.float64]

    @classmethod
    def fixed(cls, n_q: int) -> Frame3D:
        return cls(np.zeros((3, n_q)), np.zeros((3, n_q)))

    def at(self, offset: ArrayLike) -> Frame3D:
        """The frame of a point rigidly attached at nominal ``offset`` (m): ``t + r x d``."""
        return Frame3D(self.translation - skew(offset) @ self.rotation, self.rotation)

    def moved(self, translation=None, rotation=None) -> Frame3D:
        """This frame plus a relative motion (``(3, n_q)`` rows), linearised."""
        return Frame3D(self.translation + (0.0 if translation is None else translation),
                       self.rotation + (0.0 if rotation is None else rotation))

    def mapped(self, T: NDArray[np.float64]) -> Frame3D:
        """The same frame in coordinates ``r`` with ``q = T r``."""
        return Frame3D(self.translation @ T, self.rotation @ T)

    def nodal_dofs(self) -> NDArray[np.float64]:
        """``(6, n_q)``: the frame as a beam node's ``[u, y, z, phi, beta, gamma]`` (rotation ``(phi, -gamma, beta)``)."""
        T, R = self.translation, self.rotation
        return np.array([T[0], T[1], T[2], R[0], R[2], -R[1]])


@dataclass(frozen=True)
class RigidBody3D:
    """A rigid body: mass (kg), inertia tensor about its centre in the nominal axes (kg m^2), its
    frame, and the angular momentum of a rotor spinning in it (N m s, fixed in the body; zero for none)."""

    name: str
    mass: float
    inertia: NDArray[np.float64]
    frame: Frame3D
    spin_momentum: NDArray[np.float64] | None = None

    def mass_matrix(self) -> NDArray[np.float64]:
        T, R = self.frame.translation, self.frame.rotation
        return self.mass * T.T @ T + R.T @ np.asarray(self.inertia, dtype=float) @ R

    def gyroscopic_matrix(self) -> NDArray[np.float64] | None:
        """``G = -R' [h x] R`` (N m s): the rotor's term in ``M q'' + (C + G) q' + K q = F V``; ``None`` without spin.

        Euler's law for the carrier with a rotor of momentum ``h`` fixed in it, linearised:
        ``J r'' + r' x h = tau``, and ``r' x h = -[h x] r'``.
        """
        h = self.spin_momentum
        if h is None or not np.any(h):
            return None
        R = self.frame.rotation
        return -R.T @ skew(h) @ R


@dataclass
class Kinematics3D:
    """What a 3-D actuator may ask of the plant: coordinate rows and the frames of beam nodes.

    Parameters
    ----------
    beam : Beam3D
    coordinates : tuple of str
    labels : dict
        ``id(actuator) -> label``.
    boundary : {"clamped", "free"}
        Clamped: node 0 is the ground. Free: node 0 has its own six coordinates.
    carriers : dict
        ``node k -> actuator`` carrying the beam above node ``k`` (its :meth:`SpatialActuator.carrier_frame`).
    """

    beam: Beam3D
    coordinates: tuple[str, ...]
    labels: dict[int, str]
    boundary: str = "clamped"
    carriers: dict[int, SpatialActuator] = field(default_factory=dict)
    _index: dict[str, int] = field(init=False, repr=False)
    _memo: dict[object, Frame3D] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._index = {name: i for i, name in enumerate(self.coordinates)}
        self._memo = {}

    @property
    def n_q(self) -> int:
        return len(self.coordinates)

    def unit(self, name: str) -> NDArray[np.float64]:
        row = np.zeros(self.n_q)
        if name in self._index:
            row[self._index[name]] = 1.0
        return row

    def coordinate(self, actuator: object, local: str) -> NDArray[np.float64]:
        return self.unit(f"{self.labels[id(actuator)]}.{local}")

    def nodal_rows(self, k: int) -> NDArray[np.float64]:
        """``(6, n_q)``: node ``k``'s own coordinates ``[u, y, z, phi, beta, gamma]`` (zero at a clamped
        root); relative to the plate of the carrier below ``k``, if any (see :meth:`node` for the absolute motion)."""
        if not 0 <= k <= self.beam.n_elements:
            raise ValueError(f"node: must be in [0, {self.beam.n_elements}], got {k}")
        if k == 0 and self.boundary == "clamped":
            return np.zeros((6, self.n_q))
        return np.array([self.unit(f"beam.{d}{k}") for d in ("u", "y", "z", "phi", "beta", "gamma")])

    def segment_base(self, j: int) -> tuple[Frame3D, int] | None:
        """The plate the segment holding node ``j`` hangs on and the node it sits at; ``None`` below every carrier."""
        below = [k for k in self.carriers if k < j]
        if not below:
            return None
        k = max(below)
        if ("carrier", k) not in self._memo:
            self._memo[("carrier", k)] = self.carriers[k].carrier_frame(self)
        return self._memo[("carrier", k)], k

    def node(self, k: int) -> Frame3D:
        """Absolute frame of the section at node ``k``: translation ``(u, y, z)``, rotation ``(phi, -gamma, beta)``."""
        if k not in self._memo:
            u, y, z, phi, beta, gamma = self.nodal_rows(k)
            own = (np.array([u, y, z]), np.array([phi, -gamma, beta]))
            seg = self.segment_base(k)
            if seg is None:
                self._memo[k] = Frame3D(*own)
            else:
                plate, start = seg
                x = self.beam.node_positions
                self._memo[k] = plate.at((x[k] - x[start], 0.0, 0.0)).moved(*own)
        return self._memo[k]

    def element_start(self, e: int) -> Frame3D:
        """Frame of element ``e``'s first end: a carrier's plate where a segment begins."""
        if e in self.carriers:
            return self.segment_base(e + 1)[0]
        return self.node(e)

    def nodal_map(self) -> NDArray[np.float64]:
        """``6(n+1) x n_q``: every node's six DOFs, absolute, from ``q`` (the lower side at a carrier node)."""
        return np.vstack([self.node(k).nodal_dofs() for k in range(self.beam.n_nodes)])

    def element_map(self) -> NDArray[np.float64]:
        """``(n_e, 12, n_q)``: each element's end DOFs, absolute, from ``q``."""
        return np.array([np.vstack([self.element_start(e).nodal_dofs(), self.node(e + 1).nodal_dofs()])
                         for e in range(self.beam.n_elements)])


class SpatialActuator(ABC):
    """A 3-D actuator type: parameters, own coordinates, bodies (:class:`RigidBody3D`), drives.

    A subclass sets ``kind`` and registers itself in :attr:`registry`.
    """

    kind: ClassVar[str]
    display_name: ClassVar[str]
    registry: ClassVar[dict[str, type[SpatialActuator]]] = {}
    #: The planar type whose scenario section (parameters) and study placement the type takes;
    #: default ``kind`` without ``_3d``.
    planar_kind: ClassVar[str]

    node: int
    motor: DCMotor

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if "kind" in cls.__dict__:
            if "display_name" not in cls.__dict__:
                cls.display_name = cls.kind.replace("_", " ")
            if "planar_kind" not in cls.__dict__:
                cls.planar_kind = cls.kind.removesuffix("_3d")
            SpatialActuator.registry[cls.kind] = cls

    @classmethod
    def takes_axis(cls) -> bool:
        """Whether a unit acts along or about one ``axis`` (a field): the study places one unit per axis."""
        return "axis" in {f.name for f in fields(cls)} if is_dataclass(cls) else False

    @abstractmethod
    def coordinate_names(self) -> tuple[str, ...]:
        """Local names of the coordinates the actuator adds."""

    @abstractmethod
    def bodies(self, kin: Kinematics3D) -> list[RigidBody3D]:
        """Rigid bodies the actuator adds."""

    @abstractmethod
    def drives(self, kin: Kinematics3D) -> list[Drive]:
        """Motor drives, each with its shaft-speed row."""

    def outputs(self, kin: Kinematics3D) -> dict[str, NDArray[np.float64]]:
        """Named linear outputs ``row @ q`` worth recording (e.g. a truss bay's link length changes, m)."""
        return {}

    def check_fits(self, beam: Beam3D, boundary: str = "clamped") -> None:
        """``ValueError`` naming ``kind.node`` if the node is not on the beam (or is a clamped root)."""
        low = 1 if boundary == "clamped" else 0
        n = beam.n_elements
        if isinstance(self.node, bool) or not isinstance(self.node, (int, np.integer)) or not low <= self.node <= n:
            raise ValueError(f"{self.kind}.node: must be an integer in [{low}, {n}] on a {boundary} "
                             f"{n}-element beam, got {self.node!r}")

    @property
    def attachment_nodes(self) -> tuple[int, ...]:
        return (self.node,)

    def node_on(self, beam: Beam3D) -> int:
        """The node the unit sits on for ``beam`` (resolves a default such as "the tip")."""
        return self.node

    def placement_key(self, beam: Beam3D) -> tuple[tuple, str]:
        """What no other unit may share on ``beam``, and the clash's message (after ``kind.node: ``).

        Default: one unit of a kind per node and axis (``direction``).
        """
        k = self.node_on(beam)
        return ((k, self.kind, tuple(np.round(self.direction, 12))),
                f"node {k} already carries a {self.kind} along that axis (one per axis)")

    def carries_beam_from(self, beam: Beam3D) -> int | None:
        """Node ``k`` above which the beam hangs on this actuator's plate (:meth:`carrier_frame`), or ``None``."""
        return None

    def carrier_frame(self, kin: Kinematics3D) -> Frame3D:
        """The frame the beam segment above :meth:`carries_beam_from` is clamped to."""
        raise NotImplementedError(f"{self.kind} does not carry the beam")


def spatial_actuator_class(kind: str) -> type[SpatialActuator]:
    """The 3-D actuator class registered under ``kind`` (e.g. ``"proof_mass_3d"``)."""
    try:
        return SpatialActuator.registry[kind]
    except KeyError:
        raise ValueError(f"actuator: unknown 3-D type {kind!r}; available: "
                         f"{', '.join(sorted(SpatialActuator.registry))}") from None
