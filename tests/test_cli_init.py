"""``sprayavoid init``: commented templates that validate, never overwriting by accident."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from sprayavoid.cli.main import cli


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.mark.parametrize("kind", ["vehicle", "scenario", "sweep"])
def test_init_writes_a_commented_template_that_validates(tmp_path, kind):
    f = tmp_path / f"my_{kind}.toml"
    r = invoke("init", kind, f)
    assert r.exit_code == 0, r.output
    text = f.read_text(encoding="utf-8")
    assert text.startswith("# ") and text.count("#") >= 5  # commented for the user
    assert "SPEC" not in text  # no citation of a document outside the repository
    check = {"vehicle": ("vehicle", "show", f), "scenario": None, "sweep": None}[kind]
    if check:
        assert invoke(*check).exit_code == 0
    elif kind == "scenario":
        from sprayavoid.mission.scenario import load_scenario

        sc = load_scenario(f)
        assert len(sc.obstacles) == 2 and sc.liquid_level == 0.5
    else:
        from sprayavoid.experiments.sweep import plan

        _, specs, _ = plan(f)
        assert len(specs) == 6  # 3 levels x 2 speeds


def test_init_keeps_an_existing_file_unless_forced(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("mine")
    r = invoke("init", "scenario", f)
    assert r.exit_code == 2 and "exists" in r.output and "--force" in r.output
    assert f.read_text() == "mine"
    assert invoke("init", "scenario", f, "--force").exit_code == 0
    assert f.read_text() != "mine"


def test_init_rejects_an_unknown_kind(tmp_path):
    r = invoke("init", "drone", tmp_path / "x.toml")
    assert r.exit_code == 2 and "drone" in r.output


def test_the_scenario_template_flies_clean(tmp_path):
    f = tmp_path / "field.toml"
    assert invoke("init", "scenario", f).exit_code == 0
    r = invoke("run", f, "--out", tmp_path / "o", "--no-figures", "--json")
    assert r.exit_code == 0, r.output
    s = json.loads(r.stdout)["summary"]
    assert s["status"] == "completed" and s["collisions"] == 0 and s["avoidances"] >= 1
