"""Segment 3 (docs/method.md §10, Tables 5–6, Figs. 14–15): boustrophedon spray missions over the
40 × 12 m field with four obstacles; path gaps 4, 3, 2 m at 5, 3.5, 2.5 m/s; levels 10, 25, 50,
75, 100 % (15 missions), each also flown with the patch route and the real sprayer (:mod:`.patch_columns`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from . import paper, patch_columns
from .runner import RunSpec
from .tables import check, checks_markdown, diff, fmt, md_table, pair, within_pct

SEGMENT = 3
TITLE = "Segment 3: spray missions (Table 6, Figs. 14–15)"
COVERAGE_MIN_PCT = 97.0
COVERAGE_MEAN_MIN_PCT = 98.0
TIME_BAND_PCT = 30.0
INCREASE_BAND = (0.5, 2.0)
#: the patch route's goal (issue 11): sprayable coverage with the patch, % (reported, not a band)
PATCH_COVERAGE_GOAL_PCT = 99.5

OURS_KEYS = (
    "status",
    "mission_time_s",
    "avg_z_fall_cm",
    "max_z_fall_cm",
    "actual_length_m",
    "ideal_length_m",
    "increased_length_m",
    "coverage_pct",
    "coverage_area_m2",
    "ideal_area_m2",
    "min_clearance_m",
    "safe_distance_shortfall_m",
    "collisions",
    "avoidances",
    "avoidance_sides",
    "y_max_move_cm",
)


def scenario_name(gap: float) -> str:
    return f"paper/segment3_gap{gap:g}"


def run_id(gap: float, level: float) -> str:
    return f"gap{gap:g}_level_{round(100 * level):03d}"


def specs() -> list[RunSpec]:
    """The 15 paper missions and their patch twins (:mod:`.patch_columns`)."""
    out = []
    for gap, ms in paper.SEGMENT3_GAPS.items():
        for lv in paper.SEGMENT3_LEVELS:
            out.append(
                RunSpec(
                    SEGMENT,
                    run_id(gap, lv),
                    scenario_name(gap),
                    lv,
                    params={"path_gap_m": gap, "speed_mps": ms.speed_mps, "liquid_level": lv},
                    save_coverage=True,
                    cost=ms.ideal_length_m / ms.speed_mps * (1.0 + lv),
                )
            )
    return out + patch_columns.twins(out)


def _row(rec: dict[str, Any]) -> dict[str, Any]:
    gap = rec["params"]["path_gap_m"]
    lv = rec["liquid_level"]
    m = rec["metrics"]
    ours = {k: m.get(k) for k in OURS_KEYS}
    p = paper.TABLE6[(gap, lv)]
    pap = {
        "mission_time_s": p.time_s,
        "avg_z_fall_cm": p.avg_z_fall_cm,
        "actual_length_m": p.length_m,
        "increased_length_m": p.increase_m,
        "coverage_pct": p.coverage_pct,
        "ideal_length_m": paper.SEGMENT3_GAPS[gap].ideal_length_m,
        "ideal_area_m2": paper.SEGMENT3_GAPS[gap].ideal_area_m2,
    }
    return mission_row(rec, gap, ours, pap)


def mission_row(rec: dict[str, Any], gap: float, ours: dict[str, Any], pap: dict[str, Any]) -> dict[str, Any]:
    """One JSON row of a spray mission (Segments 3 and 4): parameters, ours, paper's, differences."""
    d, dp = diff(ours, pap)
    return {
        "run_id": rec["run_id"],
        "params": {
            "path_gap_m": gap,
            "speed_mps": rec["speed_mps"],
            "liquid_level": rec["liquid_level"],
            "safe_distance_m": rec["safe_distance_m"],
        },
        "ours": ours,
        "paper": pap,
        "diff": d,
        "diff_pct": dp,
    }


def _mean(vals: Sequence[float | None]) -> float | None:
    v = [x for x in vals if x is not None]
    return sum(v) / len(v) if v and len(v) == len(vals) else None


