"""The flown trajectory as the metrics read it: time series arrays in SI units."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mission.waypoints import Mission


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A flown trajectory, one row per sample (typically the dense 1 kHz log, or a decimated copy).

    Attributes
    ----------
    t: (N,) time from takeoff start, s, non-decreasing
    pos: (N, 3) vehicle centre in the world frame (ENU), m
    euler: (N, 3) roll, pitch, yaw, rad (Z-Y-X convention: R = Rz(yaw) Ry(pitch) Rx(roll),
        body FLU → world ENU)
    spraying: (N,) sprayer on
    leg: (N,) leg index k (waypoint k → k+1), 0 during the takeoff climb and hold; values
        outside 1 … N_wp−2 (e.g. −1 after completion) belong to no leg
    """

    t: np.ndarray
    pos: np.ndarray
    euler: np.ndarray
    spraying: np.ndarray
    leg: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float).reshape(-1)
        n = t.shape[0]
        pos = np.asarray(self.pos, dtype=float)
        euler = np.asarray(self.euler, dtype=float)
        spraying = np.asarray(self.spraying, dtype=bool).reshape(-1)
        leg = np.asarray(self.leg).reshape(-1)
        if n == 0:
            raise ValueError("a trajectory needs at least one sample")
        if pos.shape != (n, 3) or euler.shape != (n, 3):
            raise ValueError(f"pos and euler must be ({n}, 3), got {pos.shape} and {euler.shape}")
        if spraying.shape != (n,) or leg.shape != (n,):
            raise ValueError(f"spraying and leg must be ({n},), got {spraying.shape} and {leg.shape}")
        if not np.issubdtype(leg.dtype, np.integer):
            if not np.all(np.isfinite(leg)) or np.any(leg != np.round(leg)):
                raise ValueError("leg must hold integer leg indices")
            leg = leg.astype(np.int64)
        if n > 1 and np.any(np.diff(t) < 0.0):
            raise ValueError("t must be non-decreasing")
        for name, arr in (("t", t), ("pos", pos), ("euler", euler), ("spraying", spraying), ("leg", leg)):
            object.__setattr__(self, name, _ro(arr))

    @classmethod
    def from_columns(
        cls,
        t: np.ndarray,
        x: np.ndarray,
        y: np.ndarray,
        z: np.ndarray,
        roll: np.ndarray,
        pitch: np.ndarray,
        yaw: np.ndarray,
        spraying: np.ndarray,
        leg: np.ndarray,
    ) -> Trajectory:
        """Build from separate columns (angles in rad)."""
        return cls(
            t=t,
            pos=np.column_stack((x, y, z)),
            euler=np.column_stack((roll, pitch, yaw)),
            spraying=spraying,
            leg=leg,
        )

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def xy(self) -> np.ndarray:
        return self.pos[:, :2]

    def until(self, t_end_s: float) -> Trajectory:
        """The samples with ``t ≤ t_end_s``."""
        n = int(np.searchsorted(self.t, t_end_s, side="right"))
        n = max(n, 1)
        return Trajectory(self.t[:n], self.pos[:n], self.euler[:n], self.spraying[:n], self.leg[:n])


def ideal_trajectory(mission: Mission, rate_hz: float = 1000.0, climb_speed_mps: float = 1.0) -> Trajectory:
    """The trajectory of a perfect flight: climb at ``climb_speed_mps``, hold, then every leg at
    exactly v_D on the line, with level attitude and heading along the leg, sampled at ``rate_hz``
    (waypoints included exactly). Sprayer on along the legs. A reference for the metrics: it
    has 100 % coverage, zero z fall and cross-track, and its length is the ideal length.
    """
    if not (rate_hz > 0.0 and climb_speed_mps > 0.0):
        raise ValueError("rate_hz and climb_speed_mps must be > 0")
    wp = mission.waypoints
    ts: list[np.ndarray] = []
    ps: list[np.ndarray] = []
    yaws: list[np.ndarray] = []
    sprays: list[np.ndarray] = []
    legs: list[np.ndarray] = []
    t0 = 0.0

    def add(a: np.ndarray, b: np.ndarray, speed: float, leg: int, spray: bool, yaw: float, first: bool) -> float:
        dist = float(np.linalg.norm(b - a))
        duration = dist / speed
        n = max(1, int(np.ceil(duration * rate_hz)))
        s = np.linspace(0.0, 1.0, n + 1)
        if not first:
            s = s[1:]
        ts.append(t0 + s * duration)
        ps.append(a + s[:, None] * (b - a))
        yaws.append(np.full(len(s), yaw))
        sprays.append(np.full(len(s), spray))
        legs.append(np.full(len(s), leg))
        return t0 + duration

    first_yaw = mission.legs[0].heading_rad if mission.legs else 0.0
    t0 = add(wp[0], wp[1], climb_speed_mps, 0, False, first_yaw, True)
    n_hold = int(np.ceil(mission.takeoff_hold_s * rate_hz))
    if n_hold:
        s = np.arange(1, n_hold + 1) / n_hold
        ts.append(t0 + s * mission.takeoff_hold_s)
        ps.append(np.repeat(wp[1][None, :], n_hold, axis=0))
        yaws.append(np.full(n_hold, first_yaw))
        sprays.append(np.zeros(n_hold, dtype=bool))
        legs.append(np.zeros(n_hold, dtype=int))
        t0 += mission.takeoff_hold_s
    for leg in mission.legs:
        t0 = add(np.asarray(leg.start), np.asarray(leg.end), mission.speed_mps, leg.index, True, leg.heading_rad, leg.index == 1)
    yaw = np.concatenate(yaws)
    return Trajectory(
        t=np.concatenate(ts),
        pos=np.concatenate(ps),
        euler=np.column_stack((np.zeros_like(yaw), np.zeros_like(yaw), yaw)),
        spraying=np.concatenate(sprays),
        leg=np.concatenate(legs),
    )
