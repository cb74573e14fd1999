"""The whole vehicle's multi-rate loop: chunking does not change the flight; slow events keep their rates."""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.scenario import scenario_from_dict
from sitl.dynamics import IX_POS
from sitl.process import Vehicle, VehicleConfig

from .conftest import arm_in_auto, command, short_delivery, small_city


def _armed_vehicle(seed: int) -> Vehicle:
    v = Vehicle(scenario_from_dict(small_city()), VehicleConfig(seed=seed, telemetry_wall_cap_hz=1e6))
    v.autopilot.load_mission(short_delivery())
    arm_in_auto(v)
    return v


@pytest.mark.timeout(90)
def test_the_flight_is_the_same_stepped_one_step_or_a_navigation_period_at_a_time():
    a, b = _armed_vehicle(4), _armed_vehicle(4)
    assert a.k == b.k
    end = a.k + 7500  # 15 s: takeoff and the first leg
    while a.k < end:
        a.step(a.sim.t_s)
    while b.k < end:
        assert b.advance(b.sim.t_s, end - b.k) <= 10
    assert a.sim.x[IX_POS + 2] > a.scenario.truck.position_m[2] + 5.0  # it flew
    assert np.array_equal(a.sim.x, b.sim.x)
    assert [m.get_type() for m in a.take_outbox()] == [m.get_type() for m in b.take_outbox()]


@pytest.mark.timeout(90)
def test_slow_events_run_at_their_rates_in_simulated_time():
    v = _armed_vehicle(6)
    ap = v.autopilot
    est = ap.inner.estimator
    v.take_outbox()
    fused0 = est.gps_fused
    navigations = 0
    last = ap.setpoint
    v.advance(v.sim.t_s)  # to a navigation step
    start = v.k
    while v.k < start + 5000:  # 10 s of flight
        v.advance(v.sim.t_s)
        if ap.setpoint is not last:
            navigations, last = navigations + 1, ap.setpoint
        assert v.k % 10 == 0  # a chunk ends at a navigation step
    kinds = [m.get_type() for m in v.take_outbox()]
    assert est.gps_fused - fused0 == pytest.approx(100, abs=1)  # GPS at 10 Hz
    assert navigations == 500  # navigation at 50 Hz: a new setpoint every 20 ms
    # The node looks for due streams every 20 steps (25 Hz); a 10 Hz stream keeps its own
    # schedule (every second or third look), so it averages 10 Hz.
    assert kinds.count("ATTITUDE") == pytest.approx(100, abs=1)
    assert kinds.count("GLOBAL_POSITION_INT") == pytest.approx(100, abs=1)


@pytest.mark.timeout(120)
def test_a_fast_simulation_thins_streams_by_their_ratios_and_sends_state_changes_at_once():
    """At 50x with a 25 Hz wall cap: position (10 Hz) at the cap, the 1 Hz battery at a tenth
    of it (not at the cap, not starved); the short delivery's take-off and touchdown go out the
    moment they happen although the thinned EXTENDED_SYS_STATE comes every 20 simulated s.
    (The position floor of 5 Hz simulated is off here: it is what this thinning would leave
    too sparse for a log, tested in tests/vehicle/test_node.py.)"""
    v = Vehicle(scenario_from_dict(small_city()), VehicleConfig(seed=3, telemetry_wall_cap_hz=25.0,
                                                                position_floor_sim_hz=0.0))
    v.autopilot.load_mission(short_delivery())
    arm_in_auto(v)
    v.take_outbox()
    speedup, span_s = 50.0, 200.0
    t0 = v.sim.t_s
    out = []
    while v.sim.t_s - t0 < span_s:  # the flight, then the vehicle on the pad
        v.advance((v.sim.t_s - t0) / speedup)  # wall time: the simulated time / 50
        out += v.take_outbox()
    assert not v.autopilot.armed  # landed and disarmed
    wall_s = span_s / speedup
    kinds = [m.get_type() for m in out]
    # the fastest stream (10 Hz) gets the cap, k = 25 / 10: the 1 Hz battery gets 2.5 Hz of wall time
    assert kinds.count("GLOBAL_POSITION_INT") == pytest.approx(25.0 * wall_s, abs=3)
    assert kinds.count("BATTERY_STATUS") == pytest.approx(2.5 * wall_s, abs=1.5)
    landed = [m.landed_state for m in out if m.get_type() == "EXTENDED_SYS_STATE"]
    air = mavlink.MAV_LANDED_STATE_IN_AIR
    assert air in landed and mavlink.MAV_LANDED_STATE_ON_GROUND in landed[landed.index(air):]
    armed = [bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
             for m in out if m.get_type() == "HEARTBEAT"]
    assert armed[-1] is False and True in armed


@pytest.mark.timeout(120)
def test_a_stream_asked_for_above_the_cap_is_capped_and_leaves_the_others_their_share():
    """ATTITUDE at 100 Hz with a 25 Hz cap: ATTITUDE gets the cap, and position (10 Hz) still
    gets 25 Hz of wall time at 50x instead of falling back to its real-time 10 Hz (the 5 Hz
    simulated position floor off, as above)."""
    v = Vehicle(scenario_from_dict(small_city()), VehicleConfig(seed=3, telemetry_wall_cap_hz=25.0,
                                                                position_floor_sim_hz=0.0))
    while not v.autopilot.estimate.converged:
        v.step(0.0)
    assert command(v, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE,
                   10_000) == mavlink.MAV_RESULT_ACCEPTED
    v.take_outbox()
    speedup, span_s = 50.0, 100.0
    t0 = v.sim.t_s
    out = []
    while v.sim.t_s - t0 < span_s:
        v.advance((v.sim.t_s - t0) / speedup)
        out += v.take_outbox()
    kinds = [m.get_type() for m in out]
    wall_s = span_s / speedup
    assert kinds.count("ATTITUDE") == pytest.approx(25.0 * wall_s, abs=3)
    assert kinds.count("GLOBAL_POSITION_INT") == pytest.approx(25.0 * wall_s, abs=3)
