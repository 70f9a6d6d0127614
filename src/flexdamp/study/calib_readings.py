"""How Table 1 is read (:class:`Reading`), the cell table against Table 1, the figure of merit
and the residual the search minimises. Part of :mod:`flexdamp.study.calibrate`.

Names: ``J``, ``J_P``, ``J_D`` bare are **Table 1's** columns (the study's numbers, whatever they
meant). Ours always carry the project's names, one definition each, and a reading says which
of ours each Table 1 column is compared with (:meth:`Reading.ours`):

* ``J`` (with the 1/2 of Eq. 5.1) or ``J_full`` (``2 J``, without it);
* ``J_P_abs`` (the absolute electrical energy, saturated runs only: it is not a quadratic form)
  or ``J_P_net_mag`` (``|J_P_net|``; the unsaturated search always compares this one);
* ``J_D`` (over the total mechanical energy) or ``J_D_beam`` (over the beam's own energy).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
import pandas as pd

from .calib_constants import PRIOR_SIGMA, FitParam
from .reference import table1

if TYPE_CHECKING:
    from .calib_model import Model

__all__ = ["INDICES", "INITIALS", "Weights", "Reading", "READINGS", "cell_table", "figure_of_merit", "table1_like"]

#: Table 1's columns (the study's names).
INDICES = ("J", "J_P", "J_D")
INITIALS = ("mode1", "mode2", "mode3", "all")

#: ``{(actuator, initial, index): weight}``; missing cells weigh 1.
Weights = dict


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

    @classmethod
    def from_key(cls, key: str) -> "Reading":
        """The reading of :attr:`key` (a record's ``reading_switches`` row key; a ``|sat|...`` suffix ignored)."""
        h, p, d = key.split("|")[0].split("-")
        return cls(h == "Jhalf", p[2:], d[2:])

    def compared_label(self, saturated: bool) -> str:
        """:attr:`label` naming what Table 1's J_P is compared with (:meth:`ours`): on unsaturated runs
        ``|J_P_net|`` under either J_P reading, so a label there never says "absolute"."""
        if saturated or self.J_P == "net":
            return self.label
        return self.label.replace("J_P absolute", "J_P as |J_P_net| (unsaturated)")


    def ours(self, saturated: bool) -> dict[str, str]:
        """Table 1's column -> the name of our quantity it is compared with under this reading
        (``saturated``: from saturated runs, where ``J_P_abs`` exists; else unsaturated)."""
        return {"J": "J" if self.J_half else "J_full",
                "J_P": "J_P_abs" if self.J_P == "abs" and saturated else "J_P_net_mag",
                "J_D": "J_D" if self.J_D == "total" else "J_D_beam"}


#: All eight readings.
READINGS = tuple(Reading(h, p, d) for h, p, d in itertools.product((True, False), ("abs", "net"), ("total", "beam")))


def cell_table(ours: pd.DataFrame, reading: Reading, *, saturated: bool, weights: Weights | None = None,
               reference: pd.DataFrame | None = None) -> pd.DataFrame:
    """Long table ``actuator, initial, index, ours_index, study, ours, ratio, log10_ratio, weight`` (48 rows).

    ``ours``: :func:`~.calib_model.lyapunov_cells` (``saturated=False``) or
    :func:`~.calib_model.saturated_cells` rows; ``index`` is Table 1's column, ``ours_index`` the
    one of ours ``reading`` compares it with (:meth:`Reading.ours`).
    ``reference``: ``actuator, initial, J, J_P, J_D`` in place of Table 1 (e.g. synthetic numbers)."""
    ref = (table1() if reference is None else reference).set_index(["actuator", "initial"])
    names = reading.ours(saturated)
    rows = []
    for r in ours.to_dict("records"):
        key = (r["actuator"], r["initial"])
        if key not in ref.index:
            continue
        for idx in INDICES:
            s = float(ref.loc[key, idx])
            o = float(r[names[idx]])
            lr = math.log10(max(abs(o), 1e-300) / s)
            rows.append({"actuator": key[0], "initial": key[1], "index": idx, "ours_index": names[idx],
                         "study": s, "ours": o, "ratio": 10 ** lr, "log10_ratio": lr,
                         "weight": float((weights or {}).get((key[0], key[1], idx), 1.0))})
    return pd.DataFrame(rows)


def table1_like(ours: pd.DataFrame, reading: Reading, *, saturated: bool) -> pd.DataFrame:
    """``actuator, initial, J, J_P, J_D``: our numbers as Table 1 would print them under ``reading``
    (a synthetic Table 1, e.g. to check that a fit recovers known constants)."""
    names = reading.ours(saturated)
    return pd.DataFrame({"actuator": ours["actuator"], "initial": ours["initial"],
                         **{idx: ours[names[idx]].to_numpy() for idx in INDICES}})


def figure_of_merit(cells: pd.DataFrame, weighted: bool = False) -> dict[str, Any]:
    """RMS of ``log10(ours/study)``: overall, per actuator, per index of ours (``ours_index``: which of
    ours Table 1's column was compared with; unweighted unless ``weighted``)."""
    def rms(d: pd.DataFrame) -> float:
        w = d["weight"].to_numpy() if weighted else np.ones(len(d))
        return float(np.sqrt(np.sum(w * d["log10_ratio"].to_numpy() ** 2) / max(np.sum(w), 1e-300)))

    return {"overall": rms(cells),
            "per_actuator": {k: rms(d) for k, d in cells.groupby("actuator", sort=False)},
            "per_index": {k: rms(d) for k, d in cells.groupby("ours_index", sort=False)}}

def _residual_fn(model: Model, free: list[FitParam], fixed: dict[str, float], reading: Reading, weights: Weights,
                 priors: bool, u_default: np.ndarray, ref: pd.DataFrame) -> Callable[[np.ndarray], np.ndarray]:
    def fun(u: np.ndarray) -> np.ndarray:
        values = dict(fixed)
        values.update({p.name: p.value(x) for p, x in zip(free, u)})
        try:
            cells = cell_table(model.cells(values), reading, saturated=False, weights=weights, reference=ref)
        except (ValueError, ArithmeticError):  # an unstable or failed design: a large, finite residual
            return np.full(48 + (len(free) if priors else 0), 10.0)
        r = np.sqrt(cells["weight"].to_numpy()) * cells["log10_ratio"].to_numpy()
        if priors:
            pri = np.array([(x - u0) / PRIOR_SIGMA if p.prior else 0.0 for p, x, u0 in zip(free, u, u_default)])
            r = np.concatenate([r, pri])
        return r
    return fun
