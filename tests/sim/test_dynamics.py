"""The Hummingbird model: RK4 accuracy, motors, mixing signs, parameters."""

import math
from dataclasses import fields

import numpy as np
import pytest

from autopilot.control import AirframeParams
from protocol.airframe import GRAVITY_MPS2
from sitl.dynamics import (
    IX_POS,
    IX_RATE,
    IX_ROTOR,
    IX_VEL,
    POS,
    QUAT,
    Dynamics,
    HummingbirdParams,
    initial_state,
    rotation_matrix,
    specific_force_body,
)


def angular_momentum_world(d: Dynamics) -> np.ndarray:
    p = d.params
    inertia = np.diag([p.inertia_xx_kgm2, p.inertia_yy_kgm2, p.inertia_zz_kgm2])
    return rotation_matrix(d.x[QUAT]) @ inertia @ d.x[IX_RATE:IX_RATE + 3]


def test_rk4_conserves_energy_and_momentum_in_free_flight_without_drag():
    # Motors off, no drag: a thrown, tumbling rigid body (rotation about a non-principal axis).
    d = Dynamics(HummingbirdParams(drag_n_per_mps=0.0),
                 state=initial_state((0.0, 0.0, 100.0), 0.3, (3.0, -2.0, 15.0)))
    d.x[IX_RATE:IX_RATE + 3] = (4.0, -3.0, 6.0)
    e0 = d.total_energy_j()
    h0 = angular_momentum_world(d)
    off = np.zeros(4)
    for _ in range(5000):  # 10 s
        d.step(off)
    assert abs(d.total_energy_j() - e0) / e0 < 1e-9
    assert np.allclose(angular_momentum_world(d), h0, rtol=0, atol=1e-9)
    # Ballistic translation is exact for RK4 (a quadratic in time).
    assert d.x[IX_POS + 2] == pytest.approx(100.0 + 15.0 * 10 - 0.5 * GRAVITY_MPS2 * 100, abs=1e-6)
    assert abs(np.linalg.norm(d.x[QUAT]) - 1.0) < 1e-12


def test_hover_rpm_balances_weight_and_accelerometer_reads_g():
    p = HummingbirdParams()
    assert p.hover_rpm == pytest.approx(4480.0, abs=5.0)
    d = Dynamics(p, state=initial_state((0, 0, 10), 0.0, rotor_rpm=p.hover_rpm))
    cmd = np.full(4, p.hover_rpm)
    for _ in range(500):
        d.step(cmd)
    assert np.allclose(d.x[POS], (0, 0, 10), atol=1e-9)
    sf = np.zeros(3)
    specific_force_body(d.x, d.p, sf)
    assert sf == pytest.approx([0.0, 0.0, GRAVITY_MPS2], abs=1e-9)


def test_motor_lag_is_first_order_with_the_documented_time_constant():
    p = HummingbirdParams()
    d = Dynamics(p, state=initial_state((0, 0, 100), 0.0, rotor_rpm=4000.0))
    cmd = np.full(4, 5000.0)
    for _ in range(round(p.motor_tau_s / d.dt_s)):
        d.step(cmd)
    expected = 5000.0 - 1000.0 * math.exp(-1.0)
    assert d.x[IX_ROTOR] == pytest.approx(expected, abs=1.0)


@pytest.mark.parametrize(("cmd", "expected"), [(10000.0, 7800.0), (300.0, 1200.0), (0.0, 0.0),
                                               (-5.0, 0.0), (float("nan"), 0.0)])
def test_rotor_speed_limits(cmd, expected):
    d = Dynamics(state=initial_state((0, 0, 1000), 0.0, rotor_rpm=expected))
    for _ in range(200):
        d.step(np.full(4, cmd))
    assert np.allclose(d.x[IX_ROTOR:IX_ROTOR + 4], expected, atol=1e-6)


@pytest.mark.parametrize(("rotor", "axis", "sign"), [
    (1, 0, +1),  # rotor 2 (left) faster -> left side up: positive x rate (FLU)
    (3, 0, -1),  # rotor 4 (right) faster -> negative roll rate
    (2, 1, +1),  # rotor 3 (back) faster -> positive pitch rate (nose down in FLU)
    (0, 1, -1),  # rotor 1 (front) faster -> negative pitch rate
])
def test_plus_configuration_moment_signs(rotor, axis, sign):
    p = HummingbirdParams()
    d = Dynamics(p, state=initial_state((0, 0, 100), 0.0, rotor_rpm=p.hover_rpm))
    cmd = np.full(4, p.hover_rpm)
    cmd[rotor] += 300.0
    d.x[IX_ROTOR:IX_ROTOR + 4] = cmd
    d.step(cmd)
    rate = d.x[IX_RATE:IX_RATE + 3]
    assert sign * rate[axis] > 0
    other = 1 - axis  # the other tilt axis stays (nearly) untouched
    assert abs(rate[other]) < 1e-4 * abs(rate[axis])


