"""``--json`` on the commands that print results (issue 13): stdout is one JSON document."""

from __future__ import annotations

import json

from click.testing import CliRunner

from sprayavoid.cli.main import cli


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_sweep_json(tmp_path):
    p = tmp_path / "sw.toml"
    p.write_text('scenario = "demo"\n[grid]\nliquid_level = [0.1, 0.5]\n')
    r = invoke("sweep", p, "--out", tmp_path / "o", "--json", "--workers", "1")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["runs"] == 2 and doc["collisions"] == 0 and doc["status_counts"] == {"completed": 2}


def test_reproduce_json(tmp_path):
    r = invoke("reproduce", "--segment", "1", "--out", tmp_path / "o", "--json", "--no-figures", "--workers", "1")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["checks_total"] == 48 and doc["checks_passed"] == 48 and doc["timing"]["runs"] == 6
