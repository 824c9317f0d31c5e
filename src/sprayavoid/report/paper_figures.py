"""The paper's figures, redrawn from a reproduction's saved results (``sprayavoid reproduce``).

Every function reads only what the reproduction wrote into its output folder: the segment
documents (``segmentN.json``) and, per run, ``runs/segmentN/<run>/record.json``,
``trajectory.parquet`` (20 Hz), ``ticks.parquet`` (10 Hz tick log) and ``coverage.json`` (the
ideal, sprayed and uncovered regions). Nothing here simulates.

========================== ===================================================== ==========
file (in ``figures/``)     content                                               paper
========================== ===================================================== ==========
segment1_paths.png         top view of every level with the pole and its d_s     Figs. 10a, 12
segment1_timeseries.png    radar, lasers, commands and state changes at 10 %     Fig. 10c
segment1_levels.png        position, velocity and attitude of every level        Fig. 11a–c
segment1_times.png         travel time per level, ours and the paper's           Fig. 11d
segment2_approaches.png    the left, centre and right approaches to the box      Fig. 13
segment2_sweep.png         lateral-offset sweep: paths, side, min clearance      (docs/method.md §10)
segment3_paths.png         every flight path per path gap with the obstacles     Fig. 14
segment3_coverage.png      coverage map of the 2 m gap mission at 10 %           Fig. 15
segment4_coverage.png      coverage maps at 10, 50, 100 % with d_s = 2 m         Fig. 16
========================== ===================================================== ==========

The figures are drawn in :mod:`~sprayavoid.report.paper_segments12` and
:mod:`~sprayavoid.report.paper_segments34` from the results read by
:mod:`~sprayavoid.report.paper_results`, with the shared pieces of
:mod:`~sprayavoid.report.paper_draw`; this module lists them (:data:`FIGURES`), draws and saves
a segment's figures and re-exports the modules' names.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..io.files import atomic_write  # noqa: E402
from .paper_draw import (  # noqa: E402, F401 (re-exported)
    OBSTACLE_COLOUR,
    SIDE_COLOURS,
    _coverage_legend,
    _coverage_map,
    _field,
    _level_colours,
    _obstacles,
    _spray_xy,
)
from .paper_results import (  # noqa: E402, F401 (re-exported)
    _record,
    footprints,
    load_coverage,
    load_document,
    load_record,
    load_ticks,
    load_trajectory,
    run_dir,
)
from .paper_segments12 import (  # noqa: E402
    segment1_levels,
    segment1_paths,
    segment1_times,
    segment1_timeseries,
    segment2_approaches,
    segment2_sweep,
)
from .paper_segments34 import segment3_coverage, segment3_paths, segment4_coverage  # noqa: E402

DPI = 100

FIGURES = {
    1: {
        "segment1_paths": segment1_paths,
        "segment1_timeseries": segment1_timeseries,
        "segment1_levels": segment1_levels,
        "segment1_times": segment1_times,
    },
    2: {"segment2_approaches": segment2_approaches, "segment2_sweep": segment2_sweep},
    3: {"segment3_paths": segment3_paths, "segment3_coverage": segment3_coverage},
    4: {"segment4_coverage": segment4_coverage},
}


def segment_figures(segment: int, out_dir: Path) -> dict[str, Path]:
    """Draw a segment's figures into ``out_dir/figures/`` from the saved results; name → path."""
    out = {}
    for name, fn in FIGURES[segment].items():
        out[name] = save_png(fn(Path(out_dir)), Path(out_dir) / "figures" / f"{name}.png")
    return out


def save_png(fig, path: Path, dpi: int = DPI) -> Path:
    """Save a figure as PNG atomically (temporary file + rename) and close it."""
    try:
        atomic_write(Path(path), lambda p: fig.savefig(p, dpi=dpi, format="png"))
    finally:
        plt.close(fig)
    return Path(path)
