"""``sprayavoid sweep``: fly one scenario over a grid of parameters, on all cores, resumable."""

from __future__ import annotations

from pathlib import Path

import click

from ..experiments.sweep import run_sweep
from ..io.files import OutputLock
from .common import ProgressLine, compile_notice, print_json, print_table, user_errors


@click.command("sweep")
@click.argument("sweep_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), required=True, help="output folder")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="processes (default: all cores)")
@click.option("--resume", is_flag=True, help="reuse complete stored runs made from the same inputs (as reproduce and campaign)")
@click.option("--fresh", is_flag=True, hidden=True, help="redo every run (the default; kept for old scripts)")
@click.option("--quiet", is_flag=True, help="no progress and no result table")
@click.option("--json", "as_json", is_flag=True, help="print the sweep's summary (sweep.json) on stdout instead of the table")
@user_errors
def sweep(sweep_file: Path, out: Path, workers: int | None, resume: bool, fresh: bool, quiet: bool, as_json: bool) -> None:
    """Fly the scenario of SWEEP_FILE at every grid point; write results.parquet/.csv and sweep.json to --out.
    Every run is flown anew unless --resume (one convention for sweep, reproduce and campaign; a resume does
    not notice code changes)."""
    if resume and fresh:
        raise click.UsageError("--resume and --fresh contradict each other: give one")

    bar = ProgressLine("runs", enabled=not quiet)

    def progress(done: int, total: int, spec) -> None:
        bar(done, total)

    if not quiet:
        compile_notice()
    try:
        with OutputLock(out):  # one process per folder; stale temporaries of a killed sweep removed
            s = run_sweep(sweep_file, out, workers=workers, fresh=not resume, progress=progress)
    finally:
        bar.close()
    if as_json:
        print_json(s)
    elif not quiet:
        print_table(
            [
                ("runs", str(s["runs"])),
                ("status", ", ".join(f"{k} {v}" for k, v in sorted(s["status_counts"].items()))),
                ("collisions", str(s["collisions"])),
                ("simulated / wall", f"{s['sim_seconds']:.0f} s / {s['wall_seconds']:.1f} s"),
                ("results", s["results"]),
            ],
            title=f"sweep {s['name']}",
        )
