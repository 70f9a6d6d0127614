"""Exact geometry of one planar truss bay and its Jacobians (Sec. 4.3, Eqs. 4.15-4.16).

Truss coordinates ``(X, Y)``: ``X`` across the beam (the lateral direction), ``Y``
along it (axial); angles are counter-clockwise (CCW) in the ``(X, Y)`` plane.

* Base pivots: links 1 and 2 at ``(0, 0)``, link 3 at ``(2d, 0)``.
* Top plate: centre ``Z = (Z_x, Z_y)``, CCW rotation ``theta``, half-width ``d``.
  Link 1 ends at ``C + R(theta) (-d, 0)``, links 2 and 3 at ``C + R(theta) (d, 0)``.
* Nominal configuration ``Z_x = d``, ``Z_y = h``, ``theta = 0``: links 1 and 3 are
  vertical (length ``h``), link 2 is the diagonal (length ``sqrt(4 d^2 + h^2)``).

Link angle ``phi_i``: direction of the link vector (pivot to plate end), measured
CCW from the ``+X`` axis, so a vertical link has ``phi = pi/2``.

The Jacobians are derived here from the geometry, not copied from the
transcribed Eqs. 4.15/4.16 (which carry slips): with ``u_i`` the link vector,
``e_i = u_i / l_i`` and ``n_i = (-e_iy, e_ix)`` (``e_i`` turned 90 deg CCW),

``dl_i/dZ = e_i . dA_i/dZ`` and ``dphi_i/dZ = n_i . dA_i/dZ / l_i``,

where ``dA_i/dZ`` is the plate end's motion per unit ``(Z_x, Z_y, theta)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._checks import positive

__all__ = ["BayGeometry"]

#: Which end of the plate (-1 left, +1 right) each link is attached to.
_PLATE_SIDE = np.array([-1.0, 1.0, 1.0])


@dataclass(frozen=True)
class BayGeometry:
    """One bay of the planar truss.

    Parameters
    ----------
    d : float
        Half-width of the base and of the top plate (m), > 0.
    h : float
        Bay height, the nominal plate height above the base (m), > 0.
    owner : str
        Name used in error messages (e.g. ``"planar_truss"``).
    """

    d: float
    h: float
    owner: str = "planar_truss"

    def __post_init__(self) -> None:
        positive(self.owner, d=self.d, h=self.h)

    # ---- points ------------------------------------------------------------
    @property
    def nominal(self) -> NDArray[np.float64]:
        """Nominal plate configuration ``(Z_x, Z_y, theta) = (d, h, 0)`` (m, m, rad)."""
        return np.array([self.d, self.h, 0.0])

    @property
    def pivots(self) -> NDArray[np.float64]:
        """Base pivot of each link, ``(3, 2)`` (m)."""
        return np.array([[0.0, 0.0], [0.0, 0.0], [2 * self.d, 0.0]])

    def plate_ends(self, Z: ArrayLike) -> NDArray[np.float64]:
        """Plate attachment point of each link, ``(3, 2)`` (m), for ``Z = (Z_x, Z_y, theta)``."""
        zx, zy, th = np.asarray(Z, dtype=float)
        c, s = np.cos(th), np.sin(th)
        side = _PLATE_SIDE * self.d
        return np.column_stack([zx + side * c, zy + side * s])

    def _plate_end_jacobian(self, Z: ArrayLike) -> NDArray[np.float64]:
        """``dA_i/dZ``, ``(3, 2, 3)``: plate end motion per unit ``(Z_x, Z_y, theta)``."""
        th = float(np.asarray(Z, dtype=float)[2])
        J = np.zeros((3, 2, 3))
        J[:, 0, 0] = 1.0
        J[:, 1, 1] = 1.0
        # d/dtheta of R(theta) (side d, 0) = side d (-sin, cos)
        J[:, 0, 2] = -_PLATE_SIDE * self.d * np.sin(th)
        J[:, 1, 2] = _PLATE_SIDE * self.d * np.cos(th)
        return J

    def link_vectors(self, Z: ArrayLike) -> NDArray[np.float64]:
        """Pivot-to-plate vectors ``u_i``, ``(3, 2)`` (m)."""
        return self.plate_ends(Z) - self.pivots

    # ---- lengths, angles and their Jacobians --------------------------------
    def lengths(self, Z: ArrayLike | None = None) -> NDArray[np.float64]:
        """Link lengths ``l_i`` (m) at ``Z`` (nominal if ``None``)."""
        u = self.link_vectors(self.nominal if Z is None else Z)
        return np.hypot(u[:, 0], u[:, 1])

    def angles(self, Z: ArrayLike | None = None) -> NDArray[np.float64]:
        """Link angles ``phi_i`` (rad, CCW from ``+X``) at ``Z`` (nominal if ``None``)."""
        u = self.link_vectors(self.nominal if Z is None else Z)
        return np.arctan2(u[:, 1], u[:, 0])

    def T_l(self, Z: ArrayLike | None = None) -> NDArray[np.float64]:
        """``dl/dZ``, ``(3, 3)``: link extension rates per plate rate (m/m, m/rad)."""
        Z = self.nominal if Z is None else Z
        u = self.link_vectors(Z)
        e = u / np.hypot(u[:, 0], u[:, 1])[:, None]
        return np.einsum("ik,ikj->ij", e, self._plate_end_jacobian(Z))

    def T_phi(self, Z: ArrayLike | None = None) -> NDArray[np.float64]:
        """``dphi/dZ``, ``(3, 3)``: link angular rates per plate rate (rad/m, rad/rad)."""
        Z = self.nominal if Z is None else Z
        u = self.link_vectors(Z)
        l2 = u[:, 0] ** 2 + u[:, 1] ** 2
        n_over_l = np.column_stack([-u[:, 1], u[:, 0]]) / l2[:, None]
        return np.einsum("ik,ikj->ij", n_over_l, self._plate_end_jacobian(Z))
