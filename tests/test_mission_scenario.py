"""Scenario files: shipped scenarios load, every bad input of docs/method.md §11 has a clear message,
--set overrides work and bad ones are rejected."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import LineString

from sprayavoid.errors import ConfigError
from sprayavoid.mission.scenario import (
    Scenario,
    apply_overrides,
    list_shipped_scenarios,
    load_scenario,
    shipped_scenario_path,
    shipped_scenarios_dir,
)
from sprayavoid.vehicle.params import default_vehicle_path

REPO = Path(__file__).resolve().parents[1]

SEG3_OBSTACLES = [
    ("cylinder", (0.0, -3.0)),
    ("box", (10.0, -3.0)),
    ("cylinder", (-10.0, -9.0)),
    ("box", (15.0, -9.0)),
]

BASIC = """
name = "t"
liquid_level = 0.25

[mission]
waypoints_m = [[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [20.0, 0.0, 3.0]]
speed_mps = 3.5

[[obstacles]]
type = "cylinder"
center_m = [0.0, 0.0]
diameter_m = 0.2
height_m = 6.0
"""

BOUS = """
liquid_level = 0.5

[mission]
speed_mps = 3.5

[mission.boustrophedon]
x_range_m = [-20.0, 20.0]
y_range_m = [-12.0, 0.0]
path_gap_m = 3.0
altitude_m = 3.0
start_corner = "nw"
"""


def write(tmp_path: Path, text: str, name: str = "scenario.toml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def error_of(path: Path, **kw) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        load_scenario(path, **kw)
    return info.value


# --- shipped scenarios ------------------------------------------------------------------
EXPECTED_SHIPPED = {
    "demo",
    "paper/segment1",
    "paper/segment2_left",
    "paper/segment2_centre",
    "paper/segment2_right",
    "paper/segment3_gap4",
    "paper/segment3_gap3",
    "paper/segment3_gap2",
    "paper/segment4",
}


def test_all_expected_scenarios_ship() -> None:
    assert set(list_shipped_scenarios()) >= EXPECTED_SHIPPED


@pytest.mark.parametrize("name", sorted(EXPECTED_SHIPPED))
def test_every_shipped_scenario_loads(name: str) -> None:
    sc = load_scenario(shipped_scenario_path(name))
    assert isinstance(sc, Scenario)
    assert sc.vehicle_path == default_vehicle_path()
    assert sc.liquid_level == 0.10
    assert sc.mission().altitude_m == 3.0
    assert sc.time_limit_s >= 900.0
    json.dumps(sc.resolved_dict(), allow_nan=False)  # summary-ready


def test_repo_symlink_points_at_shipped_scenarios() -> None:
    link = REPO / "scenarios"
    assert link.is_symlink()
    assert not Path(link.readlink()).is_absolute()  # relative, works in any checkout
    assert link.resolve() == shipped_scenarios_dir().resolve()


@pytest.mark.parametrize("name", ["demo", "paper/segment1"])
def test_segment1_scenarios(name: str) -> None:
    sc = load_scenario(shipped_scenario_path(name))
    m = sc.mission()
    assert np.array_equal(m.waypoints, [[-20, 0, 0], [-20, 0, 3], [20, 0, 3]])
    assert m.speed_mps == 3.5
    (ob,) = sc.obstacles
    assert (ob.type, ob.center_m, ob.diameter_m, ob.height_m) == ("cylinder", (0.0, 0.0), 0.2, 6.0)
    assert sc.safe_distance_m == 1.0


@pytest.mark.parametrize(("side", "y"), [("left", -0.4), ("centre", 0.0), ("right", 0.4)])
def test_segment2_scenarios(side: str, y: float) -> None:
    sc = load_scenario(shipped_scenario_path(f"paper/segment2_{side}"))
    (ob,) = sc.obstacles
    assert (ob.type, ob.length_m, ob.width_m, ob.height_m, ob.yaw_deg) == ("box", 1.0, 0.4, 6.0, -45.0)
    assert np.all(sc.mission().waypoints[:, 1] == y)
    # the box is in the threat corridor |lateral| < d_s of the approach line
    fp, _ = sc.obstacle_footprints()[0]
    ys = np.asarray(fp.exterior.coords)[:, 1] - y
    assert ys.min() < 0.0 < ys.max() or min(abs(ys.min()), abs(ys.max())) < sc.safe_distance_m
    if side == "left":  # most of the box on the drone's left (+y)
        assert ys.max() > 0.8 and ys.min() > -0.2
    if side == "right":
        assert ys.min() < -0.8 and ys.max() < 0.2


@pytest.mark.parametrize(
    ("gap", "speed", "n_wp", "length"),
    [(4, 5.0, 9, 175.0), (3, 3.5, 11, 215.0), (2, 2.5, 15, 295.0)],
)
def test_segment3_scenarios(gap: int, speed: float, n_wp: int, length: float) -> None:
    sc = load_scenario(shipped_scenario_path(f"paper/segment3_gap{gap}"))
    m = sc.mission()
    assert (m.n_waypoints, m.ideal_length_m, m.speed_mps, m.path_gap_m) == (n_wp, length, speed, gap)
    assert [(o.type, o.center_m) for o in sc.obstacles] == SEG3_OBSTACLES
    assert sc.obstacles[3].yaw_deg == -45.0
    assert sc.obstacles[2].diameter_m == 0.75
    assert sorted(sc.field.boundary_m) == sorted([(-20.0, -12.0), (20.0, -12.0), (20.0, 0.0), (-20.0, 0.0)])
    assert sc.safe_distance_m == 1.0


def test_segment4_scenario() -> None:
    sc = load_scenario(shipped_scenario_path("paper/segment4"))
    assert sc.avoidance.safe_distance_multiplier == 4.0
    assert sc.safe_distance_m == 2.0
    m = sc.mission()
    assert (m.path_gap_m, m.speed_mps, m.n_waypoints) == (3.0, 3.5, 11)


# --- resolution -------------------------------------------------------------------------
def test_defaults_and_derived_values(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC)
    sc = load_scenario(p)
    assert sc.name == "t"
    assert sc.mission().path_gap_m == 3.0  # default swath of a waypoint mission
    assert sc.mission().takeoff_hold_s == 5.0
    assert sc.seed == 0 and sc.sim.physics_rate_hz == 1000 and sc.sim.wind_mps == (0.0, 0.0, 0.0)
    assert sc.sim.tank_drain is False and sc.sim.drag is False
    assert sc.profile_path is None
    # field defaults to the waypoints' bounding box grown by half the swath
    assert sorted(sc.field.boundary_m) == sorted([(-21.5, -1.5), (21.5, -1.5), (21.5, 1.5), (-21.5, 1.5)])
    assert sc.time_limit_s == 900.0
    # with a patch route the default is PATCH_TIME_LIMIT_FACTOR times longer (docs/patch.md)
    assert load_scenario(p, overrides=['mission.patch="end"']).time_limit_s == 3.0 * 900.0


def test_name_defaults_to_file_stem(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC.replace('name = "t"\n', ""), "my_run.toml")
    assert load_scenario(p).name == "my_run"


def test_relative_vehicle_and_profile_paths(tmp_path: Path) -> None:
    sub = tmp_path / "vehicles"
    sub.mkdir()
    (sub / "v.toml").write_text(default_vehicle_path().read_text())
    (tmp_path / "prof.toml").write_text("# profile\n")
    p = write(tmp_path, 'vehicle = "vehicles/v.toml"\nprofile = "prof.toml"\n' + BASIC)
    sc = load_scenario(p)
    assert sc.vehicle_path == (tmp_path / "vehicles" / "v.toml")
    assert sc.profile_path == tmp_path / "prof.toml"
    assert sc.vehicle.frame.arm_length_m == 0.5


def test_boustrophedon_field_is_the_default_field(tmp_path: Path) -> None:
    sc = load_scenario(write(tmp_path, BOUS))
    assert sc.field_polygon().area == 480.0
    assert sc.mission().n_waypoints == 11


def test_explicit_field(tmp_path: Path) -> None:
    sc = load_scenario(write(tmp_path, BASIC + "\n[field]\nboundary_m = [[-30, -5], [30, -5], [30, 5], [-30, 5]]\n"))
    assert sc.field_polygon().area == 600.0


def test_default_time_limit_grows_with_mission() -> None:
    sc = load_scenario(shipped_scenario_path("paper/segment3_gap2"))
    m = sc.mission()
    assert sc.time_limit_s > 3.0 * sum(leg.length_m for leg in m.legs) / m.speed_mps


def test_tank_drain_flow() -> None:
    sc = load_scenario(shipped_scenario_path("demo"), overrides=["sim.tank_drain=true", "sim.application_rate_l_per_ha=15"])
    assert sc.sim.tank_drain
    assert sc.sim.flow_lps_at(4.0, 3.0) == pytest.approx(15.0 * 3.0 * 4.0 / 1e4)
    sc = load_scenario(shipped_scenario_path("demo"), overrides=["sim.flow_lps=0.05"])
    assert sc.sim.flow_lps_at(4.0, 3.0) == 0.05


# --- bad input: one test per docs/method.md §11 / issue 5 error -------------------------------------
def assert_names(err: ConfigError, path: Path, field: str, *words: str) -> None:
    text = str(err)
    assert str(path) in text, text
    assert err.field == field, text
    assert f"field '{field}'" in text, text
    for w in words:
        assert w in text, text


def test_unknown_key(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC + '\n[avoidance]\nrecovry = "timer"\n')
    assert_names(error_of(p), p, "avoidance.recovry", "unknown key", "recovery")


def test_unknown_top_level_key(tmp_path: Path) -> None:
    p = write(tmp_path, "speed = 3\n" + BASIC)
    assert_names(error_of(p), p, "speed", "unknown key", "liquid_level")


def test_level_out_of_range(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC.replace("liquid_level = 0.25", "liquid_level = 1.3"))
    assert_names(error_of(p), p, "liquid_level", "less than or equal to 1", "1.3")


def test_negative_size(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC.replace("diameter_m = 0.2", "diameter_m = -0.2"))
    err = error_of(p)
    assert str(p) in str(err)
    assert err.field is not None and err.field.startswith("obstacles[0]") and err.field.endswith("diameter_m")
    assert "greater than 0" in str(err) and "-0.2" in str(err)


def test_single_waypoint(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC.replace("[[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [20.0, 0.0, 3.0]]", "[[-20.0, 0.0, 0.0]]"))
    assert_names(error_of(p), p, "mission.waypoints_m", "at least 2 waypoints", "got 1")


def test_obstacle_at_takeoff_point(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC.replace("center_m = [0.0, 0.0]", "center_m = [-20.0, 0.0]"))
    assert_names(error_of(p), p, "obstacles[0]", "takeoff point", "l_DA = 0.5 m")


def test_obstacle_within_arm_length_of_takeoff(tmp_path: Path) -> None:
    # edge 0.45 m from the takeoff point: inside the 0.5 m arm reach
    p = write(tmp_path, BASIC.replace("center_m = [0.0, 0.0]", "center_m = [-20.0, 0.55]"))
    assert_names(error_of(p), p, "obstacles[0]", "0.45 m from the takeoff point")
    # 0.6 m away is fine
    ok = write(tmp_path, BASIC.replace("center_m = [0.0, 0.0]", "center_m = [-20.0, 0.7]"), "ok.toml")
    assert load_scenario(ok).obstacles[0].center_m == (-20.0, 0.7)


def test_second_obstacle_named_by_index(tmp_path: Path) -> None:
    extra = '\n[[obstacles]]\ntype = "box"\ncenter_m = [-20.5, 0.0]\nlength_m = 0.4\nwidth_m = 0.4\nheight_m = 3.0\n'
    p = write(tmp_path, BASIC + extra)
    assert_names(error_of(p), p, "obstacles[1]", "box")


@pytest.mark.parametrize("gap", ["0.0", "-2.0"])
def test_path_gap_not_positive(tmp_path: Path, gap: str) -> None:
    p = write(tmp_path, BOUS.replace("path_gap_m = 3.0", f"path_gap_m = {gap}"))
    assert_names(error_of(p), p, "mission.boustrophedon.path_gap_m", "greater than 0")


def test_a_path_gap_too_small_for_the_field_is_a_config_error(tmp_path: Path) -> None:
    """Lines 1 mm apart make connecting legs of no length: one message naming the field, not a
    traceback from the route's construction (found with ``--set mission.boustrophedon.path_gap_m=0.001``)."""
    p = write(tmp_path, BOUS.replace("path_gap_m = 3.0", "path_gap_m = 0.001"))
    assert_names(error_of(p), p, "mission.boustrophedon.path_gap_m", "too small")


def test_unknown_obstacle_type(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC.replace('type = "cylinder"', 'type = "cone"'))
    assert_names(error_of(p), p, "obstacles[0]", "'cone'", "'cylinder'", "'box'", "'polygon'")


def test_missing_vehicle_file(tmp_path: Path) -> None:
    p = write(tmp_path, 'vehicle = "no_such_vehicle.toml"\n' + BASIC)
    assert_names(error_of(p), p, "vehicle", "vehicle file not found", "no_such_vehicle.toml")


def test_missing_profile_file(tmp_path: Path) -> None:
    p = write(tmp_path, 'profile = "nope.json"\n' + BASIC)
    assert_names(error_of(p), p, "profile", "not found")


def test_invalid_vehicle_file_names_the_vehicle_file(tmp_path: Path) -> None:
    (tmp_path / "bad.toml").write_text(default_vehicle_path().read_text().replace("mass_kg = 20.0", "mass_kg = -1.0"))
    p = write(tmp_path, 'vehicle = "bad.toml"\n' + BASIC)
    err = error_of(p)
    assert "bad.toml" in str(err) and err.field == "frame.mass_kg"


def test_missing_scenario_file(tmp_path: Path) -> None:
    err = error_of(tmp_path / "none.toml")
    assert "file not found" in str(err) and "none.toml" in str(err)


def test_not_toml(tmp_path: Path) -> None:
    p = write(tmp_path, "liquid_level = = 1\n")
    assert "not valid TOML" in str(error_of(p))


@pytest.mark.parametrize(
    ("old", "new", "field", "words"),
    [
        ("[[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [20.0, 0.0, 3.0]]", "[[-20.0, 0.0, 0.0], [-19.0, 0.0, 3.0]]",
         "mission.waypoints_m", ("directly above",)),
        ("[[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [20.0, 0.0, 3.0]]", "[[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [-20.0, 0.0, 5.0]]",
         "mission.waypoints_m", ("same horizontal position",)),
        ("[[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [20.0, 0.0, 3.0]]", "[[-20.0, 0.0, -1.0], [-20.0, 0.0, 3.0]]",
         "mission.waypoints_m", ("z = -1", "0 … 1000")),
        ("speed_mps = 3.5", "speed_mps = 0.0", "mission.speed_mps", ("greater than 0",)),
        ("speed_mps = 3.5", "speed_mps = 3.5\nswath_width_m = -3", "mission.swath_width_m", ("greater than 0",)),
        ("liquid_level = 0.25", "liquid_level = 0.25\nseed = -1", "seed", ("greater than or equal to 0",)),
        ("liquid_level = 0.25", "liquid_level = 0.25\ntime_limit_s = 0", "time_limit_s", ("greater than 0",)),
        ("height_m = 6.0", "height_m = 6.0\nheight = 3", "obstacles[0].height", ("unknown key",)),
    ],
)  # fmt: skip
def test_more_bad_values(tmp_path: Path, old: str, new: str, field: str, words: tuple[str, ...]) -> None:
    p = write(tmp_path, BASIC.replace(old, new))
    assert_names(error_of(p), p, field, *words)


def test_both_or_neither_route(tmp_path: Path) -> None:
    both = BOUS.replace("speed_mps = 3.5", "speed_mps = 3.5\nwaypoints_m = [[0.0, 0.0, 0.0], [0.0, 0.0, 3.0]]")
    p = write(tmp_path, both)
    assert_names(error_of(p), p, "mission", "exactly one")
    neither = BASIC.replace("waypoints_m = [[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [20.0, 0.0, 3.0]]\n", "")
    p = write(tmp_path, neither, "neither.toml")
    assert_names(error_of(p), p, "mission", "exactly one")


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ('start_corner = "nw"', 'start_corner = "north"', ("'sw', 'se', 'nw', 'ne'", "'north'")),
        ("x_range_m = [-20.0, 20.0]", "x_range_m = [20.0, -20.0]", ("min < max",)),
        ("x_range_m = [-20.0, 20.0]\n", "", ("both x_range_m and y_range_m",)),
        ("altitude_m = 3.0", "altitude_m = -3.0", ("greater than 0",)),
    ],
)
def test_bad_boustrophedon(tmp_path: Path, old: str, new: str, words: tuple[str, ...]) -> None:
    p = write(tmp_path, BOUS.replace(old, new))
    err = error_of(p)
    assert str(p) in str(err) and err.field is not None and err.field.startswith("mission.boustrophedon")
    for w in words:
        assert w in str(err), str(err)


