"""Safety campaign benchmark: ``sprayavoid campaign`` (random fields, noisy Segment 3, wind).

Runs the campaign (``--quick``: 48 missions; default: the full 2800) into a temporary folder (or
``--out``) and prints, per group, ``runs``, ``collisions``, ``blocked``, ``timeouts``, ``diverged``,
clearance percentiles in m and as a fraction of d_s, ``below_0_9_ds``, ``below_0_5_ds``, coverage
percentiles, shield interventions per mission and ``wall_seconds``, then the failing runs. Choose
fresh seeds for a final measurement with ``--seed``. Target: the full campaign in < 20 min on a
2-core machine, and no collision.

The speed of a shared virtual machine varies (by ≈ 25 % within one day here), so the report also
gives the simulated seconds flown and a probe of the machine taken before and after the campaign:
the compiled closed loop's ns per 1 kHz step on one core (``probe_ns_per_step``). Compare wall times
of two campaigns only together with their probes.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

from sprayavoid.experiments.campaign import run_campaign


def probe(seconds: float = 20.0) -> float:
    """ns per physics step of the compiled closed loop on a straight line at half tank (one core)."""
    import time

    import numpy as np

    from sprayavoid.sim.flight import Flight
    from sprayavoid.vehicle.params import default_vehicle

    wp = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [5000.0, 0.0, 3.0]])
    f = Flight(default_vehicle(), 0.5, wp, 3.5, max_time_s=seconds + 8.0)
    f.advance(6.0)  # compile / load, climb
    t0 = time.perf_counter()
    f.advance(seconds)
    return (time.perf_counter() - t0) / (seconds / f.dt) * 1e9


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--quick", action="store_true", help="the small campaign (48 missions)")
    ap.add_argument("--seed", type=int, default=0, help="campaign seed (fields and noise)")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--out", type=Path, default=None, help="keep the fields and run records here")
    args = ap.parse_args()
    before = probe()
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        rep = run_campaign(out, seed=args.seed, quick=args.quick, workers=args.workers)
    after = probe()
    rep = {
        "workers": args.workers or os.cpu_count() or 1,
        "probe_ns_per_step": {"before": round(before, 1), "after": round(after, 1)},
        **rep,
    }
    if args.json:
        print(json.dumps(rep, indent=2))
        return
    for g in rep["groups"]:
        c = g["clearance_ds"]
        print(f"{g['group']:<16} runs {g['runs']:>5}  collisions {g['collisions']:>4}  blocked {g['blocked']:>3}  "
              f"timeouts {g['timeouts']:>3}  min/p1/p5 clearance {c['min'] or 0:.2f}/{c['p1'] or 0:.2f}/{c['p5'] or 0:.2f} d_s  "
              f"{g['wall_seconds']:.1f} s")
    print(f"{rep['runs']} missions, {rep['collisions']} collisions, {len(rep['failures'])} failing runs, "
          f"{rep['wall_seconds']:.0f} s for {rep['sim_seconds']:.0f} s simulated; machine probe "
          f"{rep['probe_ns_per_step']['before']:.0f} / {rep['probe_ns_per_step']['after']:.0f} ns per step (before / after)")


if __name__ == "__main__":
    main()
