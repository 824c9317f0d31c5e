"""Threat corridor (docs/method.md §6.2): which radar targets the avoidance machine reacts to.

A target is a threat iff it is ahead (d_c = forward_m > 0) and reaches into the avoid
region: its smallest |lateral offset| over all of its returns is below the corridor half width
(default d_s). Using only the nearest return's d_b would miss a tilted box whose near face is
outside the corridor but whose corner is inside. Targets with non-finite readings are no data.
"""

from __future__ import annotations

import math

from ..messages import RadarFrame, RadarTarget

_isfinite = math.isfinite


def is_usable(target: RadarTarget) -> bool:
    """True when all of the target's readings are finite numbers (NaN/inf readings are no data)."""
    return (
        _isfinite(target.range_m)
        and _isfinite(target.lateral_m)
        and _isfinite(target.forward_m)
        and _isfinite(target.min_abs_lateral_m)
        and target.range_m >= 0.0
    )


def in_corridor(target: RadarTarget, half_width_m: float) -> bool:
    """For a usable target: ahead (d_c > 0) and reaching into |y| < ``half_width_m``."""
    return target.forward_m > 0.0 and abs(target.min_abs_lateral_m) < half_width_m


def is_threat(target: RadarTarget, half_width_m: float) -> bool:
    """True when ``target`` is usable, ahead and reaches into the corridor |y| < ``half_width_m``."""
    return is_usable(target) and in_corridor(target, half_width_m)


def threats(frame: RadarFrame, half_width_m: float) -> tuple[RadarTarget, ...]:
    """The threats of a valid scan (none for an invalid one), in the radar's order."""
    if not frame.valid:
        return ()
    return tuple(tg for tg in frame.targets if is_threat(tg, half_width_m))


def nearest_threat(frame: RadarFrame, half_width_m: float) -> RadarTarget | None:
    """The threat with the smallest range d0, or None. Its d0 and d_b drive q0–q2."""
    best: RadarTarget | None = None
    if not frame.valid:
        return None
    for tg in frame.targets:
        if is_threat(tg, half_width_m) and (best is None or tg.range_m < best.range_m):
            best = tg
    return best
