"""The option tables of docs/scenarios.md and docs/vehicles.md are the generated ones
(:mod:`sprayavoid.report.option_tables`, from the pydantic Field metadata): a default or a range changed in
the code cannot leave the docs behind. ``SPRAYAVOID_WRITE_DOCS=1`` rewrites them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from sprayavoid.io.markers import block, rewrite_blocks
from sprayavoid.report.option_tables import documented_tables

ROOT = Path(__file__).resolve().parents[1]
CASES = [(doc, name) for doc, blocks in documented_tables().items() for name in blocks]


@pytest.mark.parametrize(("doc", "name"), CASES, ids=[f"{d}:{n}" for d, n in CASES])
def test_the_option_table_in_the_docs_is_generated(doc, name):
    path = ROOT / doc
    want = documented_tables()[doc][name]
    if os.environ.get("SPRAYAVOID_WRITE_DOCS"):
        rewrite_blocks(path, {name: want})
    text = path.read_text(encoding="utf-8")
    assert block(text, name) == want.strip(), f"{doc} [{name}] is stale: python tools/regen_docs.py"


def test_every_default_of_the_avoidance_options_appears_once():
    text = (ROOT / "docs/scenarios.md").read_text(encoding="utf-8")
    table = block(text, "options:avoidance")
    assert table.count("`shield_accel_fraction`") == 1 and table.count("`plan_joins`") == 1
    assert text.count("| `plan_joins` |") == 1  # not listed twice with two defaults