def test_concave_polygon_field_gets_a_cell_route(tmp_path: Path) -> None:
    u_shape = "polygon_m = [[0, 0], [12, 0], [12, 10], [8, 10], [8, 4], [4, 4], [4, 10], [0, 10]]"
    text = BOUS.replace("x_range_m = [-20.0, 20.0]\ny_range_m = [-12.0, 0.0]", u_shape)
    sc = load_scenario(write(tmp_path, text))
    plan = sc.coverage_plan()
    assert plan is not None and len(plan.cells) >= 2
    field = sc.field_polygon().buffer(1e-9)
    assert all(field.covers(line) for line in plan.line_strings())
    m = sc.mission()
    assert m.spray_legs is not None and len(m.spray_legs) == len(m.legs)


def test_self_intersecting_polygon_field_rejected(tmp_path: Path) -> None:
    text = BOUS.replace("x_range_m = [-20.0, 20.0]\ny_range_m = [-12.0, 0.0]", "polygon_m = [[0, 0], [10, 10], [10, 0], [0, 10]]")
    err = error_of(write(tmp_path, text))
    assert err.field == "mission.boustrophedon" and "self-intersection" in str(err)


def test_convex_polygon_field(tmp_path: Path) -> None:
    text = BOUS.replace("x_range_m = [-20.0, 20.0]\ny_range_m = [-12.0, 0.0]", "polygon_m = [[0, 0], [10, 0], [5, 8]]")
    text = text.replace('start_corner = "nw"', 'start_corner = "sw"')
    sc = load_scenario(write(tmp_path, text))
    assert sc.mission().waypoints[0].tolist() == [0.0, 0.0, 0.0]
    assert sc.field_polygon().area == pytest.approx(40.0)


