"""The drift test (docs/method.md §7) in the real closed loop: shape of the drift table and of one test."""

from __future__ import annotations

import numpy as np
import pytest

from sprayavoid.sysid.drift import DriftSettings, DriftStatus, drift_test, sidestep_test
from sprayavoid.sysid.identify import DEFAULT_LEVELS, DEFAULT_SPEEDS_MPS, run_grid


@pytest.fixture(scope="module")
def grid(vehicle):
    """The default 7 × 7 grid (≈1 s on two cores)."""
    res = run_grid(vehicle, DEFAULT_SPEEDS_MPS, DEFAULT_LEVELS, workers=2)
    return np.array([r.drift_m for r in res]).reshape(len(DEFAULT_LEVELS), len(DEFAULT_SPEEDS_MPS)), res


def test_grid_is_level_major_and_all_ok(grid):
    _, res = grid
    assert [(r.level, r.speed_mps) for r in res] == [(p, s) for p in DEFAULT_LEVELS for s in DEFAULT_SPEEDS_MPS]
    assert all(r.status is DriftStatus.OK for r in res)
    # the stop command was given in steady flight at the commanded speed
    for r in res:
        assert r.steady_speed_mps == pytest.approx(r.speed_mps, rel=0.02, abs=0.01)


def test_drift_grows_with_speed_at_every_level(grid):
    m, _ = grid
    for i, level in enumerate(DEFAULT_LEVELS):
        assert np.all(np.diff(m[i]) > 0.0), f"level {level}: {m[i]}"
        assert m[i, 0] > 0.0


def test_drift_is_at_least_the_braking_distance_at_the_tilt_limit(grid, vehicle):
    """Physics bound: stopping from v with |a| ≤ g tan θ_eff takes at least v²/(2 g tan θ_eff)."""
    from sprayavoid.vehicle.tank import effective_tilt_limit_rad

    m, _ = grid
    for i, level in enumerate(DEFAULT_LEVELS):
        a_max = vehicle.gravity_mps2 * np.tan(effective_tilt_limit_rad(vehicle, level))
        v = np.array(DEFAULT_SPEEDS_MPS)
        bound = (v**2 - 0.05**2) / (2 * a_max)
        assert np.all(m[i] >= bound - 1e-3), f"level {level}: {m[i]} < {bound}"


def test_parallel_and_serial_grids_agree(vehicle, grid):
    res = run_grid(vehicle, (0.5, 2.0), (0.0, 1.0), workers=1)
    m, _ = grid
    i0, i1 = DEFAULT_LEVELS.index(0.0), DEFAULT_LEVELS.index(1.0)
    j0, j1 = DEFAULT_SPEEDS_MPS.index(0.5), DEFAULT_SPEEDS_MPS.index(2.0)
    assert [r.drift_m for r in res] == [m[i0, j0], m[i0, j1], m[i1, j0], m[i1, j1]]


def test_drift_is_symmetric_left_right(vehicle):
    left = drift_test(vehicle, 0.5, 1.25, side=1.0)
    right = drift_test(vehicle, 0.5, 1.25, side=-1.0)
    assert left.drift_m == pytest.approx(right.drift_m, abs=1e-9)
    assert right.steady_speed_mps > 0


def test_stop_instant_is_interpolated_not_quantised(vehicle):
    """Slightly different thresholds give slightly different drifts (no 1 ms steps), ordered."""
    d = [drift_test(vehicle, 0.0, 1.0, DriftSettings(stop_threshold_mps=t)).drift_m for t in (0.050, 0.0501, 0.0502)]
    assert d[0] > d[1] > d[2]
    assert d[0] - d[2] < 1e-3


def test_higher_threshold_means_less_drift(vehicle):
    lo = drift_test(vehicle, 0.9, 1.0, DriftSettings(stop_threshold_mps=0.02))
    hi = drift_test(vehicle, 0.9, 1.0, DriftSettings(stop_threshold_mps=0.2))
    assert lo.drift_m > hi.drift_m > 0
    assert lo.stop_time_s > hi.stop_time_s


def test_not_settled_is_reported(vehicle):
    r = drift_test(vehicle, 1.0, 2.5, DriftSettings(settle_min_s=0.5, settle_max_s=1.0))
    assert r.status is DriftStatus.NOT_SETTLED
    assert np.isfinite(r.drift_m)


def test_no_stop_is_reported(vehicle):
    r = drift_test(vehicle, 1.0, 2.5, DriftSettings(stop_max_s=0.5))
    assert r.status is DriftStatus.NO_STOP
    assert np.isnan(r.drift_m)


def test_sidestep_equals_drift_test_when_settled(vehicle):
    """A 3 s right sidestep from hover is the drift test mirrored (both start from hover at t = 0)."""
    a = drift_test(vehicle, 0.25, 1.0)
    b = sidestep_test(vehicle, 0.25, 1.0, 3.0, side=-1.0)
    assert b.status is DriftStatus.OK
    assert b.drift_m == pytest.approx(a.drift_m, abs=1e-9)


def test_short_sidestep_is_flagged_not_settled(vehicle):
    r = sidestep_test(vehicle, 0.9, 1.0, 0.5)
    assert r.status is DriftStatus.NOT_SETTLED
