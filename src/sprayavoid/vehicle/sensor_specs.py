"""Sensor configuration as it appears in a vehicle file (``[sensors]`` table), docs/method.md §4."""

from __future__ import annotations

from pydantic import Field

from ..config import StrictModel


class RadarConfig(StrictModel):
    """Millimetre-wave radar S0 (Table 2): front middle, ±25° × ±10°, 30 m, 10 Hz."""

    position_m: tuple[float, float, float] = Field(
        (0.2, 0.0, 0.0), description="mount point in the body frame (FLU) relative to the drone centre, m"
    )
    half_fov_horizontal_deg: float = Field(25.0, gt=0.0, lt=90.0, description="half horizontal FoV φ_max, deg")
    half_fov_vertical_deg: float = Field(10.0, gt=0.0, lt=90.0, description="half vertical FoV, deg")
    range_m: float = Field(30.0, gt=0.0, le=500.0, description="maximum range, m")
    rate_hz: float = Field(10.0, gt=0.0, le=1000.0, description="scan rate, Hz")
    resolution_deg: float = Field(1.0, gt=0.0, le=10.0, description="ray-casting angular resolution, deg")


class LaserConfig(StrictModel):
    """Single-point lasers S1–S4 at the arm tips (S1 front-left and S3 front-right facing
    forward, S2 back-left facing left, S4 back-right facing right)."""

    range_m: float = Field(5.0, gt=0.0, le=100.0, description="maximum range ('max' reading), m")
    rate_hz: float = Field(10.0, gt=0.0, le=1000.0, description="sampling rate, Hz")


class SensorsConfig(StrictModel):
    """All sensors of a vehicle."""

    radar: RadarConfig = RadarConfig()
    lasers: LaserConfig = LaserConfig()
