"""docs/avoidance.md carries the generated transition table; it must equal the CLI's output."""

from __future__ import annotations

import re
from pathlib import Path

from click.testing import CliRunner

from sprayavoid.cli.main import cli

DOC = Path(__file__).resolve().parents[1] / "docs" / "avoidance.md"


def _block(text: str, marker: str) -> str:
    m = re.search(rf"<!-- BEGIN GENERATED: {re.escape(marker)} -->\n(.*?)<!-- END GENERATED: {re.escape(marker)} -->", text, re.S)
    assert m, f"generated block '{marker}' missing from {DOC}"
    return m.group(1)


def test_doc_table_equals_cli_output():
    text = DOC.read_text(encoding="utf-8")
    out = CliRunner().invoke(cli, ["avoidance", "table"])
    assert out.exit_code == 0
    assert _block(text, "sprayavoid avoidance table") == out.stdout, (
        "docs/avoidance.md is stale: regenerate its table with `sprayavoid avoidance table`"
    )


def test_doc_mermaid_equals_cli_output():
    text = DOC.read_text(encoding="utf-8")
    out = CliRunner().invoke(cli, ["avoidance", "table", "--format", "mermaid"])
    assert out.exit_code == 0
    block = _block(text, "sprayavoid avoidance table --format mermaid")
    assert block == f"```mermaid\n{out.stdout}```\n"
