"""System identification (docs/method.md §7): drift grid → v_A per level (Rule 2) → Eq 28 fit → profile.

Steps, each a plain function so they can be tested alone:

1. :func:`check_grid` validates the speeds × levels grid;
2. :func:`run_grid` runs one :func:`~sprayavoid.sysid.drift.drift_test` per grid point on all
   cores (stdlib process pool, each worker warmed once so the cached numba code is loaded
   before the clock of the first test starts);
3. :func:`avoidance_velocity` inverts each level's drift-vs-speed curve at d_DR (Rule 2) and
   clips to the configured speed range;
4. :func:`fit_double_exponential` fits v_A(P) = a e^{bP} + c e^{dP} (Eq 28) with
   :func:`scipy.optimize.curve_fit` and decides whether the fit is good enough, else the profile
   falls back to monotone (PCHIP) interpolation of the per-level v_A;
5. :func:`identify` does all of it and returns a :class:`~sprayavoid.sysid.profile.Profile`.

The fit (step 4) is in :mod:`~sprayavoid.sysid.fit`, re-exported here.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np

from .. import __version__
from ..avoidance.distances import check_drift, max_drift, safe_distance
from ..errors import ConfigError, UserError
from ..vehicle.params import Vehicle
from .drift import DriftResult, DriftSettings, DriftStatus, drift_test
from .fit import (  # noqa: F401 (re-exported: step 4)
    FIT_MAX_CANCEL,
    FIT_MAX_RATE,
    FIT_MAX_REL_STD,
    FIT_MIN_POINTS,
    FIT_RMSE_LIMIT_MPS,
    FitResult,
    _poor,
    _rmse,
    _starts,
    fit_double_exponential,
)
from .profile import (  # noqa: F401 (double_exponential re-exported)
    DriftRow,
    FitParams,
    Profile,
    ProfileGrid,
    ProfileVehicle,
    Provenance,
    VaRow,
    double_exponential,
    loop_code_hash,
)

DEFAULT_SPEEDS_MPS: tuple[float, ...] = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5)
DEFAULT_LEVELS: tuple[float, ...] = (0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)
DEFAULT_D_DR_M = 0.59  # paper Table 2
DEFAULT_SAFE_MULTIPLIER = 2.0  # x in d_s = x l_DA (Eq 16)
DEFAULT_V_MIN_MPS = 0.3
DEFAULT_V_MAX_MPS = 2.5
MAX_GRID_SPEED_MPS = 20.0


class DriftTestError(UserError):
    """A drift test could not measure a drift (the vehicle diverged or never stopped)."""


# --- 1. grid -------------------------------------------------------------------------------
def check_grid(
    speeds: Sequence[float], levels: Sequence[float], speeds_field: str = "speeds", levels_field: str = "levels"
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Validate the grid; return (speeds, levels) sorted ascending.

    Speeds must be finite, in (0, 20] m/s and distinct; levels finite, in [0, 1] and distinct;
    neither list may be empty.

    Raises
    ------
    ConfigError: naming ``speeds_field`` or ``levels_field`` and the allowed range.
    """
    sp = _check_values(speeds, speeds_field, "speed", 0.0, MAX_GRID_SPEED_MPS, low_open=True, unit=" m/s")
    lv = _check_values(levels, levels_field, "liquid level", 0.0, 1.0, low_open=False, unit="")
    return sp, lv


def _check_values(
    values: Sequence[float], field: str, what: str, lo: float, hi: float, low_open: bool, unit: str
) -> tuple[float, ...]:
    rng = f"{'(' if low_open else '['}{lo:g}, {hi:g}]{unit}"
    if len(values) == 0:
        raise ConfigError(f"needs at least one {what}; each must be in {rng}", field=field)
    out = []
    for v in values:
        ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
        if not ok or not (lo < v <= hi if low_open else lo <= v <= hi):
            raise ConfigError(f"each {what} must be in {rng}, got {v!r}", field=field)
        out.append(float(v))
    if len(set(out)) != len(out):
        raise ConfigError(f"{what}s must be distinct, got {out}", field=field)
    return tuple(sorted(out))


# --- 2. drift grid ---------------------------------------------------------------------------
def _warm_worker() -> None:
    """Process-pool initializer: load the cached compiled loop once (a 0.1 s flight)."""
    from ..vehicle.params import default_vehicle

    drift_test(default_vehicle(), 0.0, 0.5, DriftSettings(settle_min_s=0.05, settle_max_s=0.1, stop_max_s=0.25))


def _one(args: tuple[Vehicle, float, float, DriftSettings]) -> DriftResult:
    vehicle, level, speed, settings = args
    return drift_test(vehicle, level, speed, settings)


