"""What each column of ``flexdamp calibrate``'s CSVs is, for the ``<name>_columns.csv`` beside each
(:func:`calibration_columns`): the tables' own columns here, the results tables' shared ones
(``actuator``, ``initial``, ``E0``, ``J_P_table1``) from :data:`~.cases.COLUMNS`. Part of
:mod:`flexdamp.study.calibrate`.

A cell's value is in the unit of its index (``J`` dimensionless, ``J_P`` and ``J_R`` in J, ``J_D`` in
J s), which changes from row to row: those columns' unit names each.
"""

from __future__ import annotations

from typing import Iterable

import pandas as pd

from .calib_constants import PARAMS
from .cases import columns_frame

__all__ = ["CALIBRATION_COLUMNS", "calibration_columns"]

#: The unit of a cell's value, by its row's index (Table 1's column, or the one of ours compared with it).
_BY_INDEX = "-, J or J s (by index)"
#: The same for the superposition rows (J, J_D, J_R).
_BY_CHECK = "-, J s or J (by index)"
_RMS = "RMS of log10(ours / Table 1)"

_CELL = {
    "index": ("", "Table 1's column: J, J_P or J_D (the study's numbers, whatever they meant)"),
    "ours_index": ("", "the one of ours the reading compares with it: J or J_full (2 J), J_P_abs (saturated runs) "
                       "or J_P_net_mag (|J_P_net|), J_D (total energy) or J_D_beam (the beam's)"),
    "study": (_BY_INDEX, "Table 1's value: J (-), J_P (J), J_D (J s)"),
    "ratio": ("-", "|ours| / study"),
    "log10_ratio": ("-", f"log10(|ours| / study): the cell's term of the figure of merit ({_RMS})"),
    "weight": ("-", "the cell's weight in the fit (1; below 1: a cell no fit reproduces, down-weighted)"),
    "default_ratio": ("-", "|default| / study"),
}


def _cells(runs: str) -> dict[str, tuple[str, str]]:
    return {**_CELL, "ours": (_BY_INDEX, f"ours_index at the fitted constants ({runs})"),
            "default": (_BY_INDEX, f"ours_index at the scenario's default constants ({runs})")}


