"""Fit the study's lost constants to its own Table 1, under each reading of its indices.

The default scenario's lost constants (``parameters.md``: beam mass per length, armature
resistance, voltage limit, truss geometry and link inertias) come from the real Mini-Mast and
plausible motor data, not from the study. :func:`calibrate` asks the converse question: which
values, inside ``parameters.md``'s plausible ranges, make flexdamp agree with Table 1's 48
numbers (16 cells x ``J, J_P, J_D``), and how well.

Figure of merit: the RMS of ``log10(ours / study)`` over the (weighted) cells. The search uses
the exact **unsaturated** indices from Lyapunov equations (one Schur form per actuator and
parameter set, all 16 cells from the modal Gram matrices of :mod:`.grams`; about 0.1 s per
evaluation of all 16 cells on this machine, single-threaded BLAS), with SciPy's
``least_squares`` (trust-region reflective, bounded, in coordinates scaled to ``[0, 1]`` over
each constant's range, log-scaled where ``parameters.md`` says so) from several starts. The
optimum is then confirmed with **saturated** runs (:func:`flexdamp.study.cases.run_case`, the
exact engine) and both figures are reported. The voltage limit does not enter the unsaturated
indices: when it is fitted, it is fitted on the saturated runs alone, by a bounded scalar
search (``scipy.optimize.minimize_scalar``) with the other constants held at the optimum.

Readings (:class:`Reading`) the study leaves open, each switchable:

* ``J`` with the 1/2 of Eq. 5.1 (flexdamp's) or without it (twice flexdamp's);
* ``J_P`` as ``|net|`` or as the absolute electrical energy. The absolute value is not a
  quadratic form of the initial state: the search uses ``|net|`` for both readings, and only
  the saturated confirmation tells them apart;
* ``J_D`` over the total mechanical energy or over the beam's own energy.

The result is a parameter set *consistent with* Table 1 under a reading, not recovered
constants: :attr:`Calibration.identifiability` (from the Jacobian at the optimum) says how well
each constant is pinned, and when the fit is degenerate.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd
from scipy.optimize import least_squares, minimize_scalar
from scipy.stats import qmc

from ..scenario import Scenario, load_scenario
from .cases import prepare, run_case
from .grams import ModalGrams, modal_grams
from .reference import table1

__all__ = ["FitParam", "PARAMS", "DEFAULT_PARAMS", "Reading", "READINGS", "Model", "Calibration", "calibrate",
           "INDICES", "INITIALS", "cell_table", "figure_of_merit", "fitted_scenario_toml", "Weights"]

INDICES = ("J", "J_P", "J_D")
INITIALS = ("mode1", "mode2", "mode3", "all")
TRUSS_KINDS = ("planar_truss", "planar_truss_proof_mass")

#: ``{(actuator, initial, index): weight}``; missing cells weigh 1.
Weights = dict


@dataclass(frozen=True)
class FitParam:
    """One lost constant: where it sits in a scenario, its plausible range and scale (``parameters.md``).

    ``prior``: the fit adds a weak prior residual ``(u - u_default) / prior_sigma`` in the
    scaled coordinate ``u`` (``[0, 1]`` over the range), so constants with priors are
    pulled back towards the default and do not get free rein. ``kinds``: the actuator systems
    whose plants depend on it (``None``: all). ``lyapunov``: whether it changes the
    unsaturated indices (the voltage limit does not).
    """

    name: str
    label: str
    unit: str
    paths: tuple[tuple[str, str], ...]
    lo: float
    hi: float
    log: bool
    prior: bool = False
    kinds: tuple[str, ...] | None = None
    lyapunov: bool = True

    def value(self, u: float) -> float:
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return float(self.lo * (self.hi / self.lo) ** u)
        return float(self.lo + (self.hi - self.lo) * u)

    def unit_coord(self, v: float) -> float:
        if self.log:
            return float(math.log(v / self.lo) / math.log(self.hi / self.lo))
        return float((v - self.lo) / (self.hi - self.lo))

    def spread(self, sigma_u: float) -> str:
        """A one-sigma spread in the constant's own terms (a factor on a log scale)."""
        if not np.isfinite(sigma_u):
            return "unbounded"
        if self.log:
            f = (self.hi / self.lo) ** sigma_u
            return f"x/ {f:.3g}" if f < 1e6 else "x/ >1e6"
        return f"+- {(self.hi - self.lo) * sigma_u:.3g} {self.unit}".rstrip()


