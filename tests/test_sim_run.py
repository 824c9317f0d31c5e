"""The closed mission loop end to end (issue 5): Segment 1 behaviour, repeatability, leg
completion by progress, stop statuses, decimation accuracy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.app.run import run_scenario
from sprayavoid.mission.scenario import load_scenario, shipped_scenario_path
from sprayavoid.sim.loop import TICK_COLUMNS

DEMO = shipped_scenario_path("demo")


@pytest.fixture(scope="module")
def demo_outcome():
    return run_scenario(load_scenario(DEMO))


def visited(transitions) -> list[str]:
    """States in the order visited, q2 included (it is decided within a tick)."""
    seq = ["q0"]
    for tr in transitions:
        for ev in tr["events"]:
            src = ev.split("_", 1)[0]
            if src != seq[-1]:
                seq.append(src)
        if tr["to"] != seq[-1]:
            seq.append(tr["to"])
    return seq


def test_segment1_avoids_right_with_the_paper_sequence(demo_outcome):
    s = demo_outcome.summary
    assert s["status"] == "completed"
    assert s["collisions"] == 0
    assert s["avoidances"] == 1 and s["avoidance_sides"] == ["right"]
    assert visited(s["transitions"]) == ["q0", "q1", "q2", "q3", "q5", "q6", "q8", "q9", "q0"]
    assert s["min_clearance_m"] >= 0.9 * 1.0
    assert 110.0 <= s["y_max_move_cm"] <= 160.0
    # the vehicle went right (−y) of the pole and came back to the line
    y = demo_outcome.result.dense[:, 2]
    assert y.min() < -1.0 and abs(y[-1]) < 0.05


def test_tick_log_has_the_required_columns(demo_outcome):
    ticks = demo_outcome.result.ticks
    assert tuple(ticks) == TICK_COLUMNS
    n = len(ticks["t"])
    assert n == pytest.approx(demo_outcome.result.sim_time_s * 10, abs=2)
    assert all(len(v) == n for v in ticks.values())
    d1 = ticks["d1_m"]
    assert np.all((d1 <= 5.0) & (d1 >= 0.0))
    assert np.any(d1 == 5.0) and np.any(d1 < 5.0)  # exactly max with no return, less when touched
    nothing = np.isnan(ticks["d0_m"])
    assert np.any(nothing) and np.all(np.isnan(ticks["phi_deg"][nothing]))


def test_run_is_bit_for_bit_repeatable_with_noise():
    sets = ["sensor_noise.radar_range_sigma_m=0.05", "sensor_noise.laser_range_sigma_m=0.02", "sensor_noise.dropout_prob=0.02"]
    a = run_scenario(load_scenario(DEMO, overrides=[*sets, "seed=7"]))
    b = run_scenario(load_scenario(DEMO, overrides=[*sets, "seed=7"]))
    c = run_scenario(load_scenario(DEMO, overrides=[*sets, "seed=8"]))
    assert np.array_equal(a.result.dense, b.result.dense)
    assert np.array_equal(a.result.ticks["d0_m"], b.result.ticks["d0_m"], equal_nan=True)
    assert not np.array_equal(a.result.ticks["d0_m"], c.result.ticks["d0_m"], equal_nan=True)


def test_leg_ends_by_progress_when_avoidance_overshoots_the_waypoint():
    # a pole 0.5 m before the goal: the pass carries the vehicle beyond x = 20
    sc = load_scenario(DEMO, overrides=["obstacles[0].center_m=[19.5, 0.0]"])
    out = run_scenario(sc)
    assert out.summary["status"] == "completed"
    assert out.summary["avoidances"] == 1
    assert out.result.dense[:, 1].max() > 20.0


def test_collision_run_stops_with_status_and_keeps_logs():
    out = run_scenario(load_scenario(DEMO, overrides=["avoidance.enabled=false"]))
    assert out.result.status == "collision"
    # the whole body counts (issue 15): the pole on the flight line passes between the rotor discs
    # and meets the tank's front face (0.2 m ahead of the centre, below the arms' hub)
    assert "the tank touched obstacle" in out.result.reason
    assert out.summary["status"] == "collision" and out.summary["collisions"] >= 1
    assert out.summary["contact_part"] == "tank" and out.summary["min_body_clearance_m"] == 0.0
    assert out.summary["mission_time_s"] is None
    # the tank met the pole (surface at x = −0.1) in the last tick (≤ 0.1 s at 3.5 m/s)
    assert -0.1 - 0.2 - 0.36 <= out.result.dense[-1, 1] <= -0.1 - 0.2 + 0.36


def test_timeout_status():
    out = run_scenario(load_scenario(DEMO, overrides=["time_limit_s=8.0"]))
    assert out.result.status == "timeout"
    assert out.result.sim_time_s == pytest.approx(8.0, abs=0.11)


def test_diverging_run_stops_with_status_and_keeps_logs(tmp_path, vehicle_text):
    # slow motors (0.5 s lag) under a fast attitude loop: the attitude runs away
    bad = vehicle_text.replace("time_constant_s = 0.05", "time_constant_s = 0.5")
    bad += "\n[control]\nrate_kp = [40.0, 40.0, 6.0]\natt_kp = [10.0, 10.0, 2.0]\n"
    (tmp_path / "v.toml").write_text(bad)
    # its own profile (the shipped table relabelled): the shipped one would be stale for it
    from sprayavoid.sysid.profile import default_profile_path
    from sprayavoid.vehicle.params import default_vehicle, load_vehicle

    sc_text = DEMO.read_text().replace('name = "demo"', 'name = "demo"\nvehicle = "v.toml"\nprofile = "p.toml"')
    (tmp_path / "s.toml").write_text(sc_text)
    from sprayavoid.errors import ConfigError

    with pytest.raises(ConfigError, match="profile"):
        load_scenario(tmp_path / "s.toml")  # the profile file does not exist yet
    text = default_profile_path().read_text()
    own_hash = load_vehicle(tmp_path / "v.toml").dynamics_hash()
    (tmp_path / "p.toml").write_text(text.replace(default_vehicle().dynamics_hash(), own_hash))
    out = run_scenario(load_scenario(tmp_path / "s.toml"))
    assert out.summary["status"] == "diverged"
    assert "attitude" in out.summary["reason"] or "ground" in out.summary["reason"]
    assert len(out.result.dense) > 1000 and len(out.result.ticks["t"]) > 10


def test_obstacle_free_paper_mission_full_coverage():
    sc = load_scenario(shipped_scenario_path("paper/segment3_gap4"), overrides=["obstacles=[]"], liquid=0.5)
    s = run_scenario(sc).summary
    assert s["status"] == "completed"
    # a real vehicle rounds and slightly overshoots the corners: ≈ 100 % and ≈ 0, not exactly
    assert s["coverage_pct"] >= 99.5
    assert s["ideal_length_m"] == pytest.approx(175.0)
    assert 0.0 <= s["increased_length_m"] < 0.02 * 175.0
    assert s["avoidances"] == 0


def test_dense_log_decimation_loses_no_metric_accuracy(monkeypatch):
    import sprayavoid.app.run as run_mod

    sc = load_scenario(DEMO)
    coarse = run_scenario(sc).summary
    monkeypatch.setattr(run_mod, "LOG_EVERY", 1)
    fine = run_scenario(sc).summary
    assert coarse["coverage_pct"] == pytest.approx(fine["coverage_pct"], abs=0.01)
    # 200 Hz keeps the 3-D length to 1e-4 (it misses only millimetre-scale jitter) and clearance to 1 mm
    assert coarse["actual_length_m"] == pytest.approx(fine["actual_length_m"], rel=1e-4)
    assert coarse["min_clearance_m"] == pytest.approx(fine["min_clearance_m"], abs=1e-3)
    for key in ("y_max_move_cm", "max_z_fall_cm", "avg_z_fall_cm"):
        assert coarse[key] == pytest.approx(fine[key], abs=0.1)
    assert math.isclose(coarse["mission_time_s"], fine["mission_time_s"], abs_tol=1e-9)


def test_low_obstacle_the_side_laser_never_sees_ends_the_pass_by_dead_reckoning():
    # 2.9 m tall: the radar (rays down to −10°) sees it, the lasers in the rotor plane at 3 m do not
    low = ["obstacles[0].height_m=2.9", "obstacles[0].diameter_m=0.6", "time_limit_s=60.0"]
    out = run_scenario(load_scenario(DEMO, overrides=low))
    assert out.summary["status"] == "completed"
    assert any(tr["name"] == "q6_passed_by_dead_reckoning" for tr in out.summary["transitions"])
    # the paper's machine alone waits in q6 for the side laser forever
    strict = run_scenario(load_scenario(DEMO, overrides=[*low, "avoidance.safety_layer=false"]))
    assert strict.summary["status"] == "timeout"
    assert strict.result.ticks["state"][-1] == "q6"


def test_tank_drain_empties_the_tank_while_spraying():
    sets = ["sim.tank_drain=true", "sim.application_rate_l_per_ha=200.0"]
    out = run_scenario(load_scenario(shipped_scenario_path("paper/segment3_gap4"), liquid=0.5, overrides=sets))
    assert out.summary["status"] == "completed"
    level = out.result.ticks["liquid_level"]
    assert level[0] == pytest.approx(0.5)
    assert np.all(np.diff(level) <= 1e-12)  # never refills
    # 200 L/ha on a 4 m swath = 0.08 kg per metre sprayed; ≈ 180 m sprayed of a 32 kg tank
    assert 0.5 - level[-1] == pytest.approx(0.08 * 180.0 / 32.0, rel=0.1)


def test_wind_needs_drag(tmp_path, vehicle_text):
    from sprayavoid.errors import ConfigError

    with pytest.raises(ConfigError, match="drag") as exc:
        run_scenario(load_scenario(DEMO, overrides=["sim.wind_mps=[0.0, 3.0, 0.0]"]))
    assert exc.value.field == "sim.wind_mps"
    # with drag coefficients the side wind pushes the vehicle off the line and it holds on
    draggy = vehicle_text + "\n[drag]\nlinear_ns_per_m = [2.0, 2.0, 2.0]\n"
    (tmp_path / "v.toml").write_text(draggy)
    from sprayavoid.sysid.profile import default_profile_path
    from sprayavoid.vehicle.params import default_vehicle, load_vehicle

    own = load_vehicle(tmp_path / "v.toml").dynamics_hash()
    (tmp_path / "p.toml").write_text(default_profile_path().read_text().replace(default_vehicle().dynamics_hash(), own))
    sc_text = DEMO.read_text().replace('name = "demo"', 'name = "demo"\nvehicle = "v.toml"\nprofile = "p.toml"')
    (tmp_path / "s.toml").write_text(sc_text)
    calm = run_scenario(load_scenario(tmp_path / "s.toml", overrides=["sim.drag=true"]))
    windy = run_scenario(load_scenario(tmp_path / "s.toml", overrides=["sim.drag=true", "sim.wind_mps=[0.0, 3.0, 0.0]"]))
    assert calm.summary["status"] == windy.summary["status"] == "completed"
    # a 6 N side force on 23 kg: tracked by the cross-track loop, but visibly
    def off_line(out):  # largest |y| before the avoidance (t < 9 s)
        d = out.result.dense
        return np.abs(d[d[:, 0] < 9.0, 2]).max()

    assert off_line(windy) > off_line(calm) + 0.005


NOISY = [
    "sensor_noise.radar_range_sigma_m=0.05", "sensor_noise.radar_azimuth_sigma_deg=0.5",
    "sensor_noise.laser_range_sigma_m=0.02", "sensor_noise.dropout_prob=0.05", "sensor_noise.false_return_prob=0.02",
    "sensor_noise.stuck_prob=0.01", "sensor_noise.stuck_duration_s=0.3",
]


@pytest.mark.parametrize(("gap", "seed"), [(4, 2), (3, 0), (2, 1), (2, 3)])
def test_spray_missions_with_sensor_noise_and_faults_do_not_collide(gap, seed):
    # these seeds collided before the safety layer confirmed laser returns on two readings
    sc = load_scenario(shipped_scenario_path(f"paper/segment3_gap{gap}"), overrides=[*NOISY, f"seed={seed}"], liquid=0.25)
    s = run_scenario(sc).summary
    # never a collision or a close pass; a clean stop with a reason is allowed (since session 6 the
    # gap-3 seed-0 mission stops `blocked` at 96.5 s: the shield holds it 1 m from a laser point
    # after a hover braked along the velocity; it completed before)
    assert s["status"] == "completed" or (s["status"] == "blocked" and "for 10 s" in s["reason"])
    assert s["collisions"] == 0
    assert s["min_clearance_m"] > 0.5


def test_the_dense_log_grows_with_the_flight_not_with_the_time_limit(vehicle):
    """A 1e5 s time limit must not allocate a day of log up front (it took 3 GB for a 24 s
    flight); a flight longer than the first allocation keeps every row, evenly spaced."""
    from sprayavoid.sim.flight import LOG_START_ROWS, Flight

    wp = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [5000.0, 0.0, 3.0]])
    f = Flight(vehicle, 0.1, wp, 3.5, max_time_s=1e5)
    assert f.log.shape[0] == LOG_START_ROWS  # not 1e5 s worth of rows
    seconds = 1.5 * LOG_START_ROWS * f.dt * f.log_every
    for _ in range(int(seconds / 0.1)):
        f.advance(0.1)
    log = f.log_array()
    assert len(log) == pytest.approx(seconds / (f.dt * f.log_every), abs=2)
    assert LOG_START_ROWS < f.log.shape[0] <= 2 * LOG_START_ROWS
    step = np.diff(log[:, 0])
    assert np.allclose(step, f.dt * f.log_every) and np.isfinite(log).all()
    assert log[-1, 1] > 100.0  # it flew on along the line


def test_the_dense_log_stops_at_its_time_limit(vehicle):
    from sprayavoid.sim.flight import Flight

    wp = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [5000.0, 0.0, 3.0]])
    f = Flight(vehicle, 0.1, wp, 3.5, max_time_s=2.0)
    f.advance(3.0)
    assert len(f.log_array()) <= int(2.0 / (f.dt * f.log_every)) + 2


def test_an_obstacle_on_the_last_waypoint_is_said_in_the_reason(tmp_path):
    """Avoiding a pole that stands on the goal ends the mission off the goal: completed, but the
    reason says so (it used to read plain "all legs flown")."""
    text = DEMO.read_text(encoding="utf-8").replace("center_m = [0.0, 0.0]", "center_m = [20.0, 0.0]")
    p = tmp_path / "goal.toml"
    p.write_text(text, encoding="utf-8")
    s = run_scenario(load_scenario(p)).summary
    assert s["status"] == "completed" and s["collisions"] == 0
    assert "the last waypoint lies inside 'pole'" in s["reason"] and "ended" in s["reason"]
    assert "last waypoint" not in run_scenario(load_scenario(DEMO)).summary["reason"]


def test_tick_columns_read_as_the_dict_of_arrays_they_stand_for():
    """The result's tick log converts a column when it is read: the same arrays (values and
    dtypes) as converting every column at once, in the same order; unknown names and ragged
    rows are refused."""
    import numpy as np
    import pytest

    from sprayavoid.sim.result import TickColumns

    rows = [(0.1, "q0", 1, True, float("nan")), (0.2, "q3", 2, False, 1.5)]
    names = ("t", "state", "leg", "spraying", "d_m")
    cols = TickColumns(names, rows)
    eager = {n: np.array(c) for n, c in zip(names, zip(*rows, strict=True), strict=True)}
    assert list(cols) == list(names) and len(cols) == 5 and "state" in cols and "x" not in cols
    for n in names:
        assert cols[n].dtype == eager[n].dtype and np.array_equal(cols[n], eager[n], equal_nan=cols[n].dtype.kind == "f")
    assert cols["t"] is cols["t"]  # converted once
    assert dict(cols).keys() == eager.keys()
    assert TickColumns(names, [])["t"].shape == (0,)
    with pytest.raises(KeyError):
        cols["x"]
    with pytest.raises(ValueError, match="5 values"):
        TickColumns(names, [(0.1, "q0")])


@pytest.mark.parametrize("drain", [False, True])
def test_a_run_that_keeps_no_tick_log_flies_and_scores_the_same(drain):
    """``tick_log=False`` (a batch run writing no log, experiments.runner): the tick log keeps only
    the time and the machine's state, and the flight and every summary figure are the same."""
    overrides = ["sim.tank_drain=true"] if drain else []
    sc = load_scenario(shipped_scenario_path("paper/segment3_gap3"), overrides=overrides)
    full, lean = run_scenario(sc, overlap=False), run_scenario(sc, overlap=False, tick_log=False)
    assert list(lean.result.ticks) == ["t", "state"]
    for name in ("t", "state"):
        assert np.array_equal(full.result.ticks[name], lean.result.ticks[name])
    assert np.array_equal(full.result.dense, lean.result.dense)
    skip = {"wall_time_s", "rtf", "timing_s"}
    assert {k: v for k, v in full.summary.items() if k not in skip} == {k: v for k, v in lean.summary.items() if k not in skip}
    assert full.summary["avoidances"] >= 1
    if drain:
        assert full.result.ticks["liquid_level"][-1] < full.result.ticks["liquid_level"][0]


def test_a_runner_run_keeps_the_full_tick_log_only_when_it_writes_it(tmp_path):
    """experiments.runner.execute: ``save_ticks`` writes every tick column; without it the run
    keeps the lean log (the campaign's), and the record's metrics are the same."""
    import pyarrow.parquet as pq

    from sprayavoid.experiments.runner import RunSpec, execute

    spec = RunSpec(segment=1, run_id="full", scenario="paper/segment1", liquid_level=0.5, save_trajectory=False)
    full = execute(spec, tmp_path)
    lean = execute(RunSpec(segment=1, run_id="lean", scenario="paper/segment1", liquid_level=0.5, save_ticks=False,
                           save_trajectory=False), tmp_path)
    columns = pq.read_table(spec.run_dir(tmp_path) / full["files"]["ticks"]).column_names
    assert tuple(columns) == TICK_COLUMNS
    assert "ticks" not in lean["files"]
    skip = {"wall_time_s", "rtf"}
    assert {k: v for k, v in full["metrics"].items() if k not in skip} == {
        k: v for k, v in lean["metrics"].items() if k not in skip}
    assert full["transitions"] == lean["transitions"] and full["metrics"]["avoidances"] == 1
