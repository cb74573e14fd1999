"""The whole vehicle in-process (dynamics, sensors, EKF, commander, executor, guidance, PID)."""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.vehicle import Mode
from protocol.scenario import scenario_from_dict
from sitl.dynamics import POS

from .conftest import TRUCK, arm_in_auto, command, item, small_city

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
