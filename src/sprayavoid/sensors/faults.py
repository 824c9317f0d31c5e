"""Sensor noise and faults (docs/method.md §4), applied to noiseless frames: the behaviour of
:class:`~sprayavoid.sensors.noise.SensorNoise`.

Everything random is drawn from a ``numpy.random.Generator`` passed in by the caller (never
the global ``np.random``), in a fixed order, so the same seed gives the same readings. When
the noise model is ``None`` or not enabled nothing is drawn and frames pass unchanged.

Per frame, in this order:

1. **stuck**: while a sensor is frozen it repeats its last delivered frame (values and
   validity; the time stamp is the current one). Otherwise, with probability ``stuck_prob``
   it freezes now for ``stuck_duration_s`` and repeats its last frame (or, on its first
   frame, delivers and then repeats that one).
2. **dropout**: with probability ``dropout_prob`` the frame carries no data, ``valid=False``
   (radar: no targets; lasers: all read max).
3. **Gaussian noise**: radar range σ and azimuth σ per target (d_b, d_c recomputed by
   Eqs 20–21, range clipped to [0, range], azimuth to the FoV); laser range σ on readings
   that have a return (clipped to [0, max]; a laser without a return keeps reading max).
4. **false return**: with probability ``false_return_prob`` a spurious radar target at a
   uniform range in (0, range] and azimuth in the FoV (track id −1), or one laser (chosen
   uniformly) reads a false short return uniform in [0, max).

Draws happen only for the parts whose rate or σ is non-zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..messages import LaserFrame, RadarFrame, RadarTarget
from .noise import SensorNoise


def _active(noise: SensorNoise | None, rng: np.random.Generator | None) -> bool:
    if noise is None or not noise.enabled:
        return False
    if rng is None:
        raise ValueError("sensor noise is enabled but no numpy.random.Generator was given (rng=None)")
    return True


@dataclass
class SensorFaults:
    """Fault memory of one sensor: its last delivered frame and until when it stays frozen.

    Each :class:`~sprayavoid.sensors.radar.Radar` and :class:`~sprayavoid.sensors.laser.Lasers`
    owns one; call :meth:`reset` between runs.
    """

    last_frame: RadarFrame | LaserFrame | None = None
    stuck_until_s: float = -math.inf

    def reset(self) -> None:
        self.last_frame = None
        self.stuck_until_s = -math.inf

    def _stuck(self, t_s: float, noise: SensorNoise, rng: np.random.Generator) -> bool:
        """True when the sensor is (or just became) frozen and a last frame exists to repeat."""
        if t_s < self.stuck_until_s and self.last_frame is not None:
            return True
        if noise.stuck_prob > 0.0 and rng.random() < noise.stuck_prob:
            self.stuck_until_s = t_s + noise.stuck_duration_s
            return self.last_frame is not None
        return False

    def radar(
        self,
        frame: RadarFrame,
        noise: SensorNoise | None,
        rng: np.random.Generator | None,
        *,
        half_fov_rad: float,
        range_m: float,
    ) -> RadarFrame:
        """Apply noise and faults to a noiseless radar frame (see the module docstring)."""
        if not _active(noise, rng):
            return frame
        assert noise is not None and rng is not None
        if self._stuck(frame.t_s, noise, rng):
            return replace(self.last_frame, t_s=frame.t_s)  # type: ignore[type-var]
        out = _radar_noise(frame, noise, rng, half_fov_rad, range_m)
        self.last_frame = out
        return out

    def lasers(self, frame: LaserFrame, noise: SensorNoise | None, rng: np.random.Generator | None) -> LaserFrame:
        """Apply noise and faults to a noiseless laser frame (see the module docstring)."""
        if not _active(noise, rng):
            return frame
        assert noise is not None and rng is not None
        if self._stuck(frame.t_s, noise, rng):
            return replace(self.last_frame, t_s=frame.t_s)  # type: ignore[type-var]
        out = _laser_noise(frame, noise, rng)
        self.last_frame = out
        return out


def _target(range_m: float, azimuth_rad: float, min_abs_lateral_m: float, track_id: int) -> RadarTarget:
    return RadarTarget(
        range_m=range_m,
        azimuth_rad=azimuth_rad,
        lateral_m=range_m * math.sin(azimuth_rad),
        forward_m=range_m * math.cos(azimuth_rad),
        min_abs_lateral_m=min_abs_lateral_m,
        track_id=track_id,
    )


def _radar_noise(
    frame: RadarFrame, noise: SensorNoise, rng: np.random.Generator, half_fov_rad: float, range_m: float
) -> RadarFrame:
    if noise.dropout_prob > 0.0 and rng.random() < noise.dropout_prob:
        return RadarFrame(t_s=frame.t_s, targets=(), valid=False)
    targets = list(frame.targets)
    n = len(targets)
    if n and (noise.radar_range_sigma_m > 0.0 or noise.radar_azimuth_sigma_deg > 0.0):
        dr = rng.normal(0.0, noise.radar_range_sigma_m, n) if noise.radar_range_sigma_m > 0.0 else np.zeros(n)
        sa = math.radians(noise.radar_azimuth_sigma_deg)
        da = rng.normal(0.0, sa, n) if sa > 0.0 else np.zeros(n)
        noisy = []
        for tg, e_r, e_a in zip(targets, dr.tolist(), da.tolist(), strict=True):
            r = min(range_m, max(0.0, tg.range_m + e_r))
            az = min(half_fov_rad, max(-half_fov_rad, tg.azimuth_rad + e_a))
            # the obstacle's other returns shift with its nearest return's lateral error
            shift = abs(r * math.sin(az)) - abs(tg.lateral_m)
            out = _target(r, az, max(0.0, tg.min_abs_lateral_m + shift), tg.track_id)
            if tg.outline_m:
                # the outline moves with the nearest return's error (forward, lateral)
                df, dl = out.forward_m - tg.forward_m, out.lateral_m - tg.lateral_m
                outline = tuple((f + df, lat + dl) for f, lat in tg.outline_m)
                out = replace(out, outline_m=outline, top_m=tg.top_m, far_forward_m=max(f for f, _ in outline))
            noisy.append(out)
        targets = noisy
    if noise.false_return_prob > 0.0 and rng.random() < noise.false_return_prob:
        r = float(range_m * (1.0 - rng.random()))  # (0, range]
        az = float(rng.uniform(-half_fov_rad, half_fov_rad))
        fake = _target(r, az, abs(r * math.sin(az)), -1)
        # a spurious return looks like a point target at the radar's range and azimuth
        targets.append(replace(fake, outline_m=((fake.forward_m, fake.lateral_m),) * 4, far_forward_m=fake.forward_m))
    targets.sort(key=lambda tg: tg.range_m)
    return RadarFrame(t_s=frame.t_s, targets=tuple(targets), valid=frame.valid)


def _laser_noise(frame: LaserFrame, noise: SensorNoise, rng: np.random.Generator) -> LaserFrame:
    mx = frame.max_range_m
    if noise.dropout_prob > 0.0 and rng.random() < noise.dropout_prob:
        return LaserFrame(frame.t_s, mx, mx, mx, mx, mx, valid=False)
    d = [frame.d1_m, frame.d2_m, frame.d3_m, frame.d4_m]
    if noise.laser_range_sigma_m > 0.0:
        e = rng.normal(0.0, noise.laser_range_sigma_m, 4).tolist()
        d = [x if x >= mx else min(mx, max(0.0, x + ex)) for x, ex in zip(d, e, strict=True)]
    if noise.false_return_prob > 0.0 and rng.random() < noise.false_return_prob:
        which = int(rng.integers(4))
        d[which] = float(rng.uniform(0.0, mx))
    return LaserFrame(frame.t_s, d[0], d[1], d[2], d[3], mx, valid=frame.valid)
