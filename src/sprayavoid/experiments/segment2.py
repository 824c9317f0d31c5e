"""Segment 2 (docs/method.md §10, Fig. 13): corner cases. The tilted box 1 × 0.4 × 6 m at (0, 0),
yaw −45°, approached so that it appears on the left, centre and right of the radar; and a
fine sweep of the lateral offset across the whole avoid region for the box and for the 0.2 m
pole, recording the side taken, the minimum clearance and whether the shorter side was chosen.

Offsets: the flight line is y = ``line_y_m`` (the drone flies east, +x); the obstacle's centre
is then ``obstacle_lateral_m = −line_y_m`` to the drone's left (positive = left, docs/method.md §1). The
avoid region is every line with ``|line_y_m| < d_s + h``, h the footprint's lateral half-extent
(0.495 m for the box, 0.1 m for the pole); the sweep covers it in 0.05 m steps.

The *shorter side* is defined geometrically: the side needing the smaller lateral move of the
vehicle centre to get past the whole footprint (the d_s margin is the same on both sides, so it
does not change the choice). Lines through the footprint's middle are ties (``"either"``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from . import paper
from .runner import RunSpec
from .tables import check, checks_markdown, fmt, md_table

SEGMENT = 2
TITLE = "Segment 2: corner cases (Fig. 13) and the lateral-offset sweep"
APPROACHES = {"left": "paper/segment2_left", "centre": "paper/segment2_centre", "right": "paper/segment2_right"}
#: Sweep obstacles: the scenario each is flown in (its own obstacle) and its lateral half-extent.
SWEEP_SCENARIOS = {"box": "paper/segment2_centre", "pole": "paper/segment1"}
SWEEP_STEP_M = 0.05
CLEARANCE_FRACTION = 0.9
SAFE_DISTANCE_M = 1.0
#: Lateral moves closer than this are a tie, m.
TIE_TOL_M = 1e-6


def lateral_moves(footprint: BaseGeometry, line_point: tuple[float, float], heading_rad: float) -> tuple[float, float]:
    """Lateral moves ``(right, left)`` the vehicle centre needs, from the line through
    ``line_point`` with heading ``heading_rad``, to have the whole footprint on its other side, m."""
    xy = (
        np.asarray(footprint.exterior.coords)
        if footprint.geom_type == "Polygon"
        else np.asarray(shapely.get_coordinates(footprint))
    )
    dx, dy = xy[:, 0] - line_point[0], xy[:, 1] - line_point[1]
    lat = -dx * math.sin(heading_rad) + dy * math.cos(heading_rad)  # + left
    return max(0.0, -float(lat.min())), max(0.0, float(lat.max()))


def shorter_side(footprint: BaseGeometry, line_point: tuple[float, float], heading_rad: float) -> str:
    """``"right"``, ``"left"`` or ``"either"``: the side needing the smaller lateral move."""
    right, left = lateral_moves(footprint, line_point, heading_rad)
    if abs(right - left) <= TIE_TOL_M:
        return "either"
    return "right" if right < left else "left"


def _half_extent(name: str) -> float:
    return {"box": 0.5 * (1.0 * math.sin(math.pi / 4) + 0.4 * math.cos(math.pi / 4)), "pole": 0.1}[name]


def sweep_offsets(half_extent_m: float, safe_distance_m: float = SAFE_DISTANCE_M, step_m: float = SWEEP_STEP_M) -> list[float]:
    """Line offsets ``k · step`` with ``|offset| < d_s + half_extent`` (the whole avoid region), m."""
    reach = safe_distance_m + half_extent_m
    n = math.ceil(reach / step_m - 1e-9) - 1
    return [round(k * step_m, 6) for k in range(-n, n + 1)]


def _waypoints(line_y: float) -> str:
    return f"mission.waypoints_m=[[-20.0, {line_y!r}, 0.0], [-20.0, {line_y!r}, 3.0], [20.0, {line_y!r}, 3.0]]"


def sweep_run_id(obstacle: str, line_y: float) -> str:
    return f"sweep_{obstacle}_{'m' if line_y < 0 else 'p'}{abs(line_y):.2f}"


def specs() -> list[RunSpec]:
    out = [
        RunSpec(SEGMENT, f"approach_{side}", scn, paper.SEGMENT2_LEVEL, params={"approach": side}, cost=12.0)
        for side, scn in APPROACHES.items()
    ]
    for name, scn in SWEEP_SCENARIOS.items():
        for y in sweep_offsets(_half_extent(name)):
            out.append(
                RunSpec(
                    SEGMENT,
                    sweep_run_id(name, y),
                    scn,
                    paper.SEGMENT2_LEVEL,
                    overrides=(_waypoints(y),),
                    params={"sweep": name, "line_y_m": y, "obstacle_lateral_m": -y},
                    save_ticks=False,
                    cost=11.0,
                )
            )
    return out


def _ours(rec: dict[str, Any]) -> dict[str, Any]:
    m = rec["metrics"]
    fps = [shapely.from_wkt(w) for w in rec["obstacle_footprints_wkt"]]
    wp = rec["waypoints_m"]
    heading = math.atan2(wp[2][1] - wp[1][1], wp[2][0] - wp[1][0])
    short = shorter_side(fps[0], (wp[1][0], wp[1][1]), heading)
    right, left = lateral_moves(fps[0], (wp[1][0], wp[1][1]), heading)
    sides = m.get("avoidance_sides") or []
    side = sides[0] if sides else "none"
    return {
        "status": m["status"],
        "side": side,
        "avoidances": m["avoidances"],
        "avoidance_sides": sides,
        "shorter_side": short,
        "move_right_m": right,
        "move_left_m": left,
        "shorter_chosen": None if short == "either" or side == "none" else side == short,
        "min_clearance_m": m["min_clearance_m"],
        "safe_distance_shortfall_m": m["safe_distance_shortfall_m"],
        "collisions": m["collisions"],
        "y_max_move_cm": m["y_max_move_cm"],
        "mission_time_s": m["mission_time_s"],
        "state_sequence": rec["state_sequence"],
    }


def _approach_row(rec: dict[str, Any], ours: dict[str, Any]) -> dict[str, Any]:
    """The document row of an approach run (Fig. 13)."""
    p = rec["params"]
    exp = paper.SEGMENT2_EXPECTED_SIDE[p["approach"]]
    return {
        "run_id": rec["run_id"],
        "params": {
            "approach": p["approach"],
            "line_y_m": rec["waypoints_m"][1][1],
            "liquid_level": rec["liquid_level"],
            "safe_distance_m": rec["safe_distance_m"],
        },
        "ours": ours,
        "paper": {"side": {"left": "right", "centre": "left", "right": "left"}[p["approach"]]},
        "expected_side": exp,
        "diff": {
            "side_matches_paper": ours["side"] == {"left": "right", "centre": "left", "right": "left"}[p["approach"]]
        },
    }


def _sweep_row(rec: dict[str, Any], ours: dict[str, Any]) -> dict[str, Any]:
    """The document row of a lateral-offset sweep run."""
    p = rec["params"]
    return {
        "run_id": rec["run_id"],
        "params": {
            "obstacle": p["sweep"],
            "line_y_m": p["line_y_m"],
            "obstacle_lateral_m": p["obstacle_lateral_m"],
            "liquid_level": rec["liquid_level"],
            "safe_distance_m": rec["safe_distance_m"],
        },
        "ours": ours,
    }


def _sweep_summary(sweep: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per sweep obstacle: runs, completions, collisions, clearance, sides and shorter-side choices."""
    summary = []
    for name in SWEEP_SCENARIOS:
        rs = [r for r in sweep if r["params"]["obstacle"] == name]
        if not rs:
            continue
        cl = [r["ours"]["min_clearance_m"] for r in rs if r["ours"]["min_clearance_m"] is not None]
        decided = [r for r in rs if r["ours"]["shorter_chosen"] is not None]
        summary.append(
            {
                "obstacle": name,
                "runs": len(rs),
                "obstacle_lateral_range_m": [rs[0]["params"]["obstacle_lateral_m"], rs[-1]["params"]["obstacle_lateral_m"]],
                "completed": sum(r["ours"]["status"] == "completed" for r in rs),
                "collisions": sum(r["ours"]["collisions"] for r in rs),
                "min_clearance_m": min(cl) if cl else None,
                "below_0.9_ds": sum(c < CLEARANCE_FRACTION * SAFE_DISTANCE_M for c in cl),
                "no_avoidance": sum(r["ours"]["side"] == "none" for r in rs),
                "right": sum(r["ours"]["side"] == "right" for r in rs),
                "left": sum(r["ours"]["side"] == "left" for r in rs),
                "shorter_decidable": len(decided),
                "shorter_chosen": sum(bool(r["ours"]["shorter_chosen"]) for r in decided),
                "longer_chosen_at_obstacle_lateral_m": [
                    r["params"]["obstacle_lateral_m"] for r in decided if not r["ours"]["shorter_chosen"]
                ],
            }
        )
    return summary


