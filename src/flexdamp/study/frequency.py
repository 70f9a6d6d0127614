"""Frequency response of each actuator system: a disturbance to a response, open and closed loop.

One tidy table (:data:`FREQUENCY_COLUMNS`, one row per frequency and curve) from
:func:`flexdamp.plant.frequency_response` on the plants and gains the study runs. Open loop
is ``V = 0`` (every motor shorted: back-emf damping only); closed loop ``V = -K x``
unsaturated (the linear loop: a frequency response has no meaning for the saturated one).
The grid is :func:`flexdamp.plant.frequency_grid` over every loop drawn, so each mode's
peak is sampled at its natural frequency.

:func:`mode_peaks` reads each mode's peak off the curves: the largest magnitude of the open
loop and of each closed loop in the mode's band (:func:`mode_bands`), refined between grid
points, and the reduction ``20 log10(open / closed)`` (dB) the loop gives there.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

from ..control import LQRDesign
from ..plant import (
    Plant,
    frequency_grid,
    frequency_response,
    natural_frequencies,
    signal_rows,
)
from ..scenario import Scenario

__all__ = [
    "FREQUENCY_COLUMNS",
    "FrequencyResult",
    "FrequencySpec",
    "PEAK_COLUMNS",
    "FREQUENCY_UNITS",
    "check_spec",
    "frequency_study",
    "mode_bands",
    "mode_peaks",
    "largest_response",
    "raised_bands",
    "study_frequency",
    "system_response",
]

#: The one column schema of ``frequency.csv``: ``frequency_hz`` (Hz); the curve (``actuator``,
#: ``nodes``, ``loop`` = open/closed, ``controller``: empty for the open loop); the transfer
#: (``disturbance``, ``response``, ``unit`` of the magnitude, e.g. m/N); ``magnitude`` (in
#: ``unit``), ``magnitude_dB`` (dB re 1 ``unit``), ``phase_deg`` (deg, unwrapped along each
#: curve), ``real``/``imag`` (in ``unit``); ``natural_frequency``: the row is at an open-loop
#: natural frequency of the system.
FREQUENCY_COLUMNS = ("frequency_hz", "actuator", "nodes", "loop", "controller", "disturbance", "response", "unit",
                     "magnitude", "magnitude_dB", "phase_deg", "real", "imag", "natural_frequency")

#: The unit of a column in its row's ``unit`` (the transfer's: m/N, rad/(N m), ...).
_IN_UNIT = "(unit column)"

#: ``frequency.csv``'s and ``mode_peaks.csv``'s own columns, ``{column: (unit, description)}`` for their
#: ``*_columns.csv`` (``actuator``, ``nodes``, ``controller``: the results tables' definitions).
FREQUENCY_UNITS: dict[str, tuple[str, str]] = {
    "frequency_hz": ("Hz", "frequency of the row"),
    "loop": ("", "open (motors shorted, V = 0) or closed (the controller's gain)"),
    "disturbance": ("", "the unit load and where it acts (a force, N, or a moment, N m, at a beam node)"),
    "response": ("", "the signal measured (a name of flexdamp.plant.available_signals; tip: the tip displacement)"),
    "unit": ("", "the unit of the transfer: the response's per the load's (e.g. m/N)"),
    "magnitude": (_IN_UNIT, "|G|, the response's amplitude per unit load"),
    "magnitude_dB": ("dB", "20 log10 |G| (dB re 1 of the unit column)"),
    "phase_deg": ("deg", "phase of G, unwrapped along each curve"),
    "real": (_IN_UNIT, "Re G"),
    "imag": (_IN_UNIT, "Im G"),
    "natural_frequency": ("", "true where the row is at an open-loop natural frequency of the system"),
    "mode": ("-", "mode number (1, 2, ... in the order of the open loop's natural frequencies in range, actuator "
                  "modes included)"),
    "natural_frequency_hz": ("Hz", "the mode's open-loop natural frequency"),
    "band_low_hz": ("Hz", "lower edge of the mode's band (the geometric mean with the mode below)"),
    "band_high_hz": ("Hz", "upper edge of the mode's band (the geometric mean with the mode above)"),
    "open_peak": (_IN_UNIT, "largest |G| of the open loop in the band"),
    "open_peak_dB": ("dB", "open_peak in dB re 1 of the unit column"),
    "open_peak_hz": ("Hz", "where open_peak is"),
    "open_peak_at_edge": ("", "true when open_peak is at a band edge (no peak inside)"),
    "closed_peak": (_IN_UNIT, "largest |G| of the closed loop in the band"),
    "closed_peak_dB": ("dB", "closed_peak in dB re 1 of the unit column"),
    "closed_peak_hz": ("Hz", "where closed_peak is"),
    "closed_peak_at_edge": ("", "true when closed_peak is at a band edge (no peak inside: a mode damped flat, "
                                "or a neighbour's flank)"),
    "peak_reduction_dB": ("dB", "20 log10(open_peak / closed_peak); positive: the loop lowers the peak"),
}

_LOADS = {"force": "N", "moment": "N m"}

#: The columns of :func:`mode_peaks`: the system and the closed loop's ``controller``; ``mode``
#: (1, 2, ... in the order of the open loop's natural frequencies in range, actuator modes
#: included) at ``natural_frequency_hz``; its band ``[band_low_hz, band_high_hz]``; the largest
#: magnitude in the band (in ``unit``) and where (Hz) of the open loop (``open_peak``) and of the
#: closed loop (``closed_peak``), in dB re 1 ``unit`` too (``*_dB``), each ``*_at_edge`` when the
#: largest value is at a band edge (no peak inside: a mode damped flat, or a neighbour's flank);
#: ``peak_reduction_dB = 20 log10(open_peak / closed_peak)`` (positive: the loop lowers the peak).
PEAK_COLUMNS = ("actuator", "nodes", "controller", "mode", "natural_frequency_hz", "band_low_hz", "band_high_hz",
                "unit", "open_peak", "open_peak_dB", "open_peak_hz", "open_peak_at_edge", "closed_peak",
                "closed_peak_dB", "closed_peak_hz", "closed_peak_at_edge", "peak_reduction_dB")


@dataclass(frozen=True)
class FrequencySpec:
    """What is measured: a unit ``load`` (``"force"``, N, or ``"moment"``, N m) at beam node
    ``disturbance_node`` (``"tip"``: the last node) to signal ``response`` (a name of
    :func:`flexdamp.plant.available_signals`; ``"tip"``: the tip displacement, m), on ``points``
    log-spaced frequencies in ``[f_min, f_max]`` Hz plus the modes' own."""

    disturbance_node: int | str = "tip"
    load: str = "force"
    response: str = "tip"
    f_min: float = 0.05
    f_max: float = 100.0
    points: int = 400

    def __post_init__(self) -> None:
        if self.load not in _LOADS:
            raise ValueError(f"load: must be force or moment (got {self.load!r})")
        if not (np.isfinite(self.f_min) and self.f_min > 0):
            raise ValueError(f"f_min: must be a finite number > 0 Hz (got {self.f_min})")
        if not (np.isfinite(self.f_max) and self.f_max > self.f_min):
            raise ValueError(f"f_max: must be finite and above f_min = {self.f_min:g} Hz (got {self.f_max})")
        if not 10 <= self.points <= 100_000:
            raise ValueError(f"points: must be an integer in [10, 100000] (got {self.points})")

    def describe(self) -> str:
        where = "tip" if self.disturbance_node == "tip" else f"node {self.disturbance_node}"
        return f"{self.load} at the {where}" if where == "tip" else f"{self.load} at {where}"


