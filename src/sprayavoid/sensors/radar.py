"""Millimetre-wave radar S0 (docs/method.md §4, paper Section 2.1.2 and Table 2).

Modelled as ray casting over the field of view: rays on a regular azimuth × elevation grid
(both FoV edges included), fixed in the body frame at the mount point and therefore tilted by
the vehicle's attitude. Only obstacles return (ground clutter is filtered, as agricultural
radars do). The returns are associated per obstacle, as a tracking radar reports targets.

Per obstacle seen, one :class:`~sprayavoid.messages.RadarTarget`:

- d0 = range of the obstacle's nearest return from the radar, m;
- φ = azimuth of that return in the body frame, atan2(y_b, x_b) of the return relative to the
  radar, positive to the left, rad (on the ray grid, φ is the ray's azimuth);
- d_b = d0 sin φ (Eq 20), lateral, positive left; d_c = d0 cos φ (Eq 21), forward;
- the smallest |lateral offset| over all of that obstacle's returns, measured from the
  vehicle's centre line: the lateral coordinate of each return point in the yaw-only heading
  frame relative to the drone centre (docs/method.md §6.2, the threat corridor);
- track id = the obstacle's index in the world.

Grid resolution: a thin obstacle can fall between two rays. At 1° a pole of diameter D is
always seen up to a range of about D / (2 sin 0.5°) ≈ 57 D (11.5 m for the 0.2 m pole);
farther away it is seen only when a ray happens to cross it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..messages import RadarFrame, RadarTarget
from ..vehicle.sensor_specs import RadarConfig
from ..world.world import World
from .faults import SensorFaults
from .kernels import radar_kernel
from .noise import SensorNoise

if TYPE_CHECKING:
    from ..vehicle.params import Vehicle


#: the top estimate of a scan is used only when the vehicle's roll and pitch are within this (sin 2°)
TOP_LEVEL_SIN = math.sin(math.radians(2.0))


def fov_grid(half_fov_deg: float, resolution_deg: float) -> np.ndarray:
    """Angles (deg) from −half to +half, both edges included, spacing ≤ resolution.

    The number of steps is ceil(2 half / resolution), so a resolution that divides the FoV
    (1° for ±25°) gives exactly the integer grid −25, −24, …, 25.
    """
    steps = max(1, math.ceil(2.0 * half_fov_deg / resolution_deg - 1e-9))
    return np.linspace(-half_fov_deg, half_fov_deg, steps + 1)


class Radar:
    """The radar S0 of one vehicle.

    Parameters
    ----------
    config: the vehicle file's ``[sensors.radar]`` table

    The body-frame ray grid is computed once here (azimuth-major: ``n_az × n_el`` rays). The
    object holds the fault memory (:attr:`faults`) used only when noise is enabled.
    """

    def __init__(self, config: RadarConfig | None = None):
        self.config = config if config is not None else RadarConfig()
        az = np.radians(fov_grid(self.config.half_fov_horizontal_deg, self.config.resolution_deg))
        el = np.radians(fov_grid(self.config.half_fov_vertical_deg, self.config.resolution_deg))
        A, E = np.meshgrid(az, el, indexing="ij")
        dirs = np.column_stack(((np.cos(E) * np.cos(A)).ravel(), (np.cos(E) * np.sin(A)).ravel(), np.sin(E).ravel()))
        self.azimuths_rad = az
        self.elevations_rad = el
        self._n_el = int(len(el))
        self._el_step = float(el[1] - el[0]) if len(el) > 1 else 0.0
        self._dirs_b = np.ascontiguousarray(dirs)
        self._dirs_b.setflags(write=False)
        self._az_b = np.ascontiguousarray(np.arctan2(dirs[:, 1], dirs[:, 0]))
        self._mount = np.asarray(self.config.position_m, dtype=np.float64)
        self._range = float(self.config.range_m)
        self._half_fov = math.radians(self.config.half_fov_horizontal_deg)
        self.faults = SensorFaults()
        self._last_scan: tuple[RadarFrame, np.ndarray, bool] | None = None  # (frame, kernel rows, level)

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> Radar:
        """The radar described by a vehicle file."""
        return cls(vehicle.sensors.radar)

    @property
    def ray_directions_body(self) -> np.ndarray:
        """(n_rays, 3) unit ray directions in the body frame (read-only)."""
        return self._dirs_b

    @property
    def n_rays(self) -> int:
        return int(self._dirs_b.shape[0])

    @property
    def period_s(self) -> float:
        """Time between scans, 1 / rate, s."""
        return 1.0 / self.config.rate_hz

    def kernel_rows(self, frame: RadarFrame | None) -> tuple[np.ndarray, bool] | None:
        """The compiled scan's rows of ``frame`` (:func:`~sprayavoid.sensors.kernels.radar_kernel`'s
        layout, one per target in the frame's order) and whether their top bounds hold (the vehicle
        nearly level), when ``frame`` is this radar's last scan as the kernel made it; None for any
        other frame (one the noise and faults changed, or an older one)."""
        last = self._last_scan
        return (last[1], last[2]) if last is not None and frame is last[0] else None

    def mount_world(self, position_m: Sequence[float], R_wb: np.ndarray) -> np.ndarray:
        """World position of the radar for a drone centre and attitude, m."""
        return np.asarray(position_m, dtype=np.float64) + np.asarray(R_wb, dtype=np.float64) @ self._mount

    def scan(
        self,
        world: World,
        position_m: Sequence[float] | np.ndarray,
        R_wb: np.ndarray,
        t_s: float,
        rng: np.random.Generator | None = None,
        noise: SensorNoise | None = None,
        heading_yaw_rad: float | None = None,
    ) -> RadarFrame:
        """One scan.

        Parameters
        ----------
        world: the obstacles
        position_m: drone centre (3,), world ENU, m
        R_wb: (3, 3) rotation body (FLU) → world
        t_s: time stamp of the frame, s
        rng, noise: optional noise and faults (:mod:`sprayavoid.sensors.faults`); nothing is
            drawn when ``noise`` is None or not enabled
        heading_yaw_rad: heading ψ defining the vehicle's centre line for
            ``min_abs_lateral_m``; default: the yaw of body x, atan2(R[1,0], R[0,0])

        Returns
        -------
        A :class:`RadarFrame` whose targets are sorted by range, nearest first.
        """
        p = np.ascontiguousarray(position_m, dtype=np.float64)  # one compiled signature
        R = np.ascontiguousarray(R_wb, dtype=np.float64)
        if p.shape != (3,) or R.shape != (3, 3):
            raise ValueError(f"position_m must be (3,) and R_wb (3, 3), got {p.shape} and {R.shape}")
        psi = math.atan2(R[1, 0], R[0, 0]) if heading_yaw_rad is None else heading_yaw_rad
        obs, edges = world.packed
        rows = radar_kernel(
            self._dirs_b, self._az_b, R, p, self._mount, math.cos(psi), math.sin(psi), self._range, obs, edges,
            self._n_el, self._el_step,
        )
        # The top bound holds only when the rays of one azimuth column stay in one vertical plane
        # (the vehicle nearly level): tilted, the ray above a thin obstacle's highest return can
        # pass beside it instead of over it. Otherwise this scan says nothing about the top.
        level = abs(R[2, 0]) <= TOP_LEVEL_SIN and abs(R[2, 1]) <= TOP_LEVEL_SIN
        targets = tuple(
            RadarTarget(
                r[1], r[2], r[1] * math.sin(r[2]), r[1] * math.cos(r[2]), r[3], int(r[0]),
                ((r[4], r[5]), (r[6], r[7]), (r[8], r[9]), (r[10], r[11])), r[12] if level else math.inf,
                max(r[4], r[6], r[8], r[10]),
            )
            for r in rows.tolist()
        )
        frame = RadarFrame(t_s, targets)
        self._last_scan = (frame, rows, level)
        if noise is None:
            return frame
        return self.faults.radar(frame, noise, rng, half_fov_rad=self._half_fov, range_m=self._range)
