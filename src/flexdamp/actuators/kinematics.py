"""Linear maps from the plant's generalized coordinates to the motion of its parts.

The beam is a chain of segments. The lowest hangs on the root frame: the ground
(clamped), or free coordinates of node 0 (``boundary="free"``). An actuator that
*carries* the beam from node ``k`` (a truss bay) makes the elements above ``k``
hang on its plate. Nodal coordinates ``beam.y{j}``, ``beam.beta{j}`` are relative
to the frame of the segment node ``j`` belongs to; node ``k`` itself stays on the
lower segment (it carries the bay's base).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..structure import Beam

__all__ = ["Frame", "Kinematics", "Carrier"]


@dataclass(frozen=True)
class Frame:
    """Small motion of a frame as linear maps (rows of length ``n_q``) of ``q``.

    ``lateral @ q`` is the lateral displacement (m), ``axial @ q`` the axial
    displacement (m), ``rotation @ q`` the rotation (rad); the same rows map
    ``qdot`` to velocities.
    """

    lateral: NDArray[np.float64]
    axial: NDArray[np.float64]
    rotation: NDArray[np.float64]

    @classmethod
    def fixed(cls, n_q: int) -> "Frame":
        z = np.zeros(n_q)
        return cls(z, z.copy(), z.copy())

    def at(self, lateral_offset: float = 0.0, axial_offset: float = 0.0) -> "Frame":
        """The frame of a point rigidly attached at the given nominal offsets (m)."""
        return Frame(
            self.lateral + self.rotation * axial_offset,
            self.axial - self.rotation * lateral_offset,
            self.rotation,
        )

    def mapped(self, T: NDArray[np.float64]) -> "Frame":
        """The same frame in coordinates ``r`` with ``q = T r``."""
        return Frame(self.lateral @ T, self.axial @ T, self.rotation @ T)

    def moved(self, lateral=None, axial=None, rotation=None) -> "Frame":
        """This frame plus a relative motion (rows), linearised: ``absolute = frame + relative``."""
        z = 0.0
        return Frame(
            self.lateral + (lateral if lateral is not None else z),
            self.axial + (axial if axial is not None else z),
            self.rotation + (rotation if rotation is not None else z),
        )


class Carrier(Protocol):
    """An actuator that carries the beam above a node (a truss bay): it gives the frame of its
    plate, on which the segment above hangs."""

    def carrier_frame(self, kin: "Kinematics") -> Frame: ...


@dataclass
class Kinematics:
    """What an actuator may ask of the plant while it declares bodies and drives.

    Parameters
    ----------
    beam : Beam
    coordinates : tuple of str
        Names of all generalized coordinates, in order.
    labels : dict
        ``id(actuator) -> label`` such as ``"proof_mass[1]"``.
    carriers : dict
        ``node k -> actuator`` carrying the beam above node ``k``.
    boundary : {"clamped", "free"}
    """

    beam: Beam
    coordinates: tuple[str, ...]
    labels: dict[int, str]
    carriers: dict[int, Carrier] = field(default_factory=dict)
    boundary: str = "clamped"
    _index: dict[str, int] = field(init=False, repr=False)
    _memo: dict[object, Frame] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._index = {name: i for i, name in enumerate(self.coordinates)}
        self._memo = {}

    @property
    def n_q(self) -> int:
        return len(self.coordinates)

    def unit(self, name: str) -> NDArray[np.float64]:
        """Row selecting the generalized coordinate ``name``."""
        row = np.zeros(self.n_q)
        row[self._index[name]] = 1.0
        return row

    def coordinate(self, actuator: object, local: str) -> NDArray[np.float64]:
        """Row selecting one of ``actuator``'s own coordinates."""
        return self.unit(f"{self.labels[id(actuator)]}.{local}")

    @property
    def root(self) -> Frame:
        """Frame of node 0: the ground (clamped) or node 0's own free motion."""
        if "root" not in self._memo:
            if self.boundary == "free":
                self._memo["root"] = Frame(self.unit("beam.y0"), self.unit("beam.axial"), self.unit("beam.beta0"))
            else:
                self._memo["root"] = Frame.fixed(self.n_q)
        return self._memo["root"]

    def segment_base(self, j: int) -> tuple[Frame, int]:
        """Frame of the segment holding node ``j > 0`` and the node its base sits at."""
        below = [k for k in self.carriers if k < j]
        if not below:
            return self.root, 0
        k = max(below)
        key = ("carrier", k)
        if key not in self._memo:
            self._memo[key] = self.carriers[k].carrier_frame(self)
        return self._memo[key], k

    def node(self, k: int) -> Frame:
        """Absolute motion of beam node ``k`` (0 = root)."""
        if not 0 <= k <= self.beam.n_elements:
            raise ValueError(f"node: must be in [0, {self.beam.n_elements}], got {k}")
        if k == 0:
            return self.root
        if k not in self._memo:
            base, start = self.segment_base(k)
            x = self.beam.node_positions
            self._memo[k] = base.at(0.0, x[k] - x[start]).moved(
                lateral=self.unit(f"beam.y{k}"), rotation=self.unit(f"beam.beta{k}")
            )
        return self._memo[k]

    def element_start(self, e: int) -> Frame:
        """Frame of element ``e``'s first end: a carrier's plate where a segment begins."""
        if e in self.carriers:
            return self.segment_base(e + 1)[0]
        return self.node(e)

    def element_map(self) -> NDArray[np.float64]:
        """``(n_e, 4, n_q)``: ``[y_a, beta_a, y_b, beta_b]`` of each element, absolute, from ``q``."""
        out = np.empty((self.beam.n_elements, 4, self.n_q))
        for e in range(self.beam.n_elements):
            a, b = self.element_start(e), self.node(e + 1)
            out[e] = [a.lateral, a.rotation, b.lateral, b.rotation]
        return out

    def nodal_map(self) -> NDArray[np.float64]:
        """``G`` with ``[y_0, beta_0, ..., y_n, beta_n]_absolute = G q`` (lower side at a carrier node)."""
        rows = []
        for k in range(self.beam.n_nodes):
            f = self.node(k)
            rows += [f.lateral, f.rotation]
        return np.array(rows)
