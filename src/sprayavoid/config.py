"""Loading TOML files and validating them with pydantic models, with clear error messages.

Every file the user gives is validated before any work starts (docs/method.md §11). Validation errors
become a single :class:`~sprayavoid.errors.ConfigError` whose message names the file, the
dotted field and the allowed values or range.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Literal, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from .errors import ConfigError

M = TypeVar("M", bound=BaseModel)


class StrictModel(BaseModel):
    """Base for every file model: unknown keys are errors, models are immutable, numbers are
    finite (NaN and infinity are errors). Boolean fields are declared ``StrictBool``: ``"off"``,
    ``0`` or ``"yes"`` are errors, not silently converted."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False)


#: byte-order marks of encodings that are not UTF-8 (TOML files must be UTF-8)
_FOREIGN_BOMS = {
    b"\xff\xfe\x00\x00": "UTF-32", b"\x00\x00\xfe\xff": "UTF-32",
    b"\xff\xfe": "UTF-16", b"\xfe\xff": "UTF-16",
}


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning I/O, encoding and syntax problems into :class:`ConfigError`.

    A UTF-8 byte-order mark (written by some Windows editors) is accepted and skipped.
    """
    p = Path(path)
    if p.is_dir():
        raise ConfigError("is a folder, expected a TOML file", file=p)
    if not p.is_file():
        raise ConfigError("file not found" if not p.exists() else "not a regular file, expected a TOML file", file=p)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read file: {exc.strerror}", file=p) from None
    for bom, name in _FOREIGN_BOMS.items():
        if raw.startswith(bom):
            raise ConfigError(f"is {name} encoded; TOML files must be UTF-8 (save it again as UTF-8)", file=p)
    if b"\x00" in raw:
        raise ConfigError(
            "not a text file (NUL bytes: binary, or UTF-16 without a byte-order mark); TOML files must be UTF-8", file=p
        )
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"not a UTF-8 text file (undecodable byte at offset {exc.start}); expected a TOML file", file=p
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML: {exc}", file=p) from None


def _allowed_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str] | None:
    """Allowed keys of the (sub)model that contains the field at ``loc``."""
    current: Any = model
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        fields = getattr(current, "model_fields", None)
        if fields is None or part not in fields:
            return None
        ann = fields[part].annotation
        current = _model_in(ann)
        if current is None:
            return None
    fields = getattr(current, "model_fields", None)
    return sorted(fields) if fields else None


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """Find a BaseModel class inside an annotation like ``Model``, ``list[Model]`` or ``A | None``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """Every BaseModel class inside an annotation (all members of a union)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[type[BaseModel]] = []
    for arg in getattr(annotation, "__args__", ()) or ():
        out.extend(_models_in(arg))
    return out


def _tags(model: type[BaseModel]) -> tuple[Any, ...]:
    """Literal values of a model's fields (the discriminator tags it answers to)."""
    tags: tuple[Any, ...] = ()
    for f in model.model_fields.values():
        if getattr(f.annotation, "__origin__", None) is Literal:
            tags += tuple(f.annotation.__args__)
    return tags


def _clean_loc(model: type[BaseModel], loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """Drop the tags pydantic inserts for discriminated unions (``obstacles[0].cylinder.x`` →
    ``obstacles[0].x``), so the field path is the one written in the file."""
    out: list[Any] = []
    candidates: list[type[BaseModel]] = [model]
    for part in loc:
        if isinstance(part, int):
            out.append(part)
            continue
        owners = [m for m in candidates if part in m.model_fields]
        if not owners:
            tagged = [m for m in candidates if part in _tags(m)]
            if len(candidates) > 1 and tagged:  # a union tag: narrow to that member, skip the part
                candidates = tagged
                continue
            out.append(part)
            candidates = []
            continue
        out.append(part)
        candidates = [m for o in owners for m in _models_in(o.model_fields[part].annotation)]
    return tuple(out)


def format_validation_error(
    exc: ValidationError, model: type[BaseModel], file: str | Path | None
) -> ConfigError:
    """Turn a pydantic ``ValidationError`` into one :class:`ConfigError`.

    The first error is the message (file, field, what is wrong); further errors, if any, are
    named on the same line (``; 2 more problems: field 'a', field 'b'``), so every mistake stays
    one line on the terminal.
    """
    lines: list[str] = []
    more: list[str] = []
    first_field: str | None = None
    for err in exc.errors(include_url=False):
        loc = _clean_loc(model, tuple(err.get("loc", ())))
        field = ".".join(str(p) if not isinstance(p, int) else f"[{p}]" for p in loc)
        field = field.replace(".[", "[")
        etype = err.get("type", "")
        msg = err.get("msg", "invalid value")
        if etype == "extra_forbidden":
            allowed = _allowed_keys(model, loc)
            msg = "unknown key"
            if allowed:
                msg += f" (allowed keys here: {', '.join(allowed)})"
        elif etype == "missing":
            msg = "missing required field"
        elif etype == "bool_type":
            msg = f"should be a boolean, true or false (got {err.get('input')!r})"
        elif etype == "finite_number":
            inp = err.get("input")
            nan = isinstance(inp, float) and math.isnan(inp)
            msg = f"not a number (got {inp!r}); give a finite value" if nan else f"should be a finite number (got {inp!r})"
        elif msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        else:
            inp = err.get("input")
            if etype not in ("missing",) and not isinstance(inp, dict):
                msg = f"{msg} (got {inp!r})"
        if not lines:
            first_field = field or None
            lines.append(msg)
        else:
            more.append(f"field '{field}'")
    if more:
        shown = ", ".join(more[:4]) + (", …" if len(more) > 4 else "")
        lines.append(f"{len(more)} more problem{'s' if len(more) > 1 else ''}: {shown}")
    return ConfigError("; ".join(lines), file=file, field=first_field)


def validate(model: type[M], data: dict[str, Any], file: str | Path | None = None) -> M:
    """Validate ``data`` against ``model``; raise :class:`ConfigError` naming file and field."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise format_validation_error(exc, model, file) from None


def load_model(model: type[M], path: str | Path) -> M:
    """Read a TOML file and validate it against ``model``."""
    return validate(model, read_toml(path), file=path)
