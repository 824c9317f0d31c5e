"""Writing avoidance profiles: TOML at full float precision, the drift table as text and CSV.

:func:`to_toml` and :func:`write_profile` (atomic) write a :class:`~sprayavoid.sysid.profile_model.Profile`
so that it reads back identical; :func:`drift_table_lines` (the paper's Table 3 layout) and
:func:`drift_csv` are what ``sprayavoid sysid`` prints and saves.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..io.files import write_bytes_atomic
from ..io.toml_text import toml_value
from .profile_model import Profile


# --- writing ------------------------------------------------------------------------------------
def _toml_table(d: dict[str, Any]) -> list[str]:
    return [f"{k} = {toml_value(v, non_finite=True)}" for k, v in d.items()]


def to_toml(profile: Profile) -> str:
    """The profile as TOML text (floats at full precision), with the drift table as a comment."""
    data = profile.model_dump(by_alias=True, mode="python")
    lines = [
        "# sprayavoid avoidance profile (docs/method.md §7), written by `sprayavoid sysid`; regenerate rather than edit.",
        f"# vehicle '{profile.vehicle.name}', d_DR = {profile.d_dr_m:g} m. Drift distance, m (rows: speed, columns: level):",
    ]
    lines += ["#   " + row for row in drift_table_lines(profile)]
    lines.append("")
    tables, arrays = [], []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            arrays.append((k, v))
        else:
            lines.append(f"{k} = {toml_value(v, non_finite=True)}")
    for k, v in tables:
        lines += ["", f"[{k}]", *_toml_table(v)]
    for k, rows in arrays:
        for row in rows:
            lines += ["", f"[[{k}]]", *_toml_table(row)]
    return "\n".join(lines) + "\n"


def drift_table_lines(profile: Profile) -> list[str]:
    """The drift table as text lines like the paper's Table 3 (rows speed, columns level)."""
    m = profile.drift_matrix()
    head = "speed m/s |" + "".join(f"{'P=' + format(p, 'g'):>8}" for p in profile.grid.levels)
    out = [head, "-" * len(head)]
    for j, s in enumerate(profile.grid.speeds_mps):
        out.append(f"{s:>9.2f} |" + "".join(f"{m[i, j]:>8.3f}" for i in range(len(profile.grid.levels))))
    return out


def write_profile(profile: Profile, path: str | Path) -> Path:
    """Write ``profile`` to ``path`` (TOML, atomically)."""
    return write_bytes_atomic(path, to_toml(profile))


def drift_csv(profile: Profile) -> str:
    """The drift table as CSV, one row per test (level-major)."""
    cols = ["level", "speed_mps", "drift_m", "stop_time_s", "steady_speed_mps", "overshoot_m", "status"]
    rows = [",".join(cols)]
    for r in profile.drift:
        rows.append(",".join(repr(getattr(r, c)) if c != "status" else r.status for c in cols))
    return "\n".join(rows) + "\n"
