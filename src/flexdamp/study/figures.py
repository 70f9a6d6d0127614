"""The study's figures (PNG): Figs. 2, 10-15, the index comparison, damping per mode, sensitivity.

Every figure has a title, axis labels with units and a legend. Built from a
:class:`~flexdamp.study.results.StudyRun` (no simulation here).
"""

from __future__ import annotations

import dataclasses
from functools import partial
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..actuators import display_name
from ..metrics import RIGID_BENDING, rigid_labels
from . import plots
from .parallel import run_jobs
from .plots import plt  # Agg backend set by plots
from .reference import CONTROLLER_WORDS

__all__ = ["study_figures", "FIGURE_NUMBERS", "crop", "frequency_figure"]

#: The study's figure number of each actuator's response (Figs. 11-14).
FIGURE_NUMBERS = {"proof_mass": 11, "reaction_wheel": 12, "planar_truss": 13, "planar_truss_proof_mass": 14}


#: Controllers in words (legends).
_CONTROLLER_WORDS = CONTROLLER_WORDS



def crop(result, span: float):
    """``result`` with its time series cut to ``t <= span`` (s)."""
    keep = result.t <= span + 1e-9
    return dataclasses.replace(result, t=result.t[keep], x=result.x[keep], V=result.V[keep],
                               current=result.current[keep], energy=result.energy[keep])


def _save(fig, path: Path, keep: bool = False) -> Path:
    return plots.save_png(fig, path, 100, keep=keep)


def response_figure(path: Path, plant, result, span: float, title: str) -> Path:
    """Figs. 11-14: (a) system energy (J) and (b) the beam tip's absolute lateral displacement (m) versus time (s)."""
    return response_figures([(path, plant, result, span, title)])[0]


@plots.styled
def response_figures(items) -> list[Path]:
    """:func:`response_figure` of each ``(path, plant, result, span, title)``, one after the other
    on one figure (its panels and ticks kept from one to the next)."""
    fig, paths = None, []
    try:
        for path, plant, result, span, title in items:
            r = crop(result, span)
            if fig is None:
                fig, (a, b) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
            else:
                plots.clear_data(fig)
            a.plot(r.t, r.energy, "C0-", label="system energy E")
            a.axhline(0.01 * result.E0, color="C3", ls=":", lw=0.8, label="1 % of E(0)")
            a.set_ylabel("energy (J)")
            a.set_title("a. system energy")
            b.plot(r.t, r.x[:, : plant.n_q] @ plant.tip_row, "C2-", label="tip displacement")
            b.set_ylabel("tip displacement (m)")
            b.set_xlabel("time t (s)")
            # absolute: on a root truss most of it can be the whole beam's rigid rotation, not bending
            b.set_title("b. beam tip: absolute lateral displacement (rigid motion included)")
            for ax in (a, b):
                ax.grid(alpha=0.3)
                ax.legend()
                ax.set_xlim(0, span)
            fig.suptitle(title)
            plots.place_axes(fig, left=plots.left_inches((a, b)), right=0.32, top=0.72, bottom=0.61, hgap=0.43)
            paths.append(_save(fig, path, keep=True))
    finally:
        if fig is not None:
            plt.close(fig)
    return paths


#: The span (s) the voltage figure draws: the study's runs saturate in their first tenths of a second.
VOLTAGE_SPAN = 1.0


@plots.styled
def voltage_figure(path: Path, items, span: float = VOLTAGE_SPAN, title: str = "") -> Path:
    """Each system's applied motor voltages (V) over the first ``span`` s, one panel per system
    (``items``: ``(name, plant, result)``), the voltage limits dashed and the stretches with any motor at
    its limit shaded (the exact engine's switch times, whatever the output interval)."""
    fig, axes = plt.subplots(len(items), 1, figsize=(9, 1.9 * len(items) + 1.0), sharex=True, squeeze=False)
    for ax, (name, plant, result) in zip(axes[:, 0], items):
        r = crop(result, span)
        for k, drive in enumerate(plant.drive_names):
            ax.plot(r.t, r.V[:, k], lw=0.9, color=f"C{k}",
                    label=plots.describe_coordinate(drive, unit=True).removesuffix(": motor"))
        vmax = float(np.max(plant.V_max))
        for v in (vmax, -vmax):
            ax.axhline(v, color="0.4", ls="--", lw=0.8)
        for k in range(len(plant.drive_names)):
            for a, b in result.saturated_intervals(k):
                if a < span:
                    ax.axvspan(a, min(b, span), color="0.85", lw=0, zorder=0)
        ax.set_ylabel("V (V)")
        ax.set_title(f"{name}: any motor at its limit for {result.saturated_time_any:.3g} s in all", fontsize=10)
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time t (s)")
    axes[-1, 0].set_xlim(0, span)
    fig.suptitle(title or "Applied motor voltages")
    legend = max(plots.artist_inches(fig, ax.get_legend())[0] for ax in axes[:, 0])
    plots.place_axes(fig, left=plots.left_inches(axes[:, 0]), right=legend + 0.3, top=0.8, bottom=0.61, hgap=0.45)
    return _save(fig, path)