def test_rotors_1_and_3_spin_the_body_positive_yaw():
    p = HummingbirdParams()
    d = Dynamics(p, state=initial_state((0, 0, 100), 0.0, rotor_rpm=p.hover_rpm))
    cmd = np.full(4, p.hover_rpm) + np.array([200.0, -200.0, 200.0, -200.0])
    d.x[IX_ROTOR:IX_ROTOR + 4] = cmd
    for _ in range(50):
        d.step(cmd)
    assert d.x[IX_RATE + 2] > 0
    assert abs(d.x[IX_RATE]) < 1e-9 and abs(d.x[IX_RATE + 1]) < 1e-9


def test_linear_drag_gives_terminal_velocity_in_free_fall():
    p = HummingbirdParams()
    d = Dynamics(p, state=initial_state((0, 0, 5000), 0.0))
    for _ in range(60000):  # 120 s, tau = m / c = 10 s
        d.step(np.zeros(4))
    assert d.x[IX_VEL + 2] == pytest.approx(-p.mass_kg * p.gravity_mps2 / p.drag_n_per_mps, rel=1e-4)


def test_autopilot_airframe_knowledge_matches_the_simulated_airframe():
    truth = HummingbirdParams()
    model = AirframeParams()
    for f in fields(model):
        assert getattr(model, f.name) == getattr(truth, f.name), f.name


@pytest.mark.parametrize("bad", [{"mass_kg": 0.0}, {"motor_tau_s": -1.0}, {"rotor_min_rpm": 9000.0},
                                 {"drag_n_per_mps": -0.1}, {"inertia_zz_kgm2": float("nan")}])
def test_bad_parameters_are_named(bad):
    with pytest.raises(ValueError, match="HummingbirdParams"):
        HummingbirdParams(**bad)


def test_drag_acts_on_the_air_relative_velocity():
    """In a steady wind a body at rest is pushed downwind; moving with the air it feels no drag."""
    p = HummingbirdParams()
    d = Dynamics(p, state=initial_state((0, 0, 100), 0.0, rotor_rpm=p.hover_rpm))
    d.wind_mps = (5.0, 0.0, 0.0)
    d.step(np.full(4, p.hover_rpm))
    # Starting at rest: a = c w / m along the wind.
    assert d.x[IX_VEL] / 0.002 == pytest.approx(p.drag_n_per_mps * 5.0 / p.mass_kg, rel=1e-3)
    d = Dynamics(p, state=initial_state((0, 0, 100), 0.0, (5.0, 0.0, 0.0), rotor_rpm=p.hover_rpm))
    d.wind_mps = (5.0, 0.0, 0.0)
    d.step(np.full(4, p.hover_rpm))
    assert d.x[IX_VEL] == pytest.approx(5.0, abs=1e-12)


def test_a_heavier_vehicle_sinks_at_the_old_hover_speed_and_the_mass_is_an_input():
    p = HummingbirdParams()
    d = Dynamics(p, state=initial_state((0, 0, 100), 0.0, rotor_rpm=p.hover_rpm))
    d.mass_kg = 0.7
    for _ in range(50):
        d.step(np.full(4, p.hover_rpm))
    assert d.x[IX_VEL + 2] / 0.1 == pytest.approx(-9.81 * 0.2 / 0.7, rel=0.02)
    with pytest.raises(ValueError, match="mass_kg"):
        d.mass_kg = 0.0


def test_rotor_power_includes_the_work_of_climbing():
    """Climbing steadily, the shaft power exceeds the static rotor power by about m g v_z."""
    from sitl.dynamics import IX_MECH_ENERGY, RPM_TO_RADPS

    p = HummingbirdParams(drag_n_per_mps=0.0)
    v_up = 2.5
    d = Dynamics(p, state=initial_state((0, 0, 100), 0.0, (0.0, 0.0, v_up), rotor_rpm=p.hover_rpm))
    cmd = np.full(4, p.hover_rpm)
    for _ in range(500):
        d.step(cmd)
    static_w = 4 * p.k_moment_nm_per_rpm2 * p.hover_rpm ** 3 * RPM_TO_RADPS
    assert d.x[IX_MECH_ENERGY] / 1.0 == pytest.approx(static_w + p.mass_kg * p.gravity_mps2 * v_up,
                                                      rel=1e-6)