@dataclass(frozen=True)
class FrequencyResult:
    """The table (:data:`FREQUENCY_COLUMNS`), each system's open-loop natural frequencies
    (Hz, within the range), by ``(actuator, nodes)``, and each mode's peaks (:data:`PEAK_COLUMNS`)."""

    table: pd.DataFrame
    natural: dict[tuple[str, str], np.ndarray]
    spec: FrequencySpec
    peaks: pd.DataFrame | None = None


def check_spec(plant: Plant, spec: FrequencySpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """The load vector, the response's rows ``C``, ``D`` (``y = C x + D V``) and the unit of the
    transfer; ``ValueError`` naming the option (``disturbance_node``, ``load``, ``response``,
    ``f_min``, ``f_max``, ``points``) on bad input."""
    try:
        d = plant.disturbance_input(spec.disturbance_node, spec.load)
    except ValueError as exc:
        field, _, msg = str(exc).partition(": ")
        raise ValueError(f"{'disturbance_node' if field == 'node' else 'load'}: {msg}") from None
    try:
        sig = signal_rows(plant, spec.response)
    except KeyError as exc:
        raise ValueError("response: " + str(exc.args[0]).split(": ", 1)[1]) from None
    unit = sig.units[0] or "1"
    load = _LOADS[spec.load]
    return d, sig.C[0], sig.D[0], f"{unit}/({load})" if " " in load else f"{unit}/{load}"


def _grid(plant: Plant, designs: Mapping[str, LQRDesign], spec: FrequencySpec) -> np.ndarray:
    """The frequencies (Hz) of the curves: :func:`~flexdamp.plant.frequency_grid` over the open
    loop and every closed one."""
    return frequency_grid([plant.A] + [plant.A - plant.B @ des.K for des in designs.values()], spec.f_min,
                          spec.f_max, spec.points)


def _natural(plant: Plant, spec: FrequencySpec) -> np.ndarray:
    """The open loop's natural frequencies (Hz) in ``[f_min, f_max]``."""
    f_n = natural_frequencies(plant.A)[0]
    return f_n[(f_n >= spec.f_min) & (f_n <= spec.f_max)]


def system_response(plant: Plant, designs: Mapping[str, LQRDesign], spec: FrequencySpec, actuator: str,
                    nodes: str = "", f: np.ndarray | None = None) -> tuple[pd.DataFrame, np.ndarray]:
    """Open loop and closed loop under each design (by controller name) of one system.

    Returns the rows (:data:`FREQUENCY_COLUMNS`) and the open loop's natural frequencies (Hz)
    in range. ``f`` (Hz) overrides the grid.
    """
    d, C, D, unit = check_spec(plant, spec)
    loops = [("open", "", None)] + [("closed", name, des.K) for name, des in designs.items()]
    if f is None:
        f = _grid(plant, designs, spec)
    f_n = _natural(plant, spec)
    marked = np.isin(f, f_n)
    frames = []
    for loop, name, K in loops:
        row = C if K is None else C - D @ K  # V = 0 open; V = -K x closed
        G = frequency_response(plant, 2 * np.pi * f, d, K=K, state_row=row)
        mag = np.abs(G)
        if not np.all(np.isfinite(G)):
            raise ArithmeticError(f"frequency: {actuator} {loop} loop: the response is not finite on the grid "
                                  "(an undamped mode at a grid frequency)")
        frames.append(pd.DataFrame({
            "frequency_hz": f, "actuator": actuator, "nodes": nodes, "loop": loop, "controller": name,
            "disturbance": spec.describe(), "response": spec.response, "unit": unit, "magnitude": mag,
            # a response that vanishes identically (a signal the load cannot reach) is -inf dB: floor it
            "magnitude_dB": 20 * np.log10(np.maximum(mag, 1e-300)), "phase_deg": np.degrees(np.unwrap(np.angle(G))),
            "real": G.real, "imag": G.imag, "natural_frequency": marked}))
    return pd.concat(frames, ignore_index=True)[list(FREQUENCY_COLUMNS)], f_n


def mode_bands(f_n: np.ndarray, f_min: float, f_max: float) -> np.ndarray:
    """``(n, 2)`` band edges (Hz) of the modes at natural frequencies ``f_n`` (Hz, ascending):
    from the geometric mean with the mode below to that with the mode above (the first and last
    bands as wide, in log frequency, on their open side; one mode alone: the whole range), clipped
    to ``[f_min, f_max]``."""
    f = np.asarray(f_n, float)
    if f.size == 0:
        return np.zeros((0, 2))
    if f.size == 1:
        return np.array([[f_min, f_max]])
    mid = np.sqrt(f[:-1] * f[1:])
    lo = np.concatenate([[f[0] ** 2 / mid[0]], mid])
    hi = np.concatenate([mid, [f[-1] ** 2 / mid[-1]]])
    return np.column_stack([np.clip(lo, f_min, f_max), np.clip(hi, f_min, f_max)])


def _dB(mag: float) -> float | None:
    """``20 log10(mag)`` (dB); ``None`` for a zero magnitude."""
    return float(20 * np.log10(mag)) if mag > 0 else None


def _band_peak(G: Callable[[np.ndarray], np.ndarray], f: np.ndarray, lo: float, hi: float) -> tuple[float, float, bool]:
    """Largest ``|G|`` on ``[lo, hi]`` Hz: every local maximum of the grid ``f`` in the band (two
    peaks of nearly one height, as a mode split by a proof mass tuned to it gives, are both
    looked at) refined by a bounded Brent search between its grid neighbours, and the band's
    edges; ``(peak, at Hz, at a band edge)``."""
    pts = np.unique(np.concatenate([[lo, hi], f[(f > lo) & (f < hi)]]))
    mag = np.abs(G(pts))
    best = [(float(mag[0]), float(pts[0]), True), (float(mag[-1]), float(pts[-1]), True)]
    inner = np.flatnonzero((mag[1:-1] >= mag[:-2]) & (mag[1:-1] >= mag[2:])) + 1
    for k in inner[np.argsort(-mag[inner])][:_REFINED]:
        opt = minimize_scalar(lambda x: -abs(G(np.array([x]))[0]), bounds=(pts[k - 1], pts[k + 1]),
                              method="bounded", options={"xatol": 1e-10 * pts[k]})
        best.append((float(-opt.fun), float(opt.x), False) if -opt.fun > mag[k] else
                    (float(mag[k]), float(pts[k]), False))
    return max(best, key=lambda b: b[0])


#: The most local maxima of a band's grid that :func:`_band_peak` refines (the highest first).
_REFINED = 8


def mode_peaks(plant: Plant, designs: Mapping[str, LQRDesign], spec: FrequencySpec, actuator: str,
               nodes: str = "", f: np.ndarray | None = None) -> pd.DataFrame:
    """Each open-loop mode's peak, open loop and closed under each design, and the reduction (dB).

    The band of each mode in range is :func:`mode_bands`; in it, the largest magnitude of each
    loop on the grid ``f`` (Hz; default :func:`system_response`'s), refined between grid points
    (:data:`PEAK_COLUMNS`). The one definition of the peak reduction the report and
    ``results.json`` show.
    """
    d, C, D, unit = check_spec(plant, spec)
    if f is None:
        f = _grid(plant, designs, spec)
    f_n = _natural(plant, spec)
    bands = mode_bands(f_n, spec.f_min, spec.f_max)

    def transfer(K):
        row = C if K is None else C - D @ K
        return lambda hz: frequency_response(plant, 2 * np.pi * np.asarray(hz, float), d, K=K, state_row=row)

    opened = transfer(None)
    open_peaks = [_band_peak(opened, f, lo, hi) for lo, hi in bands]
    rows = []
    for name, des in designs.items():
        closed = transfer(des.K)
        for k, ((lo, hi), (po, fo, eo)) in enumerate(zip(bands, open_peaks)):
            pc, fc, ec = _band_peak(closed, f, lo, hi)
            rows.append({"actuator": actuator, "nodes": nodes, "controller": name, "mode": k + 1,
                         "natural_frequency_hz": float(f_n[k]), "band_low_hz": float(lo), "band_high_hz": float(hi),
                         "unit": unit, "open_peak": po, "open_peak_dB": _dB(po), "open_peak_hz": fo,
                         "open_peak_at_edge": eo, "closed_peak": pc, "closed_peak_dB": _dB(pc), "closed_peak_hz": fc,
                         "closed_peak_at_edge": ec,
                         "peak_reduction_dB": _dB(po / pc) if pc > 0 and po > 0 else None})
    return pd.DataFrame(rows, columns=list(PEAK_COLUMNS))


def frequency_study(scenario: Scenario, spec: FrequencySpec, kinds: Iterable[str] | None = None,
                    nodes: list[int] | None = None, controllers: Iterable[str] | None = None,
                    progress: Callable[[str, int, int], None] | None = None) -> FrequencyResult:
    """:func:`system_response` of every study case of ``scenario`` (or of ``kinds``; ``nodes``
    with one kind), each closed by ``controllers`` (default LQR and energy LQR)."""
    from .cases import _selected, nodes_used, prepare

    controllers = list(controllers) if controllers is not None else ["lqr", "energy_lqr"]
    if nodes is not None:
        kinds = list(kinds or [])
        if len(kinds) != 1:
            raise ValueError("nodes: give exactly one actuator with nodes")
        cases = [(kinds[0], nodes, "nodes")]
    else:
        cases = [(c.actuator, c.nodes, f"study.cases[{i}].nodes")
                 for i, c in enumerate(_selected(scenario, kinds))]
    frames, natural, peaks = [], {}, []
    for i, (kind, nd, where) in enumerate(cases):
        designs = {}
        plant = None
        for ctrl in controllers:
            plant, designs[ctrl] = prepare(scenario, kind, nd, where=where, controller=ctrl)
        if plant is None:  # the open loop only
            plant = prepare(scenario, kind, nd, where=where)[0]
        label = ",".join(map(str, nodes_used(nd, plant)))  # the class's own place where none was given
        rows, f_n = system_response(plant, designs, spec, kind, label)
        frames.append(rows)
        natural[(kind, label)] = f_n
        peaks.append(mode_peaks(plant, designs, spec, kind, label))
        if progress is not None:
            progress(kind, i + 1, len(cases))
    return FrequencyResult(pd.concat(frames, ignore_index=True), natural, spec, _concat(peaks))


def _concat(peaks: list[pd.DataFrame]) -> pd.DataFrame:
    peaks = [p for p in peaks if len(p)]
    return pd.concat(peaks, ignore_index=True) if peaks else pd.DataFrame(columns=list(PEAK_COLUMNS))


def largest_response(table: pd.DataFrame, actuator: str, loop: str = "closed") -> tuple[float, float] | None:
    """The largest magnitude of one curve over the frequencies drawn: ``(magnitude_dB, frequency_hz)``
    (``None`` when the curve is missing). Unlike a mode's peak it includes the band's ends, where a
    mechanism's compliance (the root truss) is largest."""
    rows = table[(table["actuator"] == actuator) & (table["loop"] == loop)]
    if rows.empty:
        return None
    top = rows.loc[rows["magnitude_dB"].idxmax()]
    return float(top["magnitude_dB"]), float(top["frequency_hz"])


def raised_bands(table: pd.DataFrame, actuator: str, rise_dB: float, min_ratio: float = 1.2) -> list[tuple[float, float]]:
    """The frequency bands (Hz) in which a closed loop is more compliant than the open loop.

    ``table``: :data:`FREQUENCY_COLUMNS` rows. A band is a run of the open curve's frequencies at which
    the closed loop's magnitude is more than ``rise_dB`` above the open loop's (the closed curve read
    there by linear interpolation in log frequency, dB), from its first to its last such frequency;
    bands narrower than a factor ``min_ratio`` (a peak moved by the loop, a grid's rounding) are left
    out. Empty when a curve is missing."""
    rows = table[table["actuator"] == actuator]
    op, cl = (rows[rows["loop"] == k].sort_values("frequency_hz") for k in ("open", "closed"))
    if op.empty or cl.empty:
        return []
    f = op["frequency_hz"].to_numpy(float)
    up = np.interp(np.log(f), np.log(cl["frequency_hz"].to_numpy(float)), cl["magnitude_dB"].to_numpy(float)) \
        - op["magnitude_dB"].to_numpy(float) > rise_dB
    edges = np.flatnonzero(np.diff(np.r_[0, up.astype(int), 0]))  # starts and ends (exclusive) of the runs
    bands = [(float(f[a]), float(f[b - 1])) for a, b in zip(edges[::2], edges[1::2])]
    return [(lo, hi) for lo, hi in bands if hi >= min_ratio * lo]


def study_frequency(run, spec: FrequencySpec | None = None) -> FrequencyResult:
    """:func:`system_response` of each actuator system of a study run (``run``: a
    :class:`~flexdamp.study.results.StudyRun`), closed by the study's primary controller, from
    the plants and gains the study ran (no design here)."""
    from .cases import nodes_used

    spec = spec or FrequencySpec()
    frames, natural, seen, peaks = [], {}, set(), []
    for (kind, ctrl, _), case in run.runs.items():
        if ctrl != run.primary or kind in seen:
            continue
        seen.add(kind)
        label = ",".join(map(str, nodes_used(case.nodes, case.plant)))  # as the results tables name it
        rows, f_n = system_response(case.plant, {ctrl: case.design}, spec, kind, label)
        frames.append(rows)
        natural[(kind, label)] = f_n
        peaks.append(mode_peaks(case.plant, {ctrl: case.design}, spec, kind, label))
    table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(FREQUENCY_COLUMNS))
    return FrequencyResult(table, natural, spec, _concat(peaks))
