"""The field: the polygon boundary of the area to spray, world frame (docs/method.md §5)."""

from __future__ import annotations

from collections.abc import Sequence

from shapely.geometry import Point, Polygon

from .specs import FieldSpec


class Field:
    """A field boundary as a shapely polygon (world x, y, m); a rectangle for the paper."""

    def __init__(self, boundary_m: Sequence[Sequence[float]]):
        poly = Polygon([(float(x), float(y)) for x, y in boundary_m])
        if not poly.is_valid or poly.area <= 0.0:
            raise ValueError("the field boundary must be a simple polygon with non-zero area")
        self.polygon: Polygon = poly

    @classmethod
    def from_spec(cls, spec: FieldSpec) -> Field:
        return cls(spec.boundary_m)

    @classmethod
    def rectangle(cls, x_min: float, x_max: float, y_min: float, y_max: float) -> Field:
        """Axis-aligned rectangular field, m (the paper's Segment 3 field is x ∈ [−20, 20], y ∈ [−12, 0])."""
        return cls.from_spec(FieldSpec.rectangle(x_min, x_max, y_min, y_max))

    @property
    def area_m2(self) -> float:
        return float(self.polygon.area)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max), m."""
        return tuple(float(b) for b in self.polygon.bounds)  # type: ignore[return-value]

    def contains(self, x: float, y: float) -> bool:
        """True when (x, y) is inside or on the boundary."""
        return bool(self.polygon.covers(Point(x, y)))

    def __repr__(self) -> str:
        return f"Field(boundary_m={list(self.polygon.exterior.coords)[:-1]})"
