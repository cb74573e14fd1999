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
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavwp
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.bench.link import bench_mission
from protocol.link import GCS_HEARTBEAT, MavLink
from protocol.mission_client import download_mission
from protocol.mission_items import has_location
from protocol.relay import LinkFaults, UdpRelay

from .conftest import HOME, ROOT, TRUCK, SitlProc, distance_to_truck_m, short_delivery, terminate

pytestmark = pytest.mark.slow  # real clients (MAVProxy, MAVSDK) flying a sitl

M = mavlink
MAVPROXY = Path(sys.executable).parent / "mavproxy.py"
_FLOAT_FRAME = {M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                M.MAV_FRAME_GLOBAL_INT: M.MAV_FRAME_GLOBAL}

CLIENT_SPEEDUP = "10"
"""Fast enough for a short test, slow enough that the sitl leaves CPU to the client on
a busy 2-core machine ('max' took a whole core and starved MAVProxy's link at load 4)."""


def write_wpl(path: Path, items=None) -> None:
    """The test mission (or ``items``) as a QGC WPL 110 file (degrees), written by pymavlink's mavwp."""
    wp = mavwp.MAVWPLoader()
    for it in items if items is not None else short_delivery():
        wp.add(M.MAVLink_mission_item_message(
            1, 1, it.seq, _FLOAT_FRAME.get(it.frame, it.frame), it.command, it.current, it.autocontinue,
            it.param1, it.param2, it.param3, it.param4, *_degrees(it), it.z))
    wp.save(str(path))


def _degrees(it) -> tuple[float, float]:
    return (it.x * 1e-7, it.y * 1e-7) if has_location(it.command) else (float(it.x), float(it.y))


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
                self.on_reached(m.seq)
            elif t == "SYS_STATUS":
                self.armable = bool(m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK)

    def on_reached(self, seq: int) -> None:
        """Called for each MISSION_ITEM_REACHED (subclasses record more)."""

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


@pytest.mark.timeout(180)
def test_mavproxy_wp_load_of_175_items_through_10_percent_loss(city_file, tmp_path):
    """MAVProxy sends MISSION_COUNT once and stops answering after its last item: a lost COUNT or
    last item needs a second ``wp load`` (as a person would type it); every other loss the vehicle
    recovers by re-requesting, so most loads complete at once."""
    lat, lon, _ = HOME.to_int(TRUCK)
    items = bench_mission(175, lat, lon, random.Random(175))
    wpl = tmp_path / "big.waypoints"
    write_wpl(wpl, items)
    with SitlProc(city_file(), speedup="1") as s, \
            UdpRelay(("127.0.0.1", s.port), LinkFaults(drop=0.1), seed=10) as relay:
        mp = MavProxy(relay.port, tmp_path)
        try:
            assert _until(lambda: mp.saw("Detected vehicle 1:1"), 30), mp.lines[-20:]
            accepted = False
            for _attempt in range(3):
                start = len(mp.lines)
                mp.type(f"wp load {wpl}")

                def ended(start=start):
                    return any("Got MISSION_ACK: TYPE_MISSION:" in line for line in mp.lines[start:])

                _until(ended, 30)
                accepted = any("TYPE_MISSION: ACCEPTED" in line for line in mp.lines[start:])
                if accepted:
                    break
            assert accepted, mp.lines[-20:]
            assert relay.stats()["up"].dropped > 0
        finally:
            mp.stop()
        with MavLink.connect("127.0.0.1", s.port, heartbeat=GCS_HEARTBEAT) as clean:
            back = download_mission(clean)
    assert [it.command for it in back] == [it.command for it in items]
    # MAVProxy reads the file's degrees into float32 (spacing 3.8e-6 deg at 40.7 deg N)
    assert max(max(abs(a.x - b.x), abs(a.y - b.y)) for a, b in zip(back, items, strict=True)) <= 20
