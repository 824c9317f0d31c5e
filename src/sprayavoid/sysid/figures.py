"""Figures of a system identification, drawn from a saved profile only (STYLE: compute, then plot).

:func:`profile_figure` returns a matplotlib :class:`~matplotlib.figure.Figure` (no pyplot, no
global state) with two panels: drift vs speed per liquid level with the d_DR line and the
chosen v_A marked, and v_A vs level with the Eq 28 fit (or the fallback interpolation) and the
paper's v_A for reference. :func:`save_profile_figure` writes it atomically.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..avoidance.velocity import PAPER_LEVELS, PAPER_V_A_MPS
from ..io.files import write_bytes_atomic
from .profile import Profile, double_exponential, read_profile


def _is_paper_vehicle(profile: Profile) -> bool:
    """True when the profile was identified for the paper's vehicle (its dynamics, Table 2)."""
    from ..vehicle.params import default_vehicle

    return profile.vehicle.dynamics_hash == default_vehicle().dynamics_hash()


def profile_figure(profile: Profile) -> Figure:
    """Drift vs speed per level (left) and v_A vs level with the fit (right).

    Lines carry labels (``"P=0.5"``, ``"d_DR"``, ``"v_A (Rule 2)"``, ``"Eq 28 fit"`` or
    ``"PCHIP (fallback)"``, and ``"paper"`` — the paper's v_A, drawn only for the paper's vehicle) so
    tests can check the data drawn.
    """
    fig = Figure(figsize=(11.0, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    m = profile.drift_matrix()
    speeds = np.array(profile.grid.speeds_mps)
    for i, (level, row) in enumerate(zip(profile.grid.levels, profile.v_a_rows, strict=True)):
        (line,) = ax1.plot(speeds, m[i], "o-", ms=3, label=f"P={level:g}")
        at = float(np.interp(row.v_a_mps, np.r_[0.0, speeds], np.r_[0.0, m[i]]))  # drift at v_A on the curve
        ax1.plot([row.v_a_mps], [at], "x", color=line.get_color(), ms=8)
    ax1.axhline(profile.d_dr_m, color="k", ls="--", lw=1, label="d_DR")
    ax1.axhline(profile.d_dr_max_m, color="r", ls=":", lw=1, label="d_DRmax")
    ax1.set_xlabel("lateral speed before the stop, m/s")
    ax1.set_ylabel("drift distance, m")
    ax1.set_title(f"Drift test ({profile.vehicle.name}); × = v_A")
    ax1.legend(fontsize=7, ncol=2)
    ax1.grid(alpha=0.3)

    levels = np.array(profile.grid.levels)
    v_a = np.array(profile.v_a_table)
    clipped = np.array([r.clipped for r in profile.v_a_rows])
    ax2.plot(levels, v_a, "o", color="C0", label="v_A (Rule 2)")
    if clipped.any():
        ax2.plot(levels[clipped], v_a[clipped], "s", mfc="none", color="C3", ms=9, label="clipped")
    P = np.linspace(levels[0], levels[-1], 201)
    if profile.fit.fallback:
        ax2.plot(P, [profile.v_a(p) for p in P], "-", color="C0", label="PCHIP (fallback)")
        f = profile.fit
        if np.all(np.isfinite([f.a, f.b, f.c, f.d])):
            ax2.plot(P, double_exponential(P, f.a, f.b, f.c, f.d), ":", color="0.5", label="Eq 28 fit (poor)")
    else:
        f = profile.fit
        ax2.plot(P, double_exponential(P, f.a, f.b, f.c, f.d), "-", color="C0", label="Eq 28 fit")
    if _is_paper_vehicle(profile):  # the paper's curve belongs to the paper's vehicle only
        ax2.plot(PAPER_LEVELS, PAPER_V_A_MPS, "^--", color="C1", ms=5, lw=1, label="paper")
    ax2.axhspan(profile.v_min_mps, profile.v_max_mps, color="0.9", zorder=0)
    ax2.set_xlabel("liquid level P_LQ")
    ax2.set_ylabel("avoidance velocity v_A, m/s")
    rmse = f"RMSE {profile.fit.rmse:.3f} m/s" if np.isfinite(profile.fit.rmse) else "no fit"
    ax2.set_title(f"v_A for d_DR = {profile.d_dr_m:g} m ({rmse}{', fallback' if profile.fit.fallback else ''})")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    return fig


def save_profile_figure(profile: Profile | str | Path, path: str | Path, dpi: int = 120) -> Path:
    """Draw :func:`profile_figure` for a profile (object or file) and write it to ``path`` (PNG) atomically."""
    prof = read_profile(profile) if isinstance(profile, str | Path) else profile
    fig = profile_figure(prof)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return write_bytes_atomic(path, buf.getvalue())
