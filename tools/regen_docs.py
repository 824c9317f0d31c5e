"""Regenerate the generated blocks of the docs (``<!-- BEGIN GENERATED: <command> -->``) by
running the named ``sprayavoid`` command. Run after changing the transition table."""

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


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[1]
    changed = [p for p in sorted((root / "docs").glob("*.md")) + [root / "README.md"] if regenerate(p)]
    print("regenerated:", ", ".join(str(p.relative_to(root)) for p in changed) or "nothing")
    sys.exit(0)
