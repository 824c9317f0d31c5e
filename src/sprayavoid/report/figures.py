"""Figures of a run, drawn from its saved tables (the tick log and the dense trajectory) and
geometry (obstacle footprints, ideal/sprayed/uncovered regions). Nothing here simulates.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import PathPatch  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402
from shapely.geometry.base import BaseGeometry  # noqa: E402

from ..io.files import atomic_write  # noqa: E402

STATE_COLOURS = {
    "q0": "#999999", "q1": "#e6ab02", "q2": "#7570b3", "q3": "#d95f02", "q4": "#1b9e77", "q5": "#e7298a",
    "q6": "#66a61e", "q7": "#a6761d", "q8": "#1f78b4", "q9": "#fb9a99", "q10": "#cab2d6",
}


def _polygons(geom: BaseGeometry | None):
    if geom is None or geom.is_empty:
        return []
    if geom.geom_type == "Polygon":
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if g.geom_type == "Polygon"]


def draw_geometry(ax: Axes, geom: BaseGeometry | None, **kw) -> None:
    """Fill a (multi)polygon with holes on ``ax``."""
    for poly in _polygons(geom):
        verts, codes = [], []
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords)
            verts.extend(xy)
            codes.extend([MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2) + [MplPath.CLOSEPOLY])
        ax.add_patch(PathPatch(MplPath(verts, codes), **kw))


def top_view(
    ax: Axes,
    xy: np.ndarray,
    footprints: Sequence[BaseGeometry],
    safe_distance_m: float,
    waypoints: np.ndarray | None = None,
    ideal: BaseGeometry | None = None,
    sprayed: BaseGeometry | None = None,
    uncovered: BaseGeometry | None = None,
    label: str | None = "flown path",
    colour: str = "C0",
) -> None:
    """Path over the field: obstacles with their d_s rings, ideal and sprayed areas, uncovered area."""
    if ideal is not None:
        draw_geometry(ax, ideal, facecolor="none", edgecolor="0.4", linestyle="--", linewidth=0.8)
    if sprayed is not None:
        draw_geometry(ax, sprayed, facecolor="#b8e186", edgecolor="none", alpha=0.6)
    if uncovered is not None:
        draw_geometry(ax, uncovered, facecolor="#d7191c", edgecolor="#d7191c", alpha=0.9)
    for fp in footprints:
        draw_geometry(ax, fp.buffer(safe_distance_m), facecolor="none", edgecolor="#fdae61", linestyle=":", linewidth=1.0)
        draw_geometry(ax, fp, facecolor="0.2", edgecolor="0.1")
    if waypoints is not None:
        ax.plot(waypoints[:, 0], waypoints[:, 1], "k--", linewidth=0.6, label="ideal path")
    ax.plot(xy[:, 0], xy[:, 1], color=colour, linewidth=1.0, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")


def draw_plan(ax: Axes, plan, keep_out: Sequence[BaseGeometry] = ()) -> None:
    """A coverage plan (:class:`~sprayavoid.mission.coverage_plan.CoveragePlan`) under a top view:
    the field outline, the keep-out zones (hatched) with their d_s buffer, the cells (tinted,
    numbered), the spray lines and the non-spraying connections."""
    cmap = matplotlib.colormaps["tab10"]
    for i, cell in enumerate(plan.cells):
        draw_geometry(ax, cell, facecolor=cmap(i % 10), edgecolor="none", alpha=0.12)
        if not cell.is_empty:
            p = cell.representative_point()
            ax.text(p.x, p.y, str(i), fontsize=7, color=cmap(i % 10), ha="center", va="center", alpha=0.9)
    draw_geometry(ax, plan.field, facecolor="none", edgecolor="k", linewidth=1.2)
    for zone in keep_out:
        draw_geometry(ax, zone, facecolor="0.85", edgecolor="0.3", hatch="///", linewidth=0.8)
    for ring in plan.transit.interiors:
        xy = np.asarray(ring.coords)
        ax.plot(xy[:, 0], xy[:, 1], color="#fdae61", linestyle=":", linewidth=1.0)
    for k, (p, q) in enumerate(plan.lines):
        ax.plot([p[0], q[0]], [p[1], q[1]], color="0.35", linewidth=0.6, label="spray lines" if k == 0 else None)
    for k, conn in enumerate(plan.connections()):
        xy = np.asarray(conn.coords)
        ax.plot(xy[:, 0], xy[:, 1], color="#7b3294", linestyle="--", linewidth=1.0,
                label="connections (no spray)" if k == 0 else None)


_GLYPHS: dict[str, set[int]] = {}


def _font_glyphs() -> set[int]:
    """Code points the default sans-serif font can draw (cached)."""
    from matplotlib import font_manager
    from matplotlib.ft2font import FT2Font

    path = font_manager.findfont(font_manager.FontProperties(family=matplotlib.rcParams["font.family"]))
    if path not in _GLYPHS:
        _GLYPHS[path] = set(FT2Font(path).get_charmap())
    return _GLYPHS[path]


def drawable(text: str) -> str:
    """``text`` with the characters the figure font cannot draw (CJK names with no CJK font
    installed) replaced by ``?``, so a title reads cleanly instead of as boxes with warnings.

    >>> drawable("field 1")
    'field 1'
    """
    glyphs = _font_glyphs()
    return "".join(c if (ord(c) in glyphs or c.isspace()) else "?" for c in text)


def state_runs(t: np.ndarray, states: np.ndarray) -> list[tuple[str, float, float]]:
    """The stretches of one avoidance state, (state, t_start, t_end), q0 left out.

    >>> state_runs(np.array([0.0, 1.0, 2.0, 3.0, 4.0]), np.array(["q0", "q1", "q1", "q3", "q0"]))
    [('q1', 1.0, 3.0), ('q3', 3.0, 4.0)]
    """
    out = []
    if len(t) == 0:
        return out
    starts = np.r_[0, np.nonzero(states[1:] != states[:-1])[0] + 1]
    ends = np.r_[starts[1:], len(t) - 1]
    for a, b in zip(starts, ends, strict=True):
        s = str(states[a])
        if s != "q0":
            out.append((s, float(t[a]), float(t[b])))
    return out


def mark_states(ax: Axes, t: np.ndarray, states: np.ndarray) -> set[str]:
    """Shade each stretch of an avoidance state in its colour (bands, not labels: many avoidances
    would clump labels into an unreadable smear); returns the states shown, for one legend."""
    shown = set()
    for s, a, b in state_runs(t, states):
        ax.axvspan(a, b, color=STATE_COLOURS.get(s, "k"), alpha=0.18, linewidth=0)
        shown.add(s)
    return shown


def state_legend(fig, shown: set[str]) -> None:
    """One legend of the state colours, outside the data, on the right of the figure."""
    if not shown:
        return
    from matplotlib.patches import Patch

    order = sorted(shown, key=lambda s: int(s[1:]) if s[1:].isdigit() else 99)
    handles = [Patch(color=STATE_COLOURS.get(s, "k"), alpha=0.35, label=s) for s in order]
    fig.legend(handles=handles, title="state", loc="center right", fontsize=8, title_fontsize=8, frameon=False)


def sensor_time_series(ticks: dict[str, np.ndarray], title: str = "", window: tuple[float, float] | None = None):
    """Radar d_b/d_c, lasers and commands over time with state changes (like the paper's Fig. 10c)."""
    t = ticks["t"]
    sel = np.ones_like(t, dtype=bool) if window is None else (t >= window[0]) & (t <= window[1])
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    ax = axes[0]
    ax.plot(t[sel], ticks["d_c_m"][sel], ".-", ms=2, label="radar d_c (forward)")
    ax.plot(t[sel], ticks["d_b_m"][sel], ".-", ms=2, label="radar d_b (lateral, + left)")
    ax.set_ylabel("m")
    ax.legend(fontsize=8, loc="upper right")
    ax = axes[1]
    for k in range(1, 5):
        ax.plot(t[sel], ticks[f"d{k}_m"][sel], label=f"S{k}")
    ax.set_ylabel("laser range (m)")
    ax.legend(fontsize=8, loc="lower right", ncol=4)
    ax = axes[2]
    ax.plot(t[sel], ticks["cmd_forward_mps"][sel], label="command forward")
    ax.plot(t[sel], ticks["cmd_lateral_mps"][sel], label="command lateral (+ left)")
    speed = np.hypot(ticks["vx"][sel], ticks["vy"][sel])
    ax.plot(t[sel], speed, "k:", linewidth=0.8, label="ground speed")
    ax.set_ylabel("m/s")
    ax.set_xlabel("t (s)")
    ax.legend(fontsize=8, loc="upper right")
    shown: set[str] = set()
    for ax in axes:
        shown |= mark_states(ax, t[sel], ticks["state"][sel])
    if title:
        fig.suptitle(drawable(title))
    fig.tight_layout(rect=(0.0, 0.0, 0.92 if shown else 1.0, 1.0))
    state_legend(fig, shown)
    return fig


def save(fig, path: Path, dpi: int = 120) -> Path:
    """Save a figure atomically (a temporary file renamed onto ``path``) and close it."""
    try:
        atomic_write(Path(path), lambda p: fig.savefig(p, dpi=dpi, format=Path(path).suffix[1:] or "png"))
    finally:
        plt.close(fig)
    return Path(path)