def test_wind_limit(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC + "\n[sim]\nwind_mps = [60.0, 0.0, 0.0]\n")
    assert_names(error_of(p), p, "sim.wind_mps", "0 … 50 m/s")


def test_flow_given_twice(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC + "\n[sim]\napplication_rate_l_per_ha = 10.0\nflow_lps = 0.1\n")
    assert_names(error_of(p), p, "sim", "either application_rate_l_per_ha or flow_lps")


# --- overrides ----------------------------------------------------------------------------
def test_overrides_apply(tmp_path: Path) -> None:
    p = write(tmp_path, BOUS)
    sc = load_scenario(
        p,
        overrides=[
            "liquid_level=0.75",
            'avoidance.recovery="position"',
            "avoidance.safety_layer=false",
            "mission.boustrophedon.path_gap_m=4",
            "sim.wind_mps=[1.0, 0.0, 0.0]",
            "seed=42",
        ],
    )
    assert sc.liquid_level == 0.75
    assert sc.avoidance.recovery == "position"
    assert sc.avoidance.safety_layer is False
    assert sc.mission().n_waypoints == 9
    assert sc.sim.wind_mps == (1.0, 0.0, 0.0)
    assert sc.seed == 42
    assert sc.resolved_dict()["overrides"][0] == "liquid_level=0.75"


