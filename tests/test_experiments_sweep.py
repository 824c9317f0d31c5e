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
