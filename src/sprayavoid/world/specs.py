"""Obstacle and field descriptions as they appear in scenario files (docs/method.md §5).

Obstacles are vertical prisms standing on the ground (z from 0 to ``height_m``)::

    [[obstacles]]
    type = "cylinder"          # or "box", "polygon"
    center_m = [0.0, 0.0]      # world x, y (ENU)
    diameter_m = 0.2
    height_m = 6.0

    [[obstacles]]
    type = "box"
    center_m = [15.0, -9.0]
    length_m = 1.0             # along world x before yaw
    width_m = 0.4              # along world y before yaw
    height_m = 6.0
    yaw_deg = -45.0            # rotation about z, counter-clockwise positive

    [[obstacles]]
    type = "polygon"
    vertices_m = [[0, 0], [1, 0], [0.5, 1]]   # convex footprint, any winding
    height_m = 4.0
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from ..config import StrictModel

Finite = Annotated[float, Field(allow_inf_nan=False)]


class CylinderSpec(StrictModel):
    type: Literal["cylinder"]
    center_m: tuple[Finite, Finite] = Field(description="world x, y of the axis, m")
    diameter_m: float = Field(gt=0.0, le=1000.0, description="diameter, m")
    height_m: float = Field(gt=0.0, le=1000.0, description="height above ground, m")
    name: str = ""


class BoxSpec(StrictModel):
    type: Literal["box"]
    center_m: tuple[Finite, Finite] = Field(description="world x, y of the footprint centre, m")
    length_m: float = Field(gt=0.0, le=1000.0, description="extent along world x before yaw, m")
    width_m: float = Field(gt=0.0, le=1000.0, description="extent along world y before yaw, m")
    height_m: float = Field(gt=0.0, le=1000.0, description="height above ground, m")
    yaw_deg: float = Field(0.0, ge=-360.0, le=360.0, description="rotation about z, deg")
    name: str = ""


class PolygonSpec(StrictModel):
    type: Literal["polygon"]
    vertices_m: list[tuple[Finite, Finite]] = Field(description="convex footprint vertices, m")
    height_m: float = Field(gt=0.0, le=1000.0, description="height above ground, m")
    name: str = ""

    @field_validator("vertices_m")
    @classmethod
    def _convex(cls, v: list[tuple[float, float]]) -> list[tuple[float, float]]:
        if len(v) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices, got {len(v)}")
        n = len(v)
        sign = 0
        area2 = 0.0
        for i in range(n):
            (x0, y0), (x1, y1), (x2, y2) = v[i], v[(i + 1) % n], v[(i + 2) % n]
            cross = (x1 - x0) * (y2 - y1) - (y1 - y0) * (x2 - x1)
            area2 += x0 * y1 - x1 * y0
            if abs(cross) < 1e-12:
                continue
            s = 1 if cross > 0 else -1
            if sign and s != sign:
                raise ValueError("the footprint must be convex (vertices in order, no reflex angle)")
            sign = s
        if abs(area2) < 1e-9:
            raise ValueError("the footprint has zero area")
        return v


ObstacleSpec = Annotated[CylinderSpec | BoxSpec | PolygonSpec, Field(discriminator="type")]


class FieldSpec(StrictModel):
    """The field: a polygon boundary in the world frame (a rectangle for the paper)."""

    boundary_m: list[tuple[Finite, Finite]] = Field(description="field polygon vertices, m")

    @model_validator(mode="after")
    def _area(self) -> FieldSpec:
        if len(self.boundary_m) < 3:
            raise ValueError("the field boundary needs at least 3 vertices")
        a = 0.0
        pts = self.boundary_m
        for i in range(len(pts)):
            x0, y0 = pts[i]
            x1, y1 = pts[(i + 1) % len(pts)]
            a += x0 * y1 - x1 * y0
        from shapely.geometry import Polygon

        x0, y0 = pts[0]
        collinear = all(
            abs((x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)) < 1e-9
            for (x1, y1), (x2, y2) in zip(pts[1:-1], pts[2:], strict=True)
        )
        if not collinear and math.isfinite(a) and not Polygon(pts).is_valid:
            raise ValueError(
                "the field boundary crosses itself (a self-intersecting polygon): list its corners in order "
                "around the field"
            )
        if not math.isfinite(a) or abs(a) < 1e-9:
            raise ValueError("the field boundary has zero area (its corners lie on one line)")
        return self

    @classmethod
    def rectangle(cls, x_min: float, x_max: float, y_min: float, y_max: float) -> FieldSpec:
        return cls(boundary_m=[(x_min, y_min), (x_max, y_min), (x_max, y_max), (x_min, y_max)])
