"""The estimator (EKF) failsafe in cruise: a GPS outage along a wall does not bring the vehicle near it.

The whole vehicle in-process (dynamics, sensors, EKF, commander, executor, guidance); the path runs
5.3 m (vehicle radius + safety margin) along a 200 m wall, and the receiver loses its fix for 20 s
just as the wall begins. Dead reckoning on this seed drifts ~3 m towards the wall by the end of the
outage; the failsafe holds at the most open point nearby instead and goes on once the fix is back.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.vehicle import Mode
from protocol.obstacles import ObstacleSet
from protocol.scenario import scenario_from_dict
from sitl.dynamics import POS

from .conftest import TRUCK, arm_in_auto, item, small_city

M = mavlink
W = M.MAV_CMD_NAV_WAYPOINT
WALL_X = 40.0


def _fly_along_the_wall(outage_s: float, failsafe: bool, seed: int = 0, land_after_s: float = 30.0):
    from sitl.process import Vehicle, VehicleConfig

    city = small_city()
    city["city"]["boxes"] = [{"min_m": [WALL_X, -100.0, 0.0], "size_m": [20.0, 200.0, 30.0]}]
    city["city"]["bounds_min_m"], city["city"]["bounds_max_m"] = [-150.0, -150.0, 0.0], [150.0, 150.0, 50.0]
    city["targets"][0]["position_m"] = [-35.0, 0.0, 10.0]
    scenario = scenario_from_dict(city)
    v = Vehicle(scenario, VehicleConfig(seed=seed))
    commander = v.autopilot._commander
    commander.configure(dataclasses.replace(commander.cfg, ekf_failsafe_enabled=failsafe,
                                            ekf_land_after_s=land_after_s))
    x = WALL_X - 5.3
    v.autopilot.load_mission([item(0, W, (0, 0)), item(1, M.MAV_CMD_NAV_TAKEOFF, None, 11),
                              item(2, W, (x, -100), 11), item(3, W, (x, 100), 11), item(4, W, (0, 0), 11),
                              item(5, M.MAV_CMD_NAV_LAND, (0, 0))])
    arm_in_auto(v)
    world = ObstacleSet(scenario.obstacles)
    outage, least, modes = None, np.inf, set()
    while v.autopilot.armed and v.sim.t_s < 400 and not v.sim.crashed:
        v.advance(0.0)
        p = v.sim.x[POS]
        if outage is None and v.autopilot.mission.seq == 3 and p[1] > -90:
            outage = (v.sim.t_s, v.sim.t_s + outage_s)
            v.sim.sensors.gps_outage(*outage)
        if outage is not None and v.k % 25 == 0 and p[2] > 5:
            least = min(least, world.clearance_m(p))
            modes.add(v.autopilot.mode)
    texts = [t for _, t in v.autopilot.statustext_log]
    return v, least, texts, modes


@pytest.mark.timeout(120)
def test_a_gps_outage_along_a_wall_holds_in_the_open_and_goes_on():
    v, least, texts, _ = _fly_along_the_wall(20.0, failsafe=True)
    assert v.sim.crash is None and not v.autopilot.armed
    assert any(t.startswith("EKF variance: position 1-sigma") and t.endswith("holding") for t in texts)
    assert any(t.startswith("EKF variance cleared") and "continuing the mission" in t for t in texts)
    assert "Mission complete" in texts
    assert np.hypot(*(v.sim.x[:2] - np.array(TRUCK[:2]))) < 0.5  # it went on and landed on the truck
    assert least > 4.0, least  # the 5.3 m margin kept within the tracking error


@pytest.mark.timeout(120)
def test_without_the_failsafe_the_same_outage_drifts_towards_the_wall():
    _, least, texts, _ = _fly_along_the_wall(20.0, failsafe=False)
    assert not any("EKF variance" in t for t in texts)
    assert least < 3.5, least  # what the failsafe prevents: metres of drift towards the wall


@pytest.mark.timeout(150)
def test_an_outage_that_does_not_end_lands_from_the_open_point_after_the_hold():
    # 5 s of holding here: the blind descent from 12 m (15 s) starts 20 m from the wall. (With the
    # default 30 s a permanent outage would drift >15 m before touchdown: docs/FLEET.md.)
    v, least, texts, modes = _fly_along_the_wall(120.0, failsafe=True, land_after_s=5.0)
    assert any("still uncertain after 5 s: LAND" in t for t in texts)
    assert Mode.LAND in modes and v.sim.crash is None and not v.autopilot.armed
    assert least > 2.0, least