@plots.styled
def initial_shape_figure(path: Path, run) -> Path:
    """Fig. 10: (a) beam deflection (m) along the beam (m) of the all-mode initial condition, per system;
    (b) each system's deflection minus their mean (mm), where near-equal shapes separate.

    Each system has its own line style and marker (the proof-mass and reaction-wheel shapes nearly coincide).
    """
    styles = [("-", "o"), ("--", "s"), ("-.", "^"), (":", "D"), ((0, (5, 1, 1, 1)), "v"), ((0, (1, 2)), "x")]
    curves = []
    for (kind, ctrl, ini), res in run.runs.items():
        if ctrl != run.primary or ini != "all":
            continue
        x = np.linspace(0.0, res.plant.beam.length, 201)
        curves.append((kind, x, res.plant.deflection(res.x0[: res.plant.n_q], x), res.plant))
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    grid = curves[0][1] if curves else np.zeros(1)
    same_grid = all(len(c[1]) == len(grid) and np.allclose(c[1], grid) for c in curves)
    mean = np.mean([c[2] for c in curves], axis=0) if curves and same_grid else None
    for i, (kind, x, y, plant) in enumerate(curves):
        ls, mk = styles[i % len(styles)]
        kw = {"color": f"C{i}", "ls": ls, "lw": 1.8, "marker": mk, "ms": 6, "mfc": "none",
              "markevery": (4 * i, 25)}  # staggered markers: a hidden line still shows its marks
        a.plot(x, y, label=plots.describe_layout(plant), **kw)
        if mean is not None:
            b.plot(x, (y - mean) * 1e3, **kw)
    a.set_ylabel("lateral deflection w (m)")
    a.set_title("a. initial deflection")
    b.set_ylabel("w minus the mean\nof the systems (mm)")
    b.set_title("b. difference from the mean of the four shapes")
    b.set_xlabel("position along the beam x (m)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    a.legend(fontsize=9, loc="upper left")
    fig.suptitle("Fig. 10: initial shape, all modes at equal strain energy")
    plots.place_axes(fig, left=plots.left_inches((a, b)), right=0.2, top=0.73, bottom=0.61, hgap=0.43)
    return _save(fig, path)


@plots.styled
def indices_figure(path: Path, table: pd.DataFrame, controller: str = "lqr") -> Path:
    """J, J_P (abs) and J_D per actuator and initial condition, ours (filled) beside the study's Table 1 (hollow),
    a line between them: on the log axis its length is the ratio, which a bar's length would not be."""
    from matplotlib.ticker import FuncFormatter, LogFormatterSciNotation, NullFormatter

    t = table[table["controller"] == controller]
    kinds = list(dict.fromkeys(t["actuator"]))
    initials = list(dict.fromkeys(t["initial"]))
    fig, axes = plt.subplots(1, 3, figsize=(11.5, 5.0))
    width = 0.8 / max(1, len(kinds))
    for ax, (col, ref, label) in zip(axes, (("J", "J_table1", "J (-)"), ("J_P_abs", "J_P_table1", "J_P_abs (J)"),
                                            ("J_D", "J_D_table1", "J_D (J s)"))):
        for i, kind in enumerate(kinds):
            sub = t[t["actuator"] == kind].set_index("initial").reindex(initials)
            xs = np.arange(len(initials)) + (i - (len(kinds) - 1) / 2) * width
            ours, study = sub[col].abs().to_numpy(float), sub[ref].to_numpy(float)
            ax.vlines(xs, np.fmin(ours, study), np.fmax(ours, study), color=f"C{i}", lw=1.2, alpha=0.6)
            # ours on top, Table 1's ring larger and open: where the two nearly meet, both stay visible
            ax.plot(xs, ours, "o", color=f"C{i}", ms=6, zorder=3, label=f"{display_name(kind)} (ours)")
            ax.plot(xs, study, "o", mfc="none", mec=f"C{i}", mew=1.6, ms=9, zorder=2,
                    label=f"{display_name(kind)} (Table 1)")
        ax.set_yscale("log")
        lo, hi = ax.get_ylim()
        if hi / lo < 100:  # short of two decades: plain numbers at the decades and at their 2s and 5s
            ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}" if round(v / 10 ** np.floor(np.log10(v)))
                                                       in (2, 5) else ""))
        else:  # decades only, as powers of ten
            ax.yaxis.set_major_formatter(LogFormatterSciNotation(labelOnlyBase=True))
            ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xticks(np.arange(len(initials)), initials)
        ax.set_xlabel("initial condition")
        ax.set_ylabel(label)
        ax.set_title(label.split(" (")[0])
        ax.grid(alpha=0.3, axis="y")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(kinds), fontsize=10, frameon=False)
    fig.suptitle(f"Indices across actuators and initial conditions ({_CONTROLLER_WORDS.get(controller, controller)}; "
                 "filled ours, hollow the study's Table 1)")
    # the legend below the panels; between panels, the next one's tick labels and y label
    plots.place_axes(fig, left=plots.left_inches(axes[:1]), right=0.16, top=0.73, bottom=1.3,
                     wgap=plots.left_inches(axes[1:]))
    return _save(fig, path)