def _truss(key: str) -> tuple[tuple[str, str], ...]:
    return (("planar_truss", key), ("planar_truss_proof_mass", key))


#: The fit candidates, ranges and scales from ``parameters.md``'s plausible-range table. The
#: beam's mass per length is varied with ``EI`` held (the study's 20 J <-> 0.089 m statement
#: fixes ``EI/L^3``), so the first frequency follows the mass.
PARAMS: dict[str, FitParam] = {p.name: p for p in (
    FitParam("rho", "beam mass per length (EI held)", "kg/m", (("beam", "mass_per_length"),), 3.0, 45.0, True),
    FitParam("R_a", "armature resistance", "Ohm", (("motor", "R_a"),), 0.5, 20.0, True),
    FitParam("V_max", "voltage limit", "V", (("motor", "V_max"),), 20.0, 300.0, True, lyapunov=False),
    FitParam("d", "truss half-width d", "m", _truss("d"), 0.3, 1.2, False, prior=True, kinds=TRUSS_KINDS),
    FitParam("h", "truss bay height h", "m", _truss("h"), 0.5, 2.24, False, prior=True, kinds=TRUSS_KINDS),
    FitParam("m_i", "link moving mass m_i", "kg", _truss("link_moving_mass"), 0.5, 10.0, True, prior=True,
             kinds=TRUSS_KINDS),
    FitParam("r_i", "link offset r_i", "m", _truss("link_offset"), 0.1, 0.6, False, prior=True, kinds=TRUSS_KINDS),
    FitParam("J_phi", "link pivot inertia J_i_phi", "kg m^2", _truss("link_pivot_inertia"), 0.05, 2.0, True,
             prior=True, kinds=TRUSS_KINDS),
    FitParam("J_l", "link extension inertia J_i_l", "kg", _truss("link_extension_inertia"), 0.2, 8.0, True,
             prior=True, kinds=TRUSS_KINDS),
)}
DEFAULT_PARAMS = ("rho", "R_a")
#: One sigma of the priors, in the scaled coordinate (half the plausible range).
PRIOR_SIGMA = 0.5


@dataclass(frozen=True)
class Reading:
    """How Table 1's numbers are read: see the module docstring."""

    J_half: bool = True
    J_P: str = "abs"
    J_D: str = "total"

    def __post_init__(self) -> None:
        if self.J_P not in ("abs", "net"):
            raise ValueError(f"reading.J_P: must be 'abs' or 'net' (got {self.J_P!r})")
        if self.J_D not in ("total", "beam"):
            raise ValueError(f"reading.J_D: must be 'total' or 'beam' (got {self.J_D!r})")

    @property
    def label(self) -> str:
        return (f"J {'with' if self.J_half else 'without'} 1/2, J_P {'absolute' if self.J_P == 'abs' else '|net|'}, "
                f"J_D over {'total' if self.J_D == 'total' else 'beam'} energy")

    @property
    def key(self) -> str:
        return f"J{'half' if self.J_half else 'full'}-JP{self.J_P}-JD{self.J_D}"


#: All eight readings.
READINGS = tuple(Reading(h, p, d) for h, p, d in itertools.product((True, False), ("abs", "net"), ("total", "beam")))


def _set(overrides: dict, section: str, key: str, value: float, unit: str, note: str) -> None:
    overrides.setdefault(section, {})[key] = {"value": value, "unit": unit, "source": "user", "note": note}


