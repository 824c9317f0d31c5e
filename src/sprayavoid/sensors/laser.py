"""Single-point lasers S1–S4 at the arm tips (docs/method.md §4, paper Fig. 5 and Table 2).

With arm length l = l_DA and arm angle α (X configuration), body frame FLU:

====  ============================  =========  ====================
name  mount point (body), m         faces      paper
====  ============================  =========  ====================
S1    (+l cos α, +l sin α, 0)       +x front   front-left arm
S2    (−l cos α, +l sin α, 0)       +y left    back-left arm
S3    (+l cos α, −l sin α, 0)       +x front   front-right arm
S4    (−l cos α, −l sin α, 0)       −y right   back-right arm
====  ============================  =========  ====================

A reading is the distance to the first obstacle hit along the beam; a laser with no return
within range reads exactly its maximum range ("max"). The beams tilt with the vehicle. The
ground is not an obstacle; a laser whose mount point is inside an obstacle reads 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..messages import LaserFrame
from ..vehicle.sensor_specs import LaserConfig
from ..world.world import World
from .faults import SensorFaults
from .kernels import laser_kernel
from .noise import SensorNoise

if TYPE_CHECKING:
    from ..vehicle.params import Vehicle


def laser_mounts(arm_length_m: float, arm_angle_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """(positions (4, 3), unit directions (4, 3)) of S1, S2, S3, S4 in the body frame."""
    lx = arm_length_m * math.cos(arm_angle_rad)
    ly = arm_length_m * math.sin(arm_angle_rad)
    pos = np.array([[lx, ly, 0.0], [-lx, ly, 0.0], [lx, -ly, 0.0], [-lx, -ly, 0.0]])
    dirs = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    return pos, dirs


class Lasers:
    """The four lasers S1–S4 of one vehicle.

    Parameters
    ----------
    config: the vehicle file's ``[sensors.lasers]`` table
    arm_length_m: l_DA, m
    arm_angle_rad: α, rad (π/4 for an X quadrotor)
    """

    def __init__(self, config: LaserConfig | None, arm_length_m: float, arm_angle_rad: float):
        self.config = config if config is not None else LaserConfig()
        if not arm_length_m > 0.0:
            raise ValueError(f"arm_length_m must be > 0, got {arm_length_m}")
        pos, dirs = laser_mounts(arm_length_m, arm_angle_rad)
        pos.setflags(write=False)
        dirs.setflags(write=False)
        self.positions_body_m = pos
        self.directions_body = dirs
        self._range = float(self.config.range_m)
        self._dist = np.empty(len(pos))  # the kernel's readings, one per laser, m
        self.faults = SensorFaults()

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> Lasers:
        """The lasers of a vehicle file (its arm length and angle, its ``[sensors.lasers]``)."""
        return cls(vehicle.sensors.lasers, vehicle.frame.arm_length_m, vehicle.arm_angle_rad)

    @property
    def max_range_m(self) -> float:
        return self._range

    @property
    def period_s(self) -> float:
        """Time between readings, 1 / rate, s."""
        return 1.0 / self.config.rate_hz

    def read(
        self,
        world: World,
        position_m: Sequence[float] | np.ndarray,
        R_wb: np.ndarray,
        t_s: float,
        rng: np.random.Generator | None = None,
        noise: SensorNoise | None = None,
    ) -> LaserFrame:
        """Read all four lasers.

        Parameters
        ----------
        world: the obstacles
        position_m: drone centre (3,), world ENU, m
        R_wb: (3, 3) rotation body (FLU) → world
        t_s: time stamp, s
        rng, noise: optional noise and faults (:mod:`sprayavoid.sensors.faults`)
        """
        p = np.ascontiguousarray(position_m, dtype=np.float64)  # one compiled signature
        R = np.ascontiguousarray(R_wb, dtype=np.float64)
        if p.shape != (3,) or R.shape != (3, 3):
            raise ValueError(f"position_m must be (3,) and R_wb (3, 3), got {p.shape} and {R.shape}")
        obs, edges = world.packed
        dist = self._dist
        laser_kernel(self.positions_body_m, self.directions_body, R, p, self._range, obs, edges, dist)
        d1, d2, d3, d4 = dist.tolist()
        frame = LaserFrame(t_s, d1, d2, d3, d4, self._range)
        if noise is None:
            return frame
        return self.faults.lasers(frame, noise, rng)
