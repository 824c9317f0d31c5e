"""Faster construction of the frozen dataclasses built at every control tick.

A frozen dataclass's generated ``__init__`` sets each field through ``object.__setattr__``,
which costs ≈ 1.5 µs for a message of nine fields; the loop builds about ten such messages per
10 Hz tick (radar frames and targets, laser frames, perceptions, decisions, the machine's
memory), thousands of millions over a campaign. :func:`fast_init` gives a frozen dataclass an
``__init__`` that writes the fields straight into the instance (its ``__dict__``, or its slots
through their descriptors): ≈ 0.6 µs, with the same signature, defaults, default factories and
``__post_init__``. Everything else stays the dataclass's own: assignment after construction
still raises ``FrozenInstanceError``, equality, hashing, ``repr`` and
:func:`dataclasses.replace` are unchanged.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

T = TypeVar("T")

class _Factory:
    """The default of a field with a default factory (the factory is called when it is passed)."""

    def __repr__(self) -> str:
        return "<factory>"  # as the dataclass's own signature shows it


_FACTORY = _Factory()


def fast_init(cls: type[T]) -> type[T]:
    """Replace the generated ``__init__`` of the frozen dataclass ``cls`` (see the module)."""
    params = getattr(cls, "__dataclass_params__", None)
    if params is None or not params.frozen:
        raise TypeError(f"{cls.__name__} is not a frozen dataclass")
    fields = dataclasses.fields(cls)
    if any(not f.init or f.kw_only for f in fields) or any(
        isinstance(v, dataclasses.InitVar) or "InitVar" in str(v) for v in getattr(cls, "__annotations__", {}).values()
    ):
        raise TypeError(f"{cls.__name__}: only plain positional fields are supported")
    local = "_fast_init_dict"  # the one local name besides the fields'
    if any(f.name in (local, "self") for f in fields):
        raise TypeError(f"{cls.__name__}: a field is named like a local of the generated __init__")
    ns: dict[str, Any] = {"_FACTORY": _FACTORY}
    args, body = [], []
    slots = "__slots__" in cls.__dict__
    if not slots:
        body.append(f"    {local} = self.__dict__")
    for k, f in enumerate(fields):
        name = f.name
        if f.default is not dataclasses.MISSING:
            ns[f"_d{k}"] = f.default
            args.append(f"{name}=_d{k}")
        elif f.default_factory is not dataclasses.MISSING:
            ns[f"_f{k}"] = f.default_factory
            args.append(f"{name}=_FACTORY")
            body.append(f"    if {name} is _FACTORY: {name} = _f{k}()")
        else:
            args.append(name)
        if slots:
            ns[f"_s{k}"] = cls.__dict__[name].__set__
            body.append(f"    _s{k}(self, {name})")
        else:
            body.append(f"    {local}[{name!r}] = {name}")
    if any(f.name in ns for f in fields):
        raise TypeError(f"{cls.__name__}: a field is named like a name of the generated __init__")
    if hasattr(cls, "__post_init__"):
        body.append("    self.__post_init__()")
    src = f"def __init__(self, {', '.join(args)}):\n" + "\n".join(body or ["    pass"]) + "\n"
    exec(src, ns)  # noqa: S102 - the source is built above from the field names alone
    init = ns["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__doc__ = cls.__init__.__doc__
    init.__annotations__ = dict(getattr(cls.__init__, "__annotations__", {}))
    cls.__init__ = init  # type: ignore[misc]
    return cls
