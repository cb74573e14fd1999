"""The whole vehicle in-process (dynamics, sensors, EKF, commander, executor, guidance, PID)."""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.vehicle import Mode
from protocol.scenario import scenario_from_dict
from sitl.dynamics import POS

from .conftest import TRUCK, arm_in_auto, command, item, short_delivery, small_city

M = mavlink
W = M.MAV_CMD_NAV_WAYPOINT


def _fly(items, max_s=300.0):
    from sitl.process import Vehicle

    v = Vehicle(scenario_from_dict(small_city()))
    v.autopilot.load_mission(items)
    arm_in_auto(v)
    track = []
    while v.autopilot.armed and v.sim.t_s < max_s and not v.sim.crashed:
        v.step(0.0)
        if v.k % 50 == 0:
            track.append(v.sim.x[POS].copy())
    return v, np.array(track)


@pytest.mark.timeout(60)
def test_corners_with_a_tiny_acceptance_radius_are_rounded_and_passed():
    # 0.1 m radius: the rounded corner never comes that close to the vertex; guidance says when
    # the corner is done.
    v, track = _fly([item(0, W, (0, 0)), item(1, M.MAV_CMD_NAV_TAKEOFF, None, 11),
                     item(2, W, (0, -40), 11, p2=0.1), item(3, W, (-40, -40), 11, p2=0.1),
                     item(4, W, (-40, 0), 11, p2=0.1), item(5, M.MAV_CMD_NAV_LAND, (0, 0))])
    assert not v.autopilot.armed and v.sim.crash is None
    assert "Mission complete" in [t for _, t in v.autopilot.statustext_log]
    assert np.hypot(*(v.sim.x[:2] - np.array(TRUCK[:2]))) < 0.3
    # At cruise height it stayed near the square's sides (guidance's corner tolerance + tracking).
    corners = np.array([(0, 0), (0, -40), (-40, -40), (-40, 0), (0, 0)], dtype=float)

    def off_path(p):
        d = []
        for a, b in zip(corners[:-1], corners[1:], strict=True):
            s = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
            d.append(np.linalg.norm(p - (a + s * (b - a))))
        return min(d)

    cruise = track[track[:, 2] > TRUCK[2] + 9.5]
    assert len(cruise) > 100
    assert max(off_path(p[:2]) for p in cruise) < 1.0


@pytest.mark.timeout(60)
def test_rtl_back_along_an_out_and_back_spur_with_a_sharp_turn():
    # Out east, a hairpin back west 4 m further north, then RTL: the return path has the same
    # hairpin (its rounded turn passes metres from the vertex) and must still get home.
    from sitl.process import Vehicle

    v = Vehicle(scenario_from_dict(small_city()))
    v.autopilot.load_mission([item(0, W, (0, 0)), item(1, M.MAV_CMD_NAV_TAKEOFF, None, 11),
                              item(2, W, (0, -30), 11), item(3, W, (25, -30), 11),
                              item(4, W, (0, -27), 11, p1=1)])
    arm_in_auto(v)
    while v.autopilot.mission.state != M.MISSION_STATE_COMPLETE and v.sim.t_s < 200:
        v.step(0.0)
    assert command(v, M.MAV_CMD_NAV_RETURN_TO_LAUNCH) == M.MAV_RESULT_ACCEPTED
    assert v.autopilot.mode == Mode.RTL
    while v.autopilot.armed and v.sim.t_s < 400:
        v.step(0.0)
    assert not v.autopilot.armed and v.sim.crash is None
    assert np.hypot(*(v.sim.x[:2] - np.array(TRUCK[:2]))) < 0.3


@pytest.mark.timeout(90)
def test_a_lost_fix_on_the_balcony_approach_backs_off_and_releases_only_on_a_good_fix():
    """GPS lost half-way along the final approach: the vehicle backs off to the approach's start
    (planned with the full margin), holds, flies the approach again once the fix is back, and
    releases the parcel only after a whole hold on a good fix."""
    from sitl.process import Vehicle

    balcony = np.array([35.0, 0.0, 10.0]) + np.array(TRUCK) * (1, 1, 0)
    v = Vehicle(scenario_from_dict(small_city()))
    v.autopilot.load_mission(short_delivery())
    arm_in_auto(v)
    outage = released_at = None
    farthest_during = 0.0
    while v.autopilot.armed and v.sim.t_s < 300 and not v.sim.crashed:
        v.advance(0.0)
        d = float(np.linalg.norm(v.sim.x[POS] - balcony))
        if outage is None and v.autopilot.mission.seq == 3 and d < 9.0:
            outage = (v.sim.t_s, v.sim.t_s + 6.0)
            v.sim.sensors.gps_outage(*outage)
        if outage is not None and v.sim.t_s < outage[1]:
            farthest_during = max(farthest_during, d)
        if released_at is None and v.autopilot.mission.parcels_delivered == 1:
            released_at = v.sim.t_s
    texts = [t for _, t in v.autopilot.statustext_log]
    assert outage is not None and v.sim.crash is None and not v.autopilot.armed
    assert "Position fix lost near the balcony: backing off to the approach start" in texts
    assert "Position fix back: approaching the balcony again" in texts
    assert farthest_during > 15.0  # back at the approach start, (20, 10): 18 m from the balcony
    assert released_at > outage[1] + 2.0 + 1.0  # fix back for 2 s, the approach again, the 1 s hold
    assert np.hypot(*(v.sim.x[:2] - np.array(TRUCK[:2]))) < 0.5  # home on the truck
