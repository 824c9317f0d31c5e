"""Entry point of the ``sprayavoid`` command."""

from __future__ import annotations

import sys

import click

from .. import __version__
from .avoidance import avoidance_group
from .campaign import campaign
from .common import EXIT_INTERRUPTED
from .fields import fields_group
from .init import init
from .reproduce import reproduce_command
from .run import demo, run, scenarios
from .sweep import sweep
from .sysid import sysid_command
from .vehicle import vehicle_group


class Cli(click.Group):
    """The command group, with click's own usage errors (a bad option value, an unknown option) in
    the one-line form of every other mistake: ``error: … (see `sprayavoid CMD --help`)``, exit 2;
    an interruption exits 130."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click.UsageError as exc:
            hint = f" (see `{exc.ctx.command_path} --help`)" if exc.ctx is not None else ""
            click.echo(f"error: {exc.format_message()}{hint}", err=True)
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            click.echo(f"error: {exc.format_message()}", err=True)
            sys.exit(exc.exit_code)
        except click.Abort:
            # Ctrl-C (click turns KeyboardInterrupt into Abort): finished files stay, each written
            # atomically; 130 = 128 + SIGINT
            click.echo("interrupted", err=True)
            sys.exit(EXIT_INTERRUPTED)
        except Exception as exc:
            if not interrupted(exc):
                raise
            click.echo("interrupted", err=True)
            sys.exit(EXIT_INTERRUPTED)
        finally:
            release_logging()
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=Cli, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sprayavoid")
@click.option("-v", "--verbose", count=True, help="more messages on stderr: -v what is flown and written, -vv debugging")
@click.option("-q", "--quiet", "quiet_all", is_flag=True, help="errors only on stderr (no warnings)")
def cli(verbose: int, quiet_all: bool) -> None:
    """sprayavoid: data-driven obstacle avoidance for sprayer quadrotors."""
    configure_logging(verbose, quiet_all)


def interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` came of a Ctrl-C: a KeyboardInterrupt that arrives while numba loads a
    compiled function from its cache surfaces as a ``SystemError`` whose cause is the interrupt."""
    seen: set[int] = set()
    cur: BaseException | None = exc
    while cur is not None and id(cur) not in seen:
        if isinstance(cur, KeyboardInterrupt):
            return True
        seen.add(id(cur))
        cur = cur.__cause__ or cur.__context__
    return False


def configure_logging(verbose: int = 0, quiet: bool = False) -> None:
    """Messages of the package (Python ``logging``, warnings included) on stderr, one line each:
    warnings by default, ``-v`` adds what is flown and written, ``-vv`` debugging, ``-q`` errors only."""
    import logging

    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    release_logging()
    logging.captureWarnings(True)  # a stale profile's warning follows the same levels
    handler = logging.StreamHandler(click.get_text_stream("stderr"))
    handler._sprayavoid = True  # type: ignore[attr-defined]
    handler.setFormatter(_OneLine())  # type: ignore[arg-type]
    root = logging.getLogger()
    root.addHandler(handler)
    root.setLevel(level)
    logging.getLogger("numba").setLevel(max(level, logging.WARNING))


def release_logging() -> None:
    """Detach the command's log handler (its stream belongs to the command's run)."""
    import logging

    root = logging.getLogger()
    for h in list(root.handlers):
        if getattr(h, "_sprayavoid", False):
            root.removeHandler(h)
    logging.captureWarnings(False)


class _OneLine:
    """``sprayavoid: level: message`` on one line (a captured warning keeps only its text)."""

    def format(self, record) -> str:
        msg = record.getMessage()
        if record.name == "py.warnings":
            msg = msg.strip().splitlines()[0]
            msg = msg.split(": ", 1)[1] if ": " in msg and "Warning:" in msg else msg
        return f"sprayavoid: {record.levelname.lower()}: {msg}"


cli.add_command(vehicle_group)
cli.add_command(sysid_command)
cli.add_command(avoidance_group)
cli.add_command(run)
cli.add_command(demo)
cli.add_command(scenarios)
cli.add_command(sweep)
cli.add_command(reproduce_command)
cli.add_command(fields_group)
cli.add_command(campaign)
cli.add_command(init)


def main() -> None:
    cli()


if __name__ == "__main__":
    main()
