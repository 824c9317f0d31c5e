"""`sprayavoid sysid`: outputs, JSON keys, bad options; the figure drawn from a saved profile."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from click.testing import CliRunner

from sprayavoid.cli.main import cli
from sprayavoid.sysid.profile import read_profile

SMALL = ("--speeds", "0.5,1,1.5,2", "--levels", "0,0.5,1", "--workers", "1", "--no-progress")


def run(*args):
    return CliRunner().invoke(cli, list(args))


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sysid") / "prof.toml"
    r = run("sysid", "--out", str(out), *SMALL, "--json")
    assert r.exit_code == 0, r.output
    return out, json.loads(r.stdout)


def test_json_keys_and_values(small_run):
    out, s = small_run
    assert {"drift_table", "v_a", "fit", "fallback"} <= set(s)
    assert len(s["drift_table"]) == 4 * 3
    assert set(s["drift_table"][0]) == {"level", "speed_mps", "drift_m"}
    assert [row["level"] for row in s["v_a"]] == [0.0, 0.5, 1.0]
    assert all({"level", "v_a_mps"} <= set(row) for row in s["v_a"])
    assert set(s["fit"]) == {"a", "b", "c", "d", "rmse"}
    assert isinstance(s["fallback"], bool)
    assert s["fallback"] is True  # 3 levels cannot judge a 4-parameter fit
    prof = read_profile(out)
    assert [row["drift_m"] for row in s["drift_table"]] == [r.drift_m for r in prof.drift]
    assert [row["v_a_mps"] for row in s["v_a"]] == list(prof.v_a_table)


def test_files_are_written_next_to_the_profile(small_run):
    out, s = small_run
    csv_path, png = out.with_name("prof.drift.csv"), out.with_name("prof.png")
    assert s["files"] == {"profile": str(out), "drift_csv": str(csv_path), "figure": str(png)}
    rows = list(csv.DictReader(csv_path.open()))
    assert len(rows) == 12 and float(rows[0]["drift_m"]) == s["drift_table"][0]["drift_m"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temp files left


def test_table_output_shows_ours_beside_the_paper(tmp_path):
    r = run("sysid", "--out", str(tmp_path / "p.toml"), *SMALL, "--no-figure")
    assert r.exit_code == 0, r.output
    assert "speed m/s |" in r.output and "P=0.5" in r.output
    assert "paper m/s" in r.output and "1.17" in r.output and "0.75" in r.output
    assert "Eq 28 fit" in r.output and "PCHIP" in r.output
    assert not (tmp_path / "p.png").exists()


def test_progress_goes_to_stderr(tmp_path):
    r = CliRunner().invoke(cli, ["sysid", "--out", str(tmp_path / "p.toml"), "--speeds", "0.5,1", "--levels", "0",
                                 "--workers", "1", "--json", "--no-figure"])
    assert r.exit_code == 0
    assert "2/2 drift tests" in r.stderr
    json.loads(r.stdout)


@pytest.mark.parametrize(
    "args, fragments",
    [
        (("--speeds", ""), ("--speeds", "at least one", "(0, 20] m/s")),
        (("--speeds", "0.5,-1"), ("--speeds", "(0, 20] m/s", "-1")),
        (("--speeds", "0,1"), ("--speeds", "(0, 20] m/s")),
        (("--speeds", "0.5,fast"), ("--speeds", "'fast' is not a number")),
        (("--speeds", "0.5,nan"), ("--speeds", "(0, 20] m/s")),
        (("--levels", "0,1.3"), ("--levels", "[0, 1]", "1.3")),
        (("--levels", "-0.1"), ("--levels", "[0, 1]")),
        (("--levels", ","), ("--levels", "at least one")),
        (("--d-dr", "0.7"), ("--d-dr", "d_DRmax", "0.6464")),
        (("--v-min", "2", "--v-max", "1"), ("--v-max",)),
    ],
)
def test_bad_options_exit_2_with_a_clear_message(tmp_path, args, fragments):
    out = tmp_path / "p.toml"
    r = run("sysid", "--out", str(out), "--no-progress", *args)
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    assert r.output.startswith("error: ")
    assert len(r.output.strip().splitlines()) == 1
    for f in fragments:
        assert f in r.output, r.output
    assert not out.exists()


def test_bad_vehicle_file_is_a_clear_error(tmp_path, vehicle_text):
    vf = tmp_path / "v.toml"
    vf.write_text(vehicle_text.replace("capacity_kg = 32.0", "capacity_kg = -3.0"))
    r = run("sysid", str(vf), "--out", str(tmp_path / "p.toml"), "--no-progress")
    assert r.exit_code == 2 and str(vf) in r.output and "tank.capacity_kg" in r.output


def test_other_vehicle_file_gets_its_own_profile(tmp_path, vehicle_text):
    vf = tmp_path / "v.toml"
    vf.write_text(vehicle_text.replace("capacity_kg = 32.0", "capacity_kg = 20.0"))
    out = tmp_path / "v.profile.toml"
    r = run("sysid", str(vf), "--out", str(out), "--speeds", "0.5,1,1.5", "--levels", "0,1", "--workers", "1",
            "--no-progress", "--no-figure", "--json")
    assert r.exit_code == 0, r.output
    from sprayavoid.sysid.profile import load_profile
    from sprayavoid.vehicle.params import load_vehicle

    p = load_profile(out, load_vehicle(vf))
    assert str(vf) in p.provenance.command


# --- figure --------------------------------------------------------------------------------------
def test_figure_draws_the_saved_data(small_run):
    from sprayavoid.sysid.figures import profile_figure

    out, _ = small_run
    prof = read_profile(out)
    fig = profile_figure(prof)
    ax1, ax2 = fig.axes
    by_label = {line.get_label(): line for line in ax1.get_lines()}
    for i, level in enumerate(prof.grid.levels):
        line = by_label[f"P={level:g}"]
        np.testing.assert_array_equal(line.get_xdata(), prof.grid.speeds_mps)
        np.testing.assert_array_equal(line.get_ydata(), prof.drift_matrix()[i])
    assert by_label["d_DR"].get_ydata()[0] == prof.d_dr_m
    labels2 = {line.get_label(): line for line in ax2.get_lines()}
    np.testing.assert_array_equal(labels2["v_A (Rule 2)"].get_ydata(), prof.v_a_table)
    assert "PCHIP (fallback)" in labels2  # this profile falls back
    assert list(labels2["paper"].get_ydata()) == [0.75, 0.92, 1.10, 1.17, 1.17, 1.17, 1.17]
    assert "liquid level" in ax2.get_xlabel() and "drift" in ax1.get_ylabel()


def test_figure_draws_the_papers_v_a_only_for_the_papers_vehicle(small_run):
    from sprayavoid.sysid.figures import profile_figure

    out, _ = small_run
    prof = read_profile(out)
    other = prof.model_copy(update={"vehicle": prof.vehicle.model_copy(update={"dynamics_hash": "0" * 16})})
    labels = {line.get_label() for line in profile_figure(other).axes[1].get_lines()}
    assert "paper" not in labels and "v_A (Rule 2)" in labels
