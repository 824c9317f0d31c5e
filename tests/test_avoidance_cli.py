"""``sprayavoid avoidance params|table`` via click's CliRunner."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from sprayavoid.avoidance.table import TRANSITIONS, render_markdown, render_mermaid
from sprayavoid.cli.main import cli
from sprayavoid.vehicle.params import default_vehicle_path

KEYS = ("d_s_m", "d_sd_m", "d_s1_m", "d_dr_m", "d_dr_max_m", "t_tr_s", "v_a_mps", "trigger_distance_m")


def run(*args):
    return CliRunner().invoke(cli, ["avoidance", *args])


def test_params_json_hand_values():
    r = run("params", "--liquid", "0.1", "--speed", "3.5", "--reference", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert all(k in d for k in KEYS)
    assert round(d["d_s1_m"], 2) == 2.14 and round(d["d_sd_m"], 2) == 0.69 and round(d["d_dr_max_m"], 3) == 0.646
    assert d["d_s_m"] == 1.0 and d["d_dr_m"] == 0.59 and d["v_a_mps"] == pytest.approx(0.92)
    assert d["t_tr_s"] == pytest.approx((d["d_dr_max_m"] - 0.59) / 0.92)
    assert d["trigger_distance_m"] == pytest.approx(d["d_sd_m"] + d["d_s1_m"])


def test_params_with_vehicle_file_x_and_drift():
    r = run("params", str(default_vehicle_path()), "--liquid", "0.5", "--speed", "2.5", "--x", "4", "--d-dr", "1.0",
            "--reference", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["d_s_m"] == 2.0 and d["d_dr_m"] == 1.0 and d["v_a_mps"] == pytest.approx(1.17)
    assert d["d_dr_max_m"] == pytest.approx(2.0 - 0.5 * 2**-0.5)
    assert "warning" in r.stderr and "0.59" in r.stderr  # paper v_A table is for d_DR = 0.59 m


def test_params_take_v_a_from_the_shipped_profile():
    from sprayavoid.sysid.profile import default_profile

    r = run("params", "--liquid", "0.1", "--speed", "3.5", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["v_a_mps"] == pytest.approx(default_profile().v_a(0.1))
    assert d["v_a_mps"] != pytest.approx(0.92)
    assert "sysid profile" in d["v_a_source"]


def test_params_reference_and_profile_together_are_refused():
    """``--reference`` used to win silently over ``--profile`` (issue 13)."""
    from sprayavoid.sysid.profile import default_profile_path

    r = run("params", "--reference", "--profile", str(default_profile_path()), "--json")
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert "--reference or --profile" in r.output and len(r.output.strip().splitlines()) == 1


def test_params_other_vehicle_without_profile_is_a_clear_error(tmp_path):
    text = default_vehicle_path().read_text().replace("capacity_kg = 32.0", "capacity_kg = 30.0")
    (tmp_path / "v.toml").write_text(text)
    r = run("params", str(tmp_path / "v.toml"), "--json")
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert "sprayavoid sysid" in r.output


def test_params_readable_table():
    r = run("params")
    assert r.exit_code == 0, r.output
    for label in ("d_s (Eq 16)", "d_SD (Eq 17)", "d_S1 (Eq 22)", "d_DRmax", "t_TR (Eq 29)", "v_A", "d_SD + d_S1"):
        assert label in r.stdout
    assert "2.145 m" in r.stdout and "0.687 m" in r.stdout


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (("--liquid", "1.3"), "--liquid"),
        (("--liquid", "-0.1"), "--liquid"),
        (("--speed", "-1"), "--speed"),
        (("--d-dr", "0.7"), "--d-dr"),
        (("--d-dr", "0.6465"), "--d-dr"),
        (("--x", "0"), "--x"),
        (("--x", "1.2"), "--d-dr"),  # d_DRmax = 0.246 m < 0.59 m
    ],
)
def test_params_bad_input_one_message_exit_2(args, field):
    r = run("params", *args, "--json")
    assert r.exit_code == 2
    assert "Traceback" not in r.output
    assert isinstance(r.exception, SystemExit)  # a clean exit, not an uncaught error
    assert r.stderr.count("error:") == 1 and field in r.stderr
    assert r.stdout == ""


def test_params_missing_vehicle_file():
    r = run("params", "/nonexistent/vehicle.toml")
    assert r.exit_code == 2 and "vehicle file not found" in r.stderr


def test_table_markdown_and_mermaid_are_generated_from_the_code():
    md = run("table")
    assert md.exit_code == 0 and md.stdout == render_markdown()
    assert md.stdout.count("\n| ") >= len(TRANSITIONS)
    mm = run("table", "--format", "mermaid")
    assert mm.exit_code == 0 and mm.stdout == render_mermaid()
    bad = run("table", "--format", "html")
    assert bad.exit_code == 2