def run_grid(
    vehicle: Vehicle,
    speeds: Sequence[float],
    levels: Sequence[float],
    settings: DriftSettings | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[DriftResult]:
    """Drift tests on the grid, level-major (all speeds of the first level, then the next ...).

    Parameters
    ----------
    workers: processes to use (default: all cores); 1 runs in this process, without a pool
    progress: called as ``progress(done, total)`` after each finished test
    """
    s = settings or DriftSettings()
    tasks = [(vehicle, float(lv), float(sp), s) for lv in levels for sp in speeds]
    n = len(tasks)
    workers = (os.cpu_count() or 1) if workers is None else max(1, int(workers))
    results: list[DriftResult | None] = [None] * n
    if workers == 1 or n == 1:
        for i, t in enumerate(tasks):
            results[i] = _one(t)
            if progress:
                progress(i + 1, n)
    else:
        # compile (cold cache) or load the loop here first: forked workers inherit it, spawned ones
        # find it in numba's cache instead of all compiling it at the same time
        _warm_worker()
        with ProcessPoolExecutor(max_workers=min(workers, n), initializer=_warm_worker) as pool:
            futures = {pool.submit(_one, t): i for i, t in enumerate(tasks)}
            for done, fut in enumerate(as_completed(futures), start=1):
                results[futures[fut]] = fut.result()
                if progress:
                    progress(done, n)
    return [r for r in results if r is not None]


# --- 3. v_A per level (Rule 2) ---------------------------------------------------------------
@dataclass(frozen=True)
class LevelVelocity:
    """The avoidance velocity of one liquid level.

    Attributes
    ----------
    level: P_LQ
    v_a_mps: v_A after clipping to [v_min, v_max], m/s
    v_raw_mps: the largest speed whose interpolated drift ≤ d_DR, before clipping, m/s (a lower
        bound, equal to the largest grid speed, when even that speed drifts less than d_DR)
    clipped: v_a_mps differs from what Rule 2 gives on the grid (see ``clip_reason``)
    clip_reason: ``""``, ``"v_min"`` (Rule 2 asks for less than v_min: the drift at v_A
        exceeds d_DR!), ``"v_max"``, or ``"grid"`` (every grid speed drifts ≤ d_DR; extend the
        grid to find the true v_A)
    monotone: the measured drift grows strictly with speed at this level
    """

    level: float
    v_a_mps: float
    v_raw_mps: float
    clipped: bool
    clip_reason: str
    monotone: bool


def avoidance_velocity(
    level: float, speeds: Sequence[float], drifts: Sequence[float], d_dr_m: float, v_min_mps: float, v_max_mps: float
) -> LevelVelocity:
    """Rule 2 for one level: the largest speed whose drift does not exceed d_DR.

    The drift-vs-speed curve is the measured points plus (0, 0) (no speed, no drift), joined
    linearly. Drift grows faster than linearly with speed (v²/2a plus the loop's lag), so the
    chords lie above the curve and linear interpolation errs on the safe side (a slightly
    smaller v_A). If the points are not increasing, their running maximum is used (again the
    safe side) and ``monotone`` is False.
    """
    sp = np.concatenate([[0.0], np.asarray(speeds, float)])
    dr = np.concatenate([[0.0], np.asarray(drifts, float)])
    monotone = bool(np.all(np.diff(dr) > 0.0))
    env = np.maximum.accumulate(dr)
    above = np.flatnonzero(env > d_dr_m)
    if above.size == 0:
        v_raw, beyond = float(sp[-1]), True
    else:
        k = int(above[0])  # env[k-1] ≤ d_DR < env[k]; k ≥ 1 because env[0] = 0 < d_DR
        v_raw = float(sp[k - 1] + (d_dr_m - env[k - 1]) / (env[k] - env[k - 1]) * (sp[k] - sp[k - 1]))
        beyond = False
    v = min(max(v_raw, v_min_mps), v_max_mps)
    if v_raw < v_min_mps:
        reason = "v_min"
    elif v_raw > v_max_mps:
        reason = "v_max"
    elif beyond:
        reason = "grid"
    else:
        reason = ""
    return LevelVelocity(float(level), float(v), v_raw, reason != "", reason, monotone)


# --- 5. everything ---------------------------------------------------------------------------
def check_drift_choice(vehicle: Vehicle, d_dr_m: float, multiplier: float, field: str = "d_dr_m") -> tuple[float, float]:
    """Validate d_DR < d_DRmax = d_s − l_DA cos α with d_s = x l_DA (Rule 1); return (d_DR, d_DRmax)."""
    if not (isinstance(multiplier, int | float) and math.isfinite(multiplier) and 0.0 < multiplier <= 20.0):
        raise ConfigError(f"must be in (0, 20], got {multiplier!r}", field="safe_distance_multiplier")
    l_da = vehicle.frame.arm_length_m
    d_max = max_drift(safe_distance(l_da, multiplier), l_da, vehicle.arm_angle_rad)
    return check_drift(d_dr_m, d_max, field=field), d_max


def check_speed_range(v_min_mps: float, v_max_mps: float, fields: tuple[str, str] = ("v_min_mps", "v_max_mps")) -> None:
    """Validate the configured v_A range: 0 < v_min < v_max ≤ 20 m/s."""
    if not (math.isfinite(v_min_mps) and 0.0 < v_min_mps < MAX_GRID_SPEED_MPS):
        raise ConfigError(f"must be in (0, {MAX_GRID_SPEED_MPS:g}) m/s, got {v_min_mps!r}", field=fields[0])
    if not (math.isfinite(v_max_mps) and v_min_mps < v_max_mps <= MAX_GRID_SPEED_MPS):
        raise ConfigError(
            f"must be in ({v_min_mps:g}, {MAX_GRID_SPEED_MPS:g}] m/s (above {fields[0]}), got {v_max_mps!r}", field=fields[1]
        )


def identify(
    vehicle: Vehicle,
    speeds: Sequence[float] = DEFAULT_SPEEDS_MPS,
    levels: Sequence[float] = DEFAULT_LEVELS,
    d_dr_m: float = DEFAULT_D_DR_M,
    safe_distance_multiplier: float = DEFAULT_SAFE_MULTIPLIER,
    v_min_mps: float = DEFAULT_V_MIN_MPS,
    v_max_mps: float = DEFAULT_V_MAX_MPS,
    settings: DriftSettings | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    command: str = "",
) -> Profile:
    """Identify ``vehicle``'s avoidance profile (docs/method.md §7). All inputs are checked before any flight.

    Raises
    ------
    ConfigError: bad grid, d_DR ≥ d_DRmax, or bad speed range.
    DriftTestError: a drift test diverged or the vehicle never stopped.
    """
    sp, lv = check_grid(speeds, levels)
    d_dr, d_dr_max = check_drift_choice(vehicle, d_dr_m, safe_distance_multiplier)
    check_speed_range(v_min_mps, v_max_mps)
    s = settings or DriftSettings()
    results = run_grid(vehicle, sp, lv, s, workers=workers, progress=progress)
    bad = [r for r in results if r.status in (DriftStatus.DIVERGED, DriftStatus.NO_STOP)]
    if bad:
        r = bad[0]
        raise DriftTestError(
            f"drift test at level {r.level:g}, {r.speed_mps:g} m/s failed ({r.status.value}); "
            f"{len(bad)} of {len(results)} tests failed: check the vehicle's control gains and thrust"
        )
    per_level = []
    for i, level in enumerate(lv):
        row = results[i * len(sp) : (i + 1) * len(sp)]
        per_level.append(avoidance_velocity(level, sp, [r.drift_m for r in row], d_dr, v_min_mps, v_max_mps))
    fit = fit_double_exponential(lv, [p.v_a_mps for p in per_level])
    return Profile(
        vehicle=ProfileVehicle(name=vehicle.name, dynamics_hash=vehicle.dynamics_hash()),
        d_dr_m=d_dr,
        d_dr_max_m=d_dr_max,
        safe_distance_multiplier=float(safe_distance_multiplier),
        v_min_mps=float(v_min_mps),
        v_max_mps=float(v_max_mps),
        drift_test=s,
        grid=ProfileGrid(speeds_mps=list(sp), levels=list(lv)),
        drift=[
            DriftRow(
                level=r.level, speed_mps=r.speed_mps, drift_m=r.drift_m, stop_time_s=r.stop_time_s,
                steady_speed_mps=r.steady_speed_mps, overshoot_m=r.overshoot_m, status=r.status.value,
            )
            for r in results
        ],
        v_a=[
            VaRow(level=p.level, v_a_mps=p.v_a_mps, v_raw_mps=p.v_raw_mps, clipped=p.clipped, clip_reason=p.clip_reason,
                  monotone=p.monotone)
            for p in per_level
        ],
        fit=FitParams(
            a=fit.a, b=fit.b, c=fit.c, d=fit.d, rmse=fit.rmse, fallback=fit.fallback, reason=fit.reason,
            rmse_limit=FIT_RMSE_LIMIT_MPS,
        ),
        provenance=Provenance(
            sprayavoid_version=__version__,
            created=datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
            command=command,
            loop_hash=loop_code_hash(),
        ),
    )