class Model:
    """flexdamp's unsaturated indices of the study's 16 cells as a function of chosen constants.

    Plants and designs are rebuilt per actuator system only when a constant it depends on
    changes (cached on the values).
    """

    def __init__(self, params: Sequence[str] = DEFAULT_PARAMS, scenario_path: str | Path | None = None,
                 base: dict | None = None):
        unknown = [p for p in params if p not in PARAMS]
        if unknown:
            raise ValueError(f"params: unknown constant {unknown[0]!r}; choose from {', '.join(PARAMS)}")
        self.params = tuple(params)
        self.scenario_path = scenario_path
        self.base = base or {}
        self.scenario = load_scenario(scenario_path, self.base or None)
        in_table = set(table1()["actuator"])
        self.kinds = [c.actuator for c in self.scenario.cases() if c.actuator in in_table]
        self._nodes = {c.actuator: c.nodes for c in self.scenario.cases()}
        self._cache: dict[tuple, ModalGrams] = {}
        self.n_evals = 0
        self.eval_time = 0.0

    # ---- values ----------------------------------------------------------------------------------
    def defaults(self) -> dict[str, float]:
        """The scenario's value of every fit candidate."""
        out = {}
        for name, p in PARAMS.items():
            section, key = p.paths[0]
            if section in ("beam", "motor"):
                out[name] = float(getattr(getattr(self.scenario, f"{section}_params"), key).value)
            else:
                out[name] = float(self.scenario.actuator_values(section)[key])
        return out

    def overrides(self, values: dict[str, float], note: str = "calibration") -> dict:
        ov: dict = {}
        for name, v in values.items():
            p = PARAMS[name]
            for section, key in p.paths:
                _set(ov, section, key, float(v), p.unit, note)
        return ov

    def scenario_for(self, values: dict[str, float]) -> Scenario:
        from ..scenario.params import deep_merge

        return load_scenario(self.scenario_path, deep_merge(self.base, self.overrides(values)) if values else
                             (self.base or None))

    # ---- indices ---------------------------------------------------------------------------------
    def grams(self, values: dict[str, float]) -> dict[str, ModalGrams]:
        """Modal Gram matrices per actuator system at ``values`` (unsaturated, Lyapunov)."""
        start = time.perf_counter()
        out: dict[str, ModalGrams] = {}
        sc = None
        for kind in self.kinds:
            rel = tuple(sorted((n, round(float(v), 12)) for n, v in values.items()
                               if PARAMS[n].lyapunov and (PARAMS[n].kinds is None or kind in PARAMS[n].kinds)))
            key = (kind, rel)
            if key not in self._cache:
                if sc is None:
                    sc = self.scenario_for({n: v for n, v in values.items() if PARAMS[n].lyapunov})
                plant, design = prepare(sc, kind, self._nodes[kind])
                n, m = plant.n_states, plant.n_motors
                c = sc.control
                self._cache[key] = modal_grams(plant, design.K, c.Q.value * np.eye(n), c.R.value * np.eye(m),
                                               energy=sc.initial_energy("all"))
                if len(self._cache) > 256:
                    self._cache.pop(next(iter(self._cache)))
            out[kind] = self._cache[key]
        self.n_evals += 1
        self.eval_time += time.perf_counter() - start
        return out

    def cells(self, values: dict[str, float], reading: Reading = Reading()) -> pd.DataFrame:
        """``actuator, initial, J, J_P, J_D`` (under ``reading``; unsaturated) and the raw indices."""
        return lyapunov_cells(self.grams(values), self.scenario.initial_energy("mode1"), reading)


def lyapunov_cells(grams: dict[str, ModalGrams], single_energy: float, reading: Reading) -> pd.DataFrame:
    rows = []
    for kind, g in grams.items():
        for initial in INITIALS:
            if initial == "all":
                v = {k: g.combined(k) for k in g.grams}
                E0 = g.energy * g.n_modes
            else:
                mode = int(initial[-1])
                v = {k: g.single(k, mode, single_energy) for k in g.grams}
                E0 = single_energy
            rows.append({"actuator": kind, "initial": initial, "E0": E0, "J_raw": v["J"], "J_P_net": v["J_P"],
                         "J_D_total": v["J_D"], "J_D_beam": v["J_D_beam"], "J_R": v["J_R"],
                         **_read(v["J"], abs(v["J_P"]), abs(v["J_P"]), v["J_D"], v["J_D_beam"], reading)})
    return pd.DataFrame(rows)


def _read(J: float, jp_abs: float, jp_net_mag: float, jd_total: float, jd_beam: float, reading: Reading) -> dict:
    return {"J": J if reading.J_half else 2.0 * J,
            "J_P": jp_abs if reading.J_P == "abs" else jp_net_mag,
            "J_D": jd_total if reading.J_D == "total" else jd_beam}


