"""World: obstacles standing on the ground (vertical prisms) and the field (SPEC §5).

The classes are imported lazily so that validating a scenario file (which uses
:mod:`sprayavoid.world.specs`) does not load numba.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "Box": ".obstacles",
    "Cylinder": ".obstacles",
    "Obstacle": ".obstacles",
    "PolygonPrism": ".obstacles",
    "obstacle_from_spec": ".obstacles",
    "Field": ".field",
    "World": ".world",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
