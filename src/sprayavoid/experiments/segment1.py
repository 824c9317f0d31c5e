"""Segment 1 (docs/method.md §10, Table 4, Figs. 10–12): the 0.2 m pole straight ahead at six liquid
levels, 3.5 m/s, d_s = 1 m."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from . import paper
from .runner import RunSpec
from .tables import check, checks_markdown, diff, fmt, md_table, pair, within_pct

SEGMENT = 1
TITLE = "Segment 1: single pole straight ahead (Table 4, Figs. 10–12)"
SCENARIO = "paper/segment1"
#: Bands of issue 7.
Y_MOVE_BAND_CM = (110.0, 145.0)
CLEARANCE_FRACTION = 0.9
TIME_BAND_PCT = 25.0
Z_FALL_MAX_CM = 25.0


def run_id(level: float) -> str:
    return f"level_{round(100 * level):03d}"


def specs() -> list[RunSpec]:
    return [
        RunSpec(SEGMENT, run_id(lv), SCENARIO, lv, params={"liquid_level": lv}, cost=40.0 / 3.5 + 10.0 * lv)
        for lv in paper.SEGMENT1_LEVELS
    ]


OURS_KEYS = (
    "status",
    "mission_time_s",
    "y_max_move_cm",
    "max_z_fall_cm",
    "roll_max_pos_deg",
    "roll_max_neg_deg",
    "min_clearance_m",
    "safe_distance_shortfall_m",
    "collisions",
    "avoidances",
    "avoidance_sides",
    "avg_z_fall_cm",
    "actual_length_m",
    "increased_length_m",
)


def _row(rec: dict[str, Any]) -> dict[str, Any]:
    lv = rec["liquid_level"]
    m = rec["metrics"]
    ours = {k: m.get(k) for k in OURS_KEYS}
    ours["state_sequence"] = rec["state_sequence"]
    start = rec["main_flight_start_s"]
    ours["timeline_s"] = {"forward": start, **rec["timeline_s"], "total": m.get("mission_time_s")}
    p = paper.TABLE4[lv]
    pap: dict[str, Any] = {
        "mission_time_s": p.time_s,
        "y_max_move_cm": p.y_max_move_cm,
        "max_z_fall_cm": p.z_max_fall_cm,
        "roll_max_pos_deg": p.roll_pos_deg,
        "roll_max_neg_deg": p.roll_neg_deg,
        "avoidance_sides": ["right"],
        "state_sequence": list(paper.SEGMENT1_STATE_SEQUENCE),
    }
    if abs(lv - 0.10) < 1e-9:
        pap["timeline_s"] = dict(paper.FIG10_TIMELINE_S)
    d, dp = diff(ours, pap)
    row = {
        "run_id": rec["run_id"],
        "params": {"liquid_level": lv, "speed_mps": rec["speed_mps"], "safe_distance_m": rec["safe_distance_m"]},
        "ours": ours,
        "paper": pap,
        "diff": d,
        "diff_pct": dp,
    }
    if "timeline_s" in pap:
        row["diff"]["timeline_s"] = {
            k: (None if ours["timeline_s"].get(k) is None else ours["timeline_s"][k] - v) for k, v in pap["timeline_s"].items()
        }
    return row


def checks(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for r in rows:
        case = f"level {r['params']['liquid_level']:.2f}"
        o, p = r["ours"], r["paper"]
        ds = r["params"]["safe_distance_m"]
        lo, hi = Y_MOVE_BAND_CM
        out += [
            check("completes", case, o["status"], o["status"] == "completed", "completed"),
            check("no collision", case, o["collisions"], o["collisions"] == 0, "0"),
            check("avoided to the right", case, o["avoidance_sides"], o["avoidance_sides"] == ["right"], "['right']"),
            check(
                "state sequence",
                case,
                " ".join(o["state_sequence"]),
                o["state_sequence"] == list(paper.SEGMENT1_STATE_SEQUENCE),
                " ".join(paper.SEGMENT1_STATE_SEQUENCE),
            ),
            check(
                "y max move",
                case,
                o["y_max_move_cm"],
                o["y_max_move_cm"] is not None and lo <= o["y_max_move_cm"] <= hi,
                f"{lo:g}–{hi:g} cm",
            ),
            check(
                "min clearance",
                case,
                o["min_clearance_m"],
                o["min_clearance_m"] is not None and o["min_clearance_m"] >= CLEARANCE_FRACTION * ds,
                f"≥ {CLEARANCE_FRACTION * ds:g} m (0.9 d_s)",
            ),
            check(
                "travel time",
                case,
                o["mission_time_s"],
                within_pct(o["mission_time_s"], p["mission_time_s"], TIME_BAND_PCT),
                f"{p['mission_time_s']:g} s ± {TIME_BAND_PCT:g} %",
            ),
            check(
                "z max fall",
                case,
                o["max_z_fall_cm"],
                o["max_z_fall_cm"] is not None and o["max_z_fall_cm"] <= Z_FALL_MAX_CM,
                f"≤ {Z_FALL_MAX_CM:g} cm",
            ),
        ]
    return out


def document(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    rows = [_row(r) for r in sorted(records, key=lambda r: r["liquid_level"])]
    return {
        "segment": SEGMENT,
        "title": TITLE,
        "source": paper.SOURCE,
        "setup": {
            "obstacle": "cylinder 0.2 m × 6 m at (0, 0)",
            "waypoints_m": records[0]["waypoints_m"] if records else None,
            "speed_mps": 3.5,
            "safe_distance_m": 1.0,
            "ideal_y_move_cm": paper.SEGMENT1_IDEAL_Y_MOVE_CM,
            "paper_ideal_y_move_cm": paper.SEGMENT1_PAPER_IDEAL_Y_MOVE_CM,
        },
        "rows": rows,
        "checks": checks(rows),
        "notes": [
            "Table 4 as re-aligned in docs/method.md §10 (the extracted table is shifted by one row; its last row is uncertain).",
            "Travel time is the mission time: takeoff start to the end of the last leg (the main flight starts at 5 s).",
            "The paper's ideal lateral move is 120 cm (it adds the 0.2 m diameter); radius + d_s is 110 cm.",
        ],
    }


def markdown(doc: dict[str, Any], details: bool = True) -> str:
    header = ["level", "time s", "y max move cm", "z max fall cm", "roll + °", "roll − °", "min clearance m", "side", "states"]
    rows = []
    for r in doc["rows"]:
        o, p = r["ours"], r["paper"]
        seq_ok = o["state_sequence"] == p["state_sequence"]
        rows.append(
            [
                f"{100 * r['params']['liquid_level']:.0f} %",
                pair(o["mission_time_s"], p["mission_time_s"]),
                pair(o["y_max_move_cm"], p["y_max_move_cm"]),
                pair(o["max_z_fall_cm"], p["max_z_fall_cm"]),
                pair(o["roll_max_pos_deg"], p["roll_max_pos_deg"]),
                pair(o["roll_max_neg_deg"], p["roll_max_neg_deg"]),
                fmt(o["min_clearance_m"], 2),
                fmt(o["avoidance_sides"]),
                "as expected" if seq_ok else " ".join(o["state_sequence"]),
            ]
        )
    parts = [
        f"## {doc['title']}\n\n",
        "Ours / paper (Table 4). Min clearance: vehicle centre to the pole's surface.\n\n",
        md_table(header, rows, align="lrrrrrrll"),
    ]
    tl = next((r for r in doc["rows"] if "timeline_s" in r["paper"]), None)
    if tl is not None:
        names = [
            ("forward", "a: forward"),
            ("slow_down", "b: slow down (q1)"),
            ("sidestep", "d: sidestep (q3)"),
            ("pass", "e: pass (q6)"),
            ("return", "f: return (q9)"),
            ("on_line", "g: back on line (q0)"),
            ("total", "end of mission"),
        ]
        trows = [
            [
                label,
                fmt(tl["ours"]["timeline_s"].get(k), 1),
                fmt(tl["paper"]["timeline_s"].get(k), 1),
                fmt(tl["diff"]["timeline_s"].get(k), 1),
            ]
            for k, label in names
        ]
        parts += [
            "\nTimeline at 10 % (Fig. 10c), s from takeoff start:\n\n",
            md_table(["event", "ours", "paper", "ours − paper"], trows),
        ]
    parts += ["\n", checks_markdown(doc["checks"])]
    return "".join(parts)
