"""Profile files: write/read, validation naming the field, staleness, missing files, the shipped profile."""

from __future__ import annotations

import math
import tomllib
import warnings

import numpy as np
import pytest

from sprayavoid.errors import ConfigError, StaleProfileError
from sprayavoid.sysid.identify import identify
from sprayavoid.sysid.profile import (
    Profile,
    ProfileWarning,
    default_profile,
    default_profile_path,
    load_profile,
    loop_code_hash,
    read_profile,
    to_toml,
    write_profile,
)
from sprayavoid.vehicle.params import default_vehicle_path, load_vehicle


@pytest.fixture(scope="module")
def small(vehicle):
    return identify(vehicle, speeds=(0.5, 1.0, 1.5, 2.0), levels=(0.0, 0.25, 0.5, 0.75, 1.0), workers=1)


@pytest.fixture()
def small_file(small, tmp_path):
    return write_profile(small, tmp_path / "p.toml")


def test_write_read_round_trip(small, small_file, vehicle):
    back = load_profile(small_file, vehicle)
    assert back.model_dump() == small.model_dump()
    assert back.path == small_file
    assert str(small_file) in back.source
    for p in (0.0, 0.33, 1.0):
        assert back.v_a(p) == small.v_a(p)


def test_file_has_the_documented_tables(small_file):
    data = tomllib.loads(small_file.read_text())
    assert set(data["vehicle"]) == {"name", "dynamics_hash"}
    assert {"d_dr_m", "safe_distance_multiplier"} <= set(data)
    assert set(data["grid"]) == {"speeds_mps", "levels"}
    assert {"level", "speed_mps", "drift_m"} <= set(data["drift"][0])
    assert {"level", "v_a_mps", "clipped"} <= set(data["v_a"][0])
    assert {"a", "b", "c", "d", "rmse", "fallback"} <= set(data["fit"])
    assert {"sprayavoid_version", "created"} <= set(data["provenance"])
    assert len(data["drift"]) == 4 * 5 and len(data["v_a"]) == 5


def test_writing_is_atomic_and_leaves_no_temp_files(small, tmp_path):
    write_profile(small, tmp_path / "p.toml")
    write_profile(small, tmp_path / "p.toml")  # replace
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toml"]


def _edit(path, old, new, count=1):
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, count))
    return path


@pytest.mark.parametrize(
    "old, new, field, fragment",
    [
        ("d_dr_m = 0.59", "d_dr_m = -1.0", "d_dr_m", "greater than 0"),
        ("drift_m = ", "drift_m = -0.2 #", "drift[0].drift_m", "greater than or equal to 0"),
        ("level = 0.0\nspeed_mps", "level = 1.5\nspeed_mps", "drift[0].level", "less than or equal to 1"),
        ("levels = [0.0,", "levels = [2.0,", "grid.levels", "[0, 1]"),
        ("speeds_mps = [0.5,", "speeds_mps = [-0.5,", "grid.speeds_mps", "(0, 20]"),
        ("v_a_mps = ", "v_a_mps = 0.0 #", "v_a[0].v_a_mps", "greater than 0"),
        ("dynamics_hash = \"", "dynamics_hash = \"zz", "vehicle.dynamics_hash", "pattern"),
        ("fallback = ", "fallback = 3 #", "fit.fallback", "boolean"),
        ("format_version = 1", "format_version = 7", "format_version", "1"),
        ("d_dr_m = 0.59", "d_dr_m = 0.59\nbogus = 1", "bogus", "unknown key"),
    ],
)
def test_bad_values_are_rejected_naming_file_and_field(small_file, old, new, field, fragment):
    _edit(small_file, old, new)
    with pytest.raises(ConfigError) as exc:
        read_profile(small_file)
    assert exc.value.field == field, exc.value.format()
    assert fragment in exc.value.message
    assert str(small_file) in exc.value.format()


def test_inconsistent_tables_are_rejected(small_file):
    text = small_file.read_text()
    first = text.index("[[drift]]")
    second = text.index("[[drift]]", first + 1)
    small_file.write_text(text[:first] + text[second:])  # drop one drift row
    with pytest.raises(ConfigError, match=r"missing \(level, speed\) \(0.0, 0.5\)"):
        read_profile(small_file)