def test_override_list_items_both_syntaxes() -> None:
    path = shipped_scenario_path("paper/segment3_gap4")
    a = load_scenario(path, overrides=["obstacles[2].diameter_m=1.0"])
    b = load_scenario(path, overrides=["obstacles.2.diameter_m=1.0"])
    assert a.obstacles[2].diameter_m == b.obstacles[2].diameter_m == 1.0


def test_bare_word_is_a_string() -> None:
    sc = load_scenario(shipped_scenario_path("demo"), overrides=["avoidance.recovery=position"])
    assert sc.avoidance.recovery == "position"


def test_liquid_option_wins(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC)
    assert load_scenario(p, overrides=["liquid_level=0.3"], liquid=0.9).liquid_level == 0.9
    # a file without a level is fine when --liquid gives it
    q = write(tmp_path, BASIC.replace("liquid_level = 0.25\n", ""), "nolevel.toml")
    assert load_scenario(q, liquid=0.5).liquid_level == 0.5
    assert error_of(q).field == "liquid_level"


def test_apply_overrides_does_not_mutate_input() -> None:
    raw = {"liquid_level": 0.1, "avoidance": {"recovery": "timer"}}
    out = apply_overrides(raw, ['avoidance.recovery="position"', "sim.drag=true"])
    assert raw == {"liquid_level": 0.1, "avoidance": {"recovery": "timer"}}
    assert out == {"liquid_level": 0.1, "avoidance": {"recovery": "position"}, "sim": {"drag": True}}