def document(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    approaches, sweep = [], []
    for rec in records:
        ours = _ours(rec)
        if "approach" in rec["params"]:
            approaches.append(_approach_row(rec, ours))
        else:
            sweep.append(_sweep_row(rec, ours))
    order = {"left": 0, "centre": 1, "right": 2}
    approaches.sort(key=lambda r: order[r["params"]["approach"]])
    sweep.sort(key=lambda r: (r["params"]["obstacle"], r["params"]["obstacle_lateral_m"]))
    summary = _sweep_summary(sweep)
    doc = {
        "segment": SEGMENT,
        "title": TITLE,
        "source": paper.SOURCE,
        "setup": {
            "box": "1 × 0.4 × 6 m at (0, 0), yaw −45°",
            "pole": "cylinder 0.2 m × 6 m at (0, 0)",
            "level": paper.SEGMENT2_LEVEL,
            "speed_mps": 3.5,
            "safe_distance_m": SAFE_DISTANCE_M,
            "sweep_step_m": SWEEP_STEP_M,
        },
        "rows": approaches + sweep,
        "approaches": approaches,
        "sweep": sweep,
        "sweep_summary": summary,
        "notes": [
            "Paper (Fig. 13 text): right-appearing → left, left-appearing → right, centre → left. docs/method.md §10 expects the "
            "first two; the centre case has no expected side (the lasers decide it by d3 ≥ d1).",
            "obstacle_lateral_m: the obstacle centre's offset from the flight line, positive = on the drone's left.",
            "Shorter side: the side needing the smaller lateral move of the vehicle centre to clear the footprint.",
        ],
    }
    doc["checks"] = checks(doc)
    return doc


def checks(doc: dict[str, Any]) -> list[dict[str, Any]]:
    out = []
    for r in doc["approaches"]:
        exp = r["expected_side"]
        if exp is not None:
            out.append(
                check(f"{r['params']['approach']}-appearing side", r["run_id"], r["ours"]["side"], r["ours"]["side"] == exp, exp)
            )
    for r in doc["sweep"]:
        o = r["ours"]
        case = f"{r['params']['obstacle']} lateral {r['params']['obstacle_lateral_m']:+.2f} m"
        ds = r["params"]["safe_distance_m"]
        out.append(
            check(
                "sweep: no collision", case, o["collisions"], o["collisions"] == 0 and o["status"] == "completed", "0, completed"
            )
        )
        out.append(
            check(
                "sweep: min clearance",
                case,
                o["min_clearance_m"],
                o["min_clearance_m"] is not None and o["min_clearance_m"] >= CLEARANCE_FRACTION * ds,
                f"≥ {CLEARANCE_FRACTION * ds:g} m",
            )
        )
    return out


def _approaches_table(doc: dict[str, Any]) -> str:
    """The approaches (Fig. 13) as a Markdown table."""
    rows = []
    for r in doc["approaches"]:
        o = r["ours"]
        rows.append(
            [
                r["params"]["approach"],
                fmt(r["params"]["line_y_m"], 2),
                o["side"],
                r["paper"]["side"],
                fmt(r["expected_side"]),
                o["shorter_side"],
                fmt(o["min_clearance_m"], 2),
                fmt(o["y_max_move_cm"], 1),
                " ".join(o["state_sequence"]),
            ]
        )
    return md_table(
        ["approach", "line y m", "ours", "paper", "expected", "shorter", "min clearance m", "y max move cm", "states"],
        rows,
        align="lrlllllrl",
    )


def _sweep_summary_table(doc: dict[str, Any]) -> str:
    """The sweep summary (one row per obstacle) as a Markdown table."""
    srows = []
    for s in doc["sweep_summary"]:
        srows.append(
            [
                s["obstacle"],
                s["runs"],
                f"{s['obstacle_lateral_range_m'][0]:+.2f} … {s['obstacle_lateral_range_m'][1]:+.2f}",
                s["completed"],
                s["collisions"],
                fmt(s["min_clearance_m"], 3),
                s["below_0.9_ds"],
                f"{s['right']} / {s['left']} / {s['no_avoidance']}",
                f"{s['shorter_chosen']} of {s['shorter_decidable']}",
            ]
        )
    return md_table(
        [
            "obstacle",
            "runs",
            "obstacle lateral m (+ left)",
            "completed",
            "collisions",
            "min clearance m",
            "< 0.9 d_s",
            "right / left / none",
            "shorter side chosen",
        ],
        srows,
    )


def _sweep_runs_table(doc: dict[str, Any]) -> str:
    """Every sweep run as a Markdown table."""
    drows = []
    for r in doc["sweep"]:
        o = r["ours"]
        drows.append(
            [
                r["params"]["obstacle"],
                f"{r['params']['obstacle_lateral_m']:+.2f}",
                o["side"],
                o["shorter_side"],
                fmt(o["shorter_chosen"]),
                fmt(o["min_clearance_m"], 3),
                o["collisions"],
            ]
        )
    return md_table(
        ["obstacle", "obstacle lateral m (+ left)", "side", "shorter", "shorter chosen", "min clearance m", "collisions"],
        drows,
        align="lrllrrr",
    )


def markdown(doc: dict[str, Any], details: bool = True) -> str:
    """The approaches and sweep tables; ``details`` adds every sweep run (collapsed)."""
    parts = [
        f"## {doc['title']}\n\n",
        "Approaches (Fig. 13), box at 10 %: the flight line y, the side taken by us and by the paper, the side "
        "docs/method.md §10 expects, the geometrically shorter side.\n\n",
        _approaches_table(doc),
    ]
    parts += [
        "\nSweep: lateral offsets across the whole avoid region in 0.05 m steps.\n\n",
        _sweep_summary_table(doc),
    ]
    if details:
        parts += [
            "\n<details><summary>Every sweep run</summary>\n\n",
            _sweep_runs_table(doc),
            "\n</details>\n",
        ]
    parts += ["\n", checks_markdown(doc["checks"])]
    return "".join(parts)
