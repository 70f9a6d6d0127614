"""The study's figures (PNG): Figs. 2, 10-15, the index comparison, damping per mode, sensitivity.

Every figure has a title, axis labels with units and a legend. Built from a
:class:`~flexdamp.study.results.StudyRun` (no simulation here).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from ..actuators import actuator_class
from ..outputs import atomic_path
from . import plots
from .plots import plt  # Agg backend set by plots

__all__ = ["study_figures", "FIGURE_NUMBERS", "crop"]

#: The study's figure number of each actuator's response (Figs. 11-14).
FIGURE_NUMBERS = {"proof_mass": 11, "reaction_wheel": 12, "planar_truss": 13, "planar_truss_proof_mass": 14}
_META = {"Software": "flexdamp"}  # no dates in PNG metadata (reproducible files)


def _name(kind: str) -> str:
    return actuator_class(kind).display_name


def crop(result, span: float):
    """``result`` with its time series cut to ``t <= span`` (s)."""
    keep = result.t <= span + 1e-9
    return dataclasses.replace(result, t=result.t[keep], x=result.x[keep], V=result.V[keep],
                               current=result.current[keep], energy=result.energy[keep])


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=100, metadata=_META)
    finally:
        plt.close(fig)
    return path


def response_figure(path: Path, plant, result, span: float, title: str) -> Path:
    """Figs. 11-14: (a) system energy (J) and (b) beam tip deflection (m) versus time (s)."""
    r = crop(result, span)
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    a.plot(r.t, r.energy, "C0-", label="system energy E")
    a.axhline(0.01 * result.E0, color="C3", ls=":", lw=0.8, label="1 % of E(0)")
    a.set_ylabel("energy (J)")
    a.set_title("a. system energy")
    b.plot(r.t, r.x[:, : plant.n_q] @ plant.tip_row, "C2-", label="tip deflection")
    b.set_ylabel("tip deflection (m)")
    b.set_xlabel("time t (s)")
    b.set_title("b. beam tip deflection")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_xlim(0, span)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def initial_shape_figure(path: Path, run) -> Path:
    """Fig. 10: beam deflection (m) along the beam (m) of the all-mode initial condition, per system."""
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for (kind, ctrl, ini), res in run.runs.items():
        if ctrl != run.primary or ini != "all":
            continue
        x = np.linspace(0.0, res.plant.beam.length, 201)
        ax.plot(x, res.plant.deflection(res.x0[: res.plant.n_q], x), label=_name(kind))
    ax.set_xlabel("position along the beam x (m)")
    ax.set_ylabel("lateral deflection (m)")
    ax.set_title("Fig. 10: initial shape, all modes at equal strain energy")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def indices_figure(path: Path, table: pd.DataFrame, controller: str = "lqr") -> Path:
    """Bar chart of J, J_P (abs) and J_D per actuator and initial condition; the study's Table 1 as markers."""
    t = table[table["controller"] == controller]
    kinds = list(dict.fromkeys(t["actuator"]))
    initials = list(dict.fromkeys(t["initial"]))
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    width = 0.8 / max(1, len(kinds))
    for ax, (col, ref, label) in zip(axes, (("J", "J_table1", "J (-)"), ("J_P_abs", "J_P_table1", "J_P abs (J)"),
                                            ("J_D", "J_D_table1", "J_D (J s)"))):
        for i, kind in enumerate(kinds):
            sub = t[t["actuator"] == kind].set_index("initial").reindex(initials)
            xs = np.arange(len(initials)) + (i - (len(kinds) - 1) / 2) * width
            ax.bar(xs, sub[col].abs(), width, color=f"C{i}", label=f"{_name(kind)} (ours)")
            ax.plot(xs, sub[ref], "k_", ms=12, mew=2, label="study's Table 1" if i == 0 else None)
        ax.set_yscale("log")
        ax.set_xticks(np.arange(len(initials)), initials)
        ax.set_xlabel("initial condition")
        ax.set_ylabel(label)
        ax.set_title(label.split(" (")[0])
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Indices across actuators and initial conditions ({controller}; bars ours, markers the study's)")
    fig.tight_layout()
    return _save(fig, path)


def damping_figure(path: Path, run) -> Path:
    """Closed-loop damping ratio (-) of each beam mode versus mode number, per actuator and controller."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    kinds = list(dict.fromkeys(k for k, _ in run.damping))
    for (kind, ctrl), d in run.damping.items():
        i = kinds.index(kind)
        ax.plot(d["mode"], d["zeta_closed"], "o-" if ctrl == "lqr" else "s--", color=f"C{i}",
                label=f"{_name(kind)}, {ctrl}")
    ax.set_yscale("log")
    ax.set_xlabel("beam mode number")
    ax.set_ylabel("closed-loop damping ratio zeta (-)")
    ax.set_title("Closed-loop damping of each beam mode (unsaturated loop)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def sensitivity_figure(path: Path, sens: pd.DataFrame) -> Path:
    """Relative change (%) of J and J_D per variation, actuator and initial condition."""
    sens = sens[sens["variation"] != "default"]
    initials = list(dict.fromkeys(sens["initial"]))
    labels = list(dict.fromkeys(sens["variation"]))
    kinds = list(dict.fromkeys(sens["actuator"]))
    fig, axes = plt.subplots(2, len(initials), figsize=(4.2 * len(initials) + 1, 0.32 * len(labels) * 2 + 3),
                             squeeze=False, sharey=True)
    h = 0.8 / max(1, len(kinds))
    for col, ini in enumerate(initials):
        for row, idx in enumerate(("J", "J_D")):
            ax = axes[row, col]
            for i, kind in enumerate(kinds):
                sub = sens[(sens["initial"] == ini) & (sens["actuator"] == kind)].set_index("variation")
                vals = sub.reindex(labels)[f"{idx}_change"].astype(float) * 100
                ys = np.arange(len(labels)) + (i - (len(kinds) - 1) / 2) * h
                ax.barh(ys, vals.fillna(0.0), h, color=f"C{i}", label=_name(kind))
            ax.axvline(0, color="k", lw=0.6)
            ax.set_xscale("symlog", linthresh=10.0)
            ax.set_yticks(np.arange(len(labels)), labels, fontsize=7)
            ax.set_xlabel(f"change of {idx} from the default (%, symlog)")
            ax.set_title(f"{idx}, initial {ini}", fontsize=9)
            ax.grid(alpha=0.3, axis="x")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Sensitivity to the assumed constants (one at a time, LQR)")
    fig.tight_layout()
    return _save(fig, path)


def _series(run, key):
    """The time series a figure draws: the series-only run of ``key`` (or the index run's own)."""
    got = run.series_of(key) if hasattr(run, "series_of") else None
    if got is not None:
        return got
    res = run.runs.get(key)
    return None if res is None else res.result


def study_figures(out: Path, run, sens: pd.DataFrame | None = None) -> list[tuple[str, Path]]:
    """Write every figure into ``out``; returns ``(caption, path)`` in report order."""
    from ..plant import assemble

    figs: list[tuple[str, Path]] = []
    bare = assemble(run.scenario.beam(), [])
    seen = set()
    for (kind, ctrl, ini), res in run.runs.items():
        if kind in seen:
            continue
        seen.add(kind)
        figs.append((f"Fig. 2: mode shapes of the beam with the {_name(kind)} actuator system",
                     plots.plot_mode_shapes(out / f"fig02_modes_{kind}.png", bare, res.plant, 4,
                                            f"Fig. 2: mode shapes, {_name(kind)}")))
    pc = run.primary
    if any(c == pc and i == "all" for _, c, i in run.runs):
        figs.append(("Fig. 10: initial shape of the all-mode initial condition",
                     initial_shape_figure(out / "fig10_initial_shape.png", run)))
    for kind, num in FIGURE_NUMBERS.items():
        res = run.runs.get((kind, pc, "all"))
        series = _series(run, (kind, pc, "all"))
        if res is None or series is None:
            continue
        spans = [20.0, 5.0] if kind == "planar_truss" else [20.0]
        for span in spans:
            suffix = "" if span == 20.0 else f"_{span:g}s"
            cap = f"Fig. {num}: response of the {_name(kind)} system to the all-mode initial condition ({span:g} s)"
            figs.append((cap, response_figure(out / f"fig{num}_{kind}{suffix}.png", res.plant, series, span,
                                              f"Fig. {num}: {_name(kind)}, all modes, {pc}")))
    res = run.runs.get(("planar_truss", pc, "all"))
    series = _series(run, ("planar_truss", pc, "all"))
    if res is not None and series is not None:
        figs.append(("Fig. 15: planar truss coordinates during control (5 s)",
                     plots.plot_actuator_coordinates(out / "fig15_truss_coordinates.png", res.plant,
                                                     crop(series, 5.0),
                                                     f"Fig. 15: planar truss coordinates, all modes, {pc}")))
    figs.append(("Indices across actuators and initial conditions", indices_figure(out / "indices.png", run.table, pc)))
    figs.append(("Closed-loop damping ratio of each beam mode", damping_figure(out / "damping.png", run)))
    if sens is not None and len(sens):
        figs.append(("Sensitivity to the assumed constants", sensitivity_figure(out / "sensitivity.png", sens)))
    return figs
