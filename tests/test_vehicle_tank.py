"""Mass properties (Eqs 3–15, Eq 14 corrected) and the tilt limit (Eq 18) against hand values."""

from __future__ import annotations

import math

import pytest

from sprayavoid.errors import ConfigError
from sprayavoid.vehicle.params import Vehicle
from sprayavoid.vehicle.tank import (
    effective_tilt_limit_rad,
    hover_thrust_n,
    mass_properties,
    thrust_to_weight,
    tilt_limit_rad,
)

# Hand-computed from the equations for the paper vehicle (M_D 20, M_LQmax 32, tank 0.4×0.4×0.2,
# d_DT 0.4, I_D = (0.03933, 0.03933, 0.076)).
#   P     M     CM_S        Ix = Iy        Iz
HAND = [
    (0.0, 20.0, 0.0, 0.03933, 0.076),
    # P=0.1: M_L 3.2, CM_L −0.49, CM_S −1.568/23.2; Ix = .03933 + 20·.0676² + 3.2(.02²+.4²)/12 + 3.2·.4224²
    (0.1, 23.2, -0.0675862069, 0.7444481609, 0.0760 + 3.2 * 0.32 / 12),
    # P=0.5: M_L 16, CM_L −0.45, CM_S −0.2; Ix = .03933 + 20·.04 + 16(.01+.16)/12 + 16·.0625
    (0.5, 36.0, -0.2, 0.03933 + 0.8 + 16 * 0.17 / 12 + 1.0, 0.076 + 16 * 0.32 / 12),
    # P=1: M_L 32, CM_L −0.4, CM_S −12.8/52
    (1.0, 52.0, -12.8 / 52,
     0.03933 + 20 * (12.8 / 52) ** 2 + 32 * 0.2 / 12 + 32 * (0.4 - 12.8 / 52) ** 2, 0.076 + 32 * 0.32 / 12),
]


@pytest.mark.parametrize(("level", "mass", "com_z", "ixy", "iz"), HAND)
def test_mass_properties_match_hand_values(vehicle, level, mass, com_z, ixy, iz):
    mp = mass_properties(vehicle, level)
    assert mp.mass_kg == pytest.approx(mass, abs=1e-12)
    assert mp.com_z_m == pytest.approx(com_z, abs=1e-9)
    assert mp.inertia_kgm2[0] == pytest.approx(ixy, rel=1e-9)
    assert mp.inertia_kgm2[1] == pytest.approx(ixy, rel=1e-9)
    assert mp.inertia_kgm2[2] == pytest.approx(iz, rel=1e-9)
    assert mp.mass_kg == pytest.approx(vehicle.frame.mass_kg + mp.liquid_mass_kg)


def test_eq14_uses_y_terms(vehicle):
    """Erratum: I_y uses I_yD and I_yL (a non-square tank and frame make x and y differ)."""
    data = vehicle.model_dump()
    data["frame"]["inertia_kgm2"] = (0.05, 0.09, 0.1)
    data["tank"]["length_m"] = 0.6
    data["tank"]["width_m"] = 0.3
    v = Vehicle.model_validate(data)
    mp = mass_properties(v, 0.5)
    m_l, h = 16.0, 0.1
    d = mp.com_z_m
    d_sl = mp.com_z_m - mp.liquid_com_z_m
    ix = 0.05 + 20 * d**2 + m_l * (h**2 + 0.3**2) / 12 + m_l * d_sl**2
    iy = 0.09 + 20 * d**2 + m_l * (h**2 + 0.6**2) / 12 + m_l * d_sl**2
    assert mp.inertia_kgm2[0] == pytest.approx(ix, rel=1e-12)
    assert mp.inertia_kgm2[1] == pytest.approx(iy, rel=1e-12)
    assert mp.inertia_kgm2[0] != pytest.approx(mp.inertia_kgm2[1])


@pytest.mark.parametrize(("level", "deg"), [(0.0, 52.513), (0.1, 42.280), (0.5, 19.591), (1.0, 4.268)])
def test_theta_max_eq18_with_square_root(vehicle, level, deg):
    m = 20 + 32 * level
    hand = (20 / m) * math.degrees(math.acos(math.sqrt(m * 9.8 / (4 * 132.3))))
    assert math.degrees(tilt_limit_rad(vehicle, level)) == pytest.approx(hand, rel=1e-12)
    assert math.degrees(tilt_limit_rad(vehicle, level)) == pytest.approx(deg, abs=1e-3)


def test_effective_tilt_applies_hard_cap(vehicle):
    assert math.degrees(effective_tilt_limit_rad(vehicle, 0.0)) == pytest.approx(45.0)
    assert effective_tilt_limit_rad(vehicle, 0.5) == pytest.approx(tilt_limit_rad(vehicle, 0.5))


def test_hover_thrust_and_thrust_to_weight(vehicle):
    assert hover_thrust_n(vehicle, 1.0) == pytest.approx(52 * 9.8)
    assert thrust_to_weight(vehicle, 0.0) == pytest.approx(4 * 132.3 / (20 * 9.8))


@pytest.mark.parametrize("level", [-0.01, 1.3, float("nan")])
def test_level_outside_range_rejected(vehicle, level):
    with pytest.raises(ConfigError, match=r"\[0, 1\]"):
        mass_properties(vehicle, level)
