"""Validation helpers shared by the actuator classes."""

from __future__ import annotations

import math

import numpy as np


def positive(owner: str, **values: float) -> None:
    """Raise ``ValueError`` naming the first value that is not finite and > 0."""
    for name, value in values.items():
        if isinstance(value, bool) or not (isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{owner}.{name}: must be finite and > 0, got {value!r}")


def non_negative(owner: str, **values: float) -> None:
    for name, value in values.items():
        if isinstance(value, bool) or not (isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(value) and value >= 0):
            raise ValueError(f"{owner}.{name}: must be finite and >= 0, got {value!r}")


def node_on_beam(owner: str, node: int, n_elements: int, *, allow_root: bool = False) -> None:
    low = 0 if allow_root else 1
    if isinstance(node, bool) or not isinstance(node, (int, np.integer)) or not (low <= node <= n_elements):
        where = (f"[1, {n_elements}] on a clamped {n_elements}-element beam, [0, {n_elements}] on a free-floating one"
                 if allow_root else f"[1, {n_elements}] for a {n_elements}-element beam")
        raise ValueError(f"{owner}.node: must be an integer in {where}, got {node!r}")
