"""The Eq 28 fit of system identification (docs/method.md §7, step 4 of :mod:`sprayavoid.sysid.identify`).

:func:`fit_double_exponential` fits v_A(P) = a e^{bP} + c e^{dP} to the per-level v_A with
:func:`scipy.optimize.curve_fit` from variable-projection starts and judges it: a poor fit
(:data:`FIT_RMSE_LIMIT_MPS` and the other ``FIT_*`` limits) makes the profile fall back to
monotone (PCHIP) interpolation of the per-level table.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import OptimizeWarning, curve_fit

from .profile_model import double_exponential

# A fit is "poor" (→ fallback) when any of these hold (see fit_double_exponential):
FIT_RMSE_LIMIT_MPS = 0.02  # RMSE over the identified levels above this
FIT_MAX_RATE = 50.0  # |b| or |d| above this (1/level): the fit is chasing single points
FIT_MAX_CANCEL = 100.0  # max(|a|, |c|) above this × max v_A: two huge terms cancelling
FIT_MAX_REL_STD = 1e3  # a parameter's standard error above this × its magnitude (+1): ill-posed
FIT_MIN_POINTS = 5  # at least one more level than the 4 parameters


# --- 4. Eq 28 fit ----------------------------------------------------------------------------
@dataclass(frozen=True)
class FitResult:
    """Eq 28 fit v_A(P) = a e^{bP} + c e^{dP}.

    ``fallback`` is True when the fit is poor (``reason`` says why); the profile then uses
    monotone interpolation of the per-level v_A instead. ``rmse`` (m/s) is over the levels fitted
    (NaN if no fit was found).
    """

    a: float
    b: float
    c: float
    d: float
    rmse: float
    fallback: bool
    reason: str


def fit_double_exponential(
    levels: Sequence[float], v_a: Sequence[float], rmse_limit_mps: float = FIT_RMSE_LIMIT_MPS
) -> FitResult:
    """Fit Eq 28 with :func:`scipy.optimize.curve_fit` and judge it.

    Start values come from a variable-projection scan: for each (b, d) on a grid the linear
    a, c are solved by least squares; the best few starts are refined by ``curve_fit`` and the
    lowest-RMSE result kept. The fit is *poor* (``fallback = True``) when: there are fewer than
    5 levels; no start converged; a parameter or its covariance is not finite; |b| or |d| >
    50; max(|a|, |c|) > 100 × max v_A (two huge terms cancelling); a standard error exceeds
    1000 × (|parameter| + 1) (ill-conditioned); or the RMSE exceeds ``rmse_limit_mps``
    (default 0.02 m/s).

    >>> P = np.array([0, .1, .25, .5, .75, .9, 1.])
    >>> f = fit_double_exponential(P, 0.5 * np.exp(1.2 * P) + 0.9 * np.exp(-3 * P))
    >>> f.fallback, round(f.rmse, 9)
    (False, 0.0)
    """
    x = np.asarray(levels, float)
    y = np.asarray(v_a, float)
    nan = math.nan
    if x.size < FIT_MIN_POINTS:
        return FitResult(nan, nan, nan, nan, nan, True, f"fewer than {FIT_MIN_POINTS} levels: 4 parameters cannot be judged")
    if not np.all(np.isfinite(y)):
        return FitResult(nan, nan, nan, nan, nan, True, "non-finite v_A")
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    for p0 in _starts(x, y):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OptimizeWarning)
            warnings.simplefilter("ignore", RuntimeWarning)
            try:
                popt, pcov = curve_fit(double_exponential, x, y, p0=p0, maxfev=20000)
            except (RuntimeError, ValueError, FloatingPointError):
                continue
        r = _rmse(popt, x, y)
        if math.isfinite(r) and (best is None or r < best[0] - 1e-12):
            best = (r, popt, pcov)
    if best is None:
        return FitResult(nan, nan, nan, nan, nan, True, "curve_fit did not converge from any start")
    rmse, popt, pcov = best
    a, b, c, d = (float(p) for p in popt)
    reason = _poor(popt, pcov, rmse, y, rmse_limit_mps)
    return FitResult(a, b, c, d, float(rmse), reason != "", reason)


def _rmse(p: np.ndarray, x: np.ndarray, y: np.ndarray) -> float:
    with np.errstate(all="ignore"):
        return float(np.sqrt(np.mean((double_exponential(x, *p) - y) ** 2)))


def _starts(x: np.ndarray, y: np.ndarray, keep: int = 6) -> list[np.ndarray]:
    """Best (a, b, c, d) starts from a scan over (b, d) with the linear (a, c) solved exactly."""
    rates = np.array([-20.0, -10.0, -5.0, -3.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0])
    cands = []
    for i, b in enumerate(rates):
        for d in rates[i + 1 :]:
            A = np.column_stack([np.exp(b * x), np.exp(d * x)])
            coef, *_ = np.linalg.lstsq(A, y, rcond=None)
            r = float(np.sqrt(np.mean((A @ coef - y) ** 2)))
            cands.append((r, np.array([coef[0], b, coef[1], d])))
    cands.sort(key=lambda t: t[0])
    return [p for _, p in cands[:keep]]


def _poor(popt: np.ndarray, pcov: np.ndarray, rmse: float, y: np.ndarray, rmse_limit: float) -> str:
    """Every reason the fit is poor, joined by "; " (empty: the fit is good)."""
    a, b, c, d = popt
    if not np.all(np.isfinite(popt)):
        return "non-finite parameters"
    reasons = []
    if rmse > rmse_limit:
        reasons.append(f"RMSE {rmse:.4f} m/s > {rmse_limit:g} m/s")
    if abs(b) > FIT_MAX_RATE or abs(d) > FIT_MAX_RATE:
        reasons.append(f"exponent rate beyond ±{FIT_MAX_RATE:g} (b = {b:.3g}, d = {d:.3g})")
    if max(abs(a), abs(c)) > FIT_MAX_CANCEL * float(np.max(np.abs(y))):
        reasons.append(f"ill-conditioned: large cancelling terms (a = {a:.3g}, c = {c:.3g})")
    if not np.all(np.isfinite(pcov)):
        reasons.append("ill-conditioned: parameter covariance not finite")
    elif np.any(np.sqrt(np.abs(np.diag(pcov))) > FIT_MAX_REL_STD * (np.abs(popt) + 1.0)):
        reasons.append("ill-conditioned: parameter standard errors > 1000 × (|value| + 1)")
    return "; ".join(reasons)