def cell_table(ours: pd.DataFrame, weights: Weights | None = None, reference: pd.DataFrame | None = None) -> pd.DataFrame:
    """Long table ``actuator, initial, index, study, ours, ratio, log10_ratio, weight`` (48 rows).

    ``reference``: ``actuator, initial, J, J_P, J_D`` in place of Table 1 (e.g. synthetic numbers)."""
    ref = (table1() if reference is None else reference).set_index(["actuator", "initial"])
    rows = []
    for r in ours.to_dict("records"):
        key = (r["actuator"], r["initial"])
        if key not in ref.index:
            continue
        for idx in INDICES:
            s = float(ref.loc[key, idx])
            o = float(r[idx])
            lr = math.log10(max(abs(o), 1e-300) / s)
            rows.append({"actuator": key[0], "initial": key[1], "index": idx, "study": s, "ours": o,
                         "ratio": 10 ** lr, "log10_ratio": lr,
                         "weight": float((weights or {}).get((key[0], key[1], idx), 1.0))})
    return pd.DataFrame(rows)


def figure_of_merit(cells: pd.DataFrame, weighted: bool = False) -> dict[str, Any]:
    """RMS of ``log10(ours/study)``: overall, per actuator, per index (unweighted unless ``weighted``)."""
    def rms(d: pd.DataFrame) -> float:
        w = d["weight"].to_numpy() if weighted else np.ones(len(d))
        return float(np.sqrt(np.sum(w * d["log10_ratio"].to_numpy() ** 2) / max(np.sum(w), 1e-300)))

    return {"overall": rms(cells),
            "per_actuator": {k: rms(d) for k, d in cells.groupby("actuator", sort=False)},
            "per_index": {k: rms(d) for k, d in cells.groupby("index", sort=False)}}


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
        }
        return out


def _residual_fn(model: Model, free: list[FitParam], fixed: dict[str, float], reading: Reading, weights: Weights,
                 priors: bool, u_default: np.ndarray, ref: pd.DataFrame) -> Callable[[np.ndarray], np.ndarray]:
    def fun(u: np.ndarray) -> np.ndarray:
        values = dict(fixed)
        values.update({p.name: p.value(x) for p, x in zip(free, u)})
        try:
            cells = cell_table(model.cells(values, reading), weights, ref)
        except (ValueError, ArithmeticError):  # an unstable or failed design: a large, finite residual
            return np.full(48 + (len(free) if priors else 0), 10.0)
        r = np.sqrt(cells["weight"].to_numpy()) * cells["log10_ratio"].to_numpy()
        if priors:
            pri = np.array([(x - u0) / PRIOR_SIGMA if p.prior else 0.0 for p, x, u0 in zip(free, u, u_default)])
            r = np.concatenate([r, pri])
        return r
    return fun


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


def saturated_cells(model: Model, values: dict[str, float], reading: Reading,
                    on_run: Callable[[str, int, int], None] | None = None) -> pd.DataFrame:
    """The 16 cells from saturated runs (exact engine) at ``values``; ``J, J_P, J_D`` under ``reading``
    plus the raw ``J_P_abs, J_P_net, J_D_total`` (and ``J_D_beam`` when the reading needs it: a
    second run with ``J`` weights ``(2 W_beam, 0)``, whose ``J`` is the beam-energy integral)."""
    from .grams import beam_energy_matrix

    sc = model.scenario_for(values)
    rows = []
    total = len(model.kinds) * len(INITIALS)
    for kind in model.kinds:
        prepared = prepare(sc, kind, model._nodes[kind])
        plant = prepared[0]
        for initial in INITIALS:
            r = run_case(sc, kind, model._nodes[kind], initial, prepared=prepared).row
            jd_beam = math.nan
            if reading.J_D == "beam":
                W = beam_energy_matrix(plant)
                rb = run_case(sc, kind, model._nodes[kind], initial, prepared=prepared,
                              J_weights=(2.0 * W, np.zeros((plant.n_motors, plant.n_motors)))).row
                jd_beam = float(rb["J"])
            rows.append({"actuator": kind, "initial": initial, "E0": r["E0"], "J_raw": r["J"], "J_P_abs": r["J_P_abs"],
                         "J_P_net": r["J_P_net"], "J_D_total": r["J_D"], "J_D_beam": jd_beam, "J_R": r["J_R"],
                         "peak_voltage": r["peak_voltage"], "saturated_fraction": r["saturated_fraction"],
                         **_read(r["J"], r["J_P_abs"], abs(r["J_P_net"]), r["J_D"], jd_beam, reading)})
            if on_run:
                on_run(f"saturated {kind} {initial}", len(rows), total)
    return pd.DataFrame(rows)


