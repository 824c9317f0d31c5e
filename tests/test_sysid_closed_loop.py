"""Closed-loop checks of identified profiles: fly v_A and measure; other vehicles, other profiles."""

from __future__ import annotations

import pytest

from sprayavoid.config import validate
from sprayavoid.errors import StaleProfileError
from sprayavoid.sysid.drift import DriftStatus, drift_test, sidestep_test
from sprayavoid.sysid.identify import identify
from sprayavoid.sysid.profile import default_profile, write_profile
from sprayavoid.vehicle.params import Vehicle

SMALL_SPEEDS = (0.5, 1.0, 1.5, 2.0)
SMALL_LEVELS = (0.0, 0.5, 1.0)


@pytest.fixture(scope="module")
def profile(vehicle):
    """The paper vehicle identified on the default grid (≈1 s on two cores)."""
    return identify(vehicle, workers=2)


def variant(vehicle: Vehicle, **changes) -> Vehicle:
    data = vehicle.model_dump()
    for dotted, value in changes.items():
        section, key = dotted.split("__")
        data[section][key] = value
    return validate(Vehicle, data)


def test_identified_v_a_gives_at_most_d_dr_when_flown(vehicle, profile):
    """Fly the drift test at each level's identified v_A: the drift must not exceed d_DR."""
    flown = 0
    for row in profile.v_a_rows:
        if row.clip_reason == "v_min":
            continue  # v_min overrides Rule 2 (reported); nothing to check
        r = drift_test(vehicle, row.level, row.v_a_mps, profile.drift_test)
        assert r.status is DriftStatus.OK
        # linear interpolation on a convex drift curve errs on the safe side; 1 mm slack for the loop's numerics
        assert r.drift_m <= profile.d_dr_m + 1e-3, f"level {row.level}: v_A {row.v_a_mps:.3f} drifts {r.drift_m:.4f} m"
        flown += 1
    assert flown >= 5


def test_round_trip_sidestep_at_v_a_drifts_d_dr(vehicle, profile):
    """Identify, then fly the avoidance sidestep (right, from hover) at v_A: drift ≈ d_DR within 10 %."""
    checked = 0
    for row in profile.v_a_rows:
        if row.clipped:
            continue
        r = sidestep_test(vehicle, row.level, row.v_a_mps, duration_s=4.0, settings=profile.drift_test, side=-1.0)
        assert r.status is DriftStatus.OK
        assert r.drift_m == pytest.approx(profile.d_dr_m, rel=0.10), f"level {row.level}"
        checked += 1
    assert checked >= 5


def test_profile_velocity_is_what_the_profile_says(profile):
    tv = profile.velocity()
    for p in (0.0, 0.05, 0.3, 0.62, 0.97, 1.0):
        assert tv(p) == pytest.approx(profile.v_a(p), abs=1e-4)
        assert profile(p) == profile.v_a(p)
    assert profile.d_dr_m == tv.drift_m


def test_heavier_tank_gets_a_different_profile(vehicle, tmp_path):
    heavy = variant(vehicle, tank__capacity_kg=40.0, rotors__max_thrust_n=170.0)
    base = identify(vehicle, SMALL_SPEEDS, SMALL_LEVELS, workers=1)
    other = identify(heavy, SMALL_SPEEDS, SMALL_LEVELS, workers=1)
    assert other.vehicle.dynamics_hash != base.vehicle.dynamics_hash
    diffs = [abs(a - b) for a, b in zip(other.v_a_table, base.v_a_table, strict=True)]
    assert max(diffs) > 0.05, (base.v_a_table, other.v_a_table)
    # and the paper's profile is stale for it
    path = write_profile(base, tmp_path / "base.toml")
    from sprayavoid.sysid.profile import load_profile

    with pytest.raises(StaleProfileError, match="sprayavoid sysid"):
        load_profile(path, heavy)


def test_weaker_motors_get_a_different_profile(vehicle):
    weak = variant(vehicle, rotors__max_thrust_n=130.0)  # still hovers at full tank (52 kg × 9.8 < 520 N)
    base = identify(vehicle, SMALL_SPEEDS, SMALL_LEVELS, workers=1)
    other = identify(weak, SMALL_SPEEDS, SMALL_LEVELS, workers=1)
    assert other.vehicle.dynamics_hash != base.vehicle.dynamics_hash
    # less thrust margin → smaller tilt limit → more drift at the full tank → slower v_A there
    assert other.v_a(1.0) < base.v_a(1.0) - 0.02


def test_shipped_profile_is_stale_for_another_vehicle(vehicle):
    with pytest.raises(StaleProfileError) as exc:
        default_profile(variant(vehicle, frame__mass_kg=21.0))
    msg = exc.value.format()
    assert "stale" in msg and "sprayavoid sysid VEHICLE_FILE --out" in msg and "paper.toml" in msg


def test_control_gains_are_part_of_the_identity(vehicle):
    tuned = validate(Vehicle, {**vehicle.model_dump(), "control": {**vehicle.control.model_dump(), "vel_kp": 2.5}})
    with pytest.raises(StaleProfileError):
        default_profile(tuned)
    # the name and the sensors do not change the dynamics
    renamed = validate(Vehicle, {**vehicle.model_dump(), "name": "my copy"})
    assert default_profile(renamed).vehicle.name == vehicle.name
