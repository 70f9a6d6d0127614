"""A sweep's tidy results table as an ``xarray.Dataset`` over its grid axes.

>>> from flexdamp.explore.datasets import sweep_dataset
>>> ds = sweep_dataset(pd.read_csv("sweep-out/results.csv"))       # doctest: +SKIP
>>> ds.J_D.sel(controller="lqr").plot()                              # doctest: +SKIP
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from ..study.cases import COLUMNS

__all__ = ["sweep_dataset", "INDEX_UNITS"]

#: Units (CF style: ``"1"`` for a dimensionless number) and descriptions of a run's numeric summary columns:
#: the results tables' one dictionary (:data:`flexdamp.study.cases.COLUMNS`), for the Dataset's attributes.
INDEX_UNITS: dict[str, tuple[str, str]] = {k: ("1" if u == "-" else u, d) for k, (u, d) in COLUMNS.items() if u}


_SPECIAL = ("actuator", "nodes", "controller", "initial")


def _default_axes(table: pd.DataFrame) -> tuple[list[str], bool]:
    """Varied grid keys: the special keys and dotted scenario paths with more than one value; ``nodes`` is
    not one where each actuator has its own (a study's cases: the nodes follow the actuator, and as a
    dimension of their own most of the grid would be empty). Also whether that is so."""
    cand = [c for c in table.columns if c in _SPECIAL or "." in c]
    # a failed case's row may have no nodes (NaN, the run named none): that is not a second value of them
    axes = [c for c in cand if table[c].nunique(dropna=c == "nodes") > 1]
    follow = _nodes_follow_actuator(table, axes)
    if follow:
        axes.remove("nodes")
    return axes, follow


def _nodes_follow_actuator(table: pd.DataFrame, axes: Sequence[str]) -> bool:
    # a failed case's row may have no nodes (NaN): it does not make the nodes vary within its actuator
    return ("nodes" in axes and "actuator" in axes
            and bool((table.groupby("actuator", sort=False)["nodes"].nunique(dropna=True) <= 1).all()))


def _node_label(v) -> str:
    """A ``nodes`` cell as the tables write it: ``"2,3,4"``, ``"4"`` (not ``"4.0"`` where a CSV read it as a
    number), ``""`` for none."""
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return ""
    if isinstance(v, (int, float, np.integer, np.floating)) and float(v).is_integer():
        return str(int(v))
    return str(v)


def sweep_dataset(table: pd.DataFrame, axes: Sequence[str] | None = None,
                  variables: Sequence[str] | None = None):
    """The sweep's table (``SweepResult.table`` or ``results.csv``) as a Dataset.

    Parameters
    ----------
    table : DataFrame
        One row per case.
    axes : sequence of str, optional
        Grid dimensions; default the varied keys (``actuator, nodes, controller, initial`` and
        dotted parameters like ``motor.R_a`` taking more than one value), except ``nodes`` where each
        actuator has one (then a coordinate along ``actuator``). Cells of the grid that no case ran are NaN.
    variables : sequence of str, optional
        Columns to carry (default every numeric non-axis column). Known indices get ``units``
        and ``long_name`` attributes (:data:`INDEX_UNITS`).
    """
    try:
        import xarray  # noqa: F401
    except ImportError as exc:  # pragma: no cover - optional dependency
        raise ImportError("sweep_dataset needs xarray: pip install 'flexdamp[xarray]'") from exc
    axes, follow = _default_axes(table) if axes is None else (list(axes), False)
    missing = [a for a in axes if a not in table.columns]
    if missing:
        raise KeyError(f"axes: no column {missing[0]!r}; the table has {', '.join(map(str, table.columns))}")
    if not axes:
        raise ValueError("axes: the table varies nothing; name the axes (columns) to use")
    if variables is None:
        # text columns (notes, error: unit-less in COLUMNS) read back from a CSV as NaN when all empty: not variables
        text = {k for k, (u, _) in COLUMNS.items() if not u}
        variables = [c for c in table.columns if c not in axes and c != "case_id" and c not in text
                     and pd.api.types.is_numeric_dtype(table[c]) and not pd.api.types.is_bool_dtype(table[c])]
    bad = [v for v in variables if v not in table.columns]
    if bad:
        raise KeyError(f"variables: no column {bad[0]!r}; the table has {', '.join(map(str, table.columns))}")
    keyed = table.set_index(axes)
    if keyed.index.has_duplicates:
        dup = keyed.index[keyed.index.duplicated()][0]
        raise ValueError(f"axes: {', '.join(axes)} do not identify the cases (repeated {dup!r}); add the other varied columns")
    ds = keyed[list(variables)].to_xarray()
    if follow:  # each actuator's nodes (its first given), a coordinate along the actuator dimension
        by = table.dropna(subset=["nodes"]).drop_duplicates("actuator").set_index("actuator")["nodes"]
        ds = ds.assign_coords(nodes=("actuator", [_node_label(by.get(a)) for a in ds["actuator"].values]))
    for v in variables:
        if v in INDEX_UNITS:
            ds[v].attrs.update(units=INDEX_UNITS[v][0], long_name=INDEX_UNITS[v][1])
    return ds
