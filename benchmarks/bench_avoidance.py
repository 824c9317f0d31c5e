"""Benchmark of one avoidance-machine step (docs/method.md §6.3) in CPython.

Usage::

    python benchmarks/bench_avoidance.py          # readable lines
    python benchmarks/bench_avoidance.py --json   # JSON object

Each case steps the machine with a realistic perception: two radar targets (the obstacle being
approached or avoided, plus a second obstacle outside the corridor), four laser readings, with
the tick time advancing 20 ms per step. ``step_us`` is the mean µs per step of the slowest
case (a conservative figure); ``cases_us`` gives every case. Target (issue 4): ≤ 20 µs.
"""

from __future__ import annotations

import argparse
import json
import math
import time

from sprayavoid.avoidance.config import default_config
from sprayavoid.avoidance.machine import Memory, step
from sprayavoid.messages import LaserFrame, Perception, RadarFrame, RadarTarget


def _target(lateral: float, forward: float, tid: int, min_abs: float | None = None) -> RadarTarget:
    rng = math.hypot(lateral, forward)
    return RadarTarget(rng, math.atan2(lateral, forward), lateral, forward, abs(lateral) if min_abs is None else min_abs, tid)


def _perceptions(n: int, avoided: RadarTarget, d: tuple[float, float, float, float]) -> list[Perception]:
    other = _target(-4.0, 12.0, 2)  # outside the corridor
    out = []
    for k in range(n):
        t = 0.02 * k
        out.append(
            Perception(
                t_s=t,
                radar=RadarFrame(t, (avoided, other)),
                lasers=LaserFrame(t, *d, 5.0),
                speed_along_mps=3.5,
                liquid_level=0.1,
                mission_speed_mps=3.5,
                cross_track_m=-0.3,
            )
        )
    return out


CASES = {
    # state, memory fields, avoided target, laser readings: each keeps the machine in that state
    "q0_cruise": ("q0", {}, _target(0.0, 9.0, 1), (5.0, 5.0, 5.0, 5.0)),
    "q1_slow_down": ("q1", {}, _target(0.0, 2.6, 1), (5.0, 5.0, 5.0, 5.0)),
    "q3_sidestep": ("q3", {"touched": (True, False, False, False)}, _target(0.2, 2.0, 1), (1.9, 5.0, 5.0, 5.0)),
    "q6_pass": ("q6", {"offset_s": -0.6}, _target(0.9, 0.4, 1), (5.0, 0.5, 5.0, 5.0)),
    "q9_return": ("q9", {"offset_s": -1e9}, _target(0.9, -0.4, 1), (5.0, 5.0, 5.0, 5.0)),
}


def bench_case(name: str, n: int, repeats: int) -> float:
    """Best-of-``repeats`` mean µs per step for one case."""
    cfg = default_config()
    state, fields, avoided, d = CASES[name]
    mem0 = Memory(
        state=state,
        v_a_mps=0.92,
        t_tr_s=cfg.trigger_time_s(0.92),
        avoided=state != "q0" and state != "q1",
        avoided_id=1,
        known_ids=frozenset({1}),
        last_t_s=-0.02,
        last_data_t_s=-0.02,
        **fields,
    )
    ps = _perceptions(n, avoided, d)
    best = math.inf
    for _ in range(repeats):
        mem = mem0
        t0 = time.perf_counter()
        for p in ps:
            mem, dec = step(mem, p, cfg)
        wall = time.perf_counter() - t0
        if mem.state != state:
            raise RuntimeError(f"benchmark case {name} left {state} for {mem.state}")
        best = min(best, wall)
    return best / n * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print a JSON object")
    ap.add_argument("--steps", type=int, default=20000, help="steps per timed run")
    ap.add_argument("--repeats", type=int, default=5, help="timed runs per case (best is kept)")
    args = ap.parse_args()
    cases = {name: bench_case(name, args.steps, args.repeats) for name in CASES}
    result = {"step_us": max(cases.values()), "cases_us": cases, "steps": args.steps, "target_us": 20.0}
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for name, us in cases.items():
            print(f"{name:14s} {us:6.2f} µs/step")
        print(f"step_us (slowest case) {result['step_us']:.2f} µs (target ≤ 20 µs)")


if __name__ == "__main__":
    main()
