"""What a closed-loop run returns: indices, diagnostics and the time series."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ..metrics.indices import Indices

__all__ = ["Indices", "RunStats", "SimulationResult"]  # Indices: defined in flexdamp.metrics


@dataclass(frozen=True)
class RunStats:
    """How a run was stepped and what it kept (``None`` where the method does not have it).

    Attributes
    ----------
    step : float or None
        Base step (s): the exact engine's switch-detection step at the start, or RK2's step.
    longest_step : float or None
        Longest base step the exact engine reached (s).
    regions : int or None
        Saturation patterns (regions) the exact engine visited.
    store_MB : float or None
        Peak memory of the exact engine's propagators and integral matrices (MiB).
    rebuilt : int or None
        Matrices the exact engine rebuilt after evicting them from its store.
    rtol : float or None
        Relative tolerance of the Radau run.
    """

    step: float | None = None
    longest_step: float | None = None
    regions: int | None = None
    store_MB: float | None = None
    rebuilt: int | None = None
    rtol: float | None = None

    def as_dict(self) -> dict[str, float | int]:
        """The statistics the method reported."""
        return {k: v for k, v in self.__dict__.items() if v is not None}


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
    stats : RunStats
        How the run was stepped (typed).
    notes : tuple of str
        Warnings a reader should see (e.g. indices truncated where the loop could still saturate).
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
    stats: RunStats = field(default_factory=RunStats)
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
