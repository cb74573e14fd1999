"""A minimal vehicle on a real UDP socket: ArduCopter heartbeat + the MissionServer, nothing flies.

Only for behaviours the real ``sitl`` cannot be made to show: a vehicle that
sends HEARTBEATs but goes totally silent in a mission transfer
(``answer_missions=False``), or answers a command with a result the real
autopilot never gives. Accepting, rejecting and verifying missions, and
refusing to arm, are tested against a real ``sitl`` process
(tests/gcs/conftest.py ``running_sitl``).
"""

from __future__ import annotations

import threading
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.command import command_ack
from protocol.link import HeartbeatFields, MavLink
from protocol.mission_server import MissionServer, accept_all


class FakeVehicle:
    def __init__(self, validator=accept_all, arm_result: int = mavlink.MAV_RESULT_ACCEPTED,
                 arm_text: str | None = None, answer_missions: bool = True):
        self.server = MissionServer(validator=validator)
        self.arm_result = arm_result
        self.arm_text = arm_text
        self.answer_missions = answer_missions
        self.link = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1,
                                   heartbeat=HeartbeatFields(mavlink.MAV_TYPE_QUADROTOR,
                                                             mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                                             mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 0))
        self.port = self.link.local_port
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            m = self.link.recv(0.05)
            now = time.monotonic()
            out = self.server.handle(m, now) if m is not None and self.answer_missions else []
            if m is not None and m.get_type() == "COMMAND_LONG":
                if m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
                    if self.arm_text:
                        out.append(mavlink.MAVLink_statustext_message(
                            mavlink.MAV_SEVERITY_WARNING, self.arm_text.encode()))
                    out.append(command_ack(m, self.arm_result))
                else:
                    out.append(command_ack(m, mavlink.MAV_RESULT_UNSUPPORTED))
            if self.answer_missions:
                out += self.server.poll(now)
            for msg in out:
                self.link.send(msg)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        self.link.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
