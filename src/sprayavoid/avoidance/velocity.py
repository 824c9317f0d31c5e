"""Avoidance velocity v_A as a function of the liquid level P_LQ (docs/method.md §6.1, §7).

Anything callable as ``velocity(level) -> v_A`` (m/s) is an :class:`AvoidanceVelocity`.
:class:`TabulatedVelocity` interpolates a table of (level, v_A) monotonically (PCHIP, no
overshoot between points) and clamps outside the table. System identification produces such a
table per vehicle (the profile file); :data:`PAPER_REFERENCE` holds the paper's values.

The machine evaluates v_A once per avoidance (at q1 entry), inside its pure ``step``; so a
velocity must be cheap and side-effect free. :class:`TabulatedVelocity` builds the PCHIP
polynomial with scipy once, at construction, and evaluates it in plain Python (≈1 µs).

>>> round(PAPER_REFERENCE(0.1), 2), round(PAPER_REFERENCE(0.5), 2), round(PAPER_REFERENCE(1.3), 2)
(0.92, 1.17, 1.17)
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

from ..errors import ConfigError


@runtime_checkable
class AvoidanceVelocity(Protocol):
    """v_A = f(P_LQ): avoidance velocity in m/s for a liquid level in [0, 1]."""

    source: str

    def __call__(self, level: float) -> float: ...


class TabulatedVelocity:
    """v_A interpolated from a table by PCHIP (monotone between points), clamped at the ends.

    Parameters
    ----------
    levels: liquid levels P_LQ, strictly increasing, within [0, 1]
    v_a: v_A at those levels, m/s, each finite and > 0
    source: where the table comes from (shown by the CLI and in reports), e.g. ``"paper
        reference (docs/method.md §7)"`` or a profile file path
    drift_m: the d_DR the table was identified for, m, if known
    field: the dotted field name used in error messages (e.g. ``"avoidance_velocity"`` in a
        profile file)

    Raises
    ------
    ConfigError: for an empty or unsorted table, levels outside [0, 1], or v_A ≤ 0.
    """

    __slots__ = ("levels", "v_a", "source", "drift_m", "_x", "_c", "_v_min")

    def __init__(
        self,
        levels: Sequence[float],
        v_a: Sequence[float],
        source: str,
        drift_m: float | None = None,
        field: str = "v_a_mps",
    ) -> None:
        lv = tuple(float(x) for x in levels)
        va = tuple(float(v) for v in v_a)
        if len(lv) == 0 or len(lv) != len(va):
            raise ConfigError(
                f"needs one v_A per level and at least one point, got {len(lv)} levels, {len(va)} values", field=field
            )
        if any(not (math.isfinite(x) and 0.0 <= x <= 1.0) for x in lv):
            raise ConfigError(f"levels must be in [0, 1], got {list(lv)}", field=field)
        if any(b <= a for a, b in zip(lv, lv[1:], strict=False)):
            raise ConfigError(f"levels must be strictly increasing, got {list(lv)}", field=field)
        if any(not (math.isfinite(v) and 0.0 < v <= 50.0) for v in va):
            raise ConfigError(f"each v_A must be in (0, 50] m/s, got {list(va)}", field=field)
        self.levels = lv
        self.v_a = va
        self.source = source
        self.drift_m = drift_m
        self._x, self._c = _pchip_coefficients(lv, va)
        self._v_min = min(va)

    def __call__(self, level: float) -> float:
        """v_A at liquid level ``level``, m/s (clamped to the table's level range)."""
        x = self._x
        if level != level:  # NaN (no data): the most conservative, smallest tabulated speed
            return self._v_min
        if level <= x[0]:
            return self.v_a[0]
        if level >= x[-1]:
            return self.v_a[-1]
        i = bisect_right(x, level) - 1
        c3, c2, c1, c0 = self._c[i]
        h = level - x[i]
        return ((c3 * h + c2) * h + c1) * h + c0

    def __repr__(self) -> str:
        return f"TabulatedVelocity(levels={list(self.levels)}, v_a={list(self.v_a)}, source={self.source!r})"

    @classmethod
    def from_mapping(cls, table: dict[float, float], source: str, drift_m: float | None = None) -> TabulatedVelocity:
        """From ``{level: v_A}`` (e.g. a profile file's per-level results)."""
        items = sorted(table.items())
        return cls([k for k, _ in items], [v for _, v in items], source=source, drift_m=drift_m)


def _pchip_coefficients(x: tuple[float, ...], y: tuple[float, ...]) -> tuple[tuple[float, ...], tuple[tuple[float, ...], ...]]:
    """Breakpoints and per-interval cubic coefficients (c3, c2, c1, c0) of the PCHIP interpolant."""
    if len(x) == 1:
        return x, ((0.0, 0.0, 0.0, y[0]),)
    from scipy.interpolate import PchipInterpolator

    pp = PchipInterpolator(x, y, extrapolate=False)
    coeffs = tuple(tuple(float(pp.c[k, i]) for k in range(4)) for i in range(len(x) - 1))
    return x, coeffs


PAPER_LEVELS: tuple[float, ...] = (0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)
PAPER_V_A_MPS: tuple[float, ...] = (0.75, 0.92, 1.10, 1.17, 1.17, 1.17, 1.17)
PAPER_DRIFT_M = 0.59

PAPER_REFERENCE = TabulatedVelocity(
    PAPER_LEVELS, PAPER_V_A_MPS, source="paper reference (docs/method.md §7, d_DR = 0.59 m)", drift_m=PAPER_DRIFT_M
)
"""The paper's v_A(P_LQ) for d_DR = 0.59 m (Section 2.3, docs/method.md §7)."""
