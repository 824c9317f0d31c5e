"""What the paper's figures read: a reproduction's saved results (``sprayavoid reproduce``).

The segment documents (``segmentN.json``) and, per run, ``runs/segmentN/<run>/record.json``,
``trajectory.parquet`` (20 Hz), ``ticks.parquet`` (10 Hz tick log) and ``coverage.json`` (the
ideal, sprayed and uncovered regions), as loaded by :mod:`sprayavoid.report.paper_figures`.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ..io.tables import read_table


def load_document(out_dir: Path, segment: int) -> dict[str, Any]:
    """``segmentN.json`` of a reproduction."""
    return json.loads((Path(out_dir) / f"segment{segment}.json").read_text())


def run_dir(out_dir: Path, segment: int, run_id: str) -> Path:
    return Path(out_dir) / "runs" / f"segment{segment}" / run_id


@lru_cache(maxsize=512)
def _record(path: str, mtime: float) -> dict[str, Any]:
    return json.loads(Path(path).read_text())


def load_record(out_dir: Path, segment: int, run_id: str) -> dict[str, Any]:
    p = run_dir(out_dir, segment, run_id) / "record.json"
    return _record(str(p), p.stat().st_mtime)


def load_trajectory(out_dir: Path, segment: int, run_id: str) -> dict[str, np.ndarray]:
    return read_table(run_dir(out_dir, segment, run_id) / "trajectory.parquet")


def load_ticks(out_dir: Path, segment: int, run_id: str) -> dict[str, np.ndarray]:
    return read_table(run_dir(out_dir, segment, run_id) / "ticks.parquet")


def load_coverage(out_dir: Path, segment: int, run_id: str) -> dict[str, Any]:
    """The coverage geometries of a run (shapely) and its coverage percentage."""
    raw = json.loads((run_dir(out_dir, segment, run_id) / "coverage.json").read_text())
    return {k: (shapely.from_wkt(v) if k != "coverage_pct" else v) for k, v in raw.items()}


def footprints(record: dict[str, Any]) -> list:
    return [shapely.from_wkt(w) for w in record["obstacle_footprints_wkt"]]
