"""Benchmark of the 1 kHz closed loop (dynamics + low-level control + guidance), single core.

Prints ``physics_ns_per_step`` (closed loop, after JIT warm-up), ``reference_ns_per_step``
(the plain-Python reference dynamics step), ``sim_seconds``, ``wall_seconds`` and ``rtf``.
Target (issue 2): physics_ns_per_step ≤ 300 ns.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sprayavoid.control.guidance import MODE_VELOCITY
from sprayavoid.sim.flight import Flight
from sprayavoid.vehicle.dynamics import plant_params
from sprayavoid.vehicle.params import default_vehicle
from sprayavoid.vehicle.reference import reference_step


def closed_loop(sim_seconds: float, repeats: int) -> tuple[float, float]:
    """Best wall time of a velocity-step flight of ``sim_seconds`` (s), and steps per run."""
    vehicle = default_vehicle()
    wp = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, 3.0], [5000.0, 0.0, 3.0]])
    best = float("inf")
    steps = 0
    for r in range(repeats + 1):
        f = Flight(vehicle, 0.1, wp, 3.5, max_time_s=sim_seconds + 1)
        f.start_track(1)
        f.mode = MODE_VELOCITY
        f.cmd[:] = (3.5, 0.5)
        t0 = time.perf_counter()
        f.advance(sim_seconds)
        wall = time.perf_counter() - t0
        steps = f.step
        if r > 0:  # run 0 is the JIT warm-up
            best = min(best, wall)
    return best, steps


def reference(n: int) -> float:
    vehicle = default_vehicle()
    p = plant_params(vehicle, 0.1)
    rng = np.random.default_rng(0)
    x = np.zeros(17)
    x[6] = 1.0
    x[13:] = 55.0
    u = rng.uniform(50, 60, 4)
    t0 = time.perf_counter()
    for _ in range(n):
        x = reference_step(x, u, p, 1e-3)
    return (time.perf_counter() - t0) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    wall, steps = closed_loop(args.seconds, args.repeats)
    ref = reference(2000)
    out = {
        "physics_ns_per_step": wall / steps * 1e9,
        "reference_ns_per_step": ref * 1e9,
        "sim_seconds": args.seconds,
        "wall_seconds": wall,
        "rtf": args.seconds / wall,
        "speedup_vs_reference": ref / (wall / steps),
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(
            f"closed loop {out['physics_ns_per_step']:.0f} ns/step (rtf {out['rtf']:.0f}); "
            f"reference dynamics {out['reference_ns_per_step'] / 1000:.1f} µs/step"
        )


if __name__ == "__main__":
    main()
