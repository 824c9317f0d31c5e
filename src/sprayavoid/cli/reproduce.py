"""``sprayavoid reproduce``: run the paper's experiments (docs/method.md §10) and compare with the paper."""

from __future__ import annotations

import re
from pathlib import Path

import click

from ..errors import ConfigError
from ..experiments.docs import splice, sync_docs
from ..experiments.reproduce import DEFAULT_OUT, SEGMENTS, reproduce, segment_specs
from ..io.files import OutputLock
from .common import ProgressLine, compile_notice, print_json, user_errors


class _Bar:
    """The reproduction's progress (:class:`~sprayavoid.cli.common.ProgressLine`) and its stages."""

    def __init__(self, total: int, enabled: bool):
        self.enabled = enabled
        self.line = ProgressLine("runs", enabled=enabled)

    def __call__(self, done: int, total: int, spec) -> None:
        self.line(done, total, f"segment {spec.segment} {spec.run_id}")

    def close(self) -> None:
        self.line.close()

    def stage(self, name: str) -> None:
        self.close()
        if self.enabled and name == "figures":
            click.echo("drawing the figures from the saved results ...", err=True)


def _segments(values: tuple[str, ...]) -> list[int]:
    if not values or "all" in values:
        return sorted(SEGMENTS)
    return sorted({int(v) for v in values})


@click.command("reproduce")
@click.option(
    "--segment",
    "segment",
    type=click.Choice(["1", "2", "3", "4", "all"]),
    multiple=True,
    help="segment(s) to run, repeatable  [default: all]",
)
@click.option(
    "--out", "out", type=click.Path(file_okay=False, path_type=Path), default=DEFAULT_OUT, show_default=True, help="output folder"
)
@click.option("--workers", type=click.IntRange(min=1), default=None, help="processes to use  [default: all cores]")
@click.option("--resume", is_flag=True, help="reuse complete stored runs made from the same inputs")
@click.option("--no-figures", is_flag=True, help="skip the figures")
@click.option("--quiet", is_flag=True, help="no progress bar and no tables")
@click.option(
    "--update-docs",
    "update_docs",
    type=click.Path(dir_okay=False, path_type=Path),
    multiple=True,
    help="rewrite the tables between the reproduction markers of this Markdown file (repeatable; needs all segments)",
)
@click.option("--json", "as_json", is_flag=True, help="print reproduce.json (band counts, timings, figures) on stdout")
@user_errors
def reproduce_command(
    segment: tuple[str, ...], out: Path, workers: int | None, resume: bool, no_figures: bool, quiet: bool,
    update_docs: tuple[Path, ...], as_json: bool,
) -> None:
    """Reproduce the paper's test segments 1-4 and write, per segment, segmentN.json (one row per run:
    parameters, our metrics, the paper's values and the difference), segmentN.md (ours beside the
    paper's) and the figures (in --out/figures), plus reproduce.json (timings) and README.md."""
    segments = _segments(segment)
    total = len(segment_specs(segments))
    if update_docs and tuple(segments) != tuple(sorted(SEGMENTS)):
        raise click.UsageError("--update-docs quotes every segment: run all of them (no --segment)")
    for doc in update_docs:  # checked before the work, so a wrong path or marker costs nothing
        if not doc.is_file():
            raise ConfigError("document not found", file=doc)
        splice(doc.read_text(encoding="utf-8"), "", str(doc))
    if not quiet:
        click.echo(f"segments {', '.join(map(str, segments))}: {total} runs into {out}", err=True)
    if not quiet:
        compile_notice()
    bar = _Bar(total, enabled=not quiet)
    try:
        with OutputLock(out):  # one process per folder; stale temporaries of a killed run removed
            result = reproduce(
                segments, out, workers=workers, resume=resume, figures=not no_figures, progress=bar, stage=bar.stage
            )
    finally:
        bar.close()
    for doc in sync_docs(out, update_docs):
        click.echo(f"updated the reproduction tables in {doc}", err=True)
    if as_json:
        print_json(result["report"])
        return
    if quiet:
        return
    for n in segments:
        text = SEGMENTS[n].markdown(result["documents"][n], details=False)
        click.echo(re.sub(r"\n{3,}", "\n\n", text))
    t = result["timing"]
    rep = result["report"]
    click.echo(
        f"acceptance bands: {rep['checks_passed']} of {rep['checks_total']} checks pass (failing ones listed per segment above)"
    )
    click.echo(
        f"{t['runs']} runs, {t['sim_seconds']:.0f} s simulated in {t['wall_seconds']:.1f} s wall "
        f"(runs {t['runs_wall_seconds']:.1f} s, figures {t['figures_wall_seconds']:.1f} s)"
    )
    click.echo(f"written: {out}/segment[{','.join(map(str, segments))}].json|.md, {out}/figures/, {out}/README.md")