def _fit_vmax(model: Model, values: dict[str, float], reading: Reading, weights: Weights, ref: pd.DataFrame,
              on_run=None, maxiter: int = 8) -> tuple[float, pd.DataFrame, int]:
    p = PARAMS["V_max"]
    seen: dict[float, pd.DataFrame] = {}

    def f(u: float) -> float:
        sat = saturated_cells(model, {**values, "V_max": p.value(u)}, reading, on_run)
        seen[u] = sat
        c = cell_table(sat, weights, ref)
        return float(np.sum(c["weight"] * c["log10_ratio"] ** 2))

    res = minimize_scalar(f, bounds=(0.0, 1.0), method="bounded", options={"maxiter": maxiter, "xatol": 0.02})
    u = float(res.x)
    if u not in seen:
        f(u)
    return p.value(u), seen[u], len(seen)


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
    ours = model.cells(values, reading)
    cells = cell_table(ours, weights, ref)
    default_cells = cell_table(model.cells({}, reading), weights, ref)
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
            vmax, sat, n = _fit_vmax(model, values, reading, weights, ref, on_run)
            cal.values["V_max"] = vmax
            cal.search["V_max"] = {"method": "scipy.optimize.minimize_scalar (bounded, log scale) on saturated runs",
                                   "evaluations": n}
            cal.identifiability.setdefault("params", {})["V_max"] = {
                "identified": "saturated fit only", "sigma_scaled": None, "spread": "-",
                "at_bound": bool(PARAMS["V_max"].unit_coord(vmax) < 0.01 or PARAMS["V_max"].unit_coord(vmax) > 0.99)}
        else:
            sat = saturated_cells(model, values, reading, on_run)
        sat_default = saturated_cells(model, {}, reading, on_run)
        sc_ = cell_table(sat, weights, ref)
        sd_ = cell_table(sat_default, weights, ref)
        cal.saturated = sc_.assign(default=sd_["ours"].to_numpy(), default_ratio=sd_["ratio"].to_numpy())
        cal.fom_saturated = {"fitted": figure_of_merit(sc_), "default": figure_of_merit(sd_),
                             "fitted_weighted": figure_of_merit(sc_, weighted=True)}
        cal.findings = _findings(sat, reading)
        cal.saturated_raw = sat
    return cal


def _findings(sat: pd.DataFrame, reading: Reading) -> list[dict[str, Any]]:
    """Sec. 7.1's findings judged on the fitted set's saturated table (J_P under ``reading``) and on Table 1."""
    from .findings import findings

    t = sat.assign(controller="lqr", J_P_read=sat["J_P"])
    return findings(t, table1(), "J_P_read")


def fitted_scenario_toml(cal: Calibration, name: str = "study-fitted") -> str:
    """A scenario file (overrides of the default) with the fitted constants, provenance ``fitted``."""
    fom = cal.fom_saturated["fitted"]["overall"] if cal.fom_saturated else cal.fom["overall"]
    lines = [
        f"# {name}: the default scenario with the lost constants fitted to the study's own Table 1",
        "# (flexdamp calibrate; reading: " + cal.reading.label + ").",
        f"# RMS of log10(ours/Table 1) over the 48 numbers: {fom:.3f} (saturated runs). These values are",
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
            note = (f"fitted to Table 1 ({cal.reading.key}); default {cal.defaults[n]:.4g}, "
                    f"plausible range {p.lo:g}-{p.hi:g}")
            by_section.setdefault(section, []).append(
                f'{key} = {{ value = {float(f"{v:.6g}")!r}, unit = "{p.unit}", source = "fitted", note = "{note}" }}')
    for section, entries in by_section.items():
        lines += ["", f"[{section}]", *entries]
    return "\n".join(lines) + "\n"
