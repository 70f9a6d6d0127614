"""Sensors on a beam node: absolute displacement, velocity, acceleration, slope and slope rate."""

from __future__ import annotations

import numpy as np

from .base import Sensor

__all__ = ["Displacement", "Velocity", "Acceleration", "Slope", "SlopeRate"]


def _position_row(plant, k: int, slope: bool):
    return plant.nodal_map[2 * k + int(slope)]  # over q


def _on_state(plant, sensor: Sensor, slope: bool, rate: bool):
    """``(c, d)`` of a node's displacement or slope (``rate``: its rate), over ``x = [q, qdot]``."""
    r, z = _position_row(plant, sensor._node(plant), slope), np.zeros(plant.n_q)
    return np.concatenate([z, r] if rate else [r, z]), np.zeros(plant.n_motors)


class Displacement(Sensor):
    """Absolute lateral displacement of beam node ``target`` (m)."""

    kind, unit = "displacement", "m"
    default_noise = 1e-10

    def row(self, plant):
        return _on_state(plant, self, False, False)


class Velocity(Sensor):
    """Absolute lateral velocity of beam node ``target`` (m/s)."""

    kind, unit = "velocity", "m/s"
    default_noise = 1e-10

    def row(self, plant):
        return _on_state(plant, self, False, True)


class Slope(Sensor):
    """Absolute slope of beam node ``target`` (rad; an inclinometer)."""

    kind, unit = "slope", "rad"
    default_noise = 1e-10

    def row(self, plant):
        return _on_state(plant, self, True, False)


class SlopeRate(Sensor):
    """Rate of the slope of beam node ``target`` (rad/s; a rate gyro)."""

    kind, unit = "slope_rate", "rad/s"
    default_noise = 1e-10

    def row(self, plant):
        return _on_state(plant, self, True, True)


class Acceleration(Sensor):
    """Absolute lateral acceleration of beam node ``target`` (m/s^2): ``r qddot`` with ``qddot`` the
    lower half of ``A x + B V``, so it feeds the voltages through (``d != 0``)."""

    kind, unit = "acceleration", "m/s^2"
    default_noise = 1e-8

    def row(self, plant):
        r = _position_row(plant, self._node(plant), False)
        nq = plant.n_q
        return r @ plant.A[nq:], r @ plant.B[nq:]
