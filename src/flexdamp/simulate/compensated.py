"""A plant and its dynamic compensator as one saturated loop ``z' = A_z z + B_z sat(-K_z z)``.

Every integrator runs a :class:`~.loop.ClosedLoop` of a plant's ``A, B`` and a gain. For a
compensator (:class:`flexdamp.control.Compensator`; LQG, IFF, PPF) the loop's state is
``z = [x; x_c]``: :class:`LoopPlant` is the plant seen on ``z`` (its ``A_z, B_z``, and the
energy, current and speed maps padded with zeros for ``x_c``), and :class:`CompensatedLoop` is the
loop on it with the plant's index forms padded likewise (:func:`flexdamp.metrics.pad_forms`), so
the exact engine, RK2 and Radau run it unchanged and the indices stay those of the plant.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ..actuators.motor import armature_current
from ..metrics import augmented_gramians, pad_forms, quadratic_forms
from ..metrics.gramians import solve_lyapunov
from ..plant import Plant
from .loop import ClosedLoop

__all__ = ["LoopPlant", "CompensatedLoop"]


def _pad_columns(X: NDArray, n: int, n_c: int) -> NDArray[np.float64]:
    return np.insert(np.asarray(X, float), [n] * n_c, 0.0, axis=1)


@dataclass(frozen=True, eq=False)
class LoopPlant:
    """``plant`` on the loop state ``z = [x; x_c]``: what the integrators read of a plant.

    Attributes
    ----------
    physical : Plant
    A, B : ndarray
        ``A_z``, ``B_z`` of :meth:`flexdamp.control.Compensator.loop`.
    """

    physical: Plant
    A: NDArray[np.float64]
    B: NDArray[np.float64]

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_compensator(self) -> int:
        return self.n_states - self.physical.n_states

    @property
    def n_motors(self) -> int:
        return self.physical.n_motors

    def __getattr__(self, name):  # motor constants, labels, structural_C: the plant's own
        if name in ("K_B", "R_a", "V_max", "structural_C", "drive_names", "labels", "motors"):
            return getattr(self.physical, name)
        raise AttributeError(name)

    @cached_property
    def energy_matrix(self) -> NDArray[np.float64]:
        n, nc = self.physical.n_states, self.n_compensator
        W = np.zeros((n + nc, n + nc))
        W[:n, :n] = self.physical.energy_matrix
        return W

    @cached_property
    def motor_speed_matrix(self) -> NDArray[np.float64]:
        return _pad_columns(self.physical.motor_speed_matrix, self.physical.n_states, self.n_compensator)

    @cached_property
    def current_matrix(self) -> NDArray[np.float64]:
        return _pad_columns(self.physical.current_matrix, self.physical.n_states, self.n_compensator)

    def energy(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """The plant's mechanical energy (J) of loop state(s) ``z``."""
        return self.physical.energy(np.asarray(z)[: self.physical.n_states])

    def currents(self, z: NDArray[np.float64], V: NDArray[np.float64]) -> NDArray[np.float64]:
        omega = np.tensordot(self.motor_speed_matrix, z, axes=1)
        shape = (-1,) + (1,) * (omega.ndim - 1)
        return armature_current(V, omega, self.K_B.reshape(shape), self.R_a.reshape(shape))


@dataclass(eq=False)
class CompensatedLoop(ClosedLoop):
    """:class:`~.loop.ClosedLoop` on a :class:`LoopPlant`: ``K`` is ``K_z``; ``Q``, ``R`` weigh the
    plant's ``x`` and ``V`` (``J`` is the plant's); ``S`` is not used (a Lyapunov matrix is solved)."""

    def __post_init__(self) -> None:
        if not isinstance(self.plant, LoopPlant):
            raise TypeError("CompensatedLoop: plant must be a LoopPlant")
        super().__post_init__()

    def _index_forms(self) -> dict[str, NDArray[np.float64]]:
        p = self.plant
        return pad_forms(quadratic_forms(p.physical, self.Q, self.R), p.physical.n_states, p.n_compensator)

    @cached_property
    def lyapunov(self) -> NDArray[np.float64]:
        """``P > 0`` with ``Acl' P + P Acl = -I`` (only for the ellipsoid fallback of the invariant-set test)."""
        P = solve_lyapunov(self.Acl.T, -np.eye(self.Acl.shape[0]))
        return 0.5 * (P + P.T)

    @cached_property
    def tail_gramians(self) -> dict[str, NDArray[np.float64]]:
        p = self.plant
        return augmented_gramians(p.physical, p.A, p.B, self.K, self.Q, self.R)
