"""Issue 13 (part): shipped names and `sprayavoid scenarios`, clear errors for folders, encodings,
lenient booleans and NaN, `--out` checked before any work, `sweep --workers` range.

Every bad input: exit code 2, one line, no traceback, the file or field named. No test here flies
(the simulation entry points are replaced by functions that fail if they are reached).
"""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

import sprayavoid as sa
from sprayavoid.cli.main import cli
from sprayavoid.cli.run import resolve_scenario
from sprayavoid.errors import ConfigError
from sprayavoid.mission.scenario import list_shipped_scenarios, load_scenario, shipped_scenario_path
from sprayavoid.vehicle.params import load_vehicle

DEMO_TEXT = shipped_scenario_path("demo").read_text()


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def assert_one_line_error(r, *fragments):
    assert r.exit_code == 2, r.output
    assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
    lines = r.output.strip().splitlines()
    assert len(lines) == 1, r.output
    assert lines[0].startswith("error: ") and "Traceback" not in r.output
    for f in fragments:
        assert f in lines[0], (f, lines[0])




def write_scenario(tmp_path, extra="", name="s.toml"):
    p = tmp_path / name
    p.write_text(DEMO_TEXT + extra)
    return p


# --- 1. discoverability ----------------------------------------------------------------------
def test_scenarios_command_lists_every_shipped_scenario_with_its_description():
    r = invoke("scenarios")
    assert r.exit_code == 0, r.output
    lines = r.output.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == list_shipped_scenarios()
    assert any(ln.startswith("demo ") and "Segment 1" in ln for ln in lines)
    rows = json.loads(invoke("scenarios", "--json").output)
    assert [row["name"] for row in rows] == list_shipped_scenarios()
    assert all(row["description"] for row in rows)


@pytest.mark.parametrize("name", ["demo", "paper/segment1", "paper/segment1.toml"])
def test_run_accepts_a_shipped_name(name):
    assert resolve_scenario(name) == shipped_scenario_path(name)


def test_a_file_beats_a_shipped_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "demo").write_text(DEMO_TEXT)
    assert resolve_scenario("demo").resolve() == (tmp_path / "demo").resolve()


def test_unknown_scenario_name_points_at_the_list(tmp_path, no_flight):
    assert_one_line_error(invoke("run", "no/such/scenario", "--out", tmp_path / "o"),
                          "no/such/scenario", "file not found", "sprayavoid scenarios")


# --- 2. folders, encodings, booleans, NaN -----------------------------------------------------
@pytest.mark.parametrize(
    "data, fragment",
    [
        (DEMO_TEXT.encode("utf-16"), "UTF-16 encoded"),
        (DEMO_TEXT.encode("utf-16-le"), "NUL bytes"),
        (DEMO_TEXT.encode("utf-32"), "UTF-32 encoded"),
        (bytes(range(256)) * 4, "not a text file"),
        ("name = 'caf\u00e9'\n".encode("latin-1"), "not a UTF-8 text file"),
    ],
    ids=["utf16-bom", "utf16-no-bom", "utf32", "binary", "latin1"],
)
def test_undecodable_scenario_is_one_line_naming_the_file(tmp_path, no_flight, data, fragment):
    p = tmp_path / "bad.toml"
    p.write_bytes(data)
    assert_one_line_error(invoke("run", p, "--out", tmp_path / "o"), str(p), fragment)


def test_utf8_bom_is_accepted(tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + DEMO_TEXT.encode())
    assert load_scenario(p).name == "demo"


def test_folder_as_scenario_or_vehicle_says_folder(tmp_path, no_flight):
    (tmp_path / "vdir").mkdir()
    assert_one_line_error(invoke("run", tmp_path / "vdir", "--out", tmp_path / "o"), "is a folder")
    p = tmp_path / "s.toml"
    p.write_text(DEMO_TEXT.replace("seed = 0", 'seed = 0\nvehicle = "vdir"', 1))
    assert_one_line_error(invoke("run", p, "--out", tmp_path / "o"), str(p), "field 'vehicle'", "is a folder")
    with pytest.raises(ConfigError, match="is a folder"):
        load_vehicle(tmp_path / "vdir")
    with pytest.raises(ConfigError, match="is a folder"):
        sa.load_scenario(tmp_path / "vdir")


@pytest.mark.parametrize("table, key", [("avoidance", "enabled"), ("sim", "drag")])
@pytest.mark.parametrize("value", ['"off"', "0", "1", '"yes"', '"false"'])
def test_booleans_are_strict_in_files(tmp_path, no_flight, table, key, value):
    p = write_scenario(tmp_path, f"\n[{table}]\n{key} = {value}\n")
    r = invoke("run", p, "--out", tmp_path / "o")
    assert_one_line_error(r, str(p), f"field '{table}.{key}'", "true or false", value.strip('"'))


