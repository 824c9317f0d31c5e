"""Segment 4 (docs/method.md §10, Fig. 16): scalability. Segment 3's 3 m gap mission at 3.5 m/s with a
safe distance d_s = 2 m, at levels 10, 50, 100 %."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from . import paper, patch_columns
from .runner import RunSpec
from .segment3 import mission_checks, mission_row
from .tables import checks_markdown, fmt, md_table, pair

SEGMENT = 4
TITLE = "Segment 4: scalability, d_s = 2 m (Fig. 16)"
SCENARIO = "paper/segment4"
COVERAGE_MIN_PCT = 93.0
#: the patch route's goal (issue 11): sprayable coverage with the patch, % (reported, not a band)
PATCH_COVERAGE_GOAL_PCT = 99.0

OURS_KEYS = (
    "status",
    "mission_time_s",
    "avg_z_fall_cm",
    "actual_length_m",
    "increased_length_m",
    "coverage_pct",
    "min_clearance_m",
    "safe_distance_shortfall_m",
    "collisions",
    "avoidances",
    "avoidance_sides",
)


def run_id(level: float) -> str:
    return f"level_{round(100 * level):03d}"


def specs() -> list[RunSpec]:
    """The three paper missions and their patch twins (:mod:`.patch_columns`)."""
    out = [
        RunSpec(SEGMENT, run_id(lv), SCENARIO, lv, params={"liquid_level": lv}, save_coverage=True, cost=215.0 / 3.5 * (1.0 + lv))
        for lv in paper.SEGMENT4_LEVELS
    ]
    return out + patch_columns.twins(out)


def document(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    records, twins = patch_columns.split(records)
    rows = []
    for rec in sorted(records, key=lambda r: r["liquid_level"]):
        lv = rec["liquid_level"]
        ours = {k: rec["metrics"].get(k) for k in OURS_KEYS}
        pap = {"coverage_pct": paper.SEGMENT4_COVERAGE_PCT[lv]}
        rows.append({**mission_row(rec, rec["path_gap_m"], ours, pap), "patch": patch_columns.row(twins.get(rec["run_id"]))})
    return {
        "segment": SEGMENT,
        "title": TITLE,
        "source": paper.SOURCE,
        "setup": {"mission": "Segment 3, 3 m gap at 3.5 m/s", "safe_distance_m": paper.SEGMENT4_SAFE_DISTANCE_M},
        "rows": rows,
        "checks": mission_checks(rows, COVERAGE_MIN_PCT, None),
        "notes": ["The paper reports only the coverage for this segment."],
    }


def markdown(doc: dict[str, Any], details: bool = True) -> str:
    rows = [
        [
            f"{100 * r['params']['liquid_level']:.0f} %",
            pair(r["ours"]["coverage_pct"], r["paper"]["coverage_pct"], 2),
            fmt(r["ours"]["mission_time_s"]),
            fmt(r["ours"]["increased_length_m"], 2),
            fmt(r["ours"]["min_clearance_m"], 2),
            r["ours"]["avoidances"],
            r["ours"]["collisions"],
        ]
        for r in doc["rows"]
    ]
    return "".join(
        [
            f"## {doc['title']}\n\n",
            "Coverage ours / paper; the other columns are ours (the paper gives only the coverage).\n\n",
            md_table(["level", "coverage %", "time s", "increase m", "min clearance m", "avoidances", "collisions"], rows),
            patch_columns.markdown([(f"{100 * r['params']['liquid_level']:.0f} %", r.get("patch")) for r in doc["rows"]],
                                   PATCH_COVERAGE_GOAL_PCT, time_goal=False),
            "\n",
            checks_markdown(doc["checks"]),
        ]
    )
