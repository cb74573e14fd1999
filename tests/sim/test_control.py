"""The cascaded PID: hover, a 10 m step, limits, mixing — flown with the EKF in the loop."""

import math

import numpy as np
import pytest

from autopilot.control import (
    PARAM_NAMES,
    AirframeParams,
    ControlGains,
    Controller,
    mix,
)
from autopilot.estimator import Estimator
from autopilot.messages import Setpoint
from protocol.scenario import Box
from sitl.dynamics import QUAT, HummingbirdParams
from sitl.simulation import Simulation, fly

from .conftest import WaypointScript, open_scenario


class StepScript:
    """Take off from the pad to ``top``, hold ``hold_s``, then step the setpoint to ``target``."""

    def __init__(self, pad, top, target, hold_s=5.0):
        self.climb = WaypointScript([pad, top], stops={1})
        self.top = np.asarray(top, float)
        self.target = np.asarray(target, float)
        self.hold_s = hold_s
        self.t_top = None
        self.t_step = None

    def __call__(self, t, est):
        if self.t_top is None:
            sp = self.climb(t, est)
            if self.climb.done:
                self.t_top = t
            return sp
        if t < self.t_top + self.hold_s:
            return Setpoint(self.top.copy())
        if self.t_step is None:
            self.t_step = t
        return Setpoint(self.target.copy())


def test_hover_holds_position_with_the_estimator_in_the_loop(manhattan):
    pad = np.array(manhattan.truck.position_m)
    top = pad + (0.0, 0.0, 10.0)
    script = StepScript(pad, top, top, hold_s=1e9)
    sim = Simulation(manhattan, seed=11)
    est = Estimator(origin=manhattan.home)
    log = fly(sim, script, 50.0, estimator=est, setpoint_every=10, record_every=5)
    assert not sim.crashed and script.t_top is not None
    a = log.arrays()
    m = (a["t_s"] > script.t_top + 5.0) & (a["t_s"] <= script.t_top + 35.0)
    assert a["t_s"][m][-1] - a["t_s"][m][0] >= 29.9
    truth_err = np.linalg.norm(a["position_m"][m] - top, axis=1)
    est_err = np.linalg.norm(a["est_position_m"][m] - top, axis=1)
    # The controller holds its belief tightly; truth is within 0.2 m RMS, limited by
    # the GPS error the estimator cannot see (slow wander, 0.1 m per axis). Over
    # seeds 1-8: RMS 0.09-0.20 m, max 0.12-0.28 m, estimate-to-setpoint max < 0.09 m.
    assert est_err.max() < 0.12
    assert math.sqrt(np.mean(truth_err**2)) < 0.2
    assert truth_err.max() < 0.3


def test_hover_holds_within_2cm_on_true_state(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(0.0, 0.0, 20.0))
    sp = Setpoint(np.array([0.0, 0.0, 20.0]), yaw_rad=0.5)
    log = fly(sim, lambda t, e: sp, 30.0, use_truth=True)
    p = log.arrays()["position_m"]
    assert np.linalg.norm(p[250:] - sp.position_m, axis=1).max() < 0.02  # after the 5 s yaw turn


@pytest.mark.parametrize("motor_tau_s", [0.02, 0.05])
def test_10m_step_settles_without_overshoot_into_the_next_buildings_margin(motor_tau_s):
    # Target 10 m east; the next building's face 5.3 m beyond it (5 m margin + 0.3 m radius).
    wall = Box((10.0 + 5.3, -50.0, 0.0), (20.0, 100.0, 60.0))
    sc = open_scenario(obstacles=(wall,))
    pad = np.array([0.0, 0.0, 1.0])
    top = np.array([0.0, 0.0, 15.0])
    target = top + (10.0, 0.0, 0.0)
    script = StepScript(pad, top, target)
    sim = Simulation(sc, seed=5, params=HummingbirdParams(motor_tau_s=motor_tau_s))
    log = fly(sim, script, 45.0, setpoint_every=10, record_every=5)
    assert not sim.crashed
    a = log.arrays()
    after = a["t_s"] >= script.t_step
    x = a["position_m"][after, 0]
    t = a["t_s"][after] - script.t_step
    overshoot = x.max() - target[0]
    assert overshoot < 0.5
    settled = t >= 8.0
    assert np.abs(a["position_m"][after][settled] - target).max() < 0.3
    # Settled in the vehicle's own belief; the truth adds the estimator's error.
    assert np.abs(a["est_position_m"][after][settled] - target).max() < 0.15


