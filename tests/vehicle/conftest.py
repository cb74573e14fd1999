"""Fixtures for the vehicle tests: a small test city and a real ``sitl`` subprocess."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.geodesy import GeoOrigin
from protocol.mission_items import MissionItem

ROOT = Path(__file__).resolve().parents[2]
TRUCK = (0.0, 0.0, 1.0)
HOME = GeoOrigin(40.758, -73.9855, 0.0, home_enu_m=TRUCK)
"""The test city's frame as the sitl loads it: MAVLink home is the truck pad."""
WALL_X_M = 40.0
"""A building's west face: the test city is one 20 x 20 x 30 m block east of the truck."""


def small_city(**limits) -> dict:
    """The test scenario as a TOML table: truck at the origin, one building, a 50 m ceiling."""
    return {
        "name": "vehicle-test",
        "home": {"lat_deg": HOME.lat_deg, "lon_deg": HOME.lon_deg, "alt_amsl_m": 0.0},
        "truck": {"position_m": list(TRUCK), "pad_size_m": [3.0, 3.0]},
        "targets": [{"name": "G1", "position_m": [35.0, 0.0, 10.0]}],
        "city": {
            "bounds_min_m": [-100.0, -100.0, 0.0],
            "bounds_max_m": [100.0, 100.0, limits.pop("ceiling_m", 50.0)],
            "boxes": [{"min_m": [WALL_X_M, -10.0, 0.0], "size_m": [20.0, 20.0, 30.0]}],
        },
        "limits": {"cruise_speed_mps": 8.0, "takeoff_altitude_m": 10.0, **limits},
    }


@pytest.fixture
def city_file(tmp_path):
    def write(**limits) -> Path:
        p = tmp_path / "city.toml"
        p.write_bytes(tomli_w.dumps(small_city(**limits)).encode())
        return p

    return write


def item(seq: int, command: int, enu=None, z: float = 0.0, p1: float = 0.0, p2: float = 0.0,
         frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) -> MissionItem:
    lat, lon = (0, 0) if enu is None else HOME.to_int((enu[0], enu[1], 0.0))[:2]
    return MissionItem(seq, command, frame=frame, current=int(seq == 0), param1=p1, param2=p2,
                       x=lat, y=lon, z=z)


def short_delivery() -> list[MissionItem]:
    """Truck -> 10 m -> a corner -> the balcony (hold 1 s, release) -> back -> land on the truck."""
    W = mavlink.MAV_CMD_NAV_WAYPOINT
    return [
        item(0, W, (0, 0), 0.0),
        item(1, mavlink.MAV_CMD_NAV_TAKEOFF, None, 11.0),
        item(2, W, (20, 10), 11.0),
        item(3, W, (35, 0), 10.0, p1=1.0),
        item(4, mavlink.MAV_CMD_DO_GRIPPER, None, 0.0, p1=1, p2=mavlink.GRIPPER_ACTION_RELEASE,
             frame=mavlink.MAV_FRAME_MISSION),
        item(5, W, (0, 0), 11.0),
        item(6, mavlink.MAV_CMD_NAV_LAND, (0, 0), 0.0),
    ]


PORT_LINE = re.compile(r"^listening on udpin:([0-9.]+):(\d+)$")


def command(vehicle, command_id: int, *params: float) -> int:
    """A COMMAND_LONG as a ground station sends it, through the vehicle's MAVLink face: the ACK's result."""
    p = [*map(float, params), *[0.0] * 7][:7]
    out = vehicle.autopilot.handle(mavlink.MAVLink_command_long_message(1, 1, command_id, 0, *p), 0.0)
    return next(m for m in out if m.get_type() == "COMMAND_ACK").result


def arm_in_auto(vehicle) -> None:
    """Step until the estimate converges (and telemetry has run), then ARM and switch to AUTO."""
    while not vehicle.autopilot.estimate.converged:
        vehicle.step(0.0)
    for _ in range(20):  # one telemetry tick: what the node answers ARM from
        vehicle.step(0.0)
    assert command(vehicle, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    assert command(vehicle, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                   3) == mavlink.MAV_RESULT_ACCEPTED


class SitlProc:
    """A real ``sitl`` process; ``lines`` collects its stdout."""

    def __init__(self, scenario: Path, *extra: str, speedup: str = "max"):
        self.cmd = [sys.executable, "-m", "sitl.cli", str(scenario), "--listen", "udpin:127.0.0.1:0",
                    "--speedup", speedup, "--seed", "1", *extra]
        self.lines: list[str] = []
        self.port: int | None = None

    def __enter__(self) -> SitlProc:
        self.proc = subprocess.Popen(self.cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     stdin=subprocess.DEVNULL, text=True, bufsize=1,
                                     env={**os.environ, "PYTHONUNBUFFERED": "1"})
        got = threading.Event()

        def read():
            for line in self.proc.stdout:
                line = line.rstrip("\n")
                self.lines.append(line)
                m = PORT_LINE.match(line)
                if m and self.port is None:
                    self.port = int(m.group(2))
                    got.set()

        threading.Thread(target=read, daemon=True).start()
        deadline = time.monotonic() + 60
        while not got.wait(0.1):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.proc.kill()
                raise RuntimeError(f"sitl did not start: {self.proc.stderr.read()}")
        return self

    def wait_line(self, pattern: str, timeout_s: float) -> str | None:
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        seen = 0
        while time.monotonic() < deadline:
            for line in self.lines[seen:]:
                if rx.search(line):
                    return line
            seen = len(self.lines)
            time.sleep(0.05)
        return None

    def stop(self) -> int:
        return terminate(self.proc)

    def __exit__(self, *exc) -> None:
        self.stop()


def terminate(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGTERM, then SIGKILL after ``timeout_s``; the exit code."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def distance_to_truck_m(msg) -> float:
    """Horizontal distance of a GLOBAL_POSITION_INT from the truck pad's centre."""
    p = HOME.from_int(msg.lat, msg.lon, msg.relative_alt / 1000.0)
    return float(np.hypot(p[0] - TRUCK[0], p[1] - TRUCK[1]))
