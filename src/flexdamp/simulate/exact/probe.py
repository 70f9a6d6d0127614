"""The probe: what the engine reads off a state at a step's end, by name.

A region's probe matrix maps ``z = [x; 1]`` to eight blocks of ``m`` rows (one per motor)::

    [u, u', V, i, V', i', V'', i'']

the commanded voltages ``u = -K x`` (V) and their rates (V/s), the applied voltages ``V`` (V),
the armature currents ``i`` (A), and the first and second time derivatives of ``V`` and ``i``.
The switch checks read ``u`` and ``u'``, the tally ``u`` and ``V``, the records ``V`` and ``i``,
the power split all of ``V`` and ``i``. :class:`ProbeLayout` names the blocks, as slices of a
probe (``pr[layout.voltage]``) or of the last axis of many (``PR[:, layout.voltage]``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

__all__ = ["ProbeLayout", "probe_layout"]


class ProbeLayout:
    """The probe's blocks for ``m`` motors, as slices.

    Attributes
    ----------
    command, command_rate : slice
        ``u`` (V) and ``du/dt`` (V/s): the check's cubic Hermite data.
    voltage, current : slice
        ``V`` (V) and ``i`` (A), the motor outputs; ``outputs`` is both, ``y = [V; i]``.
    voltage_rate, current_rate, voltage_accel, current_accel : slice
        Their first (V/s, A/s) and second (V/s^2, A/s^2) time derivatives (the power's shape).
    """

    ROWS = ("command", "command_rate", "voltage", "current", "voltage_rate", "current_rate", "voltage_accel",
            "current_accel")

    def __init__(self, m: int):
        self.m = m
        self.size = len(self.ROWS) * m

        def block(k: int) -> slice:
            return slice(k * m, (k + 1) * m)

        self.command, self.command_rate = block(0), block(1)
        self.voltage, self.current = block(2), block(3)
        self.voltage_rate, self.current_rate = block(4), block(5)
        self.voltage_accel, self.current_accel = block(6), block(7)
        self.outputs = slice(2 * m, 4 * m)  # y = [V; i]: voltage and current together

    def stack(self, **rows: NDArray) -> NDArray[np.float64]:
        """The probe matrix ``(8m, n+1)`` from its blocks by name (each ``(m, n+1)``)."""
        if set(rows) != set(self.ROWS):
            raise ValueError(f"rows: expected {', '.join(self.ROWS)}, got {', '.join(rows)}")
        return np.vstack([rows[name] for name in self.ROWS])


@lru_cache(maxsize=8)
def probe_layout(m: int) -> ProbeLayout:
    """The layout for ``m`` motors (one object per ``m``)."""
    return ProbeLayout(m)