def test_d_dr_above_the_max_in_a_file_is_rejected(small_file):
    _edit(small_file, "d_dr_m = 0.59", "d_dr_m = 0.65")
    with pytest.raises(ConfigError, match="Rule 1"):
        read_profile(small_file)


def test_nan_drift_is_rejected(small_file):
    _edit(small_file, "drift_m = ", "drift_m = nan #")
    with pytest.raises(ConfigError) as exc:
        read_profile(small_file)
    assert exc.value.field == "drift[0].drift_m"


def test_missing_profile_is_a_clear_error(tmp_path, vehicle):
    p = tmp_path / "nope.toml"
    with pytest.raises(ConfigError) as exc:
        load_profile(p, vehicle)
    msg = exc.value.format()
    assert str(p) in msg and "not found" in msg and f"sprayavoid sysid VEHICLE_FILE --out {p}" in msg


def test_stale_profile_is_rejected_with_the_command_to_run(small_file, vehicle_text, tmp_path):
    vf = tmp_path / "v.toml"
    vf.write_text(vehicle_text.replace("capacity_kg = 32.0", "capacity_kg = 30.0"))
    other = load_vehicle(vf)
    with pytest.raises(StaleProfileError) as exc:
        load_profile(small_file, other)
    msg = exc.value.format()
    assert str(small_file) in msg and "stale" in msg
    assert f"sprayavoid sysid VEHICLE_FILE --out {small_file}" in msg
    assert exc.value.exit_code == 2


def test_changed_loop_code_warns(small_file, vehicle):
    _edit(small_file, f'loop_hash = "{loop_code_hash()}"', 'loop_hash = "0000000000000000"')
    with pytest.warns(ProfileWarning, match="closed-loop code"):
        load_profile(small_file, vehicle)


def test_v_a_is_clamped_and_clipped(small):
    assert small.v_a(-1.0) == small.v_a(0.0)
    assert small.v_a(7.0) == small.v_a(1.0)
    assert small.v_a(math.nan) == min(small.v_a_table)
    for p in np.linspace(0, 1, 41):
        assert small.v_min_mps <= small.v_a(p) <= small.v_max_mps


def test_profile_satisfies_the_avoidance_velocity_protocol(small):
    from sprayavoid.avoidance.velocity import AvoidanceVelocity, TabulatedVelocity

    assert isinstance(small, AvoidanceVelocity)
    assert isinstance(small.velocity(), TabulatedVelocity)


def test_to_toml_is_parseable_and_exact(small):
    data = tomllib.loads(to_toml(small))
    assert [r["drift_m"] for r in data["drift"]] == [r.drift_m for r in small.drift]


# --- the shipped profile ------------------------------------------------------------------------
def test_default_profile_loads_for_the_paper_vehicle(vehicle):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ProfileWarning)  # the shipped profile matches the current loop
        p = default_profile(vehicle)
    assert p.path == default_profile_path()
    assert p.vehicle.dynamics_hash == vehicle.dynamics_hash()
    assert p.grid.levels == [0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0]
    assert p.d_dr_m == 0.59


def test_shipped_profile_regenerates(vehicle):
    """The checked-in profile is what `sprayavoid sysid` gives now (full default grid, ≈1 s)."""
    shipped = read_profile(default_profile_path())
    assert load_vehicle(default_vehicle_path()).dynamics_hash() == shipped.vehicle.dynamics_hash
    fresh = identify(
        vehicle, shipped.grid.speeds_mps, shipped.grid.levels, shipped.d_dr_m, shipped.safe_distance_multiplier,
        shipped.v_min_mps, shipped.v_max_mps, shipped.drift_test, workers=2,
    )
    assert [(r.level, r.speed_mps) for r in fresh.drift] == [(r.level, r.speed_mps) for r in shipped.drift]
    np.testing.assert_allclose(fresh.drift_matrix(), shipped.drift_matrix(), rtol=0, atol=1e-6)
    np.testing.assert_allclose(fresh.v_a_table, shipped.v_a_table, rtol=0, atol=1e-6)
    assert fresh.fit.fallback == shipped.fit.fallback
    assert fresh.vehicle == shipped.vehicle


def test_profile_model_is_frozen(small):
    with pytest.raises(Exception):  # noqa: B017 (pydantic's frozen-instance error)
        small.d_dr_m = 0.3  # type: ignore[misc]
    assert isinstance(small, Profile)
