"""Benchmark of the heaviest paper mission (Segment 3, 2 m path gap, 100 % liquid, ≈ 280–390 s of
flight): closed loop with sensors and avoidance, then the metrics.

Prints ``sim_seconds``, ``wall_seconds`` (loop + metrics, after JIT warm-up, best of N),
``rtf`` and the share of wall time in physics, sensing, avoidance, metrics and the rest of the
loop. Target (issue 5): rtf ≥ 1000 on one core.
"""

from __future__ import annotations

import argparse
import json
import time

from sprayavoid.app.run import run_scenario
from sprayavoid.mission.scenario import load_scenario, shipped_scenario_path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default="paper/segment3_gap2")
    ap.add_argument("--liquid", type=float, default=1.0)
    args = ap.parse_args()
    scenario = load_scenario(shipped_scenario_path(args.scenario), liquid=args.liquid)
    run_scenario(scenario)  # JIT warm-up
    best = None
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        outcome = run_scenario(scenario)
        wall = time.perf_counter() - t0
        if best is None or wall < best[0]:
            best = (wall, outcome)
    wall, outcome = best
    r = outcome.result
    loop = r.wall_time_s
    parts = dict(r.timing_s)
    parts["loop_other"] = loop - sum(parts.values())
    parts["metrics"] = wall - loop
    out = {
        "scenario": args.scenario,
        "liquid_level": args.liquid,
        "status": r.status,
        "sim_seconds": r.sim_time_s,
        "wall_seconds": wall,
        "rtf": r.sim_time_s / wall,
        "share": {k: v / wall for k, v in parts.items()},
        "seconds": parts,
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        shares = ", ".join(f"{k} {100 * v:.0f} %" for k, v in out["share"].items())
        print(f"{args.scenario} at {args.liquid:.0%}: {out['sim_seconds']:.1f} s simulated in {wall:.3f} s "
              f"(rtf {out['rtf']:.0f}); {shares}")


if __name__ == "__main__":
    main()