def aggregates(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per path gap: mean coverage and mean increased length, ours and the paper's."""
    out = []
    for gap in paper.SEGMENT3_GAPS:
        rs = [r for r in rows if r["params"]["path_gap_m"] == gap]
        if not rs:
            continue
        out.append(
            {
                "path_gap_m": gap,
                "missions": len(rs),
                "ours": {
                    "mean_coverage_pct": _mean([r["ours"]["coverage_pct"] for r in rs]),
                    "mean_increased_length_m": _mean([r["ours"]["increased_length_m"] for r in rs]),
                    "mean_mission_time_s": _mean([r["ours"]["mission_time_s"] for r in rs]),
                    "min_clearance_m": min(
                        (r["ours"]["min_clearance_m"] for r in rs if r["ours"]["min_clearance_m"] is not None), default=None
                    ),
                },
                "paper": {
                    "mean_coverage_pct": _mean([r["paper"]["coverage_pct"] for r in rs]),
                    "mean_increased_length_m": _mean([r["paper"]["increased_length_m"] for r in rs]),
                    "mean_mission_time_s": _mean([r["paper"]["mission_time_s"] for r in rs]),
                },
            }
        )
    return out


def mission_checks(rows: Sequence[dict[str, Any]], coverage_min_pct: float, time_band_pct: float | None) -> list[dict]:
    out = []
    for r in rows:
        o, p = r["ours"], r["paper"]
        case = f"gap {r['params']['path_gap_m']:g} m, level {100 * r['params']['liquid_level']:.0f} %"
        out += [
            check("completes", case, o["status"], o["status"] == "completed", "completed"),
            check("no collision", case, o["collisions"], o["collisions"] == 0, "0"),
            check(
                "coverage",
                case,
                o["coverage_pct"],
                o["coverage_pct"] is not None and o["coverage_pct"] >= coverage_min_pct,
                f"≥ {coverage_min_pct:g} %",
            ),
        ]
        if time_band_pct is not None:
            out.append(
                check(
                    "mission time",
                    case,
                    o["mission_time_s"],
                    within_pct(o["mission_time_s"], p["mission_time_s"], time_band_pct),
                    f"{p['mission_time_s']:g} s ± {time_band_pct:g} %",
                )
            )
    return out


def checks(rows: Sequence[dict[str, Any]], aggs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    out = mission_checks(rows, COVERAGE_MIN_PCT, TIME_BAND_PCT)
    lo, hi = INCREASE_BAND
    for a in aggs:
        case = f"gap {a['path_gap_m']:g} m"
        mc = a["ours"]["mean_coverage_pct"]
        out.append(
            check("mean coverage", case, mc, mc is not None and mc >= COVERAGE_MEAN_MIN_PCT, f"≥ {COVERAGE_MEAN_MIN_PCT:g} %")
        )
        inc, pinc = a["ours"]["mean_increased_length_m"], a["paper"]["mean_increased_length_m"]
        out.append(
            check(
                "mean increased length",
                case,
                inc,
                inc is not None and lo * pinc <= inc <= hi * pinc,
                f"{lo * pinc:.2f}–{hi * pinc:.2f} m ({lo:g}–{hi:g} × the paper's {pinc:.2f} m)",
            )
        )
    return out


def document(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    records, twins = patch_columns.split(records)
    rows = [_row(r) for r in records]
    rows.sort(key=lambda r: (-r["params"]["path_gap_m"], r["params"]["liquid_level"]))
    for r in rows:
        r["patch"] = patch_columns.row(twins.get(r["run_id"]))
    aggs = aggregates(rows)
    return {
        "segment": SEGMENT,
        "title": TITLE,
        "source": paper.SOURCE,
        "setup": {
            "field_m": "x ∈ [−20, 20], y ∈ [−12, 0], altitude 3 m",
            "safe_distance_m": 1.0,
            "gaps": {
                f"{g:g}": {"speed_mps": s.speed_mps, "ideal_length_m": s.ideal_length_m, "ideal_area_m2": s.ideal_area_m2}
                for g, s in paper.SEGMENT3_GAPS.items()
            },
        },
        "rows": rows,
        "aggregates": aggs,
        "checks": checks(rows, aggs),
        "notes": [
            "Coverage per docs/method.md §9 (Eqs 30–31; Y_M = 12 m). Increased length = actual − ideal (takeoff included)."
        ],
    }


def markdown(doc: dict[str, Any], details: bool = True) -> str:
    rows = []
    for r in doc["rows"]:
        o, p = r["ours"], r["paper"]
        rows.append(
            [
                f"{r['params']['path_gap_m']:g} m",
                f"{100 * r['params']['liquid_level']:.0f} %",
                pair(o["mission_time_s"], p["mission_time_s"]),
                pair(o["avg_z_fall_cm"], p["avg_z_fall_cm"], 2),
                pair(o["actual_length_m"], p["actual_length_m"], 2),
                pair(o["increased_length_m"], p["increased_length_m"], 2),
                pair(o["coverage_pct"], p["coverage_pct"], 2),
                fmt(o["min_clearance_m"], 2),
                o["avoidances"],
                o["collisions"],
            ]
        )
    arows = [
        [
            f"{a['path_gap_m']:g} m",
            pair(a["ours"]["mean_mission_time_s"], a["paper"]["mean_mission_time_s"]),
            pair(a["ours"]["mean_increased_length_m"], a["paper"]["mean_increased_length_m"], 2),
            pair(a["ours"]["mean_coverage_pct"], a["paper"]["mean_coverage_pct"], 2),
            fmt(a["ours"]["min_clearance_m"], 2),
        ]
        for a in doc["aggregates"]
    ]
    return "".join(
        [
            f"## {doc['title']}\n\n",
            "Ours / paper (Table 6). Min clearance: vehicle centre to the nearest obstacle surface.\n\n",
            md_table(
                [
                    "gap",
                    "level",
                    "time s",
                    "avg z fall cm",
                    "length m",
                    "increase m",
                    "coverage %",
                    "min clearance m",
                    "avoidances",
                    "collisions",
                ],
                rows,
            ),
            "\nPer path gap (means over the five levels), ours / paper:\n\n",
            md_table(["gap", "mission time s", "increased length m", "coverage %", "min clearance m"], arows),
            patch_columns.markdown(
                [(f"gap {r['params']['path_gap_m']:g} m, {100 * r['params']['liquid_level']:.0f} %", r.get("patch"))
                 for r in doc["rows"]],
                PATCH_COVERAGE_GOAL_PCT, time_goal=True,
            ),
            "\n",
            checks_markdown(doc["checks"]),
        ]
    )
