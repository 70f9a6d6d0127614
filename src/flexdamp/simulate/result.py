"""What a closed-loop run returns: indices, diagnostics and the time series."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from numpy.typing import NDArray

__all__ = ["Indices", "SimulationResult"]


@dataclass(frozen=True)
class Indices:
    """The study's indices of one run.

    Attributes
    ----------
    J : float
        LQR cost ``1/2 int (x'Qx + V'RV) dt`` with the applied (saturated) voltages.
    J_P_net, J_P_drawn, J_P_abs : float
        Electrical energy ``int sum_k V_k i_k dt`` (J): net; drawn only (positive
        power of each motor); absolute (``int sum_k |V_k i_k| dt``).
    J_D : float
        ``int E dt`` (J s), ``E`` the total mechanical energy.
    J_R : float
        Copper loss ``int sum_k R_a i_k^2 dt`` (J).
    """

    J: float
    J_P_net: float
    J_P_drawn: float | None
    J_P_abs: float | None
    J_D: float
    J_R: float

    def as_dict(self) -> dict[str, float | None]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class SimulationResult:
    """A closed-loop run from ``x0``.

    Attributes
    ----------
    indices : Indices
    E0, E_end : float
        Mechanical energy at the start and at ``t_end`` (J).
    energy_audit : float
        ``(E0 - E_end + J_P_net - J_R) / E0`` over the simulated span (should vanish).
    ended_by : str
        ``"energy_tolerance"``, ``"time_limit"`` or ``"invariant_set"`` (the loop can
        no longer saturate, so the rest was integrated exactly).
    tail_added : bool
        Whether the exact remainder ``t_end -> inf`` of the unsaturated loop was added.
    saturation_time : ndarray
        Seconds each motor spent saturated; ``saturated_time_any`` for any motor.
    peak_voltage, peak_command : ndarray
        Largest applied ``|V|`` and commanded ``|K x|`` per motor (V).
    time_to_1pct : float or None
        First time the energy falls below 1 % of ``E0`` (s).
    t, x, V, current, energy : ndarray
        Time series at the output rate.
    """

    integrator: str
    indices: Indices
    E0: float
    E_end: float
    t_end: float
    energy_audit: float
    ended_by: str
    tail_added: bool
    saturation_time: NDArray[np.float64]
    saturated_time_any: float
    peak_voltage: NDArray[np.float64]
    peak_command: NDArray[np.float64]
    time_to_1pct: float | None
    n_switches: int
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    V: NDArray[np.float64]
    current: NDArray[np.float64]
    energy: NDArray[np.float64]
    notes: tuple[str, ...] = field(default=())

    @property
    def saturated_fraction(self) -> float:
        """Fraction of the simulated span with any motor saturated."""
        return self.saturated_time_any / self.t_end if self.t_end > 0 else 0.0

    def summary(self) -> dict[str, float | str | None]:
        """Flat dictionary of indices and diagnostics (for tables)."""
        out: dict[str, float | str | None] = dict(self.indices.as_dict())
        out.update(
            E0=self.E0,
            peak_voltage=float(np.max(self.peak_voltage)) if self.peak_voltage.size else 0.0,
            peak_command=float(np.max(self.peak_command)) if self.peak_command.size else 0.0,
            saturated_fraction=self.saturated_fraction,
            saturated_time=self.saturated_time_any,
            time_to_1pct=self.time_to_1pct,
            energy_audit=self.energy_audit,
            ended_by=self.ended_by,
            t_end=self.t_end,
            tail_added=self.tail_added,
            integrator=self.integrator,
        )
        return out

    def to_dataframe(self, plant=None) -> pd.DataFrame:
        """Time series as a wide table: ``t``, ``E``, ``tip`` (if ``plant``), states, the actuators'
        named outputs (e.g. truss link length changes, m), volts, amps."""
        cols: dict[str, NDArray] = {"t": self.t, "E": self.energy}
        if plant is not None:
            cols["tip"] = self.x[:, : plant.n_q] @ plant.tip_row
            names = plant.state_names
            motors = plant.drive_names
        else:
            names = [f"x{i}" for i in range(self.x.shape[1])]
            motors = [f"motor{k}" for k in range(self.V.shape[1])]
        for i, name in enumerate(names):
            cols[name] = self.x[:, i]
        if plant is not None:
            for name, row in plant.outputs.items():
                cols[name] = self.x[:, : plant.n_q] @ row
        for k, name in enumerate(motors):
            cols[f"{name}.V"] = self.V[:, k]
            cols[f"{name}.i"] = self.current[:, k]
        return pd.DataFrame(cols)
