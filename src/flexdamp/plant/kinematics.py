"""Linear maps from the plant's generalized coordinates to the motion of its parts."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..actuators.base import Actuator, Frame
from ..structure import Beam

__all__ = ["Kinematics"]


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
    """

    beam: Beam
    coordinates: tuple[str, ...]
    labels: dict[int, str]
    root: Frame | None = None
    _index: dict[str, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._index = {name: i for i, name in enumerate(self.coordinates)}

    @property
    def n_q(self) -> int:
        return len(self.coordinates)

    def unit(self, name: str) -> NDArray[np.float64]:
        """Row selecting the generalized coordinate ``name``."""
        row = np.zeros(self.n_q)
        row[self._index[name]] = 1.0
        return row

    def coordinate(self, actuator: Actuator, local: str) -> NDArray[np.float64]:
        """Row selecting one of ``actuator``'s own coordinates."""
        return self.unit(f"{self.labels[id(actuator)]}.{local}")

    def node(self, k: int) -> Frame:
        """Absolute motion of beam node ``k`` (0 = root)."""
        if self.root is None:
            raise RuntimeError("the beam root frame is not known yet")
        if not 0 <= k <= self.beam.n_elements:
            raise ValueError(f"node: must be in [0, {self.beam.n_elements}], got {k}")
        frame = self.root.at(0.0, self.beam.node_positions[k])
        if k == 0:
            return frame
        return frame.moved(lateral=self.unit(f"beam.y{k}"), rotation=self.unit(f"beam.beta{k}"))

    def nodal_map(self) -> NDArray[np.float64]:
        """``G`` with ``[y_0, beta_0, ..., y_n, beta_n]_absolute = G q``."""
        rows = []
        for k in range(self.beam.n_nodes):
            f = self.node(k)
            rows += [f.lateral, f.rotation]
        return np.array(rows)
