"""User-facing errors: one clear message naming the file, the field and the allowed range."""

from __future__ import annotations

from pathlib import Path


class UserError(Exception):
    """A mistake in the user's input. The CLI prints it without traceback and exits 2.

    Parameters
    ----------
    message:
        What is wrong and what is allowed.
    file:
        The file the mistake is in, if any.
    field:
        The dotted field name inside the file, if any.
    """

    exit_code = 2

    def __init__(self, message: str, file: str | Path | None = None, field: str | None = None):
        self.message = message
        self.file = None if file is None else str(file)
        self.field = field
        super().__init__(self.format())

    def format(self) -> str:
        parts = []
        if self.file:
            parts.append(self.file)
        if self.field:
            parts.append(f"field '{self.field}'")
        parts.append(self.message)
        return ": ".join(parts)


class ConfigError(UserError):
    """An invalid vehicle, profile, scenario or sweep file (or option value)."""


class StaleProfileError(UserError):
    """An avoidance profile that does not belong to the vehicle it is used with."""
