"""Sensors: millimetre-wave radar S0 and single-point lasers S1–S4 (docs/method.md §4).

The classes are imported lazily so that reading a vehicle file (which uses
:mod:`sprayavoid.vehicle.sensor_specs`) does not load numba.
"""

from __future__ import annotations

from ..lazy import lazy_exports

_LAZY = {
    "LaserConfig": "..vehicle.sensor_specs",
    "RadarConfig": "..vehicle.sensor_specs",
    "SensorsConfig": "..vehicle.sensor_specs",
    "SensorNoise": ".noise",
    "SensorFaults": ".faults",
    "Lasers": ".laser",
    "Radar": ".radar",
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_exports(__name__, _LAZY)
