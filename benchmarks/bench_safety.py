"""Safety campaign benchmark: ``sprayavoid campaign`` (random fields, noisy Segment 3, wind).

Runs the campaign (``--quick``: 48 missions; default: the full 2800) into a temporary folder (or
``--out``) and prints, per group, ``runs``, ``collisions``, ``blocked``, ``timeouts``, ``diverged``,
clearance percentiles in m and as a fraction of d_s, ``below_0_9_ds``, ``below_0_5_ds``, coverage
percentiles, shield interventions per mission and ``wall_seconds``, then the failing runs. Choose
fresh seeds for a final measurement with ``--seed``. Target: the full campaign in < 20 min on a
2-core machine, and no collision.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

from sprayavoid.experiments.campaign import run_campaign


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--quick", action="store_true", help="the small campaign (48 missions)")
    ap.add_argument("--seed", type=int, default=0, help="campaign seed (fields and noise)")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--out", type=Path, default=None, help="keep the fields and run records here")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        rep = run_campaign(out, seed=args.seed, quick=args.quick, workers=args.workers)
    rep = {"workers": args.workers or os.cpu_count() or 1, **rep}
    if args.json:
        print(json.dumps(rep, indent=2))
        return
    for g in rep["groups"]:
        c = g["clearance_ds"]
        print(f"{g['group']:<16} runs {g['runs']:>5}  collisions {g['collisions']:>4}  blocked {g['blocked']:>3}  "
              f"timeouts {g['timeouts']:>3}  min/p1/p5 clearance {c['min'] or 0:.2f}/{c['p1'] or 0:.2f}/{c['p5'] or 0:.2f} d_s  "
              f"{g['wall_seconds']:.1f} s")
    print(f"{rep['runs']} missions, {rep['collisions']} collisions, {len(rep['failures'])} failing runs, "
          f"{rep['wall_seconds']:.0f} s")


if __name__ == "__main__":
    main()
