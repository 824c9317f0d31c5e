"""Experiments: the paper's four test segments as data (which runs, with which parameters),
run on all cores, compared with the paper's reported values (docs/method.md §10).

``reproduce(...)`` is what ``sprayavoid reproduce`` calls; the figures are drawn separately from
the saved results by :mod:`sprayavoid.report.paper_figures`.
"""

from . import paper
from .reproduce import DEFAULT_OUT, SEGMENTS, reproduce, segment_specs, summary_markdown, write_segment
from .runner import RunSpec, execute, load_record, run_all
from .states import avoidance_timeline, event_source, first_entry_times, state_sequence

__all__ = [
    "DEFAULT_OUT",
    "SEGMENTS",
    "RunSpec",
    "avoidance_timeline",
    "event_source",
    "execute",
    "first_entry_times",
    "load_record",
    "paper",
    "reproduce",
    "run_all",
    "segment_specs",
    "state_sequence",
    "summary_markdown",
    "write_segment",
]
