"""The paper's reported results (docs/method.md §10), as data: Table 4 (Segment 1, re-aligned), the
Fig. 10 timeline, Segment 2's expected sides, Table 6 (Segment 3) and Segment 4's coverage.

Every value is the paper's, in the units of its tables; ``None`` where the paper gives none.

>>> TABLE4[0.10].time_s, TABLE4[1.00].roll_pos_deg
(25.8, None)
>>> TABLE6[(2.0, 1.00)].time_s, SEGMENT3_GAPS[2.0].ideal_area_m2
(389.5, 588.0)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

#: Source of every value below.
SOURCE = "Agronomy 2022, 12(4), 873 (docs/method.md §10)"


# --- Segment 1 (Table 4, Fig. 10) ---------------------------------------------------------
@dataclass(frozen=True)
class Table4Row:
    """One liquid level of Table 4 (single obstacle, ideal case).

    The extracted table is shifted by one row; docs/method.md §10 re-aligns it using the text (largest
    y move 128.6 cm, largest z fall at 25 %). The last row is uncertain; it has no roll values.
    """

    time_s: float
    y_max_move_cm: float
    z_max_fall_cm: float
    roll_pos_deg: float | None
    roll_neg_deg: float | None

    def as_dict(self) -> dict[str, float | None]:
        return asdict(self)


SEGMENT1_LEVELS = (0.10, 0.25, 0.50, 0.75, 0.90, 1.00)

TABLE4: dict[float, Table4Row] = {
    0.10: Table4Row(25.8, 127.1, 13.5, 10.8, 10.8),
    0.25: Table4Row(25.5, 126.8, 17.5, 12.2, 11.9),
    0.50: Table4Row(27.9, 125.2, 15.6, 11.1, 12.6),
    0.75: Table4Row(36.5, 128.6, 9.3, 8.2, 8.4),
    0.90: Table4Row(39.1, 121.1, 5.0, 4.7, 4.7),
    1.00: Table4Row(43.3, 117.4, 2.5, None, None),
}

#: Ideal lateral move of Segment 1: obstacle radius + d_s (the paper's text says 1.2 m, taking
#: the 0.2 m diameter as the radius), cm.
SEGMENT1_IDEAL_Y_MOVE_CM = 110.0
SEGMENT1_PAPER_IDEAL_Y_MOVE_CM = 120.0

#: The state sequence of a centred pole avoided to the right (docs/method.md §6.3).
SEGMENT1_STATE_SEQUENCE = ("q0", "q1", "q2", "q3", "q5", "q6", "q8", "q9", "q0")

#: Fig. 10c at 10 %: times of the events the text names (points a–g), s from takeoff start.
#: Point c (v_A reached, 10.1 s) is a speed, not a state change; the total is the text's 25.2 s.
FIG10_TIMELINE_S: dict[str, float] = {
    "forward": 5.0,  # a: fly-forward command (main flight starts)
    "slow_down": 9.4,  # b: q0 → q1
    "sidestep": 11.4,  # d: q2 → q3 (move right)
    "pass": 12.9,  # e: q5 → q6 (S1 confirms the crossing; forward again)
    "return": 15.4,  # f: q8 → q9 (S2 confirms the pass; move left)
    "on_line": 16.6,  # g: q9 → q0 (back on the path line)
    "total": 25.2,
}


# --- Segment 2 (Fig. 13) -------------------------------------------------------------------
#: Expected side per approach (docs/method.md §10): left-appearing → right, right-appearing → left. The
#: centre case has no expected side (the paper's text avoids it to the left, by the d3 ≥ d1 test).
SEGMENT2_EXPECTED_SIDE: dict[str, str | None] = {"left": "right", "centre": None, "right": "left"}
SEGMENT2_LEVEL = 0.10


# --- Segment 3 (Table 6) -------------------------------------------------------------------
@dataclass(frozen=True)
class MissionSet:
    """One path gap of Segment 3: speed, waypoint count, ideal length and area (Eq 30)."""

    path_gap_m: float
    speed_mps: float
    n_waypoints: int
    ideal_length_m: float
    ideal_area_m2: float


SEGMENT3_GAPS: dict[float, MissionSet] = {
    4.0: MissionSet(4.0, 5.0, 9, 175.0, 704.0),
    3.0: MissionSet(3.0, 3.5, 11, 215.0, 645.0),
    2.0: MissionSet(2.0, 2.5, 15, 295.0, 588.0),
}
SEGMENT3_LEVELS = (0.10, 0.25, 0.50, 0.75, 1.00)


@dataclass(frozen=True)
class Table6Row:
    """One mission of Table 6."""

    time_s: float
    avg_z_fall_cm: float
    length_m: float
    increase_m: float
    coverage_pct: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def _table6(gap: float, times, falls, lengths, increases, coverages) -> dict[tuple[float, float], Table6Row]:
    return {
        (gap, lv): Table6Row(t, f, ln, inc, c)
        for lv, t, f, ln, inc, c in zip(SEGMENT3_LEVELS, times, falls, lengths, increases, coverages, strict=True)
    }


TABLE6: dict[tuple[float, float], Table6Row] = {
    **_table6(
        4.0,
        (121.9, 124.2, 140.3, 198.1, 205.9),
        (3.13, 4.09, 3.29, 1.72, 0.56),
        (177.13, 177.67, 177.84, 178.12, 177.13),
        (2.13, 2.67, 2.84, 3.12, 2.13),
        (98.64, 98.58, 98.63, 98.90, 99.23),
    ),
    **_table6(
        3.0,
        (164.1, 165.2, 184.7, 254.6, 294.8),
        (1.74, 2.30, 2.07, 1.18, 0.34),
        (224.63, 225.03, 225.19, 225.00, 224.55),
        (9.63, 10.03, 10.19, 10.00, 9.55),
        (98.26, 98.22, 98.30, 98.55, 98.98),
    ),
    **_table6(
        2.0,
        (240.9, 243.3, 263.3, 338.8, 389.5),
        (0.80, 1.13, 1.27, 0.95, 0.33),
        (299.10, 299.68, 300.65, 301.22, 299.17),
        (4.10, 4.69, 5.65, 6.22, 4.17),
        (98.05, 98.08, 98.02, 98.13, 98.47),
    ),
}


def table6_mean_increase_m(gap: float) -> float:
    """Mean increased length of one path gap over its five levels, m."""
    vals = [r.increase_m for (g, _), r in TABLE6.items() if g == gap]
    return sum(vals) / len(vals)


# --- Segment 4 ------------------------------------------------------------------------------
SEGMENT4_LEVELS = (0.10, 0.50, 1.00)
SEGMENT4_SAFE_DISTANCE_M = 2.0
SEGMENT4_COVERAGE_PCT: dict[float, float] = {0.10: 95.41, 0.50: 94.87, 1.00: 95.35}
