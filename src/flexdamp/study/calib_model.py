"""flexdamp's 16 cells of Table 1 as a function of the fitted constants: unsaturated from the
modal Gram matrices (:class:`Model`, :func:`lyapunov_cells`) and saturated from the exact engine
(:func:`saturated_cells`). Part of :mod:`flexdamp.study.calibrate`."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import pandas as pd

from ..scenario import Scenario, load_scenario
from .calib_constants import DEFAULT_PARAMS, PARAMS
from .calib_readings import INITIALS, Reading
from .cases import prepare, run_case
from .grams import ModalGrams, modal_grams
from .reference import table1

__all__ = ["Model", "lyapunov_cells", "saturated_cells"]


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
                m = plant.n_motors
                c = sc.control
                self._cache[key] = modal_grams(plant, design.K, plant.state_weight(c.Q.value), c.R.value * np.eye(m),
                                               energy=sc.initial_energy("all"))
                if len(self._cache) > 256:
                    self._cache.pop(next(iter(self._cache)))
            out[kind] = self._cache[key]
        self.n_evals += 1
        self.eval_time += time.perf_counter() - start
        return out

    def cells(self, values: dict[str, float]) -> pd.DataFrame:
        """The 16 cells, unsaturated (:func:`lyapunov_cells`)."""
        return lyapunov_cells(self.grams(values), self.scenario.initial_energy("mode1"))


def lyapunov_cells(grams: dict[str, ModalGrams], single_energy: float) -> pd.DataFrame:
    """``actuator, initial, E0`` and our unsaturated indices under their own names: ``J``, ``J_full``
    (``2 J``), ``J_P_net``, ``J_P_net_mag``, ``J_D``, ``J_D_beam``, ``J_R`` (a reading picks the ones
    compared with Table 1: :meth:`~.calib_readings.Reading.ours`)."""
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
            rows.append({"actuator": kind, "initial": initial, "E0": E0, "J": v["J"], "J_full": 2.0 * v["J"],
                         "J_P_net": v["J_P"], "J_P_net_mag": abs(v["J_P"]), "J_D": v["J_D"],
                         "J_D_beam": v["J_D_beam"], "J_R": v["J_R"]})
    return pd.DataFrame(rows)

def saturated_cells(model: Model, values: dict[str, float], reading: Reading,
                    on_run: Callable[[str, int, int], None] | None = None) -> pd.DataFrame:
    """The 16 cells from saturated runs (exact engine) at ``values``: our indices under their own
    names as :func:`lyapunov_cells` plus ``J_P_abs`` (``J_D_beam`` only when ``reading`` needs it: a
    second run with ``J`` weights ``(2 W_beam, 0)``, whose ``J`` is the beam-energy integral; NaN
    otherwise), ``peak_voltage`` and ``saturated_time``."""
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
            rows.append({"actuator": kind, "initial": initial, "E0": r["E0"], "J": r["J"], "J_full": 2.0 * r["J"],
                         "J_P_net": r["J_P_net"], "J_P_net_mag": abs(r["J_P_net"]), "J_P_abs": r["J_P_abs"],
                         "J_D": r["J_D"], "J_D_beam": jd_beam, "J_R": r["J_R"],
                         "peak_voltage": r["peak_voltage"], "saturated_time": r["saturated_time"]})
            if on_run:
                on_run(f"saturated {kind} {initial}", len(rows), total)
    return pd.DataFrame(rows)
