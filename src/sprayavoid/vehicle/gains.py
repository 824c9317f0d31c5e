"""Controller gains as they appear in a vehicle file (``[control]`` table).

One fixed set for all liquid levels (docs/method.md §3). Rate-loop gains are in angular-acceleration
units (rad/s² per rad/s), turned into torque with the inertia the vehicle knows from its tank
level, so the same numbers give the same closed-loop bandwidth whatever the load.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ..config import StrictModel


class ControlGains(StrictModel):
    """Gains of every stage of the cascade, SI units."""

    # velocity stage (world horizontal), acceleration per velocity error
    vel_kp: float = Field(2.0, gt=0.0, le=20.0, description="horizontal velocity P gain, 1/s")
    vel_ki: float = Field(0.05, ge=0.0, le=20.0, description="horizontal velocity I gain, 1/s²")
    vel_int_limit_mps2: float = Field(0.5, ge=0.0, le=20.0, description="integrator clamp, m/s²")
    # altitude stage
    alt_kp: float = Field(1.2, gt=0.0, le=20.0, description="altitude P gain (→ climb rate), 1/s")
    climb_rate_max_mps: float = Field(2.0, gt=0.0, le=20.0, description="climb/descent rate limit, m/s")
    vz_kp: float = Field(4.0, gt=0.0, le=50.0, description="vertical velocity P gain, 1/s")
    vz_ki: float = Field(2.0, ge=0.0, le=50.0, description="vertical velocity I gain, 1/s²")
    vz_int_limit_mps2: float = Field(3.0, ge=0.0, le=20.0, description="vertical integrator clamp, m/s²")
    # attitude stage (quaternion error → body-rate demand)
    att_kp: tuple[float, float, float] = Field(
        (4.0, 4.0, 2.0), description="attitude P gains roll, pitch, yaw, 1/s"
    )
    rate_max_dps: tuple[float, float, float] = Field(
        (120.0, 120.0, 60.0), description="body-rate demand limits, deg/s"
    )
    # rate stage, angular acceleration per rate error
    rate_kp: tuple[float, float, float] = Field(
        (12.0, 12.0, 6.0), description="body-rate P gains, 1/s"
    )
    rate_ki: tuple[float, float, float] = Field(
        (4.0, 4.0, 2.0), description="body-rate I gains, 1/s²"
    )
    rate_int_limit_radps2: float = Field(5.0, ge=0.0, le=100.0, description="rate integrator clamp, rad/s²")

    def as_array(self) -> np.ndarray:
        """Pack the gains into the flat float64 array the compiled loop reads (see ``GAIN_*``)."""
        g = np.empty(N_GAINS)
        g[G_VEL_KP] = self.vel_kp
        g[G_VEL_KI] = self.vel_ki
        g[G_VEL_ILIM] = self.vel_int_limit_mps2
        g[G_ALT_KP] = self.alt_kp
        g[G_CLIMB_MAX] = self.climb_rate_max_mps
        g[G_VZ_KP] = self.vz_kp
        g[G_VZ_KI] = self.vz_ki
        g[G_VZ_ILIM] = self.vz_int_limit_mps2
        g[G_ATT_KP : G_ATT_KP + 3] = self.att_kp
        g[G_RATE_MAX : G_RATE_MAX + 3] = np.radians(self.rate_max_dps)
        g[G_RATE_KP : G_RATE_KP + 3] = self.rate_kp
        g[G_RATE_KI : G_RATE_KI + 3] = self.rate_ki
        g[G_RATE_ILIM] = self.rate_int_limit_radps2
        return g


# Layout of the packed gain array read by the compiled controller.
G_VEL_KP = 0
G_VEL_KI = 1
G_VEL_ILIM = 2
G_ALT_KP = 3
G_CLIMB_MAX = 4
G_VZ_KP = 5
G_VZ_KI = 6
G_VZ_ILIM = 7
G_ATT_KP = 8  # 3 values
G_RATE_MAX = 11  # 3 values, rad/s
G_RATE_KP = 14  # 3 values
G_RATE_KI = 17  # 3 values
G_RATE_ILIM = 20
N_GAINS = 21
