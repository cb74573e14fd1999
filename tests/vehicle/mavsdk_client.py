"""MAVSDK (PyPI ``mavsdk`` 4.x, unmodified) flying a mission: run as a script, one step per line.

    python tests/vehicle/mavsdk_client.py PORT MISSION.json

Uploads the items with mission_raw, arms, starts the mission and waits until
MAVSDK itself says it is finished. Prints ``STEP <name>`` as it goes and
exits 0 when finished. It runs in its own process because libcmavsdk aborts
its process on some vehicle answers (docs/MAVLINK.md, "Commands").
"""

from __future__ import annotations

import json
import sys
import time

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.action import Action
from mavsdk.plugins.mission_raw import MissionItem, MissionRaw


def step(name: str) -> None:
    print(f"STEP {name}", flush=True)


def main() -> int:
    port, mission_path = int(sys.argv[1]), sys.argv[2]
    items = [MissionItem(**d) for d in json.loads(open(mission_path).read())]
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    sdk.add_any_connection(f"udpout://127.0.0.1:{port}")
    system = sdk.first_autopilot(45.0)  # generous: a loaded 2-core CI machine
    if system is None:
        step("no-autopilot")
        return 1
    step("connected")
    mission = MissionRaw(system)
    action = Action(system)
    mission.upload_mission(items)
    step("uploaded")
    deadline = time.monotonic() + 30
    while True:  # armable once the estimator has converged (SYS_STATUS PREARM_CHECK)
        try:
            action.arm()
            break
        except Exception as e:  # ActionError while not armable yet
            if time.monotonic() > deadline:
                step(f"arm-failed {e}")
                return 1
            time.sleep(0.5)
    step("armed")
    mission.start_mission()
    step("started")
    deadline = time.monotonic() + 60
    while not mission.is_mission_finished():
        if time.monotonic() > deadline:
            step("not-finished")
            return 1
        time.sleep(0.2)
    step("finished")
    return 0


if __name__ == "__main__":
    sys.exit(main())
