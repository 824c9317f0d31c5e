"""`sprayavoid vehicle show` and bad vehicle files."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from sprayavoid.cli.main import cli


def run(*args):
    return CliRunner().invoke(cli, list(args))


def test_show_json_default_vehicle():
    r = run("vehicle", "show", "--liquid", "0.5", "--json")
    assert r.exit_code == 0, r.output
    s = json.loads(r.output)
    assert s["mass_kg"] == pytest.approx(36.0)
    assert s["com_z_m"] == pytest.approx(-0.2)
    assert s["inertia_kgm2"][0] == pytest.approx(2.065996667)
    assert s["theta_max_deg"] == pytest.approx(19.591, abs=1e-3)
    assert s["hover_thrust_n"] == pytest.approx(36 * 9.8)
    assert s["thrust_to_weight"] == pytest.approx(529.2 / (36 * 9.8))


def test_show_table():
    r = run("vehicle", "show", "--liquid", "0.1")
    assert r.exit_code == 0
    assert "42.28°" in r.output and "23.200 kg" in r.output


def write(tmp_path, text):
    p = tmp_path / "v.toml"
    p.write_text(text)
    return p


def expect_user_error(result, *fragments):
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    for frag in fragments:
        assert frag in result.output, result.output


def test_missing_field(tmp_path, vehicle_text):
    p = write(tmp_path, vehicle_text.replace("mass_kg = 20.0", ""))
    expect_user_error(run("vehicle", "show", str(p)), str(p), "frame.mass_kg", "missing")


def test_out_of_range_field(tmp_path, vehicle_text):
    p = write(tmp_path, vehicle_text.replace("arm_length_m = 0.5", "arm_length_m = -0.5"))
    expect_user_error(run("vehicle", "show", str(p)), str(p), "frame.arm_length_m", "greater than 0")


def test_unknown_key(tmp_path, vehicle_text):
    p = write(tmp_path, vehicle_text.replace("[tank]", "[tank]\ncolour = 'red'"))
    expect_user_error(run("vehicle", "show", str(p)), "tank.colour", "unknown key", "capacity_kg")


def test_level_outside_range():
    expect_user_error(run("vehicle", "show", "--liquid", "1.3"), "--liquid", "[0, 1]")


def test_thrust_too_small_to_hover_full(tmp_path, vehicle_text):
    p = write(tmp_path, vehicle_text.replace("max_thrust_n = 132.3", "max_thrust_n = 120.0"))
    expect_user_error(run("vehicle", "show", str(p)), str(p), "max_thrust_n", "cannot hover", "> 127.40 N")


def test_missing_file(tmp_path):
    expect_user_error(run("vehicle", "show", str(tmp_path / "nope.toml")), "nope.toml", "not found")


def test_not_toml(tmp_path):
    p = write(tmp_path, "this is = = not toml")
    expect_user_error(run("vehicle", "show", str(p)), "not valid TOML")
