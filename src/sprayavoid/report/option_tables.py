"""Option tables for the docs, generated from the file models' pydantic ``Field`` metadata.

The scenario tables in ``docs/scenarios.md`` (``[avoidance]``, ``[sensor_noise]``, ``[sprayer]``,
``[sim]``) and the vehicle tables in ``docs/vehicles.md`` are blocks written by
:func:`option_table`; a test checks the documents hold exactly them, so a default or a range
changed in the code cannot leave the docs behind.

>>> from sprayavoid.vehicle.params import Limits
>>> print(option_table(Limits).splitlines()[2])  # doctest: +ELLIPSIS
| `tilt_cap_deg` | 0 < x ≤ 80 | 45.0 | ...
"""

from __future__ import annotations

import typing

import annotated_types as at
from pydantic import BaseModel

_SYMBOLS = {"gt": "<", "ge": "≤", "lt": "<", "le": "≤"}


def _num(v: float) -> str:
    return f"{v:g}"


def field_bounds(info) -> dict[str, float]:
    """The numeric bounds of a pydantic field, ``{"gt" | "ge" | "lt" | "le": value}``."""
    out = {}
    for m in info.metadata:
        for name in ("gt", "ge", "lt", "le"):
            if isinstance(m, getattr(at, name.capitalize())):
                out[name] = float(getattr(m, name))
    return out


def _range(info, is_int: bool) -> str:
    bounds = field_bounds(info)
    lo = next(((n, bounds[n]) for n in ("gt", "ge") if n in bounds), None)
    hi = next(((n, bounds[n]) for n in ("lt", "le") if n in bounds), None)
    kind = "integer " if is_int else ""
    if lo and hi:
        return f"{kind}{_num(lo[1])} {_SYMBOLS[lo[0]]} x {_SYMBOLS[hi[0]]} {_num(hi[1])}"
    if lo:
        return f"{kind}x {'>' if lo[0] == 'gt' else '≥'} {_num(lo[1])}"
    if hi:
        return f"{kind}x {_SYMBOLS[hi[0]]} {_num(hi[1])}"
    return "integer" if is_int else "number"


def type_text(info) -> str:
    """The allowed values of a field, as a reader wants them: ``bool``, ``"a" or "b"``, ``0 < x ≤ 20``."""
    ann = info.annotation
    args = [a for a in typing.get_args(ann) if a is not type(None)]
    optional = type(None) in typing.get_args(ann)
    if optional and len(args) == 1:
        ann = args[0]
    origin = typing.get_origin(ann)
    if ann is bool:
        text = "bool"
    elif origin is typing.Literal:
        text = " or ".join(f'"{a}"' for a in typing.get_args(ann))
    elif ann in (int, float):
        text = _range(info, ann is int)
    elif origin is tuple:
        text = f"[{', '.join('x' for _ in typing.get_args(ann))}]"
    elif ann is str:
        text = "string"
    else:
        text = getattr(ann, "__name__", str(ann))
    return f"{text}, or unset" if optional else text


def default_text(info) -> str:
    """The default as it would be written in the TOML file (``required`` when there is none)."""
    if info.is_required():
        return "required"
    v = info.default
    if v is None:
        return "unset"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_num(x) if isinstance(x, float) else str(x) for x in v) + "]"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def option_table(model: type[BaseModel], skip: typing.Iterable[str] = ()) -> str:
    """A Markdown table ``| key | allowed | default | meaning |`` of ``model``'s scalar fields."""
    rows = ["| key | allowed | default | meaning |", "|---|---|---|---|"]
    for name, info in model.model_fields.items():
        if name in skip:
            continue
        if isinstance(info.annotation, type) and issubclass(info.annotation, BaseModel):
            continue  # a sub-table has its own
        meaning = (info.description or "").replace("|", "\\|")
        rows.append(f"| `{name}` | {type_text(info)} | {default_text(info)} | {meaning} |")
    return "\n".join(rows)


def documented_tables() -> dict[str, dict[str, str]]:
    """Every generated option table, per document: ``{doc path: {block name: table}}``."""
    from ..avoidance.options import AvoidanceOptions
    from ..mission.scenario import SimOptions, SprayerSpec
    from ..sensors.noise import SensorNoise
    from ..vehicle.gains import ControlGains
    from ..vehicle.params import Drag, Frame, Limits, Rotors, Tank
    from ..vehicle.sensor_specs import LaserConfig, RadarConfig

    return {
        "docs/scenarios.md": {
            "options:avoidance": option_table(AvoidanceOptions),
            "options:sensor_noise": option_table(SensorNoise),
            "options:sprayer": option_table(SprayerSpec),
            "options:sim": option_table(SimOptions),
        },
        "docs/vehicles.md": {
            "options:frame": option_table(Frame),
            "options:rotors": option_table(Rotors),
            "options:tank": option_table(Tank),
            "options:limits": option_table(Limits),
            "options:drag": option_table(Drag),
            "options:control": option_table(ControlGains),
            "options:radar": option_table(RadarConfig),
            "options:lasers": option_table(LaserConfig),
        },
    }