@plots.styled
def damping_figure(path: Path, run) -> Path:
    """Closed-loop damping ratio (-) of each beam mode versus mode number, per actuator and controller."""
    fig, ax = plt.subplots(figsize=(11, 5))
    kinds = list(dict.fromkeys(k for k, _ in run.damping))
    lines, marks = [], {}  # the legend: the systems' lines, then each kind of mark once
    for (kind, ctrl), d in run.damping.items():
        i = kinds.index(kind)
        z = d["zeta_closed"].to_numpy(float)
        real = z >= 1.0  # a real eigenvalue: no oscillation, and no measure of how fast (it may be slow)
        lines += ax.plot(d["mode"], np.where(real, np.nan, z), "o-" if ctrl == "lqr" else "s--", color=f"C{i}",
                         label=f"{display_name(kind)}, {_CONTROLLER_WORDS.get(ctrl, ctrl)}")
        if real.any():
            got = ax.plot(d["mode"][real], np.ones(int(real.sum())), "x", color=f"C{i}", ms=10, mew=2,
                          label="real pole (no oscillation; its time constant: the damping table)")
            marks.setdefault("real", got[0])
        rigid = np.isin(d["mode"].to_numpy(), rigid_labels(d))  # a label that does not bend the beam: ringed
        if rigid.any():
            got = ax.plot(d["mode"][rigid], np.minimum(z[rigid], 1.0), "o", mfc="none", color=f"C{i}", ms=18,
                          mew=1.5, label=f"rigid motion, not the mode's bending (bending ratio < {RIGID_BENDING:g})")
            marks.setdefault("rigid", got[0])
    ax.set_yscale("log")
    ax.set_xlabel("beam mode number")
    ax.set_ylabel("closed-loop damping ratio zeta (-)")
    ax.set_title("Closed-loop damping of each beam mode (unsaturated loop)")
    ax.grid(alpha=0.3, which="both")
    leg = ax.legend(handles=lines + list(marks.values()), fontsize=10, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    plots.place_axes(fig, left=plots.left_inches([ax]), right=plots.artist_inches(fig, leg)[0] + 0.3, top=0.38,
                     bottom=0.61)
    return _save(fig, path)


#: The study report's frequency-response figure (``flexdamp study``; ``flexdamp frequency`` draws the same).
FREQUENCY_FIGURE = "frequency.png"


def frequency_figure(out: Path, result) -> tuple[str, Path]:
    """The study's frequency-response figure from a :class:`~flexdamp.study.frequency.FrequencyResult`
    (:func:`~flexdamp.study.frequency.study_frequency`): caption and path."""
    spec = result.spec
    unit = result.table["unit"].iloc[0]
    cap = (f"Frequency response, {spec.describe()} to the tip displacement ({unit}): open loop (V = 0, motors "
           "shorted; grey) and the unsaturated closed loop of each actuator system (coloured); dotted: the open "
           "loop's natural frequencies")
    path = plots.plot_frequency_response(out / FREQUENCY_FIGURE, result.table, result.natural,
                                         f"Frequency response: {spec.describe()} to tip displacement ({unit})")
    return cap, path


#: The varied assumed constants in words (sensitivity.csv's ``parameter``); unknown ones keep their name.
_PARAMETER_WORDS = {"motor.R_a": "armature resistance R_a", "motor.V_max": "voltage limit V_max",
                    "beam.mass_per_length": "beam mass per length rho", "truss link inertias": "truss link inertias"}
#: The indices of the sensitivity chart: column, title as the report labels it.
_SENS_INDICES = (("J", "J (-)"), ("J_P_net", "J_P_net (J)"), ("J_D", "J_D (J s)"))


def _parameter_words(name: str) -> str:
    if name.startswith("study.cases.") and name.endswith(".nodes"):
        return "nodes of the units"
    return _PARAMETER_WORDS.get(name, name)


@plots.styled
def sensitivity_figure(path: Path, sens: pd.DataFrame, initial: str = "all") -> Path:
    """Tornado charts: relative change (%) of J, J_P_net and J_D per varied assumed constant.

    One panel per actuator system (rows) and index (columns), for the ``initial`` condition
    (the figures' all-mode case; every condition is in sensitivity.csv and the appendix table).
    Each constant is a row, sorted by its largest change (largest on top); its low and high
    variation are two bars from 0, each labelled with the value and the change.
    """
    sens = sens[sens["variation"] != "default"]
    if initial not in set(sens["initial"]):
        initial = list(dict.fromkeys(sens["initial"]))[-1]
    sens = sens[sens["initial"] == initial]
    kinds = list(dict.fromkeys(sens["actuator"]))
    rows_of = {k: sens[sens["actuator"] == k] for k in kinds}
    n_bars = [len(rows_of[k]) + len(dict.fromkeys(rows_of[k]["parameter"])) for k in kinds]  # bars and gaps
    fig, axes = plt.subplots(len(kinds), len(_SENS_INDICES), figsize=(11.5, sum(0.26 * n + 1.0 for n in n_bars) + 1.2),
                             squeeze=False, gridspec_kw={"height_ratios": [n + 3 for n in n_bars]})
    colours = {"low": "C0", "high": "C3", "other": "C7"}
    for r, kind in enumerate(kinds):
        sub = rows_of[kind]
        params = list(dict.fromkeys(sub["parameter"]))
        for c, (idx, label) in enumerate(_SENS_INDICES):
            ax = axes[r, c]
            groups = []
            for prm in params:
                g = sub[sub["parameter"] == prm]
                vals = [(str(v), float(x) * 100) for v, x in zip(g["variation"], g[f"{idx}_change"]) if pd.notna(x)]
                groups.append((vals, max((abs(x) for _, x in vals), default=0.0), prm.endswith(".nodes")))
            groups.sort(key=lambda t: t[1])  # largest on top (barh draws from the bottom)
            span = max((t[1] for t in groups), default=0.0) or 1.0
            y, ticks, names, widths, roles = 0.0, [], [], [], []
            for vals, _, nodes in groups:
                for j, (var, x) in enumerate(reversed(vals)):  # the low value on top of its pair
                    roles.append("other" if nodes else "high" if j == 0 else "low" if j == len(vals) - 1 else "other")
                    ax.text(x + (0.03 * span if x >= 0 else -0.03 * span), y, f"{x:+.2g} %",
                            va="center", ha="left" if x >= 0 else "right", fontsize=10)
                    ticks.append(y)
                    names.append(var)
                    widths.append(x)
                    y += 1
                y += 0.6  # a gap between constants
            ax.barh(ticks, widths, 0.8, color=[colours[r] for r in roles])  # one call: one container a panel
            ax.axvline(0, color="k", lw=0.8)
            xs_all = [x for vals, _, _ in groups for _, x in vals] or [0.0]
            ax.set_xlim(min(0.0, min(xs_all)) - 0.75 * span, max(0.0, max(xs_all)) + 0.75 * span)
            ax.set_ylim(-0.7, y - 0.9)
            ax.set_yticks(ticks, names)
            ax.tick_params(axis="y", length=0)
            ax.grid(alpha=0.3, axis="x")
            ax.set_title(f"{display_name(kind)}: {label.split(' (')[0]}")
            ax.set_xlabel(f"change of {idx} (%)")
    from matplotlib.patches import Patch

    fig.legend(handles=[Patch(color=colours["low"], label="low value of the constant"),
                        Patch(color=colours["high"], label="high value"),
                        Patch(color=colours["other"], label="other nodes for the units")],
               loc="lower center", ncol=3, frameon=False)
    fig.suptitle(f"Sensitivity of J, J_P_net and J_D to the assumed constants\n"
                 f"(one at a time, LQR, initial condition '{initial}'; change from the default run)")
    # the variations' names left of each panel (no tick marks: 0.1 in less than with them)
    inner = max(plots.left_inches(axes[:, c], pad=0.215) for c in range(1, axes.shape[1])) if axes.shape[1] > 1 else 0
    plots.place_axes(fig, left=plots.left_inches(axes[:, 0], pad=0.215), right=0.23, top=1.26, bottom=1.07,
                     hgap=0.83, wgap=inner + 0.07)
    return _save(fig, path)


def _series(run, key):
    """The time series a figure draws: the series-only run of ``key`` (or the index run's own)."""
    got = run.series_of(key) if hasattr(run, "series_of") else None
    if got is not None:
        return got
    res = run.runs.get(key)
    return None if res is None else res.result


def study_figures(out: Path, run, sens: pd.DataFrame | None = None, jobs: int = 1,
                  frequency=None, progress=None, after: int = 0) -> list[tuple[str, Path]]:
    """Write every figure into ``out`` (on up to ``jobs`` local processes: the figures are
    independent, and drawing them is a third of a default study's time); returns
    ``(caption, path)`` in report order, the frequency-response figure of ``frequency``
    (a :class:`~flexdamp.study.frequency.FrequencyResult`, :func:`frequency_figure`) last;
    ``progress`` (a :class:`~.parallel.Ticker`) is told the figure jobs' count (and ``after`` more
    items of the caller's) once they are planned, and ticks as each figure (or set of one make) is drawn."""
    from ..plant import assemble

    # (captions, the drawing of those figures: their paths, cost): figures of one make drawn in turn on one figure
    figs: list[tuple[list[str], Callable[[], list], float]] = []
    from ..scenario import ScenarioBuilder

    bare = assemble(ScenarioBuilder(run.scenario).structure(), [])  # the truss's levels on the truss model
    caps, items, seen = [], [], set()
    for (kind, ctrl, ini), res in run.runs.items():
        if kind in seen:
            continue
        seen.add(kind)
        caps.append(f"Fig. 2: mode shapes of the beam with the {display_name(kind)} actuator system: "
                    f"{plots.describe_layout(res.plant, positions=False)} (bare beam, actuators locked and free, the free "
                    "actuator coordinates' 0 Hz motions left out; lateral deflection scaled to a largest |w| of 1, "
                    "the tip's positive)")
        items.append((out / f"fig02_modes_{kind}.png", bare, res.plant, 4, f"Fig. 2: mode shapes, {display_name(kind)}"))
    if items:
        figs.append((caps, partial(plots.plot_mode_shape_figures, items), 0.3 * len(items)))
    pc = run.primary
    if any(c == pc and i == "all" for _, c, i in run.runs):
        figs.append(_one(("Fig. 10: initial shape of the all-mode initial condition per actuator system, "
                          "and each shape's difference from their mean"),
                         partial(initial_shape_figure, out / "fig10_initial_shape.png", run)))
    caps, items = [], []
    for kind, num in FIGURE_NUMBERS.items():
        res = run.runs.get((kind, pc, "all"))
        series = _series(run, (kind, pc, "all"))
        if res is None or series is None:
            continue
        spans = [20.0, 5.0] if kind == "planar_truss" else [20.0]
        for span in spans:
            suffix = "" if span == 20.0 else f"_{span:g}s"
            first = "" if span == 20.0 else f" (the first {span:g} s)"
            caps.append(f"Fig. {num}{first}: response of the {display_name(kind)} system "
                        f"({plots.describe_layout(res.plant, positions=False)}) under "
                        f"{_CONTROLLER_WORDS.get(pc, pc)} to the all-mode initial condition ({span:g} s)")
            items.append((out / f"fig{num}_{kind}{suffix}.png", res.plant, series, span,
                          f"Fig. {num}: {display_name(kind)}, all modes, {_CONTROLLER_WORDS.get(pc, pc)}"))
    if items:
        figs.append((caps, partial(response_figures, items), 0.15 * len(items)))
    volts = [(display_name(k), run.runs[(k, pc, "all")].plant, _series(run, (k, pc, "all"))) for k in FIGURE_NUMBERS
             if (k, pc, "all") in run.runs and _series(run, (k, pc, "all")) is not None]
    if volts:
        words = _CONTROLLER_WORDS.get(pc, pc)
        figs.append(_one((f"Applied motor voltages under {words} from the all-mode initial condition, the first "
                          f"{VOLTAGE_SPAN:g} s, each system's motors (dashed: the voltage limit; shaded: any motor at "
                          "its limit, from the exact switch times; the saturated time in each title is the whole "
                          f"run's). The lines join samples {1e3 * run.sim.get('series_dt', 1e-3):g} ms apart, slower "
                          "than the switching: read the limit's stretches from the shading, not from the lines"),
                         partial(voltage_figure, out / "voltages.png", volts,
                                 title=f"Applied motor voltages, all modes, {words} (first {VOLTAGE_SPAN:g} s)"), 0.3))
    res = run.runs.get(("planar_truss", pc, "all"))
    series = _series(run, ("planar_truss", pc, "all"))
    if res is not None and series is not None:
        figs.append(_one((f"Fig. 15: planar truss coordinates under {_CONTROLLER_WORDS.get(pc, pc)} from the "
                          "all-mode initial condition (5 s): plate lateral Z_x and axial Z_y (m), rotation theta "
                          "(rad)"),
                         partial(plots.plot_actuator_coordinates, out / "fig15_truss_coordinates.png", res.plant,
                                 crop(series, 5.0),
                                 f"Fig. 15: planar truss coordinates, all modes, {_CONTROLLER_WORDS.get(pc, pc)}")))
    figs.append(_one(f"Indices across actuators and initial conditions under {_CONTROLLER_WORDS.get(pc, pc)}: "
                     "J (no unit), J_P_abs (J) and J_D (J s), ours filled, the study's Table 1 hollow, a line between "
                     "them (on the log axis its length is the ratio)",
                     partial(indices_figure, out / "indices.png", run.table, pc), 0.4))
    ctrls = " and ".join(_CONTROLLER_WORDS.get(c, c) for c in dict.fromkeys(c for _, c, _ in run.runs))
    figs.append(_one(f"Closed-loop damping ratio of each beam mode under {ctrls} (unsaturated loop)",
                     partial(damping_figure, out / "damping.png", run)))
    if sens is not None and len(sens):
        cap = (f"Sensitivity to the assumed constants under {_CONTROLLER_WORDS.get(pc, pc)}: change of J, J_P_net "
               "and J_D per varied constant, (value - default) / |default| (J_P_net: negative where less is drawn or "
               "more returned); all-mode initial condition, every condition in the appendix table")
        figs.append(_one(cap, partial(sensitivity_figure, out / "sensitivity.png", sens), 1.2))
    if frequency is not None and len(frequency.table):
        figs.append(_one("Frequency response", partial(frequency_figure, out, frequency), 0.5))
    # the costliest start first (costs: CPU seconds of the default study's, measured)
    done = None
    if progress is not None:
        progress.expect(len(figs) + after, "figures")
        def done(i: int, paths: list) -> None:  # named by its file (the frequency figure's is (caption, path))
            last = paths[-1][1] if isinstance(paths[-1], tuple) else paths[-1]
            progress(f"figure: {Path(last).name}" + (f" (+{len(paths) - 1})" if len(paths) > 1 else ""))
    drawn = run_jobs([draw for _, draw, _ in figs], jobs, done, costs=[cost for _, _, cost in figs])
    got = [(cap, path) for (caps, _, _), paths in zip(figs, drawn) for cap, path in zip(caps, paths)]
    return [path if cap == "Frequency response" else (cap, path) for cap, path in got]  # that one: (caption, path)


def _one(cap: str, draw: Callable[[], object], cost: float = 0.2):
    """A job of one figure, as :func:`study_figures` lists them: ``([caption], [its result]), cost``."""
    return [cap], partial(_listed, draw), cost


def _listed(draw):
    return [draw()]
