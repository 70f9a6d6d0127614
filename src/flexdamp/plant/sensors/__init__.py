"""Sensors: named measured signals ``y = C x + D V + v`` with white noise, one kind per class.

Kinds (:data:`SENSORS`): ``displacement``, ``velocity``, ``acceleration``, ``slope``, ``slope_rate`` at a beam
node; ``stroke`` of an actuator coordinate or output; ``current`` and ``shaft_speed`` of a motor drive.
A sensor is written ``kind@target`` (:func:`make_sensor`), e.g. ``velocity@4``,
``current@proof_mass[1].motor``.
"""

from .base import SENSORS, Measurement, Sensor, location_sensors, make_sensor, measurement, sensor_names
from .node import Acceleration, Displacement, Slope, SlopeRate, Velocity
from .actuator import Current, ShaftSpeed, Stroke

__all__ = ["location_sensors", "SENSORS", "Sensor", "Measurement", "make_sensor", "measurement", "sensor_names", "Displacement",
           "Velocity", "Acceleration", "Slope", "SlopeRate", "Stroke", "Current", "ShaftSpeed"]
