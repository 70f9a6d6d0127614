"""What a closed-loop run returns: indices, diagnostics and the time series."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..metrics.indices import Indices

if TYPE_CHECKING:  # pandas is imported where a table is made: it costs 0.2 s at start-up
    import pandas as pd

__all__ = ["Indices", "RunStats", "ResultLabels", "SimulationResult"]  # Indices: defined in flexdamp.metrics


@dataclass(frozen=True, eq=False)
class ResultLabels:
    """Names, units and output rows of a run's series, taken from the plant when the result is
    made, so a result labels itself (``to_dataframe``, ``to_xarray``) without the plant.

    Attributes
    ----------
    states, state_units : tuple of str
        ``plant.state_names`` and their units.
    motors : tuple of str
        ``plant.drive_names``.
    outputs : dict of str to ndarray
        Rows on ``q`` of the linear outputs recorded beside the states: ``tip`` (m) and the
        actuators' own (``plant.outputs``, e.g. link length changes).
    output_units : dict of str to str
    speed : ndarray ``(n_motors, n_x)``
        Shaft speeds (rad/s) from the state.
    summary : dict
        A few facts of the plant for reprs (coordinates, first frequencies).
    """

    states: tuple[str, ...]
    state_units: tuple[str, ...]
    motors: tuple[str, ...]
    outputs: dict[str, NDArray[np.float64]]
    output_units: dict[str, str]
    speed: NDArray[np.float64]
    summary: dict[str, object] = field(default_factory=dict)

    @classmethod
    def from_plant(cls, plant) -> "ResultLabels":
        from ..plant.signals import coordinate_unit, state_units

        outputs = {"tip": plant.tip_row, **plant.outputs}
        return cls(
            states=tuple(plant.state_names), state_units=state_units(plant), motors=tuple(plant.drive_names),
            outputs=outputs, output_units={k: ("m" if k == "tip" else coordinate_unit(k)) for k in outputs},
            speed=plant.motor_speed_matrix,
            summary={"n_states": plant.n_states, "actuators": ", ".join(plant.labels) or "none"},
        )

    def columns(self, x: NDArray, V: NDArray, current: NDArray) -> dict[str, tuple[NDArray, str, str]]:
        """``name -> (series, unit, long name)`` of the states, outputs and motor quantities."""
        n_q = len(self.states) // 2
        cols: dict[str, tuple[NDArray, str, str]] = {}
        for name, row in self.outputs.items():
            if name == "tip":
                cols[name] = (x[:, :n_q] @ row, "m", "tip displacement")
        for i, (name, unit) in enumerate(zip(self.states, self.state_units)):
            cols[name] = (x[:, i], unit, f"state {name}")
        for name, row in self.outputs.items():
            if name != "tip":
                cols[name] = (x[:, :n_q] @ row, self.output_units[name], name)
        omega = x @ self.speed.T
        for k, name in enumerate(self.motors):
            cols[f"{name}.V"] = (V[:, k], "V", f"voltage of motor {name}")
            cols[f"{name}.i"] = (current[:, k], "A", f"armature current of motor {name}")
            cols[f"{name}.omega"] = (omega[:, k], "rad/s", f"shaft speed of motor {name}")
        return cols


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
    peak_current_A : float or None
        Largest armature current ``|i|`` over the motors (A), at the accepted steps of a run with
        hardware limits (:class:`~flexdamp.simulate.Hardware`).
    peak_stroke_m : float or None
        Largest proof-mass stroke ``|x|`` (m) of a run with end stops, at its accepted steps.
    handover_time : float or None
        When a Radau run with hardware limits handed over to the exact engine (s; the first output
        time after its state entered an invariant set of the unsaturated loop): from then on no
        limit can act (:class:`~flexdamp.simulate.RadauOptions` ``handover``).
    """

    step: float | None = None
    longest_step: float | None = None
    regions: int | None = None
    store_MB: float | None = None
    rebuilt: int | None = None
    rtol: float | None = None
    peak_current_A: float | None = None
    peak_stroke_m: float | None = None
    handover_time: float | None = None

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
    abs_power_bounded : bool
        Whether ``J_P_drawn`` and ``J_P_abs`` are only lower bounds: the tail was added with energy left,
        and each motor's remainder counted by its net value on one side (``notes`` says so).
    saturation_time : ndarray
        Seconds each motor spent saturated; ``saturated_time_any`` for any motor.
    peak_voltage, peak_command : ndarray
        Largest applied ``|V|`` and commanded ``|K x|`` per motor (V).
    peak_current : float
        Largest armature current ``|i|`` of any motor (A), at the steps and samples the engine passes
        through (the exact engine's steps and switches, the ODE solvers' steps or outputs, a sampled loop's
        hold starts; a hardware engine's extrema inside a hold), the whole run's where an exact tail was
        added and its currents are bounded below it (the continuous loop's modal sum; a sampled loop's, the
        sample map's at its samples and hold sub-grid); else :attr:`notes` says so. Above ``V_max / R_a``
        where a motor is driven against its back-EMF.
    time_to_1pct : float or None
        First time the energy falls below 1 % of ``E0`` (s).
    t, x, V, current, energy : ndarray
        Time series at the output rate.
    stats : RunStats
        How the run was stepped (typed).
    notes : tuple of str
        Warnings a reader should see (e.g. indices truncated where the loop could still saturate).
    disturbance_work : float or None
        Work the external step or noise disturbance did on the structure, ``int w d'q' dt``
        (J), in the energy audit; ``None`` without one.
    labels : ResultLabels or None
        Names and units of the series (filled by the integrators from the plant).
    switch_times, switch_patterns : ndarray
        The exact engine's saturation switches: the time (s) each saturation pattern was entered
        (the first at ``t = 0``, the start's) and the pattern, per motor 0 (linear), +1 or -1
        (at the positive or negative limit); exact to the engine's switch location, whatever
        the output interval. Empty for the other integrators.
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
    peak_current: float
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    V: NDArray[np.float64]
    current: NDArray[np.float64]
    energy: NDArray[np.float64]
    stats: RunStats = field(default_factory=RunStats)
    disturbance_work: float | None = None
    notes: tuple[str, ...] = field(default=())
    abs_power_bounded: bool = False
    switch_times: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False, compare=False)
    switch_patterns: NDArray[np.int8] = field(default_factory=lambda: np.zeros((0, 0), np.int8), repr=False,
                                              compare=False)
    labels: ResultLabels | None = field(default=None, repr=False, compare=False)
    #: the compensator's states ``x_c`` at the output times (LQG: the estimate), ``None`` without one
    compensator_x: NDArray[np.float64] | None = field(default=None, repr=False, compare=False)

    @property
    def handover_time(self) -> float | None:
        """When a hardware Radau run handed over to the exact engine (s); ``None``: it did not."""
        return self.stats.handover_time

    def saturated_intervals(self, motor: int) -> NDArray[np.float64]:
        """``(k, 2)``: start and end (s) of each stretch with ``motor`` at its limit (the exact
        engine's switch times; empty for the other integrators)."""
        if not self.switch_times.size:
            return np.zeros((0, 2))
        sat = self.switch_patterns[:, motor] != 0
        ends = np.append(self.switch_times[1:], self.t_end)
        # merge consecutive saturated patterns (another motor switching) into one stretch
        edges = np.diff(np.concatenate([[0], sat.astype(np.int8), [0]]))
        first, last = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
        return np.column_stack([self.switch_times[first], ends[last]])

    @property
    def saturated_fraction(self) -> float:
        """Fraction of the simulated span with any motor saturated. Not shown in any table: its
        denominator is where the run stopped, so the same saturation reads differently in runs cut at
        other times; every output shows :attr:`saturated_time_any` (s)."""
        return self.saturated_time_any / self.t_end if self.t_end > 0 else 0.0

    def _brief(self) -> list[tuple[str, object]]:
        i = self.indices
        rows: list[tuple[str, object]] = []
        if self.labels is not None:
            rows.append(("plant", f"{self.labels.summary.get('actuators')}, {self.labels.summary.get('n_states')} states"))
        rows += [
            ("integrator", self.integrator), ("J", i.J), ("J_P_net (J)", i.J_P_net), ("J_P_abs (J)", i.J_P_abs),
            ("J_D (J s)", i.J_D), ("E0 (J)", self.E0),
            ("peak voltage (V)", float(np.max(self.peak_voltage)) if self.peak_voltage.size else 0.0),
            ("saturated time (s)", self.saturated_time_any), ("energy audit", self.energy_audit),
            ("ended by", f"{self.ended_by} at {self.t_end:.4g} s" + (" + exact tail" if self.tail_added else "")),
        ]
        rows += [("note", n) for n in self.notes]
        return rows

    def __repr__(self) -> str:
        from .._repr import text_line

        i = self.indices
        return text_line("SimulationResult", [("J", i.J), ("J_P_net", i.J_P_net), ("J_P_abs", i.J_P_abs), ("J_D", i.J_D),
                                              ("t_end", self.t_end), ("ended_by", self.ended_by),
                                              ("samples", len(self.t))])

    def _repr_html_(self) -> str:
        from .._repr import html_table

        return html_table("SimulationResult", self._brief())

    def summary(self) -> dict[str, float | str | None]:
        """Flat dictionary of indices and diagnostics (for tables), keyed by the results tables' column
        names (:data:`flexdamp.study.cases.COLUMNS`: ``saturated_time``, ``ended_with_tail``...)."""
        out: dict[str, float | str | None] = dict(self.indices.as_dict())
        out.update(
            E0=self.E0,
            peak_voltage=float(np.max(self.peak_voltage)) if self.peak_voltage.size else 0.0,
            peak_current=self.peak_current,
            peak_command=float(np.max(self.peak_command)) if self.peak_command.size else 0.0,
            saturated_time=self.saturated_time_any,
            time_to_1pct=self.time_to_1pct,
            energy_audit=self.energy_audit,
            ended_by=self.ended_by,
            t_end=self.t_end,
            ended_with_tail=self.tail_added,
            integrator=self.integrator,
        )
        if self.disturbance_work is not None:
            out["disturbance_work"] = self.disturbance_work
        for k in ("peak_current_A", "peak_stroke_m"):  # hardware runs only
            if getattr(self.stats, k) is not None:
                out[k] = getattr(self.stats, k)
        return out

    def peak_outputs(self, suffix: str = "length_change") -> dict[str, float]:
        """Largest ``|row @ q|`` of each actuator output whose name ends in ``suffix`` (default the truss
        links' length changes, m: the peak stroke per link), over the recorded samples (the output rate:
        a peak between two samples is missed). Empty without labels or such outputs."""
        if self.labels is None or not len(self.t):
            return {}
        n_q = len(self.labels.states) // 2
        return {name: float(np.max(np.abs(self.x[:, :n_q] @ row))) for name, row in self.labels.outputs.items()
                if name != "tip" and name.endswith(suffix)}

    def _columns(self, plant=None) -> dict[str, tuple[NDArray, str, str]]:
        labels = ResultLabels.from_plant(plant) if plant is not None else self.labels
        cols: dict[str, tuple[NDArray, str, str]] = {"t": (self.t, "s", "time"),
                                                     "E": (self.energy, "J", "mechanical energy")}
        if labels is not None:
            cols.update(labels.columns(self.x, self.V, self.current))
            return cols
        for i in range(self.x.shape[1]):
            cols[f"x{i}"] = (self.x[:, i], "", f"state {i}")
        for k in range(self.V.shape[1]):
            cols[f"motor{k}.V"] = (self.V[:, k], "V", f"voltage of motor {k}")
            cols[f"motor{k}.i"] = (self.current[:, k], "A", f"armature current of motor {k}")
        return cols

    def to_dataframe(self, plant=None) -> pd.DataFrame:
        """Time series as a wide table: ``t`` (s), ``E`` (J), ``tip`` (m), the states, the
        actuators' named outputs (e.g. truss link length changes, m), and per motor ``.V``
        (V), ``.i`` (A), ``.omega`` (rad/s). Units in ``df.attrs["units"]`` (column -> unit).

        The names come with the result (``labels``); ``plant`` is only needed for a result
        made without them."""
        import pandas as pd

        cols = self._columns(plant)
        df = pd.DataFrame({k: v[0] for k, v in cols.items()})
        df.attrs["units"] = {k: v[1] for k, v in cols.items()}
        return df

    def columns_dataframe(self, plant=None) -> pd.DataFrame:
        """What each column of :meth:`to_dataframe` is: ``column, unit, description`` (a CSV keeps
        no units, so ``simulate -o`` writes this beside ``timeseries.csv``)."""
        import pandas as pd

        return pd.DataFrame([{"column": k, "unit": u, "description": d} for k, (_, u, d) in self._columns(plant).items()],
                            columns=["column", "unit", "description"])

    def switches_dataframe(self) -> pd.DataFrame:
        """The exact engine's saturation switches as a table: ``t`` (s) each pattern was entered
        and per motor ``<motor>.limit``: 0 (linear), +1 or -1 (at the positive or negative
        voltage limit). Empty (no rows) for the other integrators."""
        import pandas as pd

        m = self.switch_patterns.shape[1] if self.switch_patterns.ndim == 2 else 0
        names = self.labels.motors if self.labels is not None else tuple(f"motor{k}" for k in range(m))
        df = pd.DataFrame({"t": self.switch_times, **{f"{name}.limit": self.switch_patterns[:, k]
                                                     for k, name in enumerate(names[:m])}})
        df.attrs["units"] = {"t": "s", **{f"{name}.limit": "-" for name in names[:m]}}
        return df

    def switches_columns_dataframe(self) -> pd.DataFrame:
        """What each column of :meth:`switches_dataframe` is: ``column, unit, description`` (``simulate -o``
        writes it beside ``switches.csv``)."""
        import pandas as pd

        df = self.switches_dataframe()
        what = {"t": "time the row's saturation pattern was entered (the exact switch time, which the output grid "
                     "may not resolve; the first row: the start's pattern)"}
        rows = [{"column": c, "unit": df.attrs["units"][c],
                 "description": what.get(c, f"{c.removesuffix('.limit')} from t on: 0 linear, +1 or -1 at the "
                                            "positive or negative voltage limit")} for c in df.columns]
        return pd.DataFrame(rows, columns=["column", "unit", "description"])

    def to_xarray(self, plant=None):
        """The time series as an ``xarray.Dataset``: coordinate ``t`` (s), one variable per
        column of :meth:`to_dataframe`, each with ``units`` and ``long_name``; the indices and
        the run's diagnostics as attributes. Needs ``pip install 'flexdamp[xarray]'``."""
        try:
            import xarray as xr
        except ImportError as exc:  # pragma: no cover - optional dependency
            raise ImportError("to_xarray needs xarray: pip install 'flexdamp[xarray]'") from exc
        cols = self._columns(plant)
        t, t_unit, t_name = cols.pop("t")
        data = {k: ("t", v, {"units": u, "long_name": ln}) for k, (v, u, ln) in cols.items()}
        attrs = {k: v for k, v in self.summary().items() if v is not None and not isinstance(v, bool)}
        attrs["ended_with_tail"] = int(self.tail_added)  # the results tables' name; netCDF has no booleans
        return xr.Dataset(data, coords={"t": ("t", t, {"units": t_unit, "long_name": t_name})}, attrs=attrs)
