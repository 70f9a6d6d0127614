"""Free-floating structures: remove the rigid-body modes that internal actuators cannot touch.

A free beam carrying only its own actuators conserves momentum: the motors exert
internal forces, so the rigid-body modes ``psi`` (everything moving together, no
motor turning: ``K psi = 0`` and ``S psi = 0``) satisfy ``psi' F = 0`` and
``C psi = 0``. They are uncontrollable, and an LQR problem on the full state is
not stabilizable. They are also decoupled: split ``q = Psi a + T r`` with ``T``
spanning the mass-orthogonal complement, then ``a'' = 0`` exactly and ``r``
carries all the vibration. Starting from zero momentum (the modal initial
conditions have it), ``a`` stays 0 forever, so the controller and every index
are computed on ``r`` with nothing lost.

The complement is parametrised by the original coordinates minus a few
eliminated ones (chosen by pivoted QR, preferring the root's ``beam.y0``,
``beam.beta0``, ``beam.axial``), fixed by the zero-momentum conditions
``Psi' M q = 0``: the remaining names keep their meaning.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from .assembly import Plant

__all__ = ["rigid_body_modes", "deflate_rigid_body"]


def rigid_body_modes(plant: Plant, rtol: float = 1e-9) -> NDArray[np.float64]:
    """``(n_q, r)`` basis of motions with no strain and no motor turning."""
    stack = np.vstack([plant.K / max(np.abs(plant.K).max(), 1e-300), plant.shaft_speed / max(np.abs(plant.shaft_speed).max(initial=0), 1e-300)])
    return sla.null_space(stack, rcond=rtol)


def deflate_rigid_body(plant: Plant) -> tuple[Plant, NDArray[np.float64]]:
    """The plant on the zero-momentum subspace, and ``T`` with ``q = T r``.

    Returns the plant unchanged (and ``T = I``) if it has no rigid-body mode.
    Project a full state with ``r = P q`` where ``P = (T' M T)^-1 T' M``.
    """
    Psi = rigid_body_modes(plant)
    n = plant.n_q
    if Psi.shape[1] == 0:
        return plant, np.eye(n)
    Cm = Psi.T @ plant.M  # momentum conditions Cm q = 0
    preferred = [plant.coordinates.index(c) for c in ("beam.y0", "beam.beta0", "beam.axial") if c in plant.coordinates]
    order = preferred + [i for i in range(n) if i not in preferred]
    _, _, piv = sla.qr(Cm[:, order], pivoting=True, mode="economic")
    elim = sorted(order[i] for i in piv[: Psi.shape[1]])
    keep = [i for i in range(n) if i not in elim]
    T = np.zeros((n, len(keep)))
    T[keep, np.arange(len(keep))] = 1.0
    T[elim] = -np.linalg.solve(Cm[:, elim], Cm[:, keep])
    return plant.transformed(T, [plant.coordinates[i] for i in keep]), T
