"""Sensors: millimetre-wave radar S0 and single-point lasers S1–S4 (SPEC §4).

The classes are imported lazily so that reading a vehicle file (which uses
:mod:`sprayavoid.sensors.config`) does not load numba.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "LaserConfig": ".config",
    "RadarConfig": ".config",
    "SensorsConfig": ".config",
    "SensorNoise": ".noise",
    "SensorFaults": ".faults",
    "Lasers": ".laser",
    "Radar": ".radar",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
