"""Entry point of the ``sprayavoid`` command."""

from __future__ import annotations

import click

from .. import __version__
from .avoidance import avoidance_group
from .campaign import campaign
from .fields import fields_group
from .init import init
from .reproduce import reproduce_command
from .run import demo, run, scenarios
from .sweep import sweep
from .sysid import sysid_command
from .vehicle import vehicle_group


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sprayavoid")
def cli() -> None:
    """sprayavoid: data-driven obstacle avoidance for sprayer quadrotors."""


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
