"""Real ground stations, unmodified, fly a mission on a running ``sitl`` process.

MAVProxy (driven through its stdin, as a person would type) loads a QGC WPL
file with ``wp load``, arms, switches to AUTO; MAVSDK 4.x uploads the same
mission with mission_raw, arms and starts it, and reports it finished. Both
must end with the vehicle landed and disarmed on the truck.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavwp
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.link import GCS_HEARTBEAT, MavLink

from .conftest import ROOT, SitlProc, distance_to_truck_m, short_delivery, terminate

M = mavlink
MAVPROXY = Path(sys.executable).parent / "mavproxy.py"
_FLOAT_FRAME = {M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                M.MAV_FRAME_GLOBAL_INT: M.MAV_FRAME_GLOBAL}

CLIENT_SPEEDUP = "10"
"""Fast enough for a short test, slow enough that the sitl leaves CPU to the client on
a busy 2-core machine ('max' took a whole core and starved MAVProxy's link at load 4)."""


def write_wpl(path: Path) -> None:
    """The test mission as a QGC WPL 110 file (degrees), written by pymavlink's mavwp."""
    wp = mavwp.MAVWPLoader()
    for it in short_delivery():
        wp.add(M.MAVLink_mission_item_message(
            1, 1, it.seq, _FLOAT_FRAME.get(it.frame, it.frame), it.command, it.current, it.autocontinue,
            it.param1, it.param2, it.param3, it.param4, it.x * 1e-7, it.y * 1e-7, it.z))
    wp.save(str(path))


class Monitor:
    """A listening ground station: last GLOBAL_POSITION_INT and HEARTBEAT, MISSION_ITEM_REACHED seqs."""

    def __init__(self, port: int):
        self.link = MavLink.connect("127.0.0.1", port, heartbeat=GCS_HEARTBEAT)
        self.pos = None
        self.hb = None
        self.reached: set[int] = set()
        self.armable = False
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def _run(self):
        while not self._stop.is_set():
            m = self.link.recv(0.2)
            if m is None:
                continue
            t = m.get_type()
            if t == "GLOBAL_POSITION_INT":
                self.pos = m
            elif t == "HEARTBEAT" and m.type == M.MAV_TYPE_QUADROTOR:
                self.hb = m
            elif t == "MISSION_ITEM_REACHED":
                self.reached.add(m.seq)
            elif t == "SYS_STATUS":
                self.armable = bool(m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK)

    def landed_on_truck(self) -> bool:
        return (self.hb is not None and not self.hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
                and self.pos is not None and distance_to_truck_m(self.pos) < 0.5
                and self.reached >= {1, 2, 3, 4, 5, 6})

    def close(self):
        self._stop.set()
        self._t.join(2)
        self.link.close()


def _until(pred, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.1)
    return False


class MavProxy:
    def __init__(self, port: int, state_dir: Path):
        self.proc = subprocess.Popen(
            [str(MAVPROXY), "--master", f"udpout:127.0.0.1:{port}", "--state-basedir", str(state_dir)],
            cwd=state_dir, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, bufsize=1, start_new_session=True)
        self.lines: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line.rstrip())

    def type(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def saw(self, text: str) -> bool:
        return any(text in line for line in self.lines)

    def stop(self):
        # End of input is how its interactive loop ends (it is blocked reading stdin).
        try:
            self.proc.stdin.close()
            self.proc.wait(5)
        except (OSError, subprocess.TimeoutExpired):
            pass
        terminate(self.proc)
        # MAVProxy forks helpers that outlive it (they were left running after the suite):
        # it runs in a session of its own, so the whole group goes with it.
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.mark.timeout(120)
def test_mavproxy_wp_load_arm_auto_flies_the_mission(city_file, tmp_path):
    wpl = tmp_path / "mission.waypoints"
    write_wpl(wpl)
    with SitlProc(city_file(), speedup=CLIENT_SPEEDUP) as s:
        mon = Monitor(s.port)
        mp = MavProxy(s.port, tmp_path)
        try:
            assert _until(lambda: mp.saw("Detected vehicle 1:1"), 30), mp.lines[-20:]
            mp.type(f"wp load {wpl}")
            assert _until(lambda: mp.saw("Got MISSION_ACK: TYPE_MISSION: ACCEPTED"), 20), mp.lines[-20:]
            assert _until(lambda: mon.armable, 30)
            mp.type("arm throttle")
            assert _until(lambda: mp.saw("ARMED"), 10), mp.lines[-20:]
            mp.type("mode auto")
            assert _until(mon.landed_on_truck, 60), (mp.lines[-20:], s.lines[-10:])
            assert s.wait_line(r"INFO: Mission complete", 2)
            assert _until(lambda: mp.saw("AP: Reached command #6"), 5)
            assert mp.saw("Parcel 1 released")
        finally:
            mp.stop()
            mon.close()


@pytest.mark.timeout(120)
def test_mavsdk_mission_raw_upload_arm_start_finishes(city_file, tmp_path):
    mission = tmp_path / "mission.json"
    mission.write_text(json.dumps([dataclasses.asdict(it) for it in short_delivery()]))
    with SitlProc(city_file(), speedup=CLIENT_SPEEDUP) as s:
        mon = Monitor(s.port)
        try:
            r = subprocess.run([sys.executable, str(ROOT / "tests/vehicle/mavsdk_client.py"), str(s.port),
                                str(mission)], capture_output=True, text=True, timeout=100)
            steps = [line.split(" ", 1)[1] for line in r.stdout.splitlines() if line.startswith("STEP ")]
            assert r.returncode == 0, (steps, r.stderr[-2000:], s.lines[-20:])
            assert steps == ["connected", "uploaded", "armed", "started", "finished"]
            assert _until(mon.landed_on_truck, 30)
        finally:
            mon.close()
