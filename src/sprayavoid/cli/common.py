"""Helpers shared by the command modules: user-error handling and output."""

from __future__ import annotations

import functools
import json
import math
import sys
import time
from collections.abc import Callable
from typing import Any

import click

from ..errors import UserError

#: exit code of a command stopped by Ctrl-C (SIGINT), as shells report it
EXIT_INTERRUPTED = 130


def user_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Print a :class:`UserError` as one clear message (no traceback) and exit with its code (2).
    An interruption (Ctrl-C) is handled once for every command by :class:`~sprayavoid.cli.main.Cli`."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except UserError as exc:
            click.echo(f"error: {exc.format()}", err=True)
            sys.exit(exc.exit_code)


    return wrapper


def compile_notice() -> None:
    """Say on stderr that the first flight compiles the simulator (numba, ≈ 25 s, once), when the
    compiled core is not in numba's on-disk cache yet; silent otherwise."""
    from pathlib import Path

    try:
        from ..sim.core import fly_steps

        index = Path(fly_steps._cache._cache_file._index_path)  # numba's cache index of the core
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


class ProgressLine:
    """The one progress display of the batch commands, on stderr.

    On a terminal: one line rewritten in place (at most 10 times a second) with the count, the
    share done, the elapsed time and the ETA. Redirected (a log file, CI): plain lines, one per
    10 % or per 30 s at most, so a log holds a readable record instead of hundreds of ``\\r``.
    ``label`` names what is counted (``runs``, ``missions``, ``drift tests``).
    """

    def __init__(self, label: str, enabled: bool = True, stream=None, tty: bool | None = None):
        self.label = label
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self._t0 = time.monotonic()
        self._last_t = -math.inf
        self._last_frac = -1.0
        self._open = False

    @staticmethod
    def _clock(s: float) -> str:
        s = int(round(s))
        return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else (f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s")

    def text(self, done: int, total: int, note: str = "") -> str:
        el = time.monotonic() - self._t0
        frac = done / total if total else 1.0
        eta = f", ETA {self._clock(el * (1 - frac) / frac)}" if 0 < frac < 1 else ""
        tail = f" ({note})" if note else ""
        return f"{done}/{total} {self.label} ({100 * frac:.0f} %), {self._clock(el)} elapsed{eta}{tail}"

    def __call__(self, done: int, total: int, note: str = "") -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        frac = done / total if total else 1.0
        final = done >= total
        if self.tty:
            if final or now - self._last_t >= 0.1:
                self.stream.write("\r  " + self.text(done, total, note).ljust(78))
                self._open = True
                if final:
                    self.stream.write("\n")
                    self._open = False
                self.stream.flush()
                self._last_t = now
        elif final or frac - self._last_frac >= 0.1 or now - self._last_t >= 30.0:
            self.stream.write("  " + self.text(done, total, note) + "\n")
            self.stream.flush()
            self._last_t, self._last_frac = now, frac

    def close(self) -> None:
        """End an unfinished terminal line (an interruption, an error)."""
        if self.enabled and self.tty and self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False
