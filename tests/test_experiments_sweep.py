"""`sprayavoid sweep`: grid runs, results table, resume, bad sweep files."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from sprayavoid.cli.main import cli
from sprayavoid.errors import ConfigError
from sprayavoid.experiments.sweep import plan, run_sweep

SWEEP = """scenario = "demo"
repeats = 2
seed = 5
[grid]
liquid_level = [0.1, 1.0]
"avoidance.recovery" = ["timer", "position"]
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_plan_is_the_cartesian_product_times_repeats(tmp_path):
    sweep, specs, values = plan(write(tmp_path, SWEEP))
    assert len(specs) == 2 * 2 * 2
    assert {(v["liquid_level"], v["avoidance.recovery"], v["seed"]) for v in values} == {
        (lv, rec, s) for lv in (0.1, 1.0) for rec in ("timer", "position") for s in (5, 6)
    }
    assert all("seed=" in spec.overrides[-1] for spec in specs)
    assert len({spec.run_id for spec in specs}) == len(specs)


def test_sweep_runs_writes_results_and_resumes(tmp_path):
    p = write(tmp_path, SWEEP.replace("repeats = 2", "repeats = 1").replace('["timer", "position"]', '["position"]'))
    out = tmp_path / "out"
    calls = []
    s = run_sweep(p, out, workers=1, progress=lambda d, t, spec: calls.append(d))
    assert s["runs"] == 2 and s["status_counts"] == {"completed": 2} and s["collisions"] == 0
    table = pq.read_table(out / "results.parquet").to_pydict()
    assert table["liquid_level"] == [0.1, 1.0]
    assert all(st == "completed" for st in table["status"])
    assert table["avoidances"] == [1, 1]
    assert (out / "results.csv").is_file()
    assert json.loads((out / "sweep.json").read_text())["runs"] == 2
    # a second run reuses both finished runs: no run is flown again
    before = [(out / "runs" / "sweep" / r / "record.json").stat().st_mtime_ns for r in table["run_id"]]
    run_sweep(p, out, workers=1)
    after = [(out / "runs" / "sweep" / r / "record.json").stat().st_mtime_ns for r in table["run_id"]]
    assert before == after
    # --fresh redoes them
    run_sweep(p, out, workers=1, fresh=True)
    assert [(out / "runs" / "sweep" / r / "record.json").stat().st_mtime_ns for r in table["run_id"]] != before


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("colour = 1\n" + SWEEP, ("colour", "unknown key")),
        (SWEEP.replace("[0.1, 1.0]", "[]"), ("grid", "at least one value")),
        (SWEEP.replace("[0.1, 1.0]", "[0.1, 1.3]"), ("grid.liquid_level", "1.3")),
        (SWEEP + '"avoidance.colour" = [1]\n', ("grid.avoidance.colour", "unknown key")),
        (SWEEP.replace('scenario = "demo"', 'scenario = "nope.toml"'), ("scenario", "not found")),
        (SWEEP.replace("repeats = 2", "repeats = 0"), ("repeats", "greater than or equal to 1")),
    ],
)
def test_bad_sweep_files(tmp_path, text, fragments):
    p = write(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        plan(p)
    msg = exc.value.format()
    assert str(p) in msg
    for f in fragments:
        assert f in msg, msg
    r = CliRunner().invoke(cli, ["sweep", str(p), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "Traceback" not in r.output


# --- obstacles in the grid, and sweeps over scenario files -----------------------------------
OBSTACLE_GRID = """scenario = "demo"
[grid]
obstacles = [
    [{type = "cylinder", name = "thick", center_m = [0.0, 0.0], diameter_m = 0.8, height_m = 6.0}],
    [{type = "box", center_m = [0.0, 0.0], length_m = 1.0, width_m = 0.5, height_m = 6.0, yaw_deg = 30.0},
     {type = "cylinder", center_m = [10.0, 0.0], diameter_m = 0.2, height_m = 6.0}],
    [],
]
"""


def test_a_grid_of_obstacle_lists_becomes_the_scenarios_obstacles(tmp_path):
    from sprayavoid.mission.scenario import load_scenario

    sweep, specs, values = plan(write(tmp_path, OBSTACLE_GRID))
    assert len(specs) == 3
    flown = [load_scenario(s.scenario_path(), overrides=list(s.overrides)).obstacles for s in specs]
    assert [len(o) for o in flown] == [1, 2, 0]
    assert flown[0][0].diameter_m == 0.8 and flown[0][0].name == "thick"
    assert flown[1][0].type == "box" and flown[1][0].yaw_deg == 30.0 and flown[1][1].center_m == (10.0, 0.0)
    assert values[1]["obstacles"][1]["diameter_m"] == 0.2


def test_a_bad_obstacle_table_in_the_grid_names_the_grid_key(tmp_path):
    p = write(tmp_path, OBSTACLE_GRID.replace("diameter_m = 0.8", "diameter_m = -0.8"))
    with pytest.raises(ConfigError) as exc:
        plan(p)
    assert exc.value.field == "grid.obstacles[0].diameter_m"
    assert "greater than 0" in exc.value.format()


def test_inline_tables_with_nested_values_round_trip_through_the_override(tmp_path):
    from sprayavoid.experiments.sweep import _toml_literal
    from sprayavoid.mission.scenario import apply_overrides

    value = [{"type": "cylinder", "center_m": [1.5, -2.0], "name": 'a "q" b', "odd key": True}]
    assert apply_overrides({}, [f"obstacles={_toml_literal(value)}"])["obstacles"] == value


def _scenario_files(tmp_path, n=3):
    from sprayavoid.mission.fields import FieldOptions, write_fields

    return write_fields(tmp_path / "fields", n, 4, FieldOptions(size_x_m=12.0, size_y_m=6.0, obstacles=(1, 1),
                                                                 min_spacing_m=1.0, takeoff_clear_m=2.0, margin_m=0.0))


@pytest.mark.parametrize("entry", ['"fields/*.toml"', '"fields"', '"fields/"'])
def test_scenarios_as_a_pattern_or_a_folder_fly_every_file_at_every_grid_point(tmp_path, entry):
    files = _scenario_files(tmp_path)
    p = write(tmp_path, f'scenarios = [{entry}]\nrepeats = 2\n[grid]\nliquid_level = [0.1, 1.0]\n')
    sweep, specs, values = plan(p)
    assert len(specs) == 3 * 2 * 2
    assert sorted({s.scenario for s in specs}) == sorted(str(f.resolve()) for f in files)
    assert {v["scenario"] for v in values} == {f"fields/{f.name}" for f in files}
    assert len({s.run_id for s in specs}) == len(specs)
    assert specs[0].run_id == "fields__field_00000-run00000-s0"


def test_scenarios_lists_each_file_once_and_accepts_shipped_names(tmp_path):
    files = _scenario_files(tmp_path, 2)
    p = write(tmp_path, 'scenarios = ["fields/*.toml", "fields/field_00001.toml", "demo"]\n')
    _, specs, values = plan(p)
    assert [v["scenario"] for v in values][:2] == [f"fields/{f.name}" for f in files]
    assert len(specs) == 3 and specs[2].scenario.endswith("demo.toml")


def test_a_scenarios_sweep_runs_and_has_a_scenario_column(tmp_path):
    _scenario_files(tmp_path, 2)
    p = write(tmp_path, 'scenarios = ["fields"]\n')
    out = tmp_path / "out"
    s = run_sweep(p, out, workers=1)
    assert s["runs"] == 2 and s["scenarios"] == 2
    table = pq.read_table(out / "results.parquet").to_pydict()
    assert table["scenario"] == ["fields/field_00000.toml", "fields/field_00001.toml"]
    assert all(st in ("completed", "collision", "timeout", "blocked") for st in table["status"])


@pytest.mark.parametrize(
    ("text", "field", "fragment"),
    [
        ('scenarios = ["nothing/*.toml"]\n', "scenarios[0]", "matches no scenario file"),
        ('scenarios = []\n', "scenarios", "at least one"),
        ('scenario = "demo"\nscenarios = ["demo"]\n', None, "either scenario"),
        ("repeats = 1\n", None, "either scenario"),
        ('scenarios = ["fields"]\n[grid]\nliquid_level = [2.0]\n', "grid.liquid_level", "field_00000.toml"),
    ],
)
def test_bad_scenarios_entries(tmp_path, text, field, fragment):
    _scenario_files(tmp_path, 1)
    p = write(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        plan(p)
    assert exc.value.field == field and fragment in exc.value.format(), exc.value.format()


def test_a_bad_file_among_the_scenarios_is_named(tmp_path):
    files = _scenario_files(tmp_path, 2)
    files[1].write_text(files[1].read_text().replace("liquid_level = 0.1", "liquid_level = 7.0"))
    with pytest.raises(ConfigError) as exc:
        plan(write(tmp_path, 'scenarios = ["fields"]\n'))
    assert exc.value.field == "scenarios" and "field_00001.toml" in exc.value.format()
