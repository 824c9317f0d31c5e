"""Random field generator (`sprayavoid fields generate`) and the safety campaign (`sprayavoid campaign`)."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from shapely.geometry import LineString, Point

from sprayavoid.cli.main import cli
from sprayavoid.errors import ConfigError
from sprayavoid.experiments import campaign as cmp
from sprayavoid.mission.fields import (
    BOX_SIDE_M,
    CLUSTER_GAP_M,
    CLUSTER_SIZE,
    GENERATOR_VERSION,
    POLE_DIAMETER_M,
    ROUTE_OFFSET_M,
    TREE_DIAMETER_M,
    FieldOptions,
    connecting_legs,
    field_rng,
    field_toml,
    generate_field,
    route_waypoints,
    turn_points,
    write_fields,
)
from sprayavoid.mission.scenario import load_scenario, obstacle_footprint, scenario_from_dict
from sprayavoid.world.specs import BoxSpec, CylinderSpec

SPARSE = FieldOptions()
CLUSTERS = FieldOptions(clusters=True, obstacles=(6, 10))


def specs_of(raw):
    return [BoxSpec(**o) if o["type"] == "box" else CylinderSpec(**o) for o in raw["obstacles"]]


def many(options, n=60, seed=11):
    return [generate_field(field_rng(seed, i), options) for i in range(n)]


# --- generator ---------------------------------------------------------------------------
def test_the_same_seed_gives_byte_identical_files_whatever_the_count(tmp_path):
    a = write_fields(tmp_path / "a", 6, 3, SPARSE)
    b = write_fields(tmp_path / "b", 3, 3, SPARSE)
    assert [p.name for p in a] == [f"field_{i:05d}.toml" for i in range(6)]
    for p, q in zip(a, b, strict=False):
        assert p.read_bytes() == q.read_bytes()
    assert a[0].read_bytes() != a[1].read_bytes()
    assert field_toml(4, 0, SPARSE) != field_toml(3, 0, SPARSE)
    head = a[2].read_text().splitlines()[0]
    assert f"generator version {GENERATOR_VERSION}" in head and "seed 3" in head and "index 2" in head


def test_every_generated_file_loads_as_the_scenario_it_describes(tmp_path):
    paths = write_fields(tmp_path, 12, 5, SPARSE) + write_fields(tmp_path / "c", 12, 5, CLUSTERS)
    for p in paths:
        sc = load_scenario(p)
        m = sc.mission()
        assert m.speed_mps == 3.5 and m.path_gap_m == 3.0 and sc.liquid_level == 0.1
        assert 5 <= len(sc.obstacles) <= 10
        assert float(m.waypoints[1, 2]) == 3.0 and tuple(m.waypoints[0, :2]) == (0.0, 0.0)
        assert sc.safe_distance_m == 1.0


def test_obstacle_counts_kinds_sizes_and_heights_are_in_range():
    heights, kinds = [], set()
    for raw in many(SPARSE):
        obs = raw["obstacles"]
        assert 5 <= len(obs) <= 8
        for o in obs:
            kind = o["name"].split()[0]
            kinds.add(kind)
            heights.append(o["height_m"])
            if kind == "pole":
                assert o["type"] == "cylinder" and POLE_DIAMETER_M[0] <= o["diameter_m"] <= POLE_DIAMETER_M[1]
            elif kind == "tree":
                assert o["type"] == "cylinder" and TREE_DIAMETER_M[0] <= o["diameter_m"] <= TREE_DIAMETER_M[1]
            else:
                assert kind == "box" and o["type"] == "box"
                assert BOX_SIDE_M[0] <= o["length_m"] <= BOX_SIDE_M[1] and BOX_SIDE_M[0] <= o["width_m"] <= BOX_SIDE_M[1]
                assert -90.0 <= o["yaw_deg"] <= 90.0
            x, y = o["center_m"]
            assert -3.0 <= x <= 43.0 and -3.0 <= y <= 43.0
    assert kinds == {"pole", "tree", "box"}
    assert min(heights) >= 1.0 and max(heights) <= 8.0
    assert min(heights) < 2.5 and max(heights) > 6.0  # below, at and above the 3 m flight altitude
    assert any(2.5 <= h <= 3.5 for h in heights)


def test_only_the_asked_kinds_heights_and_counts():
    opts = FieldOptions(kinds=("pole",), obstacles=(2, 3), heights_m=(4.0, 5.0))
    for raw in many(opts, 20):
        assert 2 <= len(raw["obstacles"]) <= 3
        assert all(o["type"] == "cylinder" and o["diameter_m"] <= POLE_DIAMETER_M[1] for o in raw["obstacles"])
        assert all(4.0 <= o["height_m"] <= 5.0 for o in raw["obstacles"])


def test_sparse_obstacles_keep_the_spacing_and_clear_the_takeoff_point():
    for raw in many(SPARSE):
        fps = [obstacle_footprint(s) for s in specs_of(raw)]
        for a, b in itertools.combinations(fps, 2):
            assert a.distance(b) >= SPARSE.min_spacing_m - 1e-9
        assert min(fp.distance(Point(0.0, 0.0)) for fp in fps) > SPARSE.takeoff_clear_m


def test_clusters_are_groups_of_two_to_four_with_two_to_four_metre_gaps():
    for raw in many(CLUSTERS, 40):
        groups: dict[str, list] = {}
        for o, s in zip(raw["obstacles"], specs_of(raw), strict=True):
            groups.setdefault(o["name"].split(":")[0], []).append(obstacle_footprint(s))
        assert sum(len(g) for g in groups.values()) == len(raw["obstacles"])
        for members in groups.values():
            assert CLUSTER_SIZE[0] <= len(members) <= CLUSTER_SIZE[1]
            for i, fp in enumerate(members):
                nearest = min(fp.distance(q) for j, q in enumerate(members) if j != i)
                assert CLUSTER_GAP_M[0] - 1e-9 <= nearest <= CLUSTER_GAP_M[1] + 1e-9
        for (_, ga), (_, gb) in itertools.combinations(groups.items(), 2):
            assert min(a.distance(b) for a in ga for b in gb) >= CLUSTERS.min_spacing_m - 1e-9
        assert all(fp.distance(Point(0.0, 0.0)) > CLUSTERS.takeoff_clear_m for g in groups.values() for fp in g)


def test_obstacles_stand_at_line_ends_and_on_connecting_legs():
    wp = route_waypoints(SPARSE)
    ends = [Point(*p) for p in turn_points(wp)]
    legs = [LineString([a, b]) for a, b in connecting_legs(wp)]
    assert len(ends) == 29 and len(legs) == 14  # 15 lines (y = 0, 3, …, 39 and the far edge 40), the first from takeoff
    at_end = on_leg = total = 0
    for raw in many(SPARSE, 100):
        for s in specs_of(raw):
            fp = obstacle_footprint(s)
            total += 1
            at_end += min(fp.distance(e) for e in ends) <= ROUTE_OFFSET_M
            on_leg += min(fp.distance(leg) for leg in legs) == 0.0
    assert at_end >= 0.1 * total and on_leg >= 0.05 * total


def test_a_field_with_no_room_is_a_clear_error():
    with pytest.raises(ValueError, match="could not place 50 obstacles"):
        generate_field(np.random.default_rng(0), FieldOptions(size_x_m=10.0, size_y_m=10.0, obstacles=(50, 50)))


def test_generated_toml_round_trips_to_the_raw_table():
    import tomllib

    raw = generate_field(field_rng(1, 2), CLUSTERS, name="x")
    text = field_toml(1, 2, CLUSTERS)
    back = tomllib.loads(text)
    assert back["obstacles"] == generate_field(field_rng(1, 2), CLUSTERS, name="x")["obstacles"] == raw["obstacles"]
    assert back["mission"]["boustrophedon"]["x_range_m"] == [0.0, 40.0]
    scenario_from_dict(back)


# --- fields CLI ----------------------------------------------------------------------------
def test_fields_generate_writes_the_files(tmp_path):
    r = CliRunner().invoke(cli, ["fields", "generate", "--out", str(tmp_path), "--count", "3", "--seed", "9",
                                 "--size-m", "30x20", "--kinds", "pole,box", "--obstacles", "2-4", "--height-m", "2-6",
                                 "--liquid", "0.5", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["count"] == 3 and len(out["files"]) == 3
    for f in out["files"]:
        sc = load_scenario(f)
        assert sc.liquid_level == 0.5 and 2 <= len(sc.obstacles) <= 4
        assert sc.spec.mission.boustrophedon.x_range_m == (0.0, 30.0)
        assert sc.spec.mission.boustrophedon.y_range_m == (0.0, 20.0)
        assert all(2.0 <= o.height_m <= 6.0 for o in sc.obstacles)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--obstacles", "8-5"], "--obstacles"),
        (["--obstacles", "a"], "--obstacles"),
        (["--kinds", "pole,rock"], "--kinds"),
        (["--height-m", "0-2"], "--height-m"),
        (["--size-m", "40x"], "--size-m"),
        (["--liquid", "1.5"], "--liquid"),
        (["--min-spacing-m", "-1"], "--min-spacing-m"),
        (["--size-m", "10", "--obstacles", "60"], "could not place"),
    ],
)
def test_fields_generate_bad_options_are_one_line_and_exit_2(tmp_path, args, fragment):
    r = CliRunner().invoke(cli, ["fields", "generate", "--out", str(tmp_path / "o"), *args])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output and fragment in r.output
    assert r.output.count("\n") == 1


def test_options_are_validated():
    with pytest.raises(ConfigError):
        from sprayavoid.mission.fields import options_from

        options_from({"kinds": ("pole", "pole")})


# --- campaign ------------------------------------------------------------------------------
def test_the_full_campaign_has_the_group_sizes_asked_for():
    assert cmp.FULL_SIZES["sparse"] >= 1000 and cmp.FULL_SIZES["clusters"] >= 200 and cmp.FULL_SIZES["noise"] >= 200
    assert cmp.LEVELS == (0.1, 1.0)
    assert 40 <= 2 * cmp.QUICK_SIZES["sparse"] + 2 * cmp.QUICK_SIZES["clusters"] + cmp.QUICK_SIZES["noise"] + \
        2 * cmp.QUICK_SIZES["wind"] <= 60


def test_the_quick_plan_flies_every_group_with_its_settings(tmp_path):
    groups = {g.name: g for g in cmp.plan(tmp_path, seed=2, quick=True)}
    assert list(groups) == ["sparse-10", "sparse-100", "clusters-10", "clusters-100", "segment3-noise", "crosswind",
                            "headwind"]
    assert tuple(groups) == cmp.GROUP_NAMES
    assert {s.liquid_level for s in groups["sparse-100"].specs} == {1.0}
    first = groups["segment3-noise"].specs[0]
    noise = load_scenario(first.scenario_path(), overrides=first.overrides)
    assert noise.sensor_noise.radar_range_sigma_m == 0.1 and noise.sensor_noise.false_return_prob == 0.01
    assert len({s.overrides[-1] for s in groups["segment3-noise"].specs}) == cmp.QUICK_SIZES["noise"]  # one seed each
    wind = load_scenario(groups["crosswind"].specs[0].scenario_path(), overrides=groups["crosswind"].specs[0].overrides)
    assert wind.sim.drag and wind.sim.wind_mps == (0.0, 3.0, 0.0) and wind.vehicle.drag.quadratic_ns2_per_m2[0] > 0.0
    head = load_scenario(groups["headwind"].specs[0].scenario_path(), overrides=groups["headwind"].specs[0].overrides)
    assert head.sim.wind_mps == (-3.0, 0.0, 0.0)
    # a new seed gives new fields
    other = cmp.plan(tmp_path / "b", seed=3, quick=True)
    name = "fields/sparse/field_00000.toml"
    assert (tmp_path / name).read_text() != (tmp_path / "b" / name).read_text()
    assert other[4].specs[0].overrides != groups["segment3-noise"].specs[0].overrides


def test_campaign_groups_option_flies_only_those_and_rejects_unknown_names(tmp_path):
    runner = CliRunner()
    bad = runner.invoke(cli, ["campaign", "--quick", "--groups", "clusters-10,nope", "--out", str(tmp_path / "x")])
    assert bad.exit_code == 2 and "nope" in bad.output and "clusters-100" in bad.output
    assert not (tmp_path / "x" / "campaign.json").exists()
    ok = runner.invoke(cli, ["campaign", "--quick", "--groups", "segment3-noise", "--json", "--quiet",
                              "--workers", "1", "--out", str(tmp_path / "y")])
    assert ok.exit_code == 0, ok.output
    rep = json.loads((tmp_path / "y" / "campaign.json").read_text())
    assert [g["group"] for g in rep["groups"]] == ["segment3-noise"] and rep["runs"] == cmp.QUICK_SIZES["noise"]


def test_campaign_set_applies_to_every_mission_and_a_bad_value_fails_before_flying(tmp_path):
    groups = cmp.plan(tmp_path, seed=2, quick=True, overrides=['mission.patch="end"'])
    for g in groups:
        assert all(s.overrides[-1] == 'mission.patch="end"' for s in g.specs)
        s = g.specs[0]
        assert load_scenario(s.scenario_path(), overrides=list(s.overrides)).spec.mission.patch == "end"
    bad = CliRunner().invoke(cli, ["campaign", "--quick", "--groups", "sparse-10", "--set", 'mission.patch="sometimes"',
                                   "--quiet", "--out", str(tmp_path / "x")])
    assert bad.exit_code == 2 and "mission.patch" in bad.output and "Traceback" not in bad.output
    assert not list((tmp_path / "x").glob("runs/*/*/record.json"))  # nothing flown


def test_group_report_of_a_patch_campaign_counts_collisions_on_patch_legs():
    g = cmp.Group("g", "d", labels=[{"index": i, "liquid_level": 0.1} for i in range(3)])

    def rec(i, collisions, lines_time_s, pct):
        m = {"status": "collision" if collisions else "completed", "min_clearance_m": 1.0, "collisions": collisions,
             "coverage_pct": 99.0, "sprayable_coverage_pct": 99.0 + 0.25 * i, "sim_time_s": 10.0,
             "lines_time_s": lines_time_s, "patch_time_s": None if lines_time_s is None else pct, "patch_time_pct": pct}
        return {"run_id": f"r{i}", "safe_distance_m": 1.0, "metrics": m}

    # a collision on a line (the lines never finished), one on a patch leg, one clean run
    r = cmp.group_report(g, [rec(0, 1, None, None), rec(1, 1, 100.0, 40.0), rec(2, 0, 100.0, 20.0)], 1.0)
    assert r["collisions"] == 2 and r["patch_collisions"] == 1
    assert r["sprayable_coverage_pct"]["min"] == 99.0 and r["patch_time_pct"]["median"] == 30.0
    assert "patch_time_pct" not in cmp.group_report(g, [rec(0, 0, None, None)] * 3, 1.0)


def test_group_report_counts_and_percentiles():
    g = cmp.Group("g", "d", labels=[{"index": i, "liquid_level": 0.1} for i in range(4)])

    def rec(i, status, clear, shield=None):
        m = {"status": status, "reason": "r", "min_clearance_m": clear, "collisions": int(status == "collision"),
             "coverage_pct": 90.0 + i, "sim_time_s": 10.0}
        if shield is not None:
            m["shield_interventions"] = shield
        return {"run_id": f"r{i}", "safe_distance_m": 1.0, "metrics": m}

    recs = [rec(0, "completed", 1.2), rec(1, "collision", 0.3, 2), rec(2, "timeout", 0.85), rec(3, "blocked", None)]
    r = cmp.group_report(g, recs, 1.5)
    assert (r["runs"], r["collisions"], r["timeouts"], r["blocked"], r["diverged"]) == (4, 1, 1, 1, 0)
    assert r["clearance_m"]["min"] == 0.3 and r["clearance_m"]["median"] == 0.85 and r["clearance_ds"]["min"] == 0.3
    assert r["below_0_9_ds"] == 2 and r["below_0_5_ds"] == 1
    assert r["shield_interventions"]["total"] == 2 and r["shield_interventions"]["missions_with"] == 1
    assert r["coverage_pct"]["min"] == 90.0 and r["wall_seconds"] == 1.5
    fails = cmp.failures(g, recs)
    assert [f["run_id"] for f in fails] == ["r1", "r2", "r3"] and fails[0]["min_clearance_m"] == 0.3


def test_the_quick_campaign_has_no_collision(tmp_path):
    """The CI safety gate: 48 missions (random sparse and cluster fields at 10 % and 100 %, noisy
    Segment 3, cross and head wind); any collision fails."""
    rep = cmp.run_campaign(tmp_path, seed=0, quick=True)
    assert rep["runs"] == sum(g["runs"] for g in rep["groups"]) == 48
    # one pool for all groups: each group's wall time is its share of the campaign's
    assert all(math.isfinite(g["wall_seconds"]) and g["wall_seconds"] > 0 for g in rep["groups"])
    assert sum(g["wall_seconds"] for g in rep["groups"]) == pytest.approx(rep["wall_seconds"], rel=0.05)
    # the same field flown at two levels: one run folder per group
    assert {p.parent.parent.name for p in (tmp_path / "runs").rglob("record.json")} == {g["group"] for g in rep["groups"]}
    assert (tmp_path / "campaign.json").is_file()
    collided = [f for f in rep["failures"] if f["status"] == "collision"]
    assert rep["collisions"] == 0, json.dumps(collided, indent=1)
