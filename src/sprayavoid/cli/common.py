"""Helpers shared by the command modules: user-error handling and output."""

from __future__ import annotations

import functools
import json
import sys
from collections.abc import Callable
from typing import Any

import click

from ..errors import UserError

#: exit code of a command stopped by Ctrl-C (SIGINT), as shells report it
EXIT_INTERRUPTED = 130


def user_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Print a :class:`UserError` as one clear message (no traceback) and exit with its code
    (2); an interruption (Ctrl-C) prints ``interrupted`` and exits with 130."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except UserError as exc:
            click.echo(f"error: {exc.format()}", err=True)
            sys.exit(exc.exit_code)
        except KeyboardInterrupt:
            # Ctrl-C: finished files stay (every file is written atomically); 130 = 128 + SIGINT
            click.echo("interrupted", err=True)
            sys.exit(EXIT_INTERRUPTED)

    return wrapper


def compile_notice() -> None:
    """Say on stderr that the first flight compiles the simulator (numba, ≈ 25 s, once), when the
    compiled core is not in numba's on-disk cache yet; silent otherwise."""
    from pathlib import Path

    try:
        from ..sim.core import fly

        index = Path(fly._cache._cache_file._index_path)  # numba's cache index of the core
    except (AttributeError, ImportError):  # another numba layout: say nothing rather than guess
        return
    if not index.exists():
        click.echo("first run: compiling the simulator (numba, about 25 s, once; later runs load it from the cache)",
                   err=True)


def print_json(obj: Any) -> None:
    """Print ``obj`` as indented JSON on stdout."""
    click.echo(json.dumps(obj, indent=2, sort_keys=False))


def print_table(rows: list[tuple[str, str]], title: str | None = None) -> None:
    """Print two-column rows aligned, with an optional title."""
    if title:
        click.echo(title)
    width = max((len(k) for k, _ in rows), default=0)
    for k, v in rows:
        click.echo(f"  {k:<{width}}  {v}")


def level_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """``--liquid P``: liquid level in [0, 1] (checked by the command, with a clear message)."""
    return click.option(
        "--liquid", "liquid", type=float, default=0.1, show_default=True,
        help="liquid level P_LQ in [0, 1]",
    )(func)
