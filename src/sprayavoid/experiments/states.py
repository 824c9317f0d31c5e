"""The avoidance machine's state sequence and event times, rebuilt from a run's transitions.

The loop records one transition per tick at which the machine changed state. q2 (decide the
side) is instantaneous: it never appears as a tick's state, only in the ``events`` list of the
q1 → q3/q4 transition (``['q1_threat_within_s1', 'q2_clear_go_right']``). Each event's name
starts with its source state (``q2_...``), so the full sequence is recovered from the events.

>>> trs = [
...     {"t": 10.2, "from": "q0", "to": "q1", "events": ["q0_threat_in_range"]},
...     {"t": 10.4, "from": "q1", "to": "q3", "events": ["q1_threat_within_s1", "q2_clear_go_right"]},
... ]
>>> state_sequence(trs)
['q0', 'q1', 'q2', 'q3']
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..results import event_source, state_sequence

__all__ = ["avoidance_timeline", "event_source", "first_entry_times", "state_sequence"]

def first_entry_times(transitions: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """Time each state was first entered (q2 at its transition's time), s."""
    out: dict[str, float] = {}
    for tr in transitions:
        t = float(tr["t"])
        for ev in tr.get("events", ()) or ():
            src = event_source(str(ev))
            if src is not None and src != tr.get("from"):
                out.setdefault(src, t)
        out.setdefault(str(tr["to"]), t)
    return out


def avoidance_timeline(transitions: Sequence[Mapping[str, Any]]) -> dict[str, float | None]:
    """Times of the first avoidance's events, named like the paper's Fig. 10 points, s.

    ``slow_down`` q0 → q1, ``sidestep`` q2 → q3/q4, ``pass`` q5 → q6/q7, ``return`` q8 → q9/q10,
    ``on_line`` back to q0 after a return. Missing events are None.
    """
    out: dict[str, float | None] = dict.fromkeys(("slow_down", "sidestep", "pass", "return", "on_line"))

    def first(cond) -> float | None:
        for tr in transitions:
            if cond(tr):
                return float(tr["t"])
        return None

    out["slow_down"] = first(lambda tr: tr["from"] == "q0" and tr["to"] == "q1")
    out["sidestep"] = first(lambda tr: tr["to"] in ("q3", "q4"))
    out["pass"] = first(lambda tr: tr["to"] in ("q6", "q7"))
    out["return"] = first(lambda tr: tr["to"] in ("q9", "q10"))
    out["on_line"] = first(lambda tr: tr["from"] in ("q9", "q10") and tr["to"] == "q0")
    return out