def test_rotor_and_tilt_limits_hold_in_an_aggressive_manoeuvre(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(0.0, 0.0, 50.0))
    gains = ControlGains(tilt_max_deg=30.0, vel_xy_max_mps=15.0)
    ctl = Controller(gains)
    far = Setpoint(np.array([200.0, 100.0, 80.0]), yaw_rad=3.0)
    log = fly(sim, lambda t, e: far, 15.0, controller=ctl, use_truth=True, record_every=1)
    a = log.arrays()
    cmd = a["rotor_cmd_rpm"]
    assert cmd.min() >= 1200.0 and cmd.max() <= 7800.0
    rpm = a["rotor_rpm"]
    assert rpm.min() >= 1200.0 - 1e-6 and rpm.max() <= 7800.0 + 1e-6
    assert max(a["tilt_cmd_rad"]) <= math.radians(30.0) + 1e-9
    assert max(a["tilt_rad"]) < math.radians(30.0 + 3.0)  # the attitude loop's small overshoot
    assert max(a["tilt_rad"]) > math.radians(25.0)  # the limit was actually reached
    assert not sim.crashed


def test_yaw_follows_the_setpoint_heading(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(0.0, 0.0, 20.0))
    sp = Setpoint(np.array([0.0, 0.0, 20.0]), yaw_rad=math.radians(170.0))
    fly(sim, lambda t, e: sp, 6.0, use_truth=True)
    w, x, y, z = sim.x[QUAT]
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    assert yaw == pytest.approx(math.radians(170.0), abs=math.radians(1.0))


def test_mixer_inverts_equation_6_exactly_when_unsaturated():
    af = AirframeParams()
    a = af.as_array()
    out = np.zeros(4)
    T, mx, my, mz = 5.5, 0.05, -0.03, 0.004
    assert not mix(T, mx, my, mz, a, out)
    s = out**2
    kf, km, L = af.k_force_n_per_rpm2, af.k_moment_nm_per_rpm2, af.arm_length_m
    assert kf * s.sum() == pytest.approx(T)
    assert L * kf * (s[1] - s[3]) == pytest.approx(mx)
    assert L * kf * (s[2] - s[0]) == pytest.approx(my)
    assert km * (s[0] - s[1] + s[2] - s[3]) == pytest.approx(mz)


def test_mixer_saturation_keeps_roll_and_pitch_and_gives_up_yaw_first():
    af = AirframeParams()
    a = af.as_array()
    out = np.zeros(4)
    hover_t = af.mass_kg * af.gravity_mps2
    assert mix(hover_t, 0.3, 0.0, 0.2, a, out)  # far more yaw than the rotors can give
    assert out.min() >= 1200.0 - 1e-9 and out.max() <= 7800.0 + 1e-9
    s = out**2
    mx = af.arm_length_m * af.k_force_n_per_rpm2 * (s[1] - s[3])
    assert mx == pytest.approx(0.3, rel=1e-6)


def test_gains_are_mavlink_parameters():
    g = ControlGains()
    params = g.params()
    assert set(params) == set(PARAM_NAMES.values())
    assert all(len(n) <= 16 for n in params)  # MAVLink param_id limit
    g2 = g.with_param("PSC_VELXY_P", 2.0)
    assert g2.vel_xy_p == 2.0 and g.vel_xy_p != 2.0
    with pytest.raises(ValueError, match="unknown control parameter 'NOPE'"):
        g.with_param("NOPE", 1.0)
    with pytest.raises(ValueError, match="ATC_TILT_MAX"):
        g.with_param("ATC_TILT_MAX", 95.0)
    with pytest.raises(ValueError, match="PSC_POSXY_P"):
        ControlGains(pos_xy_p=-1.0)
