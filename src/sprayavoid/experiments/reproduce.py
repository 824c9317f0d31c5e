"""Reproduce the paper's four test segments: run every run on all cores, then write for each
segment ``segmentN.json`` (one row per run: parameters, our metrics, the paper's values, the
difference, and the acceptance-band checks), ``segmentN.md`` (ours beside the paper's) and its
figures (drawn from the saved results only), plus ``reproduce.json`` (timings) and
``README.md`` (all tables).

>>> [len(SEGMENTS[n].specs()) for n in sorted(SEGMENTS)]
[6, 105, 30, 6]
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from .. import __version__
from ..io.files import atomic_write, check_writable_dir
from ..io.tables import write_json
from . import segment1, segment2, segment3, segment4
from .runner import RunSpec, run_all

SEGMENTS: dict[int, ModuleType] = {1: segment1, 2: segment2, 3: segment3, 4: segment4}
DEFAULT_OUT = Path("out/reproduce")


def segment_specs(segments: Sequence[int]) -> list[RunSpec]:
    """Every run of the given segments."""
    unknown = [n for n in segments if n not in SEGMENTS]
    if unknown:
        raise ValueError(f"unknown segment(s) {unknown}; the paper has segments 1–4")
    return [s for n in segments for s in SEGMENTS[n].specs()]


def write_segment(n: int, records: Sequence[dict[str, Any]], out_dir: Path) -> dict[str, Any]:
    """Build, and write atomically, ``segmentN.json`` and ``segmentN.md``; return the document."""
    mod = SEGMENTS[n]
    doc = mod.document(records)
    doc["generated_by"] = f"sprayavoid {__version__}"
    write_json(out_dir / f"segment{n}.json", doc)
    text = mod.markdown(json.loads((out_dir / f"segment{n}.json").read_text()))
    atomic_write(out_dir / f"segment{n}.md", lambda p: p.write_text(text))
    return doc


def summary_markdown(out_dir: Path, segments: Sequence[int] = (1, 2, 3, 4), heading: str = "###") -> str:
    """The segments' tables from a reproduction's ``segmentN.json`` without the per-run sweep
    table, with ``heading`` for the segment titles (for README-style summaries)."""
    parts = []
    for n in segments:
        doc = json.loads((Path(out_dir) / f"segment{n}.json").read_text())
        text = SEGMENTS[n].markdown(doc, details=False)
        parts.append(re.sub(r"^## ", heading + " ", text, flags=re.M))
    return re.sub(r"\n{3,}", "\n\n", "\n".join(parts))


def reproduce(
    segments: Sequence[int] = (1, 2, 3, 4),
    out_dir: Path = DEFAULT_OUT,
    workers: int | None = None,
    resume: bool = False,
    figures: bool = True,
    progress: Callable[[int, int, RunSpec], None] | None = None,
    stage: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the segments into ``out_dir``; return ``{"documents": {n: doc}, "timing": ..., "figures": ...}``.

    ``progress(done, total, spec)`` is called after each run, ``stage(name)`` when the tables and
    the figures start.
    """
    out_dir = Path(out_dir)
    segments = sorted(set(segments))
    specs = segment_specs(segments)
    check_writable_dir(out_dir)  # before any run (an unwritable --out would fail only at the end)
    t0 = time.perf_counter()
    records = run_all(specs, out_dir, workers=workers, resume=resume, progress=progress)
    t_runs = time.perf_counter() - t0
    if stage:
        stage("tables")
    docs = {n: write_segment(n, [r for r in records if r["segment"] == n], out_dir) for n in segments}
    t_docs = time.perf_counter() - t0 - t_runs
    figs: dict[str, str] = {}
    if figures:
        from ..report.paper_figures import segment_figures

        if stage:
            stage("figures")
        for n in segments:
            figs.update({k: str(v) for k, v in segment_figures(n, out_dir).items()})
    t_all = time.perf_counter() - t0
    per_segment = {
        str(n): {
            "runs": sum(r["segment"] == n for r in records),
            "sim_seconds": sum(r["metrics"]["sim_time_s"] or 0.0 for r in records if r["segment"] == n),
            "run_wall_seconds": sum(r["metrics"]["wall_time_s"] or 0.0 for r in records if r["segment"] == n),
        }
        for n in segments
    }
    timing = {
        "wall_seconds": t_all,
        "runs_wall_seconds": t_runs,
        "tables_wall_seconds": t_docs,
        "figures_wall_seconds": t_all - t_runs - t_docs,
        "runs": len(records),
        "sim_seconds": sum(r["metrics"]["sim_time_s"] or 0.0 for r in records),
        "per_segment": per_segment,
        "workers": workers,
        "resume": resume,
    }
    checks = [c for d in docs.values() for c in d.get("checks", [])]
    report = {
        "generated_by": f"sprayavoid {__version__}",
        "segments": segments,
        "timing": timing,
        "figures": figs,
        "checks_passed": sum(c["passed"] for c in checks),
        "checks_total": len(checks),
    }
    write_json(out_dir / "reproduce.json", report)
    readme = "# Paper reproduction\n\n" + "\n".join((out_dir / f"segment{n}.md").read_text() for n in segments)
    atomic_write(out_dir / "README.md", lambda p: p.write_text(readme))
    return {"documents": docs, "timing": timing, "figures": figs, "report": report}
