"""TOML text of Python values, for the files sprayavoid writes (profiles, generated scenarios)
and the ``--set`` overrides built from Python (``sa.load_scenario(overrides={...})``).

>>> toml_value([1, 2.5, "a", True])
'[1, 2.5, "a", true]'
>>> toml_value({"x": 1.0})
'{x = 1.0}'
>>> toml_value(float("inf"), non_finite=True)
'inf'
>>> toml_value(float("nan"))
Traceback (most recent call last):
    ...
ValueError: not a finite number: nan
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


def toml_value(v: Any, non_finite: bool = False) -> str:
    """``v`` (bool, int, float, str or path, a sequence of them, or a mapping as an inline table)
    as a TOML literal; floats at full precision. NaN and ±inf are written only when
    ``non_finite`` is set (TOML's ``nan``, ``inf``), else they raise ValueError; other types
    raise TypeError."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            if not non_finite:
                raise ValueError(f"not a finite number: {v!r}")
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        return repr(v)
    if isinstance(v, str | Path):
        return json.dumps(str(v), ensure_ascii=False)
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k} = {toml_value(x, non_finite)}" for k, x in v.items()) + "}"
    if isinstance(v, Sequence):
        return "[" + ", ".join(toml_value(x, non_finite) for x in v) + "]"
    raise TypeError(f"cannot write a {type(v).__name__} value as TOML")
