"""Regenerate the generated blocks of the docs: ``<!-- BEGIN GENERATED: <command> -->`` by running
the named ``sprayavoid`` command (after changing the transition table), and the option tables
``<!-- options:NAME:begin -->`` from the models' Field metadata (after changing a default, a range or
a description; :mod:`sprayavoid.report.option_tables`). The reproduction tables are rewritten by
``sprayavoid reproduce --update-docs README.md --update-docs docs/reproduction.md``, and
docs/errors.md by ``SPRAYAVOID_WRITE_ERRORS_DOC=1 python -m pytest tests/test_bad_inputs.py``."""

from __future__ import annotations

import re
import shlex
import sys
from pathlib import Path

from click.testing import CliRunner

from sprayavoid.cli.main import cli

PATTERN = re.compile(r"(<!-- BEGIN GENERATED: (?P<cmd>[^>]*?) -->\n)(.*?)(<!-- END GENERATED: (?P=cmd) -->)", re.S)


def regenerate(path: Path) -> bool:
    text = path.read_text(encoding="utf-8")

    def run(m: re.Match) -> str:
        args = shlex.split(m.group("cmd"))[1:]
        out = CliRunner().invoke(cli, args)
        if out.exit_code != 0:
            raise SystemExit(f"{path}: `{m.group('cmd')}` failed:\n{out.output}")
        old = m.group(3)
        body = out.stdout
        if old.startswith("```"):  # keep a code fence around the output
            body = old.splitlines(keepends=True)[0] + body + "```\n"
        return m.group(1) + body + m.group(4)

    new = PATTERN.sub(run, text)
    if new != text:
        path.write_text(new, encoding="utf-8")
        return True
    return False


def regenerate_options(root: Path) -> list[Path]:
    """Rewrite the option tables of every document that has them; the documents changed."""
    from sprayavoid.io.markers import rewrite_blocks
    from sprayavoid.report.option_tables import documented_tables

    return [root / doc for doc, blocks in documented_tables().items() if rewrite_blocks(root / doc, blocks)]


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[1]
    changed = [p for p in sorted((root / "docs").glob("*.md")) + [root / "README.md"] if regenerate(p)]
    changed += regenerate_options(root)
    print("regenerated:", ", ".join(str(p.relative_to(root)) for p in changed) or "nothing")
    sys.exit(0)
