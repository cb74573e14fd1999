"""A ground station's link keeps to its own vehicle: another vehicle heard on the same port is dropped.

In a fleet, a sortie's new link may get a port another vehicle still answers (an earlier sortie's):
that vehicle's HEARTBEATs must not be taken for this one's (one campaign flight ended a sortie at
once on another vehicle's "disarmed, landed"). Real UDP sockets and pymavlink on both sides.
"""

from __future__ import annotations

import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.flight.fly import GroundStation, LinkConfig
from gcs.logs.report import FlightRecorder
from protocol.link import HeartbeatFields, MavLink

ARMED = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
ARMED_AUTO = HeartbeatFields(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, ARMED, 3)
DISARMED = HeartbeatFields(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                           mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 5)


@pytest.mark.timeout(30)
def test_another_vehicles_heartbeats_are_neither_its_identity_nor_its_state():
    ours = MavLink.listen("127.0.0.1", 0, source_system=3, source_component=1)
    with GroundStation(LinkConfig(f"udpout:127.0.0.1:{ours.local_port}", expect_system_id=3,
                                  heartbeat_timeout_s=10.0)) as gs:
        other = MavLink(f"udpout:127.0.0.1:{gs.link.local_port}", source_system=1, source_component=1)
        try:
            for _ in range(3):  # the stale vehicle speaks first, disarmed and landed
                other.send(DISARMED.to_msg())
            time.sleep(0.2)
            ours.send(ARMED_AUTO.to_msg())  # our vehicle answers the station's heartbeat
            v = gs.wait_vehicle()
            assert v.system_id == 3
            rec = FlightRecorder()
            deadline = time.monotonic() + 3.0
            while time.monotonic() < deadline and not rec.armed:
                ours.send(ARMED_AUTO.to_msg())
                other.send(DISARMED.to_msg())
                gs.pump(rec, 0.05)
            for _ in range(10):
                other.send(DISARMED.to_msg())
                time.sleep(0.01)
                gs.pump(rec, 0.05)
            assert rec.armed and rec.vehicle_sysid == 3 and rec.mode == 3
            assert gs.stray_messages >= 10
        finally:
            other.close()
    ours.close()
