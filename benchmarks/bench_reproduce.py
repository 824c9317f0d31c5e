"""Benchmark of ``sprayavoid reproduce``: the paper's four segments on all cores.

Runs the command in a fresh interpreter (import, numba cache load, process pool, warm-up, the 147
runs — the paper's 129 and the patch-on twins of its 18 spray missions — tables and figures: what
a user waits for) into a temporary folder, once for all segments and, with ``--per-segment``, once
per segment. Prints ``wall_seconds`` (the whole command), ``runs``, ``sim_seconds`` (simulated
time of all runs), ``runs_wall_seconds``, ``figures_wall_seconds`` and, per segment,
``segmentN_wall_seconds`` / ``segmentN_runs`` / ``segmentN_sim_seconds``. Target (issue 7):
wall_seconds < 60 s on a 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run_cli(out: Path, segments: list[str], workers: int | None) -> tuple[float, dict]:
    """Wall time of ``sprayavoid reproduce`` in a new interpreter, and its ``reproduce.json``."""
    cmd = [sys.executable, "-m", "sprayavoid.cli.main", "reproduce", "--out", str(out), "--quiet"]
    for s in segments:
        cmd += ["--segment", s]
    if workers:
        cmd += ["--workers", str(workers)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    return wall, json.loads((out / "reproduce.json").read_text())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--per-segment", action="store_true", help="also time each segment on its own")
    args = ap.parse_args()
    res: dict[str, float | int] = {"workers": args.workers or os.cpu_count() or 1}
    with tempfile.TemporaryDirectory() as tmp:
        wall, rep = run_cli(Path(tmp) / "all", ["all"], args.workers)
        t = rep["timing"]
        res.update(
            wall_seconds=wall,
            runs=t["runs"],
            sim_seconds=t["sim_seconds"],
            runs_wall_seconds=t["runs_wall_seconds"],
            figures_wall_seconds=t["figures_wall_seconds"],
        )
        for n, seg in t["per_segment"].items():
            res[f"segment{n}_runs"] = seg["runs"]
            res[f"segment{n}_sim_seconds"] = seg["sim_seconds"]
        if args.per_segment:
            for n in ("1", "2", "3", "4"):
                w, _ = run_cli(Path(tmp) / f"s{n}", [n], args.workers)
                res[f"segment{n}_wall_seconds"] = w
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:28s} {v:.2f}" if isinstance(v, float) else f"{k:28s} {v}")


if __name__ == "__main__":
    main()
