"""Benchmark of system identification: the default 49-test drift grid on all cores.

Prints ``grid_wall_s`` (wall time of :func:`sprayavoid.sysid.identify.run_grid` on the default
7 speeds × 7 levels grid, including process-pool start-up and worker warm-up — what a user
waits for), ``tests``, ``per_test_ms`` (grid_wall_s / tests), ``workers``, ``serial_per_test_ms``
(one warm process, no pool: the cost of one drift test itself), ``sim_seconds_per_test`` and
``fresh_process_wall_s`` (a new Python process that imports sprayavoid, loads the cached compiled
loop and runs the grid: what ``sprayavoid sysid`` costs before writing files).
Target (issue 6): grid_wall_s < 20 s.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

from sprayavoid.sysid.drift import drift_test
from sprayavoid.sysid.identify import DEFAULT_LEVELS, DEFAULT_SPEEDS_MPS, run_grid
from sprayavoid.vehicle.params import default_vehicle

_FRESH = (
    "import time; t0 = time.perf_counter(); "
    "from sprayavoid.sysid.identify import DEFAULT_LEVELS, DEFAULT_SPEEDS_MPS, run_grid; "
    "from sprayavoid.vehicle.params import default_vehicle; "
    "run_grid(default_vehicle(), DEFAULT_SPEEDS_MPS, DEFAULT_LEVELS, workers={w}); "
    "print(time.perf_counter() - t0)"
)


def fresh_process(workers: int) -> float:
    """Wall time of import + warm-up + grid in a new interpreter, s."""
    out = subprocess.run([sys.executable, "-c", _FRESH.format(w=workers)], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--repeats", type=int, default=3, help="grid runs; the best is reported")
    args = ap.parse_args()
    vehicle = default_vehicle()
    workers = args.workers or os.cpu_count() or 1
    n = len(DEFAULT_SPEEDS_MPS) * len(DEFAULT_LEVELS)

    best = float("inf")
    for _ in range(max(1, args.repeats)):
        t0 = time.perf_counter()
        res = run_grid(vehicle, DEFAULT_SPEEDS_MPS, DEFAULT_LEVELS, workers=workers)
        best = min(best, time.perf_counter() - t0)
    assert len(res) == n

    drift_test(vehicle, 0.0, 0.5)  # JIT/cache warm-up of this process
    t0 = time.perf_counter()
    serial = [drift_test(vehicle, lv, sp) for lv in DEFAULT_LEVELS for sp in DEFAULT_SPEEDS_MPS]
    serial_wall = time.perf_counter() - t0
    sim_s = sum(r.settle_time_s + r.stop_time_s + 1.0 for r in serial) / n  # settle + stop + 1 s observed after

    out = {
        "grid_wall_s": round(best, 3),
        "tests": n,
        "per_test_ms": round(1e3 * best / n, 2),
        "workers": workers,
        "serial_per_test_ms": round(1e3 * serial_wall / n, 2),
        "sim_seconds_per_test": round(sim_s, 2),
        "fresh_process_wall_s": round(fresh_process(workers), 3),
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for k, v in out.items():
            print(f"{k:>22}: {v}")


if __name__ == "__main__":
    main()
