"""Where a 10 Hz tick of the closed loop goes, on campaign fields (the safety campaign's time).

Flies a few of the safety campaign's random fields (``experiments.campaign.SPARSE`` and
``CLUSTERS`` options, fixed seed) at P_LQ 0.1 and 1.0 with a timer around each part of
:class:`~sprayavoid.sim.loop.Simulator`'s tick — sensing (radar, lasers), the obstacle memory's
updates and views, the shield's rows, the avoidance machine, the log, the checks and the compiled
flight — and prints the microseconds per tick of each (inclusive; the timers add ≈ 0.3 µs a call,
so the parts are a little high). This is the map of what a faster per-tick pipeline must take on
(docs/campaign.md, session 11): figures, no targets. ``--repeats N`` flies the missions N times
and prints each part's smallest figure over the repeats (the least disturbed: on a shared VM
whose speed swings by 10–25 % between minutes, a single pass cannot resolve a change of a few
per cent).

    python benchmarks/bench_tick.py [--fields 3] [--repeats 1] [--json]
"""

from __future__ import annotations

import argparse
import functools
import json
import tempfile
import time
from collections import Counter
from pathlib import Path

from sprayavoid.app.run import run_scenario
from sprayavoid.avoidance import memory, memory_views
from sprayavoid.experiments.campaign import CLUSTERS, SPARSE
from sprayavoid.mission.fields import field_toml
from sprayavoid.mission.scenario import load_scenario
from sprayavoid.sensors import laser, radar
from sprayavoid.sim import flight, join_phase, loop, patch_phase, policy

#: (owner, method, label) of the parts timed
PARTS = (
    (loop.Simulator, "step", "tick"),
    (loop.Simulator, "_sense", "sense (1-3)"),
    (radar.Radar, "scan", "  radar scan"),
    (laser.Lasers, "read", "  laser read"),
    (memory.ObstacleMemory, "update_radar", "  memory: radar update"),
    (memory.ObstacleMemory, "update_lasers", "  memory: laser update"),
    (memory.ObstacleMemory, "carve_lasers", "  memory: laser carving"),
    (memory.ObstacleMemory, "expire", "  memory: expiry"),
    (memory_views.MemoryViews, "machine_frame", "  memory: machine's frame"),
    (memory_views.MemoryViews, "tick_rows", "  memory: shield's rows"),
    (join_phase.JoinPhase, "update", "  join planner"),
    (loop.Simulator, "_act", "act (4)"),
    (memory_views.MemoryViews, "extents", "  memory: extents"),
    (policy.PaperMachine, "act", "  avoidance machine"),
    (loop.Simulator, "_log", "log (5)"),
    (flight.Flight, "advance", "compiled flight (5)"),
    (loop.Simulator, "_check", "checks (6)"),
    (patch_phase.SprayTracker, "feed", "  sprayer tracker"),
)


def _timed(f, label: str, acc: Counter):
    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return f(*args, **kwargs)
        finally:
            acc[label] += time.perf_counter() - t0

    return wrapper


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fields", type=int, default=3, help="fields of each kind (sparse, clusters)")
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--repeats", type=int, default=1, help="fly the missions this many times, keep each part's least")
    ap.add_argument("--full-log", action="store_true", help="keep every tick-log column (default: the campaign's lean log)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        paths = []
        for k, options in enumerate((SPARSE, CLUSTERS)):
            for i in range(args.fields):
                path = Path(tmp) / f"field_{k}_{i}.toml"
                path.write_text(field_toml(args.seed + k, i, options), encoding="utf-8")
                paths.append(path)
        missions = [load_scenario(p, liquid=level) for p in paths for level in (0.1, 1.0)]
        run_scenario(missions[0], overlap=False, tick_log=args.full_log)  # JIT warm-up
        acc: Counter = Counter()
        for owner, name, label in PARTS:
            setattr(owner, name, _timed(getattr(owner, name), label, acc))
        best: dict[str, float] = {}
        for _ in range(max(1, args.repeats)):
            acc.clear()
            ticks, sim_s = 0, 0.0
            for sc in missions:
                out = run_scenario(sc, overlap=False, tick_log=args.full_log)
                ticks += len(out.result.ticks["t"])
                sim_s += out.result.sim_time_s
            for _, _, label in PARTS:
                us = 1e6 * acc[label] / ticks
                best[label] = min(best.get(label, us), us)
    per_tick = {label: best[label] for _, _, label in PARTS}
    report = {"missions": len(missions), "ticks": ticks, "sim_seconds": sim_s, "repeats": max(1, args.repeats),
              "tick_log": "full" if args.full_log else "lean",
              "us_per_tick": per_tick}
    if args.json:
        print(json.dumps(report, indent=2))
        return
    least = f", least of {report['repeats']} passes" if report["repeats"] > 1 else ""
    print(f"{len(missions)} campaign missions, {ticks} ticks ({sim_s:.0f} s simulated); µs per 10 Hz tick{least}:")
    for label, us in per_tick.items():
        print(f"  {label:30s} {us:7.1f}")


if __name__ == "__main__":
    main()
