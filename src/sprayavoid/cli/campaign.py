"""``sprayavoid campaign``: the safety campaign (random fields, sensor noise, wind) on all cores."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from ..experiments.campaign import DEFAULT_OUT, GROUP_NAMES, run_campaign
from ..io.files import OutputLock
from .common import ProgressLine, compile_notice, print_json, user_errors


def _fmt(v: float | None, spec: str = ".2f") -> str:
    return "–" if v is None else format(v, spec)


@click.command("campaign")
@click.option("--quick", is_flag=True, help="a small campaign (48 missions) instead of the full one (2800)")
@click.option("--seed", type=click.IntRange(min=0, max=2**40), default=0, show_default=True,
              help="seed of the fields and the sensor noise (a new seed gives new missions)")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="processes to use  [default: all cores]")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=DEFAULT_OUT, show_default=True,
              help="output folder (fields, run records, campaign.json)")
@click.option("--resume", is_flag=True, help="reuse complete stored runs made from the same inputs")
@click.option("--groups", default=None, metavar="NAMES",
              help="only these groups, comma-separated (e.g. clusters-10,clusters-100)  [default: all]")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help='override a scenario value in every mission (repeatable), e.g. --set mission.patch="end"')
@click.option("--json", "as_json", is_flag=True, help="print the report as JSON (groups and failing runs)")
@click.option("--quiet", is_flag=True, help="no progress")
@user_errors
def campaign(
    quick: bool, seed: int, workers: int | None, out: Path, resume: bool, groups: str | None, overrides: tuple[str, ...],
    as_json: bool, quiet: bool,
) -> None:
    """Fly the safety campaign's groups of missions; print per group the failures, the clearance
    (m and fraction of d_s) and coverage percentiles, and the failing runs; write --out/campaign.json.
    Exits 1 when any mission collided."""
    bar = ProgressLine("missions", enabled=not quiet)

    def progress(done: int, total: int, spec) -> None:
        bar(done, total, spec.folder)

    names = None
    if groups is not None:
        names = [g.strip() for g in groups.split(",") if g.strip()]
        unknown = sorted(set(names) - set(GROUP_NAMES))
        if unknown or not names:
            raise click.BadParameter(
                f"unknown group(s) {', '.join(unknown) or repr(groups)}; choose from {', '.join(GROUP_NAMES)}",
                param_hint="'--groups'",
            )
    try:
        if not quiet:
            compile_notice()
        with OutputLock(out):  # one process per folder; stale temporaries of a killed campaign removed
            report = run_campaign(out, seed=seed, quick=quick, workers=workers, resume=resume, progress=progress,
                                  groups=names, overrides=overrides)
    finally:
        bar.close()
    if as_json:
        print_json(report)
    else:
        click.echo(f"{'group':<16} {'runs':>5} {'coll':>5} {'block':>5} {'t/o':>4} {'div':>4} {'min m':>6} {'p1 m':>6} "
                   f"{'p5 m':>6} {'med m':>6} {'body m':>6} {'<.9ds':>5} {'<.5ds':>5} {'cov p5':>6} {'shield':>6} {'wall s':>7}")
        for g in report["groups"]:
            c, cov = g["clearance_m"], g["coverage_pct"]
            click.echo(
                f"{g['group']:<16} {g['runs']:>5} {g['collisions']:>5} {g['blocked']:>5} {g['timeouts']:>4} "
                f"{g['diverged']:>4} {_fmt(c['min']):>6} {_fmt(c['p1']):>6} {_fmt(c['p5']):>6} {_fmt(c['median']):>6} "
                f"{_fmt(g['body_clearance_m']['min']):>6} "
                f"{g['below_0_9_ds']:>5} {g['below_0_5_ds']:>5} {_fmt(cov['p5'], '.1f'):>6} "
                f"{g['shield_interventions']['per_mission_mean']:>6.2f} {g['wall_seconds']:>7.1f}"
            )
        patched = [g for g in report["groups"] if "patch_time_pct" in g]
        if patched:
            click.echo(f"\n{'group':<16} {'sprayable p5 %':>14} {'median %':>9} {'patch time median %':>20} {'patch coll':>10}")
            for g in patched:
                sc = g["sprayable_coverage_pct"]
                click.echo(f"{g['group']:<16} {_fmt(sc['p5']):>14} {_fmt(sc['median']):>9} "
                           f"{_fmt(g['patch_time_pct']['median'], '.1f'):>20} {g['patch_collisions']:>10}")
        fails = report["failures"]
        if fails:
            click.echo(f"\n{len(fails)} failing runs:")
            for f in fails:
                what = f.get("field") or f"seed {f.get('seed')}"
                click.echo(f"  {f['group']:<16} {what:<28} P_LQ {f['liquid_level']:<4g} {f['status']:<10} "
                           f"min clearance {_fmt(f['min_clearance_m'])} m (body {_fmt(f['min_body_clearance_m'])} m)  "
                           f"{f['reason']}")
        click.echo(f"\n{report['runs']} missions in {report['wall_seconds']:.0f} s; report: {out / 'campaign.json'}")
    if report["collisions"]:
        sys.exit(1)
