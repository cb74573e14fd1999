"""SmartRTL in the whole vehicle loop (dynamics, sensors, EKF, guidance, PID), lockstep in-process."""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.geometry import polyline_length_m
from protocol.obstacles import ObstacleSet
from protocol.scenario import scenario_from_dict
from sitl.dynamics import POS

from .conftest import TRUCK, arm_in_auto, item, small_city

M = mavlink
W = M.MAV_CMD_NAV_WAYPOINT


@pytest.mark.timeout(90)
@pytest.mark.slow
def test_battery_failsafe_after_a_loop_flies_the_shortcut_home_round_the_building():
    from sitl.process import Vehicle

    # Out south, a loop round the test city's edge, then a hold east of the building
    # (x 40..60, y -10..10): straight home from there would cross it.
    scenario = scenario_from_dict(small_city())
    v = Vehicle(scenario)
    v.autopilot.load_mission([item(0, W, (0, 0)), item(1, M.MAV_CMD_NAV_TAKEOFF, None, 11),
                     item(2, W, (0, -40), 11), item(3, W, (80, -40), 11), item(4, W, (80, -85), 11),
                     item(5, W, (-85, -85), 11), item(6, W, (-85, 85), 11), item(7, W, (80, 85), 11),
                     item(8, W, (80, 20), 11, p1=30.0), item(9, M.MAV_CMD_NAV_LAND, (0, 0))])
    arm_in_auto(v)
    track = []
    ap = v.autopilot
    while not (ap.mission.seq == 8 and np.linalg.norm(v.sim.x[:2] - (80, 20)) < 1.0) and v.sim.t_s < 300:
        v.step(0.0)
        if v.k % 25 == 0:
            track.append(v.sim.x[POS].copy())
    assert v.sim.crash is None and v.sim.t_s < 300
    trail_m = polyline_length_m(track)
    # The reserve is reached now (the battery the simulation drained, a reserve just above it).
    left = v.sim.battery.state().remaining_pct
    v.set_param("FS_BATT_RESERVE", left + 0.5)
    n_out = len(track)
    while v.autopilot.armed and v.sim.t_s < 500 and not v.sim.crashed:
        v.step(0.0)
        if v.k % 25 == 0:
            track.append(v.sim.x[POS].copy())
    texts = [t for _, t in v.autopilot.statustext_log]
    assert any(t.startswith("Battery failsafe") for t in texts)
    plan = v.autopilot.last_return
    assert plan is not None
    assert f"SmartRTL: {plan.length_m:.0f} m home, trail {plan.trail_length_m:.0f} m" in texts
    assert any(t.startswith("Return ~") and "% of " in t for t in texts)
    # Landed on the truck, no crash, by a path far shorter than the way it came.
    assert not v.autopilot.armed and v.sim.crash is None
    assert np.hypot(*(v.sim.x[:2] - np.array(TRUCK[:2]))) < 0.3
    back = np.asarray(track[n_out:])
    assert plan.length_m < 0.4 * plan.trail_length_m
    assert polyline_length_m(back) < 0.4 * trail_m
    # Round the building with its margin (less a metre of tracking error), not through it.
    city = ObstacleSet(scenario.obstacles)
    r = scenario.limits.vehicle_radius_m + scenario.limits.safety_margin_m
    assert min(city.clearance_m(p) for p in back) > r - 1.0
    print(f"trail {trail_m:.0f} m, plan {plan.length_m:.0f} m, flown back {polyline_length_m(back):.0f} m")
