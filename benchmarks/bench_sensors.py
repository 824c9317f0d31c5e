"""Benchmark of the radar S0 and lasers S1–S4 on the Segment 3 world (docs/method.md §10).

Usage::

    python benchmarks/bench_sensors.py          # readable line
    python benchmarks/bench_sensors.py --json   # JSON object

Times one call of :meth:`Radar.scan` / :meth:`Lasers.read` (including the Python wrapper and
building the frame messages) after JIT warm-up, from a realistic pose: drone at
(−20, −3, 3) heading east along the first obstacle's spray line, nose 5° down as in cruise.
Reports the median over repeats of the mean per call.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np

from sprayavoid.sensors.laser import Lasers
from sprayavoid.sensors.radar import Radar
from sprayavoid.vehicle.params import default_vehicle
from sprayavoid.world.specs import BoxSpec, CylinderSpec, FieldSpec
from sprayavoid.world.world import World

SEGMENT3 = [
    CylinderSpec(type="cylinder", center_m=(0.0, -3.0), diameter_m=0.2, height_m=6.0, name="1"),
    BoxSpec(type="box", center_m=(10.0, -3.0), length_m=2.0, width_m=2.0, height_m=6.0, name="2"),
    CylinderSpec(type="cylinder", center_m=(-10.0, -9.0), diameter_m=0.75, height_m=6.0, name="3"),
    BoxSpec(type="box", center_m=(15.0, -9.0), length_m=1.0, width_m=0.4, height_m=6.0, yaw_deg=-45.0, name="4"),
]


def _pitch(theta_rad: float) -> np.ndarray:
    """Body → world rotation for heading east and pitch θ (positive: nose down)."""
    c, s = math.cos(theta_rad), math.sin(theta_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _time_per_call(fn, n: int, repeats: int) -> float:
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        samples.append((time.perf_counter() - t0) / n)
    return statistics.median(samples)


def run(n: int = 2000, repeats: int = 7) -> dict[str, float | int | str]:
    vehicle = default_vehicle()
    world = World.from_specs(SEGMENT3, FieldSpec.rectangle(-20.0, 20.0, -12.0, 0.0))
    radar = Radar.from_vehicle(vehicle)
    lasers = Lasers.from_vehicle(vehicle)
    p = np.array([-20.0, -3.0, 3.0])
    R = _pitch(math.radians(5.0))
    frame = radar.scan(world, p, R, 0.0)  # JIT warm-up (or cache load)
    lasers.read(world, p + np.array([19.0, 0.0, 0.0]), R, 0.0)
    radar_s = _time_per_call(lambda: radar.scan(world, p, R, 0.0), n, repeats)
    lasers_s = _time_per_call(lambda: lasers.read(world, p, R, 0.0), n, repeats)
    return {
        "radar_us_per_scan": radar_s * 1e6,
        "lasers_us_per_scan": lasers_s * 1e6,
        "radar_rays": radar.n_rays,
        "radar_targets": len(frame.targets),
        "obstacles": world.n_obstacles,
        "pose": "(-20, -3, 3) heading east, pitch 5 deg nose down",
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print a JSON object")
    ap.add_argument("-n", type=int, default=2000, help="calls per repeat")
    args = ap.parse_args()
    res = run(args.n)
    if args.json:
        print(json.dumps(res))
    else:
        print(
            f"radar: {res['radar_us_per_scan']:.1f} us/scan ({res['radar_rays']} rays, {res['obstacles']} obstacles, "
            f"{res['radar_targets']} targets); lasers: {res['lasers_us_per_scan']:.1f} us/read"
        )


if __name__ == "__main__":
    main()
