"""The study's Table 1, shipped as ``flexdamp/data/table1.toml``, and its merge with our results."""

from __future__ import annotations

import tomllib
from functools import lru_cache
from importlib import resources

import numpy as np
import pandas as pd

__all__ = ["table1", "with_table1", "TABLE1_JP_COLUMN", "CONTROLLER_WORDS"]

#: Our J_P variant set beside Table 1's J_P. The study's values are positive and of
#: the order of the initial energy for the inertial actuators, whose net electrical
#: energy is negative (the motors regenerate): the absolute energy is the nearest reading.
TABLE1_JP_COLUMN = "J_P_abs"
#: The study's controllers in words (figures, captions, the report).
CONTROLLER_WORDS = {"lqr": "LQR", "energy_lqr": "energy LQR"}


@lru_cache(maxsize=1)
def _rows() -> tuple[dict, ...]:
    text = (resources.files("flexdamp") / "data" / "table1.toml").read_text(encoding="utf-8")
    return tuple(tomllib.loads(text)["rows"])


def table1() -> pd.DataFrame:
    """Table 1 of the study: ``actuator, initial, J, J_P`` (J), ``J_D`` (J s); source "study"."""
    df = pd.DataFrame(list(_rows()))
    df["source"] = "study"
    return df


def with_table1(results: pd.DataFrame) -> pd.DataFrame:
    """Add ``J_table1, J_P_table1, J_D_table1`` and the ratios ours / Table 1 (NaN where Table 1 has no
    row, and on rows of a controller other than the study's LQR)."""
    ref = table1().drop(columns="source").rename(columns={"J": "J_table1", "J_P": "J_P_table1", "J_D": "J_D_table1"})
    out = results.merge(ref, on=["actuator", "initial"], how="left")
    if "controller" in out:  # Table 1 is the study's LQR: no ratio of another controller's run to it
        other = out["controller"].notna() & (out["controller"] != "lqr")
        out.loc[other, ["J_table1", "J_P_table1", "J_D_table1"]] = np.nan
    out["J_ratio"] = out["J"] / out["J_table1"]
    out[f"{TABLE1_JP_COLUMN}_ratio"] = out[TABLE1_JP_COLUMN] / out["J_P_table1"]
    out["J_D_ratio"] = out["J_D"] / out["J_D_table1"]
    return out.replace([np.inf, -np.inf], np.nan)
