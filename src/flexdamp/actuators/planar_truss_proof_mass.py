"""Planar truss proof mass actuator: a truss bay hanging on a beam node, plate as secondary mass (Sec. 4.4)."""

from __future__ import annotations

from dataclasses import dataclass

from ._checks import node_on_beam
from .base import Frame
from .planar_truss import TrussBay

__all__ = ["PlanarTrussProofMass"]


@dataclass(frozen=True)
class PlanarTrussProofMass(TrussBay):
    """Truss bay on a beam node (default the tip); its plate is the secondary mass.

    The base moves rigidly with the node's lateral displacement and slope; the
    node's axial motion is neglected, as in the study. Coordinates ``Z_x, Z_y,
    theta`` are the plate's motion relative to the base (m, m, rad CCW); the
    plate centre sits nominally ``h`` beyond the node along the beam axis.
    Energy and drives as :class:`TrussBay` (link rates relative to the base).

    Parameters
    ----------
    node : int or None
        Beam node carrying the bay, 1..n; ``None`` for the tip. Node 0 is the
        clamped root: a truss there is the ``planar_truss`` actuator.
    motor, d, h, plate_mass, plate_inertia, link_moving_mass, link_offset, link_pivot_inertia, link_extension_inertia, lead
        As :class:`TrussBay`.
    """

    kind = "planar_truss_proof_mass"
    display_name = "planar truss proof mass"

    node: int | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.node, int) and self.node == 0:
            raise ValueError(f"{self.kind}.node: node 0 is the clamped root; use the planar_truss actuator there")

    @classmethod
    def candidate_nodes(cls, n_elements: int, boundary: str = "clamped") -> list[int]:
        return list(range(1, n_elements + 1))  # node 0 is the planar_truss's place

    def node_on(self, beam) -> int:
        """The node the bay sits on for ``beam`` (the tip when ``node`` is ``None``)."""
        return beam.n_elements if self.node is None else self.node

    def check_fits(self, beam) -> None:
        node_on_beam(self.kind, self.node_on(beam), beam.n_elements)

    @property
    def attachment_nodes(self) -> tuple[int, ...]:
        """``(node,)``; empty for the default tip until a beam is known (see :meth:`nodes_on`)."""
        return () if self.node is None else (self.node,)

    def nodes_on(self, beam) -> tuple[int, ...]:
        return (self.node_on(beam),)

    def base_frame(self, kin) -> Frame:
        return kin.node(self.node_on(kin.beam))