#: Each CSV's own columns, ``{csv name: {column: (unit, description)}}``; :func:`calibration_columns` adds the
#: ones named after a fitted constant or an index of ours (``fom_<name>``, ``rms_<name>``, ``refit_<constant>``).
CALIBRATION_COLUMNS: dict[str, dict[str, tuple[str, str]]] = {
    "calibration_cells.csv": _cells("unsaturated: Lyapunov"),
    "calibration_downweighted_cells.csv": _cells("unsaturated: Lyapunov; the refit with the cells no fit "
                                                 "reproduces down-weighted"),
    "calibration_saturated.csv": _cells("saturated runs, the exact engine"),
    "reading_switches.csv": {
        "reading": ("", "the reading of Table 1 (J with or without the 1/2, J_P absolute or |net|, J_D over the "
                        "total or the beam's energy) and what its J_P was compared with"),
        "key": ("", "the reading's key (J half or full, JP abs or net, JD total or beam); ending |sat|JPabs or "
                    "|sat|JPnet: the saturated runs at the main fit's optimum, their J_P read so"),
        "fom_unsaturated": ("-", f"{_RMS} over the cells at this reading's own fit (unsaturated: Lyapunov)"),
        "fom_saturated": ("-", f"{_RMS} over the cells of the saturated runs at the main fit's optimum"),
    },
    "superposition.csv": {
        "index": ("", "J (2 J under the reading without the 1/2), J_D (over the beam's energy under that reading) "
                      "or J_R, the copper loss Table 1's J_P implies read as |net| (E0 - J_P regenerating, E0 + J_P "
                      "drawing)"),
        "table_all": (_BY_CHECK, "Table 1's 'all' entry (J_R: the copper loss it implies)"),
        "implied_all": (_BY_CHECK, "the 'all' value Table 1's single-mode entries (modes 1-3, at 20 J) imply with "
                                   "the model's modes 4-8 and correlations (the congruence D G D)"),
        "ratio": ("-", "table_all / implied_all"),
        "diagonal_sum": (_BY_CHECK, "Table 1's modes 1-3 (at 20 J) plus the model's modes 4-8: the 'all' value "
                                    "without the modes' correlations"),
        "any_model_lo": (_BY_CHECK, "the least 'all' value any Gram matrix with diagonal_sum's diagonal allows"),
        "any_model_hi": (_BY_CHECK, "the largest 'all' value any Gram matrix with diagonal_sum's diagonal allows"),
        "possible": ("", "whether table_all lies within [any_model_lo, any_model_hi]"),
        "model_all": (_BY_CHECK, "the model's own 'all' value at the fitted constants (unsaturated)"),
        "model_cross_fraction": ("-", "the share of model_all the modes' correlations make, "
                                      "(model_all - trace) / model_all"),
    },
    "energy.csv": {
        "J_R_if_regenerating": ("J", "the copper loss Table 1's J_P implies read as |net| with the motors "
                                     "regenerating, E0 - J_P (empty: J_P > E0, not possible)"),
        "J_R_if_drawing": ("J", "the copper loss it implies with the motors drawing, E0 + J_P"),
        "regenerating_possible": ("", "whether J_P <= E0, so that the motors may have regenerated"),
        "model_J_R": ("J", "the model's copper loss J_R at the fitted constants (unsaturated)"),
        "model_J_P_net": ("J", "the model's J_P_net at the fitted constants (unsaturated; negative: regenerating)"),
        "model_J_R_over_E0": ("-", "model_J_R / E0"),
        "implied_J_R_nearest_model": ("J", "of J_R_if_regenerating and J_R_if_drawing, the one nearer model_J_R "
                                           "(by ratio)"),
        "copper_ratio": ("-", "implied_J_R_nearest_model / model_J_R"),
    },
    "bounds.csv": {
        "J_D_bound": ("J s", "the velocity-authority lower bound on J_D at the fitted constants, cycle-averaged "
                             "(flexdamp.study.bounds)"),
        "J_D_bound_strict": ("J s", "the pointwise bound, 2/pi of J_D_bound (no averaging assumed)"),
        "J_D_study": ("J s", "Table 1's J_D of the cell (J_D_table1 in the results tables)"),
        "study_below_bound": ("", "whether J_D_study < J_D_bound"),
        "study_below_strict_bound": ("", "whether J_D_study < J_D_bound_strict"),
        "c": ("W/sqrt(J)", "the rate of dE/dt >= -c sqrt(E), cycle-averaged, of the cell's mode (all: mode 1's)"),
        "omega": ("rad/s", "the locked structure's natural frequency of the cell's mode (all: mode 1's)"),
    },
    "unreproducible.csv": {
        "index": _CELL["index"],
        "best_abs_log10_ratio": ("-", "the least |log10(ours / Table 1)| of the cell over every reading's fit"),
        "best_factor": ("-", "10^best_abs_log10_ratio: the factor the best fit misses by (above 2: not "
                             "reproduced)"),
        "reason": ("", "why, where a structural reason is found (Table 1's own consistency, the bound)"),
    },
    "profile.csv": {
        "parameter": ("", "the fitted constant held (a name of flexdamp calibrate -p)"),
        "value": ("(unit column)", "the value it is held at, in the unit column's unit"),
        "unit": ("", "the held constant's unit"),
        "at_optimum": ("", "whether the point is the main fit's optimum"),
        "rms": ("-", f"{_RMS} over the cells, the other constants refitted (unsaturated: Lyapunov)"),
    },
}


def calibration_columns(name: str, columns: Iterable[str]) -> pd.DataFrame:
    """``column, unit, description`` of calibration CSV ``name``'s ``columns`` (:data:`CALIBRATION_COLUMNS`,
    then the columns named after a fitted constant or an index of ours, then the results tables' shared
    ones: :func:`~.cases.columns_frame`)."""
    columns = list(columns)
    own = dict(CALIBRATION_COLUMNS.get(name, {}))
    for c in columns:
        if c in own:
            continue
        if c in PARAMS:  # reading_switches.csv: the constant each reading's fit found
            own[c] = (PARAMS[c].unit, f"{PARAMS[c].label}, fitted under the row's reading (empty: a row of the "
                                      "saturated runs, no refit)")
        elif c.startswith("refit_") and c[6:] in PARAMS:
            p = PARAMS[c[6:]]
            own[c] = (p.unit, f"{p.label}, refitted with the held constant at value")
        elif c.startswith(("fom_", "rms_")) and c not in ("fom_unsaturated", "fom_saturated"):
            own[c] = ("-", f"{_RMS} over the cells whose Table 1 column is compared with our {c[4:]} (the row's "
                           "runs)")
    return columns_frame(columns, own=own)
