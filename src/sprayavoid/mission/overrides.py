"""``--set dotted.key=value`` overrides, applied to a scenario's raw table before validation so that
they are checked exactly like the file (a bad value names the key and says it came from --set).

>>> apply_overrides({"mission": {"speed_mps": 3.5}}, ["mission.speed_mps=2.5"])["mission"]["speed_mps"]
2.5
"""

from __future__ import annotations

import copy
import re
import tomllib
from pathlib import Path
from typing import Any

from ..errors import ConfigError

# --- overrides ----------------------------------------------------------------------------
_KEY_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def _parse_value(text: str) -> Any:
    """A ``--set`` value as a TOML literal; bare words that are not TOML become strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text.strip()


def _parse_key(key: str, item: str, file: str | Path | None = None) -> list[str | int]:
    parts: list[str | int] = []
    for chunk in key.split("."):
        if chunk.isdigit():
            parts.append(int(chunk))
            continue
        m = _KEY_PART.match(chunk)
        if not m:
            raise ConfigError(
                f'--set {item!r}: invalid key {key!r} (expected dotted.key=value, e.g. avoidance.recovery="position")',
                file=file,
            )
        parts.append(m.group(1))
        parts.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return parts


def apply_overrides(
    raw: dict[str, Any], overrides: list[str] | tuple[str, ...], file: str | Path | None = None
) -> dict[str, Any]:
    """Return a copy of the raw scenario table with ``dotted.key=value`` overrides applied.

    Values are TOML literals (``0.5``, ``true``, ``"position"``, ``[1.0, 0.0, 0.0]``); a bare word
    that is not valid TOML is taken as a string. List items are addressed as ``obstacles[0].x``
    or ``obstacles.0.x``. Missing tables are created; unknown keys are left for validation to
    reject, so an override can never add a field the file could not have. Malformed items raise
    :class:`ConfigError` naming ``file`` (the scenario being overridden), if given.
    """
    out = copy.deepcopy(raw)
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected dotted.key=value", file=file)
        key, text = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ConfigError(f"--set {item!r}: empty key", file=file)
        path = _parse_key(key, item, file)
        value = _parse_value(text)
        node: Any = out
        for i, part in enumerate(path):
            last = i == len(path) - 1
            parent = ".".join(str(p) for p in path[:i]) or "the top level"
            if isinstance(part, int):
                if not isinstance(node, list):
                    raise ConfigError(f"--set {item!r}: {parent} is not a list", file=file, field=key)
                if not 0 <= part < len(node):
                    raise ConfigError(
                        f"--set {item!r}: index {part} out of range (the list has {len(node)} items)", file=file, field=key
                    )
            elif not isinstance(node, dict):
                raise ConfigError(f"--set {item!r}: {parent} is a value, not a table", file=file, field=key)
            if last:
                node[part] = value
            else:
                nxt = node[part] if (isinstance(part, int) or part in node) else None
                if nxt is None:
                    nxt = {}
                    node[part] = nxt
                node = nxt
    return out


