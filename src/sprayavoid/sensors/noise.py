"""Optional sensor noise and faults (docs/method.md §4), off by default and for paper reproduction.

The ``[sensor_noise]`` table of a scenario. All randomness comes from a seeded
``numpy.random.Generator`` passed in by the caller: same seed → same readings.
"""

from __future__ import annotations

from pydantic import Field

from ..config import StrictModel


class SensorNoise(StrictModel):
    """Noise and fault rates of the radar and lasers."""

    radar_range_sigma_m: float = Field(0.0, ge=0.0, le=10.0, description="radar range noise σ, m")
    radar_azimuth_sigma_deg: float = Field(0.0, ge=0.0, le=30.0, description="radar azimuth noise σ, deg")
    laser_range_sigma_m: float = Field(0.0, ge=0.0, le=5.0, description="laser range noise σ, m")
    dropout_prob: float = Field(0.0, ge=0.0, le=1.0, description="probability a scan delivers no data")
    false_return_prob: float = Field(0.0, ge=0.0, le=1.0, description="probability of a spurious target/return per scan")
    stuck_prob: float = Field(0.0, ge=0.0, le=1.0, description="probability per scan that a sensor freezes")
    stuck_duration_s: float = Field(1.0, ge=0.0, le=60.0, description="how long a frozen sensor repeats its last reading, s")

    @property
    def enabled(self) -> bool:
        return any(
            v > 0.0
            for k, v in self.model_dump().items()
            if k != "stuck_duration_s"
        )
