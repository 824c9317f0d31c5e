"""fast_init: frozen dataclasses built faster, with the dataclass's own behaviour."""

from __future__ import annotations

import dataclasses
import inspect
import pickle
from dataclasses import dataclass, field

import pytest

from sprayavoid.avoidance.machine_state import Memory
from sprayavoid.frozen import fast_init
from sprayavoid.messages import Decision, LaserFrame, RadarFrame, RadarTarget


@dataclass(frozen=True)
class Plain:
    a: float
    d: int = 3  # a field named like a one-letter local
    tags: list[str] = field(default_factory=list)


@fast_init
@dataclass(frozen=True)
class PlainFast:
    a: float
    d: int = 3
    tags: list[str] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class Slotted:
    a: float
    items: list[int] = field(default_factory=list)


@fast_init
@dataclass(frozen=True, slots=True)
class SlottedFast:
    a: float
    items: list[int] = field(default_factory=list)


@dataclass(frozen=True)
class Checked:
    x: float

    def __post_init__(self) -> None:
        if self.x < 0:
            raise ValueError("x < 0")


@pytest.mark.parametrize(("cls", "fast"), [(Plain, PlainFast), (Slotted, SlottedFast)])
def test_same_signature_values_and_behaviour(cls, fast) -> None:
    assert str(inspect.signature(fast)) == str(inspect.signature(cls))
    for args, kw in (((1.0,), {}), ((2.0,), {}), ((1.0, 5), {}), ((), {"a": 4.0})):
        slow, quick = cls(*args, **kw), fast(*args, **kw)
        assert dataclasses.astuple(slow) == dataclasses.astuple(quick)
        assert quick == fast(*args, **kw)
        with pytest.raises(dataclasses.FrozenInstanceError):
            quick.a = 9.0  # type: ignore[misc]
        assert dataclasses.replace(quick, a=7.0).a == 7.0
        assert pickle.loads(pickle.dumps(quick)) == quick
    # a default factory gives each instance its own value
    last = dataclasses.fields(fast)[-1].name
    assert getattr(fast(1.0), last) == [] and getattr(fast(1.0), last) is not getattr(fast(2.0), last)
    with pytest.raises(TypeError):
        fast()  # the required field is still required


def test_post_init_runs_and_unsupported_classes_are_refused() -> None:
    fast = fast_init(Checked)
    assert fast(1.0).x == 1.0
    with pytest.raises(ValueError, match="x < 0"):
        fast(-1.0)

    @dataclass
    class Mutable:
        a: int

    with pytest.raises(TypeError, match="not a frozen dataclass"):
        fast_init(Mutable)

    @dataclass(frozen=True)
    class KwOnly:
        a: int = field(kw_only=True)

    with pytest.raises(TypeError, match="positional"):
        fast_init(KwOnly)


def test_the_tick_messages_are_built_by_it() -> None:
    for cls in (RadarTarget, RadarFrame, LaserFrame, Decision, Memory):
        assert cls.__init__.__qualname__ == f"{cls.__qualname__}.__init__"
        assert "_FACTORY" in cls.__init__.__globals__  # the generated one, not the dataclass's
    assert Decision("q0", None).events == () and Memory().state == "q0"
