"""A straight 3-D beam of two-node, 12-DOF frame elements (axial, torsion, bending in two planes).

Each node carries six degrees of freedom, in this order:

* ``u``     axial displacement along the beam axis ``x`` (m),
* ``y``     lateral displacement in the x-y plane (m), the planar model's deflection,
* ``z``     lateral displacement in the x-z plane (m),
* ``phi``   torsion: rotation of the section about ``x`` (rad),
* ``beta``  slope ``dy/dx`` (rad), the planar model's ``beta``,
* ``gamma`` slope ``dz/dx`` (rad).

The small rotation vector of a section is ``(phi, -gamma, beta)``: a positive ``beta`` turns the
axis toward +y (a rotation about +z), a positive ``gamma`` turns it toward +z (about -y).
Bending in each plane is the planar Bernoulli-Euler Hermite element of :mod:`.beam` (the same
matrices, so one plane of this model *is* the planar model); axial motion and torsion are linear
elements with consistent mass (``rho A`` and the polar mass moment per length ``rho I_p``).
Shear deformation and the rotary inertia of bending are left out, as in the planar model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from .beam import _per_element, element_mass, element_stiffness

__all__ = [
    "DOFS",
    "FAMILIES",
    "Beam3D",
    "cantilever_frequencies",
    "family_of",
    "frame_element_mass",
    "frame_element_stiffness",
]

#: Nodal degrees of freedom, in order.
DOFS = ("u", "y", "z", "phi", "beta", "gamma")
#: The decoupled motions of a straight, doubly symmetric beam, and their nodal DOFs.
FAMILIES = {"axial": ("u",), "bending_y": ("y", "beta"), "bending_z": ("z", "gamma"), "torsion": ("phi",)}
_FAMILY = {d: fam for fam, ds in FAMILIES.items() for d in ds}

# element DOF indices (node a: 0..5, node b: 6..11) of each motion
_AXIAL = [0, 6]
_TORSION = [3, 9]
_BEND_Y = [1, 4, 7, 10]  # [y_a, beta_a, y_b, beta_b]
_BEND_Z = [2, 5, 8, 11]  # [z_a, gamma_a, z_b, gamma_b]


def family_of(dof: str) -> str:
    """The motion (``"axial"``, ``"bending_y"``, ``"bending_z"``, ``"torsion"``) a nodal DOF belongs to."""
    return _FAMILY[dof]


def _bar(k: float) -> NDArray[np.float64]:
    return k * np.array([[1.0, -1.0], [-1.0, 1.0]])


def _bar_mass(m: float) -> NDArray[np.float64]:
    return (m / 6.0) * np.array([[2.0, 1.0], [1.0, 2.0]])


def frame_element_stiffness(EA: float, GJ: float, EI_y: float, EI_z: float, h: float) -> NDArray[np.float64]:
    """12x12 stiffness of a frame element of length ``h`` (m).

    Parameters
    ----------
    EA : float
        Axial stiffness (N).
    GJ : float
        Torsional stiffness (N m^2).
    EI_y, EI_z : float
        Bending stiffness (N m^2) for deflection ``y`` (the planar plane) and ``z``.
    """
    K = np.zeros((12, 12))
    K[np.ix_(_AXIAL, _AXIAL)] = _bar(EA / h)
    K[np.ix_(_TORSION, _TORSION)] = _bar(GJ / h)
    K[np.ix_(_BEND_Y, _BEND_Y)] = element_stiffness(EI_y, h)
    K[np.ix_(_BEND_Z, _BEND_Z)] = element_stiffness(EI_z, h)
    return K


def frame_element_mass(rho: float, rho_polar: float, h: float) -> NDArray[np.float64]:
    """12x12 consistent mass of a frame element.

    Parameters
    ----------
    rho : float
        Mass per length (kg/m): axial and both bending planes.
    rho_polar : float
        Polar mass moment of inertia per length ``rho I_p`` (kg m): torsion.
    h : float
        Element length (m).
    """
    M = np.zeros((12, 12))
    M[np.ix_(_AXIAL, _AXIAL)] = _bar_mass(rho * h)
    M[np.ix_(_TORSION, _TORSION)] = _bar_mass(rho_polar * h)
    M[np.ix_(_BEND_Y, _BEND_Y)] = element_mass(rho, h)
    M[np.ix_(_BEND_Z, _BEND_Z)] = element_mass(rho, h)
    return M


@dataclass(frozen=True)
class Beam3D:
    """A straight 3-D beam of ``n_elements`` equal frame elements, node 0 at the root.

    Parameters
    ----------
    length : float
        ``L`` (m), > 0.
    EI : float or array_like
        Bending stiffness for deflection ``y`` (N m^2), one value or one per element (the planar
        model's ``EI``).
    mass_per_length : float or array_like
        ``rho`` (kg/m).
    EA : float or array_like
        Axial stiffness (N).
    GJ : float or array_like
        Torsional stiffness (N m^2).
    polar_inertia : float or array_like
        Polar mass moment of inertia per length ``rho I_p`` (kg m).
    EI_z : float or array_like, optional
        Bending stiffness for deflection ``z`` (N m^2); default ``EI`` (a symmetric section).
    n_elements : int
    """

    length: float
    EI: float | tuple[float, ...]
    mass_per_length: float | tuple[float, ...]
    EA: float | tuple[float, ...]
    GJ: float | tuple[float, ...]
    polar_inertia: float | tuple[float, ...]
    EI_z: float | tuple[float, ...] | None = None
    n_elements: int = 4
    dofs_per_node: ClassVar[int] = 6
    _arr: dict[str, NDArray[np.float64]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.n_elements, (int, np.integer)) or self.n_elements < 1:
            raise ValueError(f"n_elements: must be an integer >= 1, got {self.n_elements!r}")
        if not np.isfinite(self.length) or self.length <= 0:
            raise ValueError(f"length: must be > 0 m, got {self.length!r}")
        n = self.n_elements
        arr = {name: _per_element(getattr(self, name), n, name)
               for name in ("EI", "mass_per_length", "EA", "GJ", "polar_inertia")}
        arr["EI_z"] = arr["EI"] if self.EI_z is None else _per_element(self.EI_z, n, "EI_z")
        object.__setattr__(self, "_arr", arr)

    @property
    def n_nodes(self) -> int:
        return self.n_elements + 1

    @property
    def element_length(self) -> float:
        return self.length / self.n_elements

    @property
    def node_positions(self) -> NDArray[np.float64]:
        return np.linspace(0.0, self.length, self.n_nodes)

    @property
    def total_mass(self) -> float:
        return float(np.sum(self._arr["mass_per_length"]) * self.element_length)

    def lateral_row(self, k: int) -> int:
        """Row of the ``y`` displacement of node ``k`` in the nodal vector (the planar deflection)."""
        return 6 * k + 1

    def element_matrices(self, e: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """12x12 mass and stiffness of element ``e`` (0-based, root first)."""
        a, h = self._arr, self.element_length
        return (frame_element_mass(a["mass_per_length"][e], a["polar_inertia"][e], h),
                frame_element_stiffness(a["EA"][e], a["GJ"][e], a["EI"][e], a["EI_z"][e], h))

    def free_free_matrices(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Assembled mass and stiffness of the unsupported beam, ``6(n+1)`` square."""
        size = 6 * self.n_nodes
        M = np.zeros((size, size))
        K = np.zeros((size, size))
        for e in range(self.n_elements):
            sl = slice(6 * e, 6 * e + 12)
            me, ke = self.element_matrices(e)
            M[sl, sl] += me
            K[sl, sl] += ke
        return M, K

    def planar(self):
        """The planar :class:`~flexdamp.structure.Beam` of the x-y plane (``EI``, ``rho``)."""
        from .beam import Beam

        as_arg = lambda v: tuple(v) if np.ndim(v) else v
        return Beam(self.length, as_arg(self.EI), as_arg(self.mass_per_length), self.n_elements)


def cantilever_frequencies(stiffness: float, inertia: float, length: float, n: int) -> NDArray[np.float64]:
    """First ``n`` circular frequencies (rad/s) ``(2j-1) pi / (2L) sqrt(stiffness / inertia)`` of a
    clamped-free rod (axial: ``EA``, ``rho``; torsion: ``GJ``, ``rho I_p``)."""
    j = np.arange(1, n + 1)
    return (2 * j - 1) * np.pi / (2 * length) * np.sqrt(stiffness / inertia)