@pytest.mark.parametrize(
    ("override", "field", "words"),
    [
        ("avoidance.nope=1", "avoidance.nope", ("unknown key", "--set")),
        ("nope=1", "nope", ("unknown key",)),
        ("liquid_level=1.3", "liquid_level", ("less than or equal to 1", "--set")),
        ('avoidance.recovery="sideways"', "avoidance.recovery", ("'timer'", "'position'")),
        ("mission.boustrophedon.path_gap_m=0", "mission.boustrophedon.path_gap_m", ("greater than 0",)),
        ("obstacles[9].diameter_m=1", "obstacles[9].diameter_m", ("out of range",)),
        ("liquid_level.x=1", "liquid_level.x", ("not a table",)),
    ],
)
def test_bad_overrides_rejected(tmp_path: Path, override: str, field: str, words: tuple[str, ...]) -> None:
    p = write(tmp_path, BOUS + '\n[[obstacles]]\ntype = "cylinder"\ncenter_m = [0.0, -3.0]\ndiameter_m = 0.2\nheight_m = 6.0\n')
    err = error_of(p, overrides=[override])
    assert err.field == field, str(err)
    assert str(p) in str(err)
    for w in words:
        assert w in str(err), str(err)


@pytest.mark.parametrize("override", ["novalue", "=3", "a..b=1", "a b=1"])
def test_malformed_override_syntax(tmp_path: Path, override: str) -> None:
    p = write(tmp_path, BASIC)
    err = error_of(p, overrides=[override])
    assert "--set" in str(err)


