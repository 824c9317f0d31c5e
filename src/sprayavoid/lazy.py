"""Lazy package exports: names resolved on first use, so importing a package for its data models
(vehicle, scenario files) does not load its compiled (numba) modules."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, names: dict[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` that imports ``names[name]`` (a relative module) of ``package`` on demand."""

    def module_getattr(name: str) -> Any:
        if name in names:
            return getattr(importlib.import_module(names[name], package), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return module_getattr
