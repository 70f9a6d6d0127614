"""Sensors on an actuator: its stroke (a coordinate or a declared output such as a link's length change),
and its motor's armature current and shaft speed."""

from __future__ import annotations

import numpy as np

from .base import Sensor

__all__ = ["Stroke", "Current", "ShaftSpeed"]


class Stroke(Sensor):
    """An actuator coordinate (``proof_mass[1].x``, m or rad) or declared output
    (``planar_truss[1].link1.length_change``, m), by name."""

    kind, unit = "stroke", "m"
    default_noise = 1e-12

    def row(self, plant):
        nq = plant.n_q
        if self.target in plant.outputs:
            r = plant.outputs[self.target]
        elif self.target in plant.coordinates and not self.target.startswith("beam."):
            r = np.zeros(nq)
            r[plant.index(self.target)] = 1.0
        else:
            names = [c for c in plant.coordinates if not c.startswith("beam.")] + list(plant.outputs)
            raise ValueError(f"sensor {self.name}: target must be an actuator coordinate or output, one of "
                             f"{', '.join(names) or 'none'} (got {self.target!r})")
        return np.concatenate([r, np.zeros(nq)]), np.zeros(plant.n_motors)


class Current(Sensor):
    """Armature current of motor drive ``target`` (A): ``i = G [x; V]`` (the plant's current law)."""

    kind, unit = "current", "A"
    default_noise = 1e-8

    def row(self, plant):
        k, n = self._drive(plant), plant.n_states
        G = plant.current_matrix
        return G[k, :n].copy(), G[k, n:].copy()


class ShaftSpeed(Sensor):
    """Shaft speed of motor drive ``target`` (rad/s): a tachometer."""

    kind, unit = "shaft_speed", "rad/s"
    default_noise = 1e-8

    def row(self, plant):
        k = self._drive(plant)
        return plant.motor_speed_matrix[k].copy(), np.zeros(plant.n_motors)
