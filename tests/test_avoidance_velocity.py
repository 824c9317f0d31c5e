"""v_A(P_LQ): the paper reference table, monotone interpolation, clamping, bad tables."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from sprayavoid.avoidance.velocity import (
    PAPER_LEVELS,
    PAPER_REFERENCE,
    PAPER_V_A_MPS,
    AvoidanceVelocity,
    TabulatedVelocity,
)
from sprayavoid.errors import ConfigError


def test_paper_reference_values_spec7():
    assert PAPER_LEVELS == (0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)
    assert PAPER_V_A_MPS == (0.75, 0.92, 1.10, 1.17, 1.17, 1.17, 1.17)
    for p, v in zip(PAPER_LEVELS, PAPER_V_A_MPS, strict=True):
        assert PAPER_REFERENCE(p) == pytest.approx(v, abs=1e-12)
    assert PAPER_REFERENCE.drift_m == 0.59
    assert isinstance(PAPER_REFERENCE, AvoidanceVelocity)


def test_interpolation_is_pchip_and_monotone_without_overshoot():
    xs = np.linspace(0.0, 1.0, 501)
    ours = np.array([PAPER_REFERENCE(float(x)) for x in xs])
    ref = PchipInterpolator(PAPER_LEVELS, PAPER_V_A_MPS)(xs)
    np.testing.assert_allclose(ours, ref, atol=1e-12)
    assert np.all(np.diff(ours) >= -1e-12)
    assert ours.max() <= 1.17 + 1e-12  # the plateau does not overshoot
    assert 0.92 < PAPER_REFERENCE(0.2) < 1.10


def test_clamped_outside_and_nan_is_the_smallest():
    t = TabulatedVelocity([0.2, 0.8], [1.0, 2.0], source="test")
    assert t(0.0) == 1.0 and t(1.0) == 2.0 and t(-5.0) == 1.0
    assert t(0.5) == pytest.approx(1.5)
    assert t(math.nan) == 1.0
    assert TabulatedVelocity([0.5], [0.8], source="one point")(0.9) == 0.8


def test_from_mapping_sorts():
    t = TabulatedVelocity.from_mapping({1.0: 1.2, 0.0: 0.7, 0.5: 1.0}, source="profile.toml", drift_m=0.5)
    assert t.levels == (0.0, 0.5, 1.0) and t.drift_m == 0.5 and t.source == "profile.toml"
    assert "profile.toml" in repr(t)


@pytest.mark.parametrize(
    ("levels", "values", "match"),
    [
        ([], [], "at least one"),
        ([0.0, 0.5], [1.0], "one v_A per level"),
        ([0.0, 1.2], [1.0, 1.0], r"\[0, 1\]"),
        ([0.5, 0.5], [1.0, 1.0], "strictly increasing"),
        ([0.6, 0.5], [1.0, 1.0], "strictly increasing"),
        ([0.0, 1.0], [1.0, -0.1], r"\(0, 50\]"),
        ([0.0, 1.0], [1.0, math.nan], r"\(0, 50\]"),
    ],
)
def test_bad_tables_are_config_errors(levels, values, match):
    with pytest.raises(ConfigError, match=match) as exc:
        TabulatedVelocity(levels, values, source="t", field="profile.v_a_mps")
    assert exc.value.field == "profile.v_a_mps"
