"""The scenarios shipped with the package (``data/scenarios``), by name: ``demo``, ``paper/segment1``, ….

>>> shipped_scenario_path("demo").name
'demo.toml'
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import ConfigError


# --- shipped scenarios --------------------------------------------------------------------
def shipped_scenarios_dir() -> Path:
    """Folder of the scenarios that ship with the package (``scenarios/`` at the repository top)."""
    return Path(str(resources.files("sprayavoid") / "data" / "scenarios"))


def list_shipped_scenarios() -> list[str]:
    """Names of the shipped scenarios, e.g. ``"demo"``, ``"paper/segment1"``."""
    root = shipped_scenarios_dir()
    return sorted(p.relative_to(root).with_suffix("").as_posix() for p in root.rglob("*.toml"))


def shipped_scenario_path(name: str) -> Path:
    """Path of a shipped scenario by name (``"demo"``, ``"paper/segment3_gap2"``; ``.toml`` optional)."""
    root = shipped_scenarios_dir()
    p = root / (name if name.endswith(".toml") else f"{name}.toml")
    if not p.is_file():
        raise ConfigError(f"no shipped scenario {name!r}; available: {', '.join(list_shipped_scenarios())}")
    return p

