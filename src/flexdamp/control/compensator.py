"""A linear dynamic compensator of a plant seen through sensors, and the LQG compensator.

A compensator reads the sensors ``y = C x + D V`` and has its own state ``x_c``::

    x_c' = A_c x_c + B_y y + B_u V,      V = sat(-K_c x_c - K_y y)

(``V`` the applied, saturated voltages; ``K_y D = 0``: no algebraic loop). With the plant it is one
loop in ``z = [x; x_c]``, of the form every integrator runs, ``z' = A_z z + B_z sat(-K_z z)``::

    A_z = [[A, 0], [B_y C, A_c]],   B_z = [[B], [B_y D + B_u]],   K_z = [K_y C, K_c]

(:meth:`Compensator.loop`). LQG is the case ``A_c = A - L C``, ``B_y = L``, ``B_u = B - L D``,
``K_c = K`` (the LQR gain on the Kalman estimate ``x_c = xhat``), ``K_y = 0``: the estimator is fed
the applied voltage, so between saturation switches the loop is linear and time-invariant.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..plant import Plant
from .kalman import KalmanFilter, kalman
from .lqr import LQRDesign

__all__ = ["Compensator", "lqg"]


@dataclass(frozen=True, eq=False)
class Compensator:
    """A dynamic (or static, ``n_c = 0``) output-feedback law; see the module docstring.

    Attributes
    ----------
    name : str
    C, D : ndarray ``(p, n)``, ``(p, m)``
        The sensors' rows.
    A_c, B_y, B_u, K_c, K_y : ndarray
        ``(n_c, n_c)``, ``(n_c, p)``, ``(n_c, m)``, ``(m, n_c)``, ``(m, p)``.
    sensor_names : tuple of str
    residual : float or None
        Largest relative Riccati residual of its design (``None``: no Riccati equation).
    gain : float or None
        The scalar gain of a tuned law (DVF, IFF, PPF).
    parts : dict
        What it was built from (``lqr``, ``kalman``), for reports.
    """

    name: str
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    A_c: NDArray[np.float64]
    B_y: NDArray[np.float64]
    B_u: NDArray[np.float64]
    K_c: NDArray[np.float64]
    K_y: NDArray[np.float64]
    sensor_names: tuple[str, ...] = ()
    residual: float | None = None
    gain: float | None = None
    parts: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        p, n = self.C.shape
        m = self.D.shape[1]
        nc = self.A_c.shape[0]
        shapes = dict(D=(p, m), A_c=(nc, nc), B_y=(nc, p), B_u=(nc, m), K_c=(m, nc), K_y=(m, p))
        for name, shape in shapes.items():
            if getattr(self, name).shape != shape:
                raise ValueError(f"{self.name}: {name} must have shape {shape}, got {getattr(self, name).shape}")
        if np.any(np.abs(self.K_y @ self.D) > 0):
            raise ValueError(f"{self.name}: a sensor with feedthrough (D != 0) fed straight to the voltage "
                             "makes an algebraic loop")

    @property
    def n_c(self) -> int:
        """Compensator states."""
        return self.A_c.shape[0]

    @property
    def n_motors(self) -> int:
        return self.D.shape[1]

    def loop(self, A: NDArray, B: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """``(A_z, B_z, K_z)`` of the loop with the plant ``(A, B)``: ``z' = A_z z + B_z V``, ``V = -K_z z``."""
        n, nc = A.shape[0], self.n_c
        A_z = np.block([[A, np.zeros((n, nc))], [self.B_y @ self.C, self.A_c]])
        B_z = np.vstack([B, self.B_y @ self.D + self.B_u])
        K_z = np.hstack([self.K_y @ self.C, self.K_c])
        return A_z, B_z, K_z

    def closed_loop_matrix(self, plant: Plant) -> NDArray[np.float64]:
        """``A_z - B_z K_z``: the unsaturated loop's state matrix over ``[x; x_c]``."""
        A_z, B_z, K_z = self.loop(plant.A, plant.B)
        return A_z - B_z @ K_z

    def closed_loop_eigenvalues(self, plant: Plant) -> NDArray[np.complex128]:
        return np.linalg.eigvals(self.closed_loop_matrix(plant))

    def stability_margin(self, plant: Plant) -> float:
        """``-max Re(lambda)`` of the unsaturated loop (1/s); > 0 when it is asymptotically stable."""
        return float(-np.max(self.closed_loop_eigenvalues(plant).real))

    def on(self, plant: Plant, C: NDArray, D: NDArray) -> "Compensator":
        """The same law reading sensors with rows ``C, D`` of another plant (a finer truth model)."""
        from dataclasses import replace

        return replace(self, C=np.asarray(C, float), D=np.asarray(D, float))

    def __repr__(self) -> str:
        from .._repr import text_line

        return text_line("Compensator", [("name", self.name), ("states", self.n_c), ("sensors", len(self.sensor_names)),
                                         ("motors", self.n_motors)])


def lqg(plant: Plant, regulator: LQRDesign, sensors=None, process_noise: float = 1.0,
        n_modes: int | None = None, voltage_noise: float = 0.0, *,
        estimator: KalmanFilter | None = None) -> Compensator:
    """The LQG compensator: ``regulator``'s gain on the Kalman estimate from ``sensors``.

    Give either ``sensors`` (and the process noise, see :func:`.kalman.kalman`) or a designed
    ``estimator``. Its compensator state is the estimate ``xhat`` (``n_c = n``).
    """
    kf = estimator if estimator is not None else kalman(plant, sensors, process_noise, n_modes, voltage_noise)
    C, D, L = kf.sensors.C, kf.sensors.D, kf.L
    m, p = plant.n_motors, C.shape[0]
    return Compensator("lqg", C, D, A_c=plant.A - L @ C, B_y=L, B_u=plant.B - L @ D, K_c=regulator.K,
                       K_y=np.zeros((m, p)), sensor_names=kf.sensors.names,
                       residual=max(regulator.residual, kf.residual), parts={"lqr": regulator, "kalman": kf})
