"""World: obstacles standing on the ground (vertical prisms) and the field (docs/method.md §5).

The classes are imported lazily so that validating a scenario file (which uses
:mod:`sprayavoid.world.specs`) does not load numba.
"""

from __future__ import annotations

from ..lazy import lazy_exports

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


__getattr__ = lazy_exports(__name__, _LAZY)