@pytest.mark.parametrize("value", ['"off"', "0"])
def test_booleans_are_strict_in_set(tmp_path, no_flight, value):
    r = invoke("run", "demo", "--out", tmp_path / "o", "--set", f"avoidance.enabled={value}")
    assert_one_line_error(r, "field 'avoidance.enabled'", "true or false")


def test_sweep_save_ticks_is_strict(tmp_path, no_flight):
    p = tmp_path / "sw.toml"
    p.write_text('scenario = "demo"\nsave_ticks = "yes"\n[grid]\nliquid_level = [0.1]\n')
    assert_one_line_error(invoke("sweep", p, "--out", tmp_path / "o"), str(p), "field 'save_ticks'",
                          "true or false")


@pytest.mark.parametrize("key", ["mission.speed_mps", "liquid_level", "sim.wind_mps"])
def test_nan_is_not_a_number(tmp_path, no_flight, key):
    value = "[nan, 0.0, 0.0]" if key == "sim.wind_mps" else "nan"
    r = invoke("run", "demo", "--out", tmp_path / "o", "--set", f"{key}={value}")
    assert_one_line_error(r, f"field '{key}", "not a number")
    assert "should be" not in r.output


def test_good_booleans_still_load():
    sc = load_scenario(shipped_scenario_path("demo"), overrides=["avoidance.enabled=false"])
    assert sc.avoidance.enabled is False


# --- 3. --out checked before any work ---------------------------------------------------------
@pytest.fixture(params=["proc", "under-a-file"])
def bad_out(request, tmp_path):
    if request.param == "proc":
        return tmp_path, "/proc/sprayavoid-no-such/out"
    (tmp_path / "plain").write_text("x")
    return tmp_path, str(tmp_path / "plain" / "out")


def test_run_refuses_an_unwritable_out_before_flying(bad_out, no_flight):
    _, out = bad_out
    assert_one_line_error(invoke("run", "demo", "--out", out), out, "cannot create or write")


def test_sweep_refuses_an_unwritable_out_before_flying(bad_out, no_flight):
    tmp_path, out = bad_out
    p = tmp_path / "sw.toml"
    p.write_text('scenario = "demo"\n[grid]\nliquid_level = [0.1]\n')
    assert_one_line_error(invoke("sweep", p, "--out", out, "--quiet"), out, "cannot create or write")


def test_reproduce_refuses_an_unwritable_out_before_flying(bad_out, no_flight):
    _, out = bad_out
    assert_one_line_error(invoke("reproduce", "--segment", "1", "--out", out, "--quiet"), out,
                          "cannot create or write")


@pytest.mark.parametrize("content", [None, "# no markers\n"])
def test_reproduce_update_docs_checks_the_document_before_flying(tmp_path, no_flight, content):
    doc = tmp_path / "doc.md"
    if content is not None:
        doc.write_text(content)
    r = invoke("reproduce", "--out", tmp_path / "o", "--quiet", "--update-docs", doc)
    assert_one_line_error(r, str(doc), "not found" if content is None else "reproduction:begin")


def test_reproduce_update_docs_needs_every_segment(tmp_path, no_flight):
    doc = tmp_path / "doc.md"
    doc.write_text("<!-- reproduction:begin -->\n<!-- reproduction:end -->\n")
    r = invoke("reproduce", "--segment", "1", "--out", tmp_path / "o", "--update-docs", doc)
    assert r.exit_code == 2 and "every segment" in r.output and "Traceback" not in r.output


def test_sysid_refuses_an_unwritable_out_before_flying(bad_out, no_flight):
    _, out = bad_out
    assert_one_line_error(invoke("sysid", "--out", f"{out}/p.toml", "--no-progress"), out, "cannot create or write")


# --- 5. sweep --workers -------------------------------------------------------------------------
@pytest.mark.parametrize("workers", ["0", "-1"])
def test_sweep_rejects_workers_below_one(tmp_path, no_flight, workers):
    p = tmp_path / "sw.toml"
    p.write_text('scenario = "demo"\n[grid]\nliquid_level = [0.1]\n')
    r = invoke("sweep", p, "--out", tmp_path / "o", "--workers", workers)
    assert r.exit_code == 2 and "--workers" in r.output and "Traceback" not in r.output


# --- where a value came from ----------------------------------------------------------------------
def test_a_sweep_grid_error_says_it_came_from_the_grid_not_from_set(tmp_path, no_flight):
    p = tmp_path / "sw.toml"
    p.write_text('scenario = "demo"\n[grid]\n"mission.speed_mps" = [3.0, nan]\n')
    r = invoke("sweep", p, "--out", tmp_path / "o")
    assert_one_line_error(r, str(p), "field 'grid.mission.speed_mps'", "not a number", "value from the sweep's grid")
    assert "--set" not in r.output
