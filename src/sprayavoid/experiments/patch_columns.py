"""Patch-on columns of the reproduction's spray missions (Segments 3 and 4; issue 11, docs/patch.md).

Beside each paper mission the reproduction flies a twin with the re-spray patch route
(``mission.patch = "end"``) and the real sprayer (``sprayer.rule = "speed"``: the pump runs only
at ≥ 1 m/s ground speed, with its on/off delays), shield on, as a new scenario flies them. The
paper's columns stay as they are (the paper's assumption: spray along the legs, no patch); the
patch-on table reports, per mission, the sprayable coverage of the lines alone and with the patch,
the ACP with the patch, the patch's extra flight time and what it could not reach, against the
issue's goals (sprayable coverage ≥ 99.5 % on Segment 3, ≥ 99 % on Segment 4; extra flight time
≤ 15 % of the lines' on Segment 3). They are reported, not counted among the paper's bands.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from .runner import RunSpec
from .tables import fmt, md_table

#: what the patch twin of a paper mission sets (a new scenario's defaults for these two)
PATCH_OVERRIDES = ('mission.patch="end"', 'sprayer.rule="speed"')
#: run id suffix of a patch twin
SUFFIX = "_patch"
#: the issue's goal for the extra flight time of the patch on Segment 3, % of the lines' time
PATCH_TIME_GOAL_PCT = 15.0
#: summary keys the patch table reads (records keep them: ``runner.OPTIONAL_METRIC_KEYS``)
KEYS = (
    "status",
    "coverage_pct",
    "sprayable_coverage_pct",
    "sprayable_coverage_before_patch_pct",
    "lines_time_s",
    "patch_time_s",
    "patch_time_pct",
    "patch_length_m",
    "patch_passes",
    "patch_unreachable_m2",
    "missed_near_obstacles_m2",
    "missed_slivers_m2",
    "min_clearance_m",
    "collisions",
)


def twins(specs: Sequence[RunSpec]) -> list[RunSpec]:
    """The patch twin of each paper mission: the same run with the patch and the real sprayer,
    a longer cost estimate (the patch flies after the lines) and no tick log."""
    return [
        replace(s, run_id=s.run_id + SUFFIX, overrides=(*s.overrides, *PATCH_OVERRIDES), params={**s.params, "patch": True},
                save_ticks=False, save_trajectory=False, save_coverage=False, cost=3.0 * s.cost)
        for s in specs
    ]  # fmt: skip


def split(records: Sequence[dict[str, Any]]) -> tuple[list[dict[str, Any]], dict[str, dict[str, Any]]]:
    """(the paper missions' records, the patch twins' records by their paper mission's run id)."""
    paper = [r for r in records if not r["params"].get("patch")]
    patch = {r["run_id"].removesuffix(SUFFIX): r for r in records if r["params"].get("patch")}
    return paper, patch


def row(rec: dict[str, Any] | None) -> dict[str, Any] | None:
    """The patch twin's figures (None: not flown)."""
    if rec is None:
        return None
    return {k: rec["metrics"].get(k) for k in KEYS}


def _meets(value: float | None, ok: bool) -> str:
    return "–" if value is None else ("met" if ok else "not met")


def markdown(cases: Sequence[tuple[str, dict[str, Any] | None]], coverage_goal_pct: float, time_goal: bool) -> str:
    """The patch-on table: one row per (case label, :func:`row`), with the issue's goals."""
    rows = []
    for label, p in cases:
        if p is None:
            continue
        cov, pct = p["sprayable_coverage_pct"], p["patch_time_pct"]
        time_cell = f"{fmt(p['patch_time_s'])} ({fmt(pct)} %)" if p["patch_time_s"] is not None else "–"
        goals = _meets(cov, cov is not None and cov >= coverage_goal_pct)
        if time_goal:
            goals += " / " + _meets(pct, pct is not None and pct <= PATCH_TIME_GOAL_PCT)
        rows.append([
            label, p["status"], fmt(p["sprayable_coverage_before_patch_pct"], 2), fmt(cov, 2), fmt(p["coverage_pct"], 2),
            fmt(p["lines_time_s"]), time_cell, fmt(p["patch_passes"]), fmt(p["patch_unreachable_m2"], 1),
            fmt(p["min_clearance_m"], 2), p["collisions"], goals,
        ])  # fmt: skip
    if not rows:
        return ""
    goal = f"sprayable ≥ {coverage_goal_pct:g} %" + (f" / patch ≤ {PATCH_TIME_GOAL_PCT:g} % of the lines" if time_goal else "")
    header = ["case", "status", "sprayable %, lines only", "sprayable %, with patch", "ACP % with patch", "lines s",
              "patch s (% of lines)", "passes", "unreachable m²", "min clearance m", "collisions", f"goal: {goal}"]  # fmt: skip
    return "".join([
        "\nPatch on (beyond the paper, docs/patch.md): the same missions with the re-spray patch route and the real "
        "sprayer (pump on at ≥ 1 m/s, with its delays), shield on. Sprayable = the ideal region less the obstacle "
        "footprints; unreachable = what no pass kept d_s from a footprint can spray.\n\n",
        md_table(header, rows),
    ])  # fmt: skip