def test_liquid_option_out_of_range(tmp_path: Path) -> None:
    err = error_of(write(tmp_path, BASIC), liquid=1.3)
    assert err.field == "liquid_level" and "--liquid" in str(err)


def test_override_cannot_place_obstacle_on_takeoff(tmp_path: Path) -> None:
    p = write(tmp_path, BASIC)
    err = error_of(p, overrides=["obstacles[0].center_m=[-20.0, 0.1]"])
    assert err.field == "obstacles[0]" and "takeoff" in str(err)


# --- the format documentation covers every field -----------------------------------------
def _documented_fields() -> dict[str, list[str]]:
    from sprayavoid.avoidance.options import AvoidanceOptions
    from sprayavoid.mission.scenario import BoustrophedonSpec, GeoSpec, MissionSpec, ScenarioFile, SimOptions
    from sprayavoid.sensors.noise import SensorNoise
    from sprayavoid.world.specs import BoxSpec, CylinderSpec, FieldSpec, PolygonSpec

    models = [ScenarioFile, MissionSpec, BoustrophedonSpec, GeoSpec, SimOptions, AvoidanceOptions, SensorNoise]
    models += [CylinderSpec, BoxSpec, PolygonSpec, FieldSpec]
    return {m.__name__: list(m.model_fields) for m in models}


