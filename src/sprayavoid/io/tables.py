"""Writing run results: ``summary.json``, ``log.parquet`` (one row per tick), ``trajectory.parquet``
(the dense physics log) and optionally ``log.csv``. Every file is written atomically (temporary
file + rename), so an interrupted run never leaves a half-written result.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from .files import atomic_write

__all__ = ["atomic_write", "read_table", "table_from_columns", "write_json", "write_table"]


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _clean(o: Any) -> Any:
    """Replace non-finite floats by None so the JSON is standard."""
    if isinstance(o, float | np.floating):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    return o


def write_json(path: Path, obj: Any) -> None:
    text = json.dumps(_clean(obj), indent=2, default=_json_default, allow_nan=False)
    atomic_write(path, lambda p: p.write_text(text + "\n"))


def table_from_columns(columns: dict[str, np.ndarray]) -> pa.Table:
    return pa.table({k: pa.array(np.asarray(v)) for k, v in columns.items()})


def write_table(path: Path, columns: dict[str, np.ndarray], csv: bool = False) -> None:
    table = table_from_columns(columns)
    atomic_write(path, lambda p: pq.write_table(table, p))
    if csv:
        atomic_write(path.with_suffix(".csv"), lambda p: pacsv.write_csv(table, p))


def read_table(path: Path) -> dict[str, np.ndarray]:
    t = pq.read_table(path)
    return {name: t.column(name).to_numpy(zero_copy_only=False) for name in t.column_names}
