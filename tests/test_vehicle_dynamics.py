"""Physics invariants of the compiled dynamics and the cross-check against the reference."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sprayavoid.vehicle import dynamics as d
from sprayavoid.vehicle.quat import quat_to_matrix
from sprayavoid.vehicle.reference import reference_derivative, reference_step
from sprayavoid.vehicle.rotors import allocation_matrix, mix, mixer_matrix

LEVELS = [0.0, 0.1, 0.25, 0.5, 0.75, 1.0]


@pytest.mark.parametrize("level", LEVELS)
def test_hover_equilibrium_exactly_mg(vehicle, level):
    p = d.plant_params(vehicle, level)
    x = d.hover_state(p, (1.0, 2.0, 3.0), yaw_rad=0.7)
    u = np.full(4, p[d.P_MASS] * p[d.P_G] / 4.0)
    assert x[d.S_T:].sum() == pytest.approx(p[d.P_MASS] * p[d.P_G], rel=1e-15)
    dx = np.zeros(d.N_STATE)
    d.derivative(x, u, p, dx)
    assert np.max(np.abs(dx)) < 1e-12
    x0 = x.copy()
    for _ in range(1000):
        d.rk4_step(x, u, p, 1e-3)
    assert np.max(np.abs(x - x0)) < 1e-9


def test_free_fall(vehicle):
    p = d.plant_params(vehicle, 0.5)
    x = d.hover_state(p, (0.0, 0.0, 100.0))
    x[d.S_T:] = 0.0
    x[d.S_V:d.S_V + 3] = (1.0, -2.0, 0.5)
    z0 = x[2]
    u = np.zeros(4)
    t = 2.0
    for _ in range(2000):
        d.rk4_step(x, u, p, 1e-3)
    g = p[d.P_G]
    assert x[2] == pytest.approx(z0 + 0.5 * t - 0.5 * g * t * t, abs=1e-9)
    assert x[0] == pytest.approx(2.0, abs=1e-12)
    assert x[1] == pytest.approx(-4.0, abs=1e-12)
    assert x[5] == pytest.approx(0.5 - g * t, abs=1e-9)


def test_torque_free_rotation_conserves_momentum_and_energy(vehicle):
    p = d.plant_params(vehicle, 0.5)
    p[d.P_JX], p[d.P_JY], p[d.P_JZ] = 1.0, 2.0, 3.0  # asymmetric body: the rate vector tumbles
    x = d.hover_state(p)
    x[d.S_T:] = 0.0
    x[d.S_W:d.S_W + 3] = (0.3, 1.5, -0.2)
    J = np.diag([1.0, 2.0, 3.0])

    def invariants(s):
        w = s[d.S_W:d.S_W + 3]
        R = quat_to_matrix(s[d.S_Q:d.S_Q + 4])
        return R @ (J @ w), 0.5 * w @ J @ w

    L0, E0 = invariants(x)
    u = np.zeros(4)
    w_start = x[d.S_W:d.S_W + 3].copy()
    for _ in range(10000):
        d.rk4_step(x, u, p, 1e-3)
    L1, E1 = invariants(x)
    assert np.linalg.norm(L1 - L0) / np.linalg.norm(L0) < 1e-8
    assert abs(E1 - E0) / E0 < 1e-8
    assert np.linalg.norm(x[d.S_W:d.S_W + 3] - w_start) > 0.1  # it really tumbled
    assert np.linalg.norm(x[d.S_Q:d.S_Q + 4]) == pytest.approx(1.0, abs=1e-14)


def test_unit_quaternion_kept_in_closed_loop(vehicle):
    from sprayavoid.control.guidance import MODE_VELOCITY
    from sprayavoid.sim.flight import Flight

    f = Flight(vehicle, 0.3, np.array([[0, 0, 3.0], [0, 0, 3.0], [500, 0, 3.0]]), 3.5, max_time_s=20)
    f.start_track(1)
    f.mode = MODE_VELOCITY
    f.cmd[:] = (3.0, -1.0)
    f.advance(10.0)
    q = f.log_array()[:, 7:11]
    assert np.max(np.abs(np.linalg.norm(q, axis=1) - 1.0)) < 1e-12


def test_mixer_round_trip(vehicle):
    l, a, k = vehicle.frame.arm_length_m, vehicle.arm_angle_rad, vehicle.rotors.drag_torque_ratio_m
    A = allocation_matrix(l, a, k)
    M = mixer_matrix(l, a, k)
    assert np.allclose(A @ M, np.eye(4), atol=1e-12)
    wrench = np.array([300.0, 2.0, -3.0, 0.4])
    out = np.zeros(4)
    mix(M, *wrench, 132.3, out)
    assert np.allclose(A @ out, wrench, atol=1e-9)


def test_mixer_and_motors_respect_saturation(vehicle):
    M = mixer_matrix(vehicle.frame.arm_length_m, vehicle.arm_angle_rad, vehicle.rotors.drag_torque_ratio_m)
    out = np.zeros(4)
    mix(M, 600.0, 80.0, 0.0, 5.0, 132.3, out)
    assert np.all(out >= 0.0) and np.all(out <= 132.3)
    assert out.max() == pytest.approx(132.3)
    p = d.plant_params(vehicle, 0.5)
    x = d.hover_state(p)
    u = np.array([1e6, -1e6, 1e6, 500.0])
    for _ in range(3000):
        d.rk4_step(x, u, p, 1e-3)
        assert np.all(x[d.S_T:] <= p[d.P_UMAX] + 1e-9)
        assert np.all(x[d.S_T:] >= -1e-9)
    assert x[d.S_T] == pytest.approx(p[d.P_UMAX], rel=1e-6)
    assert x[d.S_T + 1] == pytest.approx(0.0, abs=1e-6)


def test_rotor_lag_is_first_order(vehicle):
    p = d.plant_params(vehicle, 0.5)
    x = d.hover_state(p)
    t0 = x[d.S_T]
    u = np.full(4, t0 + 20.0)
    tau = p[d.P_TAU]
    for _ in range(int(round(tau / 1e-3))):
        d.rk4_step(x, u, p, 1e-3)
    assert x[d.S_T] - t0 == pytest.approx(20.0 * (1 - np.exp(-1)), rel=1e-6)


finite = st.floats(-3.0, 3.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    level=st.floats(0.0, 1.0),
    pos=st.tuples(finite, finite, finite),
    vel=st.tuples(finite, finite, finite),
    quat=st.tuples(finite, finite, finite, finite).filter(lambda q: sum(c * c for c in q) > 0.1),
    rates=st.tuples(finite, finite, finite),
    thrusts=st.tuples(*[st.floats(0.0, 132.3)] * 4),
    cmds=st.tuples(*[st.floats(-50.0, 200.0)] * 4),
    wind=st.tuples(finite, finite, finite),
)
def test_compiled_step_equals_reference(vehicle, level, pos, vel, quat, rates, thrusts, cmds, wind):
    data = vehicle.model_dump()
    data["drag"] = {"linear_ns_per_m": (0.3, 0.3, 0.5), "quadratic_ns2_per_m2": (0.05, 0.05, 0.1)}
    from sprayavoid.vehicle.params import Vehicle

    v = Vehicle.model_validate(data)
    p = d.plant_params(v, level, wind_mps=wind, external_force_n=(1.0, -2.0, 0.5))
    q = np.array(quat) / np.linalg.norm(quat)
    x = np.concatenate([pos, vel, q, rates, thrusts]).astype(float)
    u = np.array(cmds)
    dx = np.zeros(d.N_STATE)
    d.derivative(x, u, p, dx)
    assert np.allclose(dx, reference_derivative(x, u, p), rtol=1e-12, atol=1e-9)
    y = x.copy()
    d.rk4_step(y, u, p, 1e-3)
    assert np.max(np.abs(y - reference_step(x, u, p, 1e-3))) < 1e-9