def test_docs_describe_every_scenario_field() -> None:
    text = (REPO / "docs" / "scenarios.md").read_text()
    forms = ("`{}", "`[{}]`", "`[[{}]]`")  # a key, a table or an array of tables
    missing = [
        f"{model}.{name}"
        for model, names in _documented_fields().items()
        for name in names
        if not any(f.format(name) in text for f in forms)
    ]
    assert not missing, f"docs/scenarios.md does not describe: {missing}"


HOLED = BOUS.replace(
    "x_range_m = [-20.0, 20.0]\ny_range_m = [-12.0, 0.0]",
    "x_range_m = [0.0, 30.0]\ny_range_m = [0.0, 20.0]\nholes_m = [[[10, 8], [14, 8], [14, 12], [10, 12]]]",
)


def test_holes_give_a_cell_route_that_keeps_d_s(tmp_path: Path) -> None:
    sc = load_scenario(write(tmp_path, HOLED))
    plan = sc.coverage_plan()
    assert plan is not None
    (zone,) = sc.keep_out_polygons()
    m = sc.mission()
    route = LineString(m.waypoints[1:, :2])
    assert route.distance(zone) >= sc.safe_distance_m - 1e-6
    assert m.spray_legs is not None and not all(m.spray_legs)
    assert sc.resolved_dict()["mission"]["keep_out_m"]


@pytest.mark.parametrize(
    ("hole", "words"),
    [
        ("[[[40, 8], [44, 8], [44, 12]]]", ["holes_m[0]", "outside the field"]),
        ("[[[10, 8], [14, 12], [14, 8], [10, 12]]]", ["holes_m[0]", "simple polygon"]),
        ("[[[-1, -1], [31, -1], [31, 21], [-1, 21]]]", ["cover the whole field"]),
    ],
)
def test_bad_holes_rejected(tmp_path: Path, hole: str, words: list[str]) -> None:
    text = HOLED.replace("holes_m = [[[10, 8], [14, 8], [14, 12], [10, 12]]]", f"holes_m = {hole}")
    err = error_of(write(tmp_path, text))
    assert err.field is not None and err.field.startswith("mission.boustrophedon")
    for w in words:
        assert w in str(err), str(err)


def test_hole_splitting_the_field_rejected(tmp_path: Path) -> None:
    wall = "holes_m = [[[10, -1], [12, -1], [12, 21], [10, 21]]]"
    text = HOLED.replace("holes_m = [[[10, 8], [14, 8], [14, 12], [10, 12]]]", wall)
    err = error_of(write(tmp_path, text))
    assert err.field == "mission.boustrophedon" and "split the field" in str(err)


def test_auto_direction_on_a_convex_field_keeps_the_single_boustrophedon(tmp_path: Path) -> None:
    text = BOUS.replace('start_corner = "nw"', 'start_corner = "nw"\ndirection_deg = "auto"')
    sc = load_scenario(write(tmp_path, text))
    assert sc.coverage_plan() is None and sc.mission().spray_legs is None
    ys = set(np.round(sc.mission().waypoints[1:, 1], 9))
    assert len(ys) == 5  # the 40 × 12 m field, lines along x: 12 / 3 + 1 lines
