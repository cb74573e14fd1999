"""A minimal mission-serving vehicle process for the multi-process tests.

Run as ``python -m tests.protocol.vehicle_process``: listens on 127.0.0.1 with
an OS-assigned port, prints ``PORT <n>`` on stdout, serves the mission and
command protocols until stdin closes or SIGTERM.
"""

from __future__ import annotations

import signal
import sys
import threading
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.command import command_ack
from protocol.link import HeartbeatFields, MavLink
from protocol.mission_server import MissionServer, MissionServerParams


def main() -> int:
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    link = MavLink.listen(
        "127.0.0.1", 0, source_system=1, source_component=1, heartbeat_period_s=0.2,
        heartbeat=HeartbeatFields(type=mavlink.MAV_TYPE_QUADROTOR,
                                  autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base_mode=1),
    )
    server = MissionServer(MissionServerParams(no_progress_timeout_s=2.0))
    print(f"PORT {link.local_port}", flush=True)
    try:
        while not stop.is_set():
            msg = link.recv(0.002)
            now = time.monotonic()
            out = server.handle(msg, now) if msg is not None else []
            if msg is not None and msg.get_type() == "COMMAND_LONG":
                out.append(command_ack(msg, mavlink.MAV_RESULT_ACCEPTED))
            for m in out + server.poll(now):
                link.send(m)
    finally:
        link.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
