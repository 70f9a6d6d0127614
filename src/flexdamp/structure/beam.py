"""Bernoulli-Euler beam finite elements (Hermite cubic, consistent mass).

Nodal degrees of freedom are ordered ``[y_0, beta_0, y_1, beta_1, ..., y_n, beta_n]``:
lateral displacement ``y`` (m) and slope ``beta = dy/dx`` (rad) at each of the
``n + 1`` nodes, node 0 at the root (``x = 0``) and node ``n`` at the tip.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Beam", "hermite_shape_functions", "element_mass", "element_stiffness", "bending_cantilever_frequencies"]

#: ``beta_j L`` of a uniform clamped-free Euler-Bernoulli beam (the roots of ``cos x cosh x = -1``).
CANTILEVER_BETA_L = (1.875104068711961, 4.694091132974175, 7.854757438237613, 10.995540734875467)


def bending_cantilever_frequencies(EI: float, mass_per_length: float, length: float, n: int = 1) -> NDArray[np.float64]:
    """First ``n`` (at most 4) circular frequencies (rad/s) ``(beta_j L)^2 sqrt(EI / (rho L^4))`` of a uniform
    clamped-free Euler-Bernoulli beam: the continuum the elements converge to (the bare beam, no actuators)."""
    if not 1 <= n <= len(CANTILEVER_BETA_L):
        raise ValueError(f"n: must be an integer in 1..{len(CANTILEVER_BETA_L)}, got {n!r}")
    return np.asarray(CANTILEVER_BETA_L[:n]) ** 2 * np.sqrt(EI / (mass_per_length * length**4))


def hermite_shape_functions(s: ArrayLike, h: float) -> NDArray[np.float64]:
    """Hermite cubic interpolating polynomials ``L_1..L_4`` of Eq. 3.9.

    Parameters
    ----------
    s : array_like
        Local coordinate ``x / h`` in ``[0, 1]``.
    h : float
        Element length (m).

    Returns
    -------
    ndarray, shape ``(..., 4)``
        ``[L1, L2, L3, L4]`` so that ``w = L @ [y1, beta1, y2, beta2]``.
    """
    s = np.asarray(s, dtype=float)
    return np.stack(
        [2 * s**3 - 3 * s**2 + 1, (s**3 - 2 * s**2 + s) * h, 3 * s**2 - 2 * s**3, (s**3 - s**2) * h],
        axis=-1,
    )


def element_mass(mass_per_length: float, h: float) -> NDArray[np.float64]:
    """Consistent element mass matrix, Eq. 3.15 (kg, kg m, kg m^2)."""
    return (mass_per_length * h / 420.0) * np.array(
        [
            [156, 22 * h, 54, -13 * h],
            [22 * h, 4 * h**2, 13 * h, -3 * h**2],
            [54, 13 * h, 156, -22 * h],
            [-13 * h, -3 * h**2, -22 * h, 4 * h**2],
        ]
    )


def element_stiffness(EI: float, h: float) -> NDArray[np.float64]:
    """Element stiffness matrix with the factor ``EI / h^3`` (Eq. 3.21 corrected)."""
    return (EI / h**3) * np.array(
        [
            [12, 6 * h, -12, 6 * h],
            [6 * h, 4 * h**2, -6 * h, 2 * h**2],
            [-12, -6 * h, 12, -6 * h],
            [6 * h, 2 * h**2, -6 * h, 4 * h**2],
        ]
    )


def _per_element(value: float | ArrayLike, n: int, field_name: str) -> NDArray[np.float64]:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy() if np.ndim(value) == 0 else np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise ValueError(f"{field_name}: expected a scalar or {n} per-element values, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{field_name}: every value must be finite and > 0")
    return arr


@dataclass(frozen=True)
class Beam:
    """A straight Bernoulli-Euler beam cut into ``n_elements`` Hermite elements.

    Parameters
    ----------
    length : float
        Beam length ``L`` (m), > 0.
    EI : float or array_like
        Bending stiffness (N m^2), one value or one per element.
    mass_per_length : float or array_like
        Mass per unit length (kg/m), one value or one per element.
    n_elements : int
        Number of equal-length elements, >= 1.
    """

    length: float
    EI: float | tuple[float, ...]
    mass_per_length: float | tuple[float, ...]
    n_elements: int = 4
    _EI: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _rho: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.n_elements, (int, np.integer)) or self.n_elements < 1:
            raise ValueError(f"n_elements: must be an integer >= 1, got {self.n_elements!r}")
        if not np.isfinite(self.length) or self.length <= 0:
            raise ValueError(f"length: must be > 0 m, got {self.length!r}")
        object.__setattr__(self, "_EI", _per_element(self.EI, self.n_elements, "EI"))
        object.__setattr__(self, "_rho", _per_element(self.mass_per_length, self.n_elements, "mass_per_length"))

    @property
    def n_nodes(self) -> int:
        return self.n_elements + 1

    @property
    def element_length(self) -> float:
        """Element length ``h = L / n`` (m)."""
        return self.length / self.n_elements

    @property
    def node_positions(self) -> NDArray[np.float64]:
        """Axial position of each node (m), root first."""
        return np.linspace(0.0, self.length, self.n_nodes)

    def lateral_row(self, k: int) -> int:
        """Row of node ``k``'s deflection ``y`` in the nodal vector ``[y_0, beta_0, ...]``."""
        return 2 * k

    @property
    def total_mass(self) -> float:
        """Beam mass (kg)."""
        return float(np.sum(self._rho) * self.element_length)

    def element_matrices(self, e: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Mass and stiffness matrices of element ``e`` (0-based, root first)."""
        h = self.element_length
        return element_mass(self._rho[e], h), element_stiffness(self._EI[e], h)

    def element_mass_total(self, e: int) -> float:
        """Mass of element ``e`` (kg)."""
        return float(self._rho[e] * self.element_length)

    def free_free_matrices(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Assembled mass and stiffness matrices of the unsupported beam, ``2(n+1)`` square (new arrays
        on every call: a placement search asks for them once per placement)."""
        M, K = self._free_free
        return M.copy(), K.copy()

    @cached_property
    def _free_free(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The assembly, once per (frozen) beam."""
        n, h = self.n_elements, self.element_length
        size = 2 * (n + 1)
        M = np.zeros((size, size))
        K = np.zeros((size, size))
        for e in range(n):
            sl = slice(2 * e, 2 * e + 4)  # the Boolean assembly of Eq. 3.22
            M[sl, sl] += element_mass(self._rho[e], h)
            K[sl, sl] += element_stiffness(self._EI[e], h)
        return M, K

    def deflection(self, nodal: ArrayLike, x: ArrayLike) -> NDArray[np.float64]:
        """Lateral deflection at axial positions ``x`` from nodal values.

        Parameters
        ----------
        nodal : array_like, shape ``(2(n+1),)`` or ``(2(n+1), m)``
            Absolute nodal displacements and slopes.
        x : array_like
            Axial positions (m) in ``[0, L]``.
        """
        nodal = np.asarray(nodal, dtype=float)
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if np.any(x < -1e-12) or np.any(x > self.length * (1 + 1e-12)):
            raise ValueError(f"x: positions must lie in [0, {self.length}] m")
        h = self.element_length
        e = np.clip((x // h).astype(int), 0, self.n_elements - 1)
        s = (x - e * h) / h
        L = hermite_shape_functions(s, h)  # (len(x), 4)
        idx = 2 * e[:, None] + np.arange(4)[None, :]
        return np.einsum("ij,ij...->i...", L, nodal[idx])
