"""`sprayavoid run` / `sprayavoid demo` end to end: files, figures, overrides, user errors."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from sprayavoid.cli.main import cli
from sprayavoid.metrics.summary import SUMMARY_KEYS
from sprayavoid.mission.scenario import shipped_scenario_path
from sprayavoid.sim.loop import TICK_COLUMNS

DEMO = str(shipped_scenario_path("demo"))


def invoke(*args):
    return CliRunner().invoke(cli, list(args))


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    r = invoke("run", DEMO, "--out", str(out), "--csv")
    return r, out


def test_run_writes_summary_logs_and_figures(demo_run):
    r, out = demo_run
    assert r.exit_code == 0, r.output
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed"
    for key in ("status", *SUMMARY_KEYS, "sim_time_s", "wall_time_s", "rtf", "scenario"):
        assert key in s
    assert s["scenario"]["liquid_level"] == pytest.approx(0.1)
    log = pq.read_table(out / "log.parquet")
    assert tuple(log.column_names) == TICK_COLUMNS
    assert log.num_rows > 150
    assert (out / "log.csv").read_text().splitlines()[0].replace('"', "").split(",") == list(TICK_COLUMNS)
    assert pq.read_table(out / "trajectory.parquet").num_rows > 3000
    for fig in ("top_view.png", "timeseries.png"):
        data = (out / fig).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert "coverage" in r.output and "completed" in r.output


def test_run_with_liquid_and_set_overrides(tmp_path):
    r = invoke("run", DEMO, "--out", str(tmp_path), "--liquid", "0.9", "--set", "mission.speed_mps=2.5",
               "--no-figures", "--quiet")
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["scenario"]["liquid_level"] == pytest.approx(0.9)
    assert s["scenario"]["mission"]["speed_mps"] == pytest.approx(2.5)
    assert not (tmp_path / "top_view.png").exists()


def test_collision_run_exits_nonzero_but_keeps_results(tmp_path):
    r = invoke("run", DEMO, "--out", str(tmp_path), "--set", "avoidance.enabled=false", "--no-figures", "--quiet")
    assert r.exit_code == 1
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "collision"
    assert (tmp_path / "log.parquet").exists() and (tmp_path / "trajectory.parquet").exists()


def expect_user_error(r, *fragments):
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    for f in fragments:
        assert f in r.output, r.output


@pytest.mark.parametrize(
    ("extra", "fragments"),
    [
        (("--liquid", "1.3"), ("liquid_level", "1")),
        (("--set", "colour=1"), ("colour", "unknown key")),
        (("--set", "obstacles[0].diameter_m=-0.2"), ("obstacles[0].diameter_m", "greater than 0")),
        (("--set", "obstacles[0].type='cone'"), ("obstacles[0]", "cone")),
        (("--set", "mission.waypoints_m=[[0.0, 0.0, 0.0]]"), ("mission.waypoints_m",)),
        (("--set", "obstacles[0].center_m=[-20.0, 0.0]"), ("obstacles[0]", "takeoff")),
        (("--set", "vehicle='missing.toml'"), ("vehicle", "not found")),
        (("--set", "avoidance.drift_m=0.7"), ("drift_m",)),
    ],
)
def test_bad_scenario_input_is_one_clear_message(tmp_path, extra, fragments):
    expect_user_error(invoke("run", DEMO, "--out", str(tmp_path), "--quiet", "--no-figures", *extra), *fragments)


def test_missing_scenario_file(tmp_path):
    expect_user_error(invoke("run", str(tmp_path / "nope.toml"), "--out", str(tmp_path)), "nope.toml", "not found")


def test_path_gap_must_be_positive(tmp_path):
    sc = shipped_scenario_path("paper/segment3_gap4")
    r = invoke("run", str(sc), "--out", str(tmp_path), "--set", "mission.boustrophedon.path_gap_m=0.0")
    expect_user_error(r, "path_gap_m")


def test_demo_command(tmp_path):
    r = invoke("demo", "--out", str(tmp_path))
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "summary.json").read_text())["avoidance_sides"] == ["right"]


def _earlier_run(folder, extra=()):
    """What an earlier `run --csv` with figures left behind (and ``extra`` files of the user's)."""
    for name in ("log.csv", "top_view.png", "timeseries.png", "summary.json", *extra):
        (folder / name).write_text("old")


def test_run_refuses_a_used_folder_without_force_and_touches_nothing(tmp_path):
    _earlier_run(tmp_path)
    r = invoke("run", "demo", "--out", str(tmp_path), "--no-figures", "--quiet")
    assert r.exit_code == 2 and "not empty" in r.output and "--force" in r.output, r.output
    assert (tmp_path / "summary.json").read_text() == "old" and (tmp_path / "log.csv").read_text() == "old"


def test_run_force_replaces_an_earlier_result_whole(tmp_path):
    _earlier_run(tmp_path)
    (tmp_path / ".log.parquet.abc.tmp").write_text("left by a killed run")
    r = invoke("run", "demo", "--out", str(tmp_path), "--no-figures", "--quiet", "--force")
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "completed"
    assert not (tmp_path / "log.csv").exists()
    assert not (tmp_path / "top_view.png").exists() and not (tmp_path / "timeseries.png").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.parquet", "summary.json", "trajectory.parquet"]


def test_run_force_never_deletes_files_it_did_not_write(tmp_path):
    _earlier_run(tmp_path, extra=("notes.txt",))
    r = invoke("run", "demo", "--out", str(tmp_path), "--no-figures", "--quiet", "--force")
    assert r.exit_code == 2 and "notes.txt" in r.output and "did not write" in r.output, r.output
    assert (tmp_path / "notes.txt").read_text() == "old" and (tmp_path / "summary.json").read_text() == "old"


def test_a_second_process_is_kept_out_of_a_folder_being_written(tmp_path):
    import subprocess
    import sys

    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (tmp_path / ".sprayavoid.lock").write_text(f"{other.pid}\n")
        r = invoke("run", "demo", "--out", str(tmp_path), "--no-figures", "--quiet")
        assert r.exit_code == 2 and f"pid {other.pid}" in r.output and "Traceback" not in r.output, r.output
        assert sorted(p.name for p in tmp_path.iterdir()) == [".sprayavoid.lock"]
    finally:
        other.kill()
        other.wait()
    # the same lock left by a process that is gone is taken over, and released after the run
    r = invoke("run", "demo", "--out", str(tmp_path), "--no-figures", "--quiet")
    assert r.exit_code == 0, r.output
    assert not (tmp_path / ".sprayavoid.lock").exists()


def test_run_json_prints_the_summary_and_the_files(tmp_path):
    r = invoke("run", "demo", "--out", str(tmp_path / "o"), "--no-figures", "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["summary"]["status"] == "completed" and doc["summary"]["avoidance_sides"] == ["right"]
    assert set(doc["written"]) == {"summary", "log", "trajectory"}


@pytest.mark.parametrize("cached", [False, True])
def test_the_first_run_says_it_compiles_the_simulator(tmp_path, monkeypatch, cached):
    from sprayavoid.sim.core import fly_steps

    index = tmp_path / "core.fly_steps.nbi"
    if cached:
        index.write_text("")
    monkeypatch.setattr(fly_steps._cache._cache_file, "_index_path", str(index))
    r = invoke("run", "demo", "--out", str(tmp_path / "o"), "--no-figures")
    assert r.exit_code == 0, r.output
    assert ("first run: compiling the simulator" in r.output) is not cached


def test_the_result_table_summarises_many_avoidances_on_one_line():
    from sprayavoid.cli.run import _sides

    assert _sides(2, ["right", "left"]) == "2 ['right', 'left']"
    assert _sides(1199, ["right"] * 600 + ["left"] * 599) == "1199 (left 599, right 600)"


def test_verbosity_levels_on_stderr(tmp_path):
    """-v says what is flown; the default shows warnings (a stale profile); -q errors only."""
    stale = tmp_path / "stale.toml"
    text = (Path(__file__).resolve().parents[1] / "src/sprayavoid/data/profiles/paper.toml").read_text(encoding="utf-8")
    stale.write_text(re.sub(r'(?m)^loop_hash = ".*"$', 'loop_hash = "0000000000000000"', text), encoding="utf-8")
    sc = tmp_path / "s.toml"
    sc.write_text(Path(DEMO).read_text(encoding="utf-8").replace("seed = 0", 'seed = 0\nprofile = "stale.toml"', 1),
                  encoding="utf-8")
    r = invoke("-v", "run", str(sc), "--out", str(tmp_path / "a"), "--no-figures", "--quiet")
    assert r.exit_code == 0 and "sprayavoid: info: flying" in r.output and "completed" in r.output, r.output
    import subprocess
    import sys

    def cli_stderr(*args):  # a real process: pytest records warnings itself in-process
        p = subprocess.run([sys.executable, "-c", "from sprayavoid.cli.main import main; main()", *args],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr
        return p.stderr

    err = cli_stderr("run", str(sc), "--out", str(tmp_path / "b"), "--no-figures", "--quiet")
    assert "sprayavoid: warning:" in err and "different version of the closed-loop code" in err and "info:" not in err
    assert cli_stderr("-q", "run", str(sc), "--out", str(tmp_path / "c"), "--no-figures", "--quiet").strip() == ""
