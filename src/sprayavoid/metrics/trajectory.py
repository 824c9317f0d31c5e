"""The flown trajectory as the metrics read it: time series arrays in SI units."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
