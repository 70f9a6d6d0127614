"""The search (:func:`calibrate`): bounded least squares from several starts on the unsaturated
cells, identifiability from the Jacobian, the saturated confirmation (and the voltage-limit fit
on it), the result (:class:`Calibration`) and its scenario file. Part of :mod:`flexdamp.study.calibrate`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd
from scipy.optimize import least_squares, minimize_scalar
from scipy.stats import qmc

from .calib_constants import DEFAULT_PARAMS, PARAMS, PRIOR_SIGMA, FitParam
from .calib_model import Model, saturated_cells
from .calib_readings import Reading, Weights, _residual_fn, cell_table, figure_of_merit
from .findings import FINDINGS_JP
from .reference import table1

__all__ = ["Calibration", "calibrate", "fitted_scenario_toml"]


@dataclass
class Calibration:
    """The outcome of :func:`calibrate` (all values SI; ``values`` have provenance ``fitted``)."""

    params: tuple[str, ...]
    reading: Reading
    values: dict[str, float]
    defaults: dict[str, float]
    cells: pd.DataFrame                        # fitted vs default, Lyapunov (unsaturated)
    fom: dict[str, Any]                        # unweighted, fitted
    fom_weighted: dict[str, Any]
    fom_default: dict[str, Any]
    identifiability: dict[str, Any]
    search: dict[str, Any]
    weights: Weights = field(default_factory=dict)
    saturated: pd.DataFrame | None = None      # fitted and default, saturated runs
    fom_saturated: dict[str, Any] | None = None
    findings: list[dict[str, Any]] | None = None
    saturated_raw: pd.DataFrame | None = None   # the saturated runs' raw indices at the optimum

    def summary(self) -> dict[str, Any]:
        """JSON-ready dict (floats as numbers, frames as record lists)."""
        out = {
            "reading": {"J_half": self.reading.J_half, "J_P": self.reading.J_P, "J_D": self.reading.J_D,
                        "label": self.reading.label},
            "params": list(self.params),
            "fitted": {n: {"value": self.values[n], "unit": PARAMS[n].unit, "source": "fitted",
                           "default": self.defaults[n], "range": [PARAMS[n].lo, PARAMS[n].hi],
                           "scale": "log" if PARAMS[n].log else "linear", "prior": PARAMS[n].prior}
                       for n in self.params},
            "figure_of_merit": {"note": "RMS of log10(ours/study) over Table 1's cells; unsaturated (Lyapunov) "
                                        "unless named saturated", "fitted": self.fom,
                                "fitted_weighted": self.fom_weighted, "default": self.fom_default,
                                "fitted_saturated": self.fom_saturated},
            "identifiability": self.identifiability,
            "search": self.search,
            "weights": [{"actuator": a, "initial": i, "index": x, "weight": w} for (a, i, x), w in self.weights.items()],
            "cells": self.cells.to_dict("records"),
            "saturated": None if self.saturated is None else self.saturated.to_dict("records"),
            "findings": self.findings,
            "findings_jp": FINDINGS_JP,
        }
        return out

def _identifiability(jac: np.ndarray, resid: np.ndarray, free: list[FitParam], u: np.ndarray) -> dict[str, Any]:
    """From the data rows of the Jacobian (scaled coordinates): covariance ``s^2 (J'J)^+``."""
    n, p = jac.shape
    if p == 0:
        return {"degenerate": False, "note": "no constant fitted on unsaturated indices", "params": {}}
    sv = np.linalg.svd(jac, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    s2 = float(resid @ resid) / max(n - p, 1)
    cov = s2 * np.linalg.pinv(jac.T @ jac)
    sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sig, sig)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    params = {}
    for i, prm in enumerate(free):
        at_bound = bool(u[i] < 2e-3 or u[i] > 1 - 2e-3)
        s = float(sig[i]) if sv[-1] > 1e-12 * sv[0] else math.inf
        quality = "well" if s < 0.1 else "weakly" if s < 0.35 else "not"
        params[prm.name] = {"sigma_scaled": s, "spread": prm.spread(s), "identified": quality, "at_bound": at_bound}
    max_corr = float(np.max(np.abs(corr - np.eye(p)))) if p > 1 else 0.0
    degenerate = bool(cond > 1e4 or max_corr > 0.95 or any(v["identified"] == "not" for v in params.values()))
    return {"degenerate": degenerate, "condition_number": cond, "singular_values": sv.tolist(),
            "residual_sigma": math.sqrt(s2), "max_abs_correlation": max_corr,
            "correlation": {a.name: {b.name: float(corr[i, j]) for j, b in enumerate(free)} for i, a in enumerate(free)},
            "params": params,
            "note": "linearised at the optimum, in coordinates scaled to [0, 1] over each plausible range; "
                    "'well' < 0.1, 'weakly' < 0.35 of the range (one sigma), else 'not'"}

def _fit_vmax(model: Model, values: dict[str, float], reading: Reading, weights: Weights, ref: pd.DataFrame,
              on_run=None, maxiter: int = 8) -> tuple[float, pd.DataFrame, list[dict[str, float]]]:
    """The bounded scalar search of ``V_max`` on saturated runs, the others held at ``values``:
    ``(V_max, its saturated cells, every point visited as {V_max, rms})`` (``rms``: weighted, as searched)."""
    p = PARAMS["V_max"]
    seen: dict[float, pd.DataFrame] = {}

    def f(u: float) -> float:
        sat = saturated_cells(model, {**values, "V_max": p.value(u)}, reading, on_run)
        seen[u] = sat
        c = cell_table(sat, reading, saturated=True, weights=weights, reference=ref)
        return float(np.sum(c["weight"] * c["log10_ratio"] ** 2))

    res = minimize_scalar(f, bounds=(0.0, 1.0), method="bounded", options={"maxiter": maxiter, "xatol": 0.02})
    u = float(res.x)
    if u not in seen:
        f(u)
    points = []
    for x, sat in sorted(seen.items()):
        c = cell_table(sat, reading, saturated=True, weights=weights, reference=ref)
        points.append({"V_max": p.value(x), "rms": figure_of_merit(c, weighted=True)["overall"]})
    return p.value(u), seen[u], points


def calibrate(params: Sequence[str] = DEFAULT_PARAMS, reading: Reading = Reading(), *,
              scenario: str | Path | None = None, weights: Weights | None = None, n_starts: int = 3,
              seed: int = 0, priors: bool = True, confirm: bool = True, target: pd.DataFrame | None = None,
              model: Model | None = None, on_run: Callable[[str, int, int], None] | None = None,
              max_nfev: int = 200) -> Calibration:
    """Fit ``params`` (names of :data:`PARAMS`) to Table 1 under ``reading``.

    Parameters
    ----------
    params : sequence of str
        Constants to fit; the others keep the scenario's values.
    reading : Reading
    scenario : path, optional
        Scenario the constants are varied in (default the built-in one).
    weights : dict, optional
        ``{(actuator, initial, index): w}`` to down-weight cells (default 1).
    n_starts : int
        Extra starts (Latin hypercube, ``seed``) beside the scenario's values; the best is kept.
    priors : bool
        Weak priors on the constants that carry one (:attr:`FitParam.prior`).
    confirm : bool
        Run the 16 saturated cases at the optimum and at the default (and fit ``V_max`` on
        them when it is among ``params``).
    target : DataFrame, optional
        Replace Table 1 by ``actuator, initial, J, J_P, J_D`` (e.g. synthetic numbers from
        flexdamp itself, to check that the fit recovers known constants).

    Returns
    -------
    Calibration
    """
    weights = dict(weights or {})
    saturated_only = [n for n in params if n in PARAMS and not PARAMS[n].lyapunov]
    if saturated_only and not confirm:  # fitted on the saturated confirmation runs alone
        raise ValueError(f"param: {', '.join(saturated_only)} is fitted on the saturated runs only, which "
                         "--no-confirm skips: drop --no-confirm, or the parameter")
    model = model or Model(params, scenario)
    defaults = model.defaults()
    free = [PARAMS[n] for n in params if PARAMS[n].lyapunov]
    fixed: dict[str, float] = {}
    u_default = np.array([p.unit_coord(defaults[p.name]) for p in free])
    t0 = time.perf_counter()
    ev0 = model.n_evals
    ref = table1() if target is None else target[["actuator", "initial", "J", "J_P", "J_D"]]
    fun = _residual_fn(model, free, fixed, reading, weights, priors, u_default, ref)
    starts = [np.clip(u_default, 0, 1)]
    if free and n_starts > 0:
        starts += list(qmc.LatinHypercube(d=len(free), seed=seed).random(n_starts))
    best = None
    runs = []
    for u0 in starts:
        if not free:
            break
        res = least_squares(fun, u0, bounds=(0.0, 1.0), method="trf", diff_step=1e-3, x_scale=1.0,
                            max_nfev=max_nfev)
        runs.append({"start": [p.value(x) for p, x in zip(free, u0)], "end": [p.value(x) for p, x in zip(free, res.x)],
                     "cost": float(res.cost), "nfev": int(res.nfev), "status": int(res.status)})
        if best is None or res.cost < best.cost:
            best = res
    u = best.x if best is not None else np.zeros(0)
    values = {p.name: p.value(x) for p, x in zip(free, u)}
    cells = cell_table(model.cells(values), reading, saturated=False, weights=weights, reference=ref)
    default_cells = cell_table(model.cells({}), reading, saturated=False, weights=weights, reference=ref)
    n_data = len(cells)
    ident = _identifiability(best.jac[:n_data] if best is not None else np.zeros((n_data, 0)),
                             fun(u)[:n_data] if free else np.zeros(n_data), free, u)
    search_time = time.perf_counter() - t0
    n_ev = model.n_evals - ev0
    cells = cells.assign(default=default_cells["ours"].to_numpy(), default_ratio=default_cells["ratio"].to_numpy())
    cal = Calibration(
        params=tuple(params), reading=reading, values=values, defaults={n: defaults[n] for n in params},
        cells=cells, fom=figure_of_merit(cells), fom_weighted=figure_of_merit(cells, weighted=True),
        fom_default=figure_of_merit(default_cells), identifiability=ident,
        search={"method": "scipy.optimize.least_squares (trf, bounded, scaled coordinates, 2-point Jacobian)",
                "starts": runs, "evaluations": n_ev, "seconds": search_time,
                "seconds_per_evaluation": search_time / max(n_ev, 1), "priors": priors,
                "prior_sigma_scaled": PRIOR_SIGMA},
        weights=weights,
    )
    if confirm:
        if "V_max" in params:
            vmax, sat, points = _fit_vmax(model, values, reading, weights, ref, on_run)
            cal.values["V_max"] = vmax
            cal.search["V_max"] = {"method": "scipy.optimize.minimize_scalar (bounded, log scale) on saturated runs",
                                   "evaluations": len(points), "points": points,
                                   "note": "RMS (weighted) at each V_max visited, the other constants held: "
                                           "how flat the figure of merit is in V_max"}
            cal.identifiability.setdefault("params", {})["V_max"] = {
                "identified": "saturated fit only", "sigma_scaled": None, "spread": "-",
                "at_bound": bool(PARAMS["V_max"].unit_coord(vmax) < 0.01 or PARAMS["V_max"].unit_coord(vmax) > 0.99)}
        else:
            sat = saturated_cells(model, values, reading, on_run)
        sat_default = saturated_cells(model, {}, reading, on_run)
        sc_ = cell_table(sat, reading, saturated=True, weights=weights, reference=ref)
        sd_ = cell_table(sat_default, reading, saturated=True, weights=weights, reference=ref)
        cal.saturated = sc_.assign(default=sd_["ours"].to_numpy(), default_ratio=sd_["ratio"].to_numpy())
        cal.fom_saturated = {"fitted": figure_of_merit(sc_), "default": figure_of_merit(sd_),
                             "fitted_weighted": figure_of_merit(sc_, weighted=True)}
        cal.findings = _findings(sat, reading)
        cal.saturated_raw = sat
    return cal


def _findings(sat: pd.DataFrame, reading: Reading) -> list[dict[str, Any]]:
    """Sec. 7.1's findings judged on the fitted set's saturated table and on Table 1, on energy by
    :data:`~flexdamp.study.findings.FINDINGS_JP` as the study report judges them (whatever the reading),
    so the verdicts under the fitted set and under the default constants compare one to one."""
    from .findings import FINDINGS_JP, findings

    return findings(sat.assign(controller="lqr"), table1(), FINDINGS_JP)


def fitted_scenario_toml(cal: Calibration, name: str = "study-fitted") -> str:
    """A scenario file (overrides of the default) with the fitted constants, provenance ``fitted``."""
    fom = cal.fom_saturated["fitted"]["overall"] if cal.fom_saturated else cal.fom["overall"]
    how = "saturated runs" if cal.fom_saturated else "unsaturated Lyapunov indices: no saturated confirmation"
    lines = [
        f"# {name}: the default scenario with the lost constants fitted to the study's own Table 1",
        "# (flexdamp calibrate; reading: " + cal.reading.label + ").",
        f"# RMS of log10(ours/Table 1) over the 48 numbers: {fom:.3f} ({how}). These values are",
        "# CONSISTENT WITH Table 1 under that reading, not recovered constants: see the calibration's",
        "# identifiability (docs/calibration.md). Everything not listed is the default scenario's.",
        "",
        "[meta]",
        f'name = "{name}"',
        'description = "Clark\'s comparison with lost constants fitted to Table 1 (flexdamp calibrate)"',
    ]
    by_section: dict[str, list[str]] = {}
    for n in cal.params:
        p = PARAMS[n]
        v = cal.values[n]
        for section, key in p.paths:
            note = (f"fitted to Table 1 ({cal.reading.key}), RMS of log10(ours/Table 1) {fom:.3f} "
                    f"({'saturated' if cal.fom_saturated else 'unsaturated'}); default {cal.defaults[n]:.4g}, "
                    f"plausible range {p.lo:g}-{p.hi:g}")
            by_section.setdefault(section, []).append(
                f'{key} = {{ value = {float(f"{v:.6g}")!r}, unit = "{p.unit}", source = "fitted", note = "{note}" }}')
    for section, entries in by_section.items():
        lines += ["", f"[{section}]", *entries]
    return "\n".join(lines) + "\n"
