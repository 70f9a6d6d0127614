"""A sensor: one measured signal ``y = c x + d V + v`` of a plant, with white measurement noise ``v``.

A sensor kind is one small subclass of :class:`Sensor` (its ``kind``, ``unit`` and :meth:`Sensor.row`)
in its own module; defining it registers it (:data:`SENSORS`), so :func:`make_sensor` and the CLI find
it by name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from ..assembly import Plant

__all__ = ["Sensor", "SENSORS", "make_sensor", "sensor_names", "measurement", "Measurement", "location_sensors"]

#: The registered sensor kinds, by name (filled as the kinds are defined).
SENSORS: dict[str, type["Sensor"]] = {}


@dataclass(frozen=True)
class Sensor:
    """One measured signal, placed by name.

    Attributes
    ----------
    target : str
        Where it measures: a beam node number (``"4"``), an actuator coordinate or output name
        (``"proof_mass[1].x"``), or a motor drive name (``"proof_mass[1].motor"``), as the kind says.
    noise : float
        Intensity of its white measurement noise: the two-sided power spectral density
        ``E[v(t) v(s)] = noise delta(t - s)``, in ``unit^2 s``; > 0 (a Kalman filter needs it);
        default the kind's ``default_noise``.
    """

    target: str
    noise: float | None = None
    kind: ClassVar[str] = ""
    unit: ClassVar[str] = ""
    #: the kind's noise intensity when none is given (unit^2 s; assumed: about 1e-5 unit/sqrt(Hz))
    default_noise: ClassVar[float] = 1e-10

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if cls.kind:
            SENSORS[cls.kind] = cls

    def __post_init__(self) -> None:
        if self.noise is None:
            object.__setattr__(self, "noise", float(self.default_noise))
        if not (np.isfinite(self.noise) and self.noise > 0):
            raise ValueError(f"sensor {self.name}: noise must be a finite intensity > 0 ({self.unit}^2 s), "
                             f"got {self.noise!r}")

    @property
    def name(self) -> str:
        return f"{self.kind}@{self.target}"

    def row(self, plant: Plant) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(c, d)``: the signal is ``c x + d V`` (``c`` over the state, ``d`` over the motor voltages)."""
        raise NotImplementedError

    # ---- helpers the kinds share -------------------------------------------
    def _node(self, plant: Plant) -> int:
        try:
            k = int(self.target)
        except ValueError:
            k = -1
        if not 0 <= k < plant.beam.n_nodes:
            raise ValueError(f"sensor {self.name}: target must be a beam node in 0..{plant.beam.n_nodes - 1}, "
                             f"got {self.target!r}")
        return k

    def _drive(self, plant: Plant) -> int:
        if self.target not in plant.drive_names:
            raise ValueError(f"sensor {self.name}: target must be a motor drive, one of "
                             f"{', '.join(plant.drive_names) or 'none'} (got {self.target!r})")
        return plant.drive_names.index(self.target)


def sensor_names() -> tuple[str, ...]:
    """The registered sensor kinds."""
    return tuple(SENSORS)


def make_sensor(spec: str, noise: float | None = None) -> Sensor:
    """A sensor from ``"kind@target"`` (e.g. ``"velocity@4"``), ``noise`` its intensity (default the kind's).

    ``ValueError`` on one line naming the sensor for an unknown kind or a malformed spec.
    """
    kind, sep, target = str(spec).partition("@")
    if not sep or not target:
        raise ValueError(f"sensor: expected kind@target like velocity@4, got {spec!r}")
    if kind not in SENSORS:
        raise ValueError(f"sensor: kind must be one of {', '.join(SENSORS)} (got {kind!r})")
    return SENSORS[kind](target, None if noise is None else float(noise))


@dataclass(frozen=True)
class Measurement:
    """The sensors' rows stacked: ``y = C x + D V + v``, ``E[v v'] = diag(noise) delta``."""

    names: tuple[str, ...]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    noise: NDArray[np.float64]


def measurement(plant: Plant, sensors) -> Measurement:
    """Stack ``sensors`` (a sequence of :class:`Sensor`) on ``plant``; ``ValueError`` naming a bad one."""
    sensors = tuple(sensors)
    if not sensors:
        raise ValueError("sensors: at least one sensor is needed")
    names = [s.name for s in sensors]
    dup = [n for n in names if names.count(n) > 1]
    if dup:
        raise ValueError(f"sensors: {dup[0]} is given twice")
    rows = [s.row(plant) for s in sensors]
    C = np.array([r[0] for r in rows]).reshape(len(rows), plant.n_states)
    D = np.array([r[1] for r in rows]).reshape(len(rows), plant.n_motors)
    return Measurement(tuple(names), C, D, np.array([s.noise for s in sensors]))


def location_sensors(plant: Plant, noise_scale: float = 1.0) -> list[Sensor]:
    """Two kinds of sensor at every actuator location, each kind at its default noise times
    ``noise_scale``: the absolute displacement of the actuator's highest beam node (of the tip
    for a bay at the root, whose node 0 moves with the plate only) and the actuator's own strokes
    (its declared outputs, e.g. link length changes, else its coordinates: a free proof mass's
    stroke or a wheel's angle must be measured, velocity alone cannot see where it drifted)."""
    out: list[Sensor] = []
    for a, lab in zip(plant.actuators, plant.labels):
        node = max(a.nodes_on(plant.beam))
        out.append(SENSORS["displacement"](str(node if node > 0 else plant.beam.n_elements)))
        own = [k for k in plant.outputs if k.startswith(lab + ".")]
        own = own or [c for c in plant.coordinates if c.startswith(lab + ".")]
        out += [SENSORS["stroke"](k) for k in own]
    return [type(s)(s.target, s.noise * noise_scale) for s in out]
