"""The public Python API (``import sprayavoid as sa``): loading, flying, typed results, tables,
figures in memory, saving — and that importing the package loads no compiled code."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import sprayavoid as sa
from sprayavoid.results import ExitStatus, Summary, TransitionEvent, state_sequence

SHORT = {"time_limit_s": 60.0}


@pytest.fixture(scope="module")
def seg1():
    return sa.run(sa.load_scenario("paper/segment1", liquid=0.1))


def test_import_loads_no_compiled_code_and_lists_the_api():
    code = "import sys, sprayavoid as sa; print(int('numba' in sys.modules)); print(','.join(dir(sa)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == "0"
    assert {"load_scenario", "run", "Result", "Summary", "ExitStatus", "identify", "sweep"} <= set(out[1].split(","))


def test_load_by_shipped_name_or_path_with_dict_or_string_overrides(tmp_path):
    by_name = sa.load_scenario("paper/segment1", liquid=0.5, overrides={"avoidance.shield": False, **SHORT})
    assert by_name.liquid_level == 0.5 and by_name.avoidance.shield is False and by_name.time_limit_s == 60.0
    path = tmp_path / "s.toml"
    path.write_text((sa.load_scenario("paper/segment1").file).read_text())
    by_path = sa.load_scenario(path, overrides=["avoidance.shield=false"])
    assert by_path.avoidance.shield is False
    assert "paper/segment1" in sa.shipped_scenarios()


@pytest.mark.parametrize("bad", [{"avoidance.shield": object()}, {"time_limit_s": float("nan")}])
def test_bad_override_values_are_config_errors(bad):
    with pytest.raises(sa.ConfigError):
        sa.load_scenario("paper/segment1", overrides=bad)


def test_an_unknown_scenario_name_is_a_config_error_listing_the_shipped_ones():
    with pytest.raises(sa.ConfigError, match="paper/segment1"):
        sa.load_scenario("no/such/scenario")


def test_run_gives_a_typed_summary_equal_to_the_summary_json(seg1):
    s = seg1.summary
    assert isinstance(s, Summary) and s.status is ExitStatus.COMPLETED and s.ok
    assert s.avoidances == 1 and s.collisions == 0 and s.min_clearance_m > 0.9
    assert Summary.from_dict(seg1.outcome.summary).to_dict() == seg1.outcome.summary
    assert s.extra["scenario"] == seg1.outcome.summary["scenario"]
    seq = s.state_sequence()
    assert seq[0] == "q0" and "q2" in seq and seq[-1] == "q0"
    assert all(isinstance(t, TransitionEvent) for t in s.transitions)
    assert state_sequence([t.to_dict() for t in s.transitions]) == seq


def test_tables_and_figures_in_memory_and_save(seg1, tmp_path):
    ticks, traj = seg1.ticks, seg1.trajectory
    assert ticks.num_rows > 100 and {"t", "x", "state", "shield"} <= set(ticks.column_names)
    assert traj.num_rows > ticks.num_rows and {"x", "y", "z", "phase"} <= set(traj.column_names)
    fig = seg1.plot_top_view()
    assert fig.axes and fig.axes[0].get_title().startswith(seg1.scenario.name)
    assert seg1.plot_timeseries().axes
    paths = seg1.save(tmp_path / "run")
    assert json.loads(paths["summary"].read_text())["status"] == "completed"
    assert paths["top_view"].is_file() and paths["log"].is_file()


def test_exit_status_covers_every_status_the_loop_reports():
    from sprayavoid.sim import loop

    src = Path(loop.__file__).read_text(encoding="utf-8")
    for status in ("completed", "collision", "blocked", "timeout", "diverged"):
        assert f'"{status}"' in src and ExitStatus(status).value == status
    with pytest.raises(ValueError):
        ExitStatus("crashed")
