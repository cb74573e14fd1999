"""Ctrl-C at every moment of ``gcs fly`` / ``gcs demo``, on real processes against a real sitl.

Each ``gcs`` process is started as a shell without job control starts a background job
(``make test &``, a CI runner): SIGINT ignored, which it inherits - the condition in which
a Ctrl-C was once flown through (issue 17) - and in a session of its own; the SIGINT goes
to its whole process group, as a terminal's Ctrl-C does (so a ``gcs demo`` sitl that
shared the group would be stopped under the vehicle). Where the phase needs a window a
person could hit (upload, arming, the pack swap), the link goes through a relay with
0.15 s of latency each way.

Outcomes: before take-off (upload, arming, between sorties, planning, maps) the command
stops with exit 130 and the vehicle is disarmed; in flight the vehicle is sent home (RTL),
lands, and the command exits 1; a second Ctrl-C leaves at once (130).
"""

from __future__ import annotations

import json
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from gcs.flight.sitl_launcher import SitlLauncher
from protocol.link import GCS_HEARTBEAT, MavLink
from protocol.relay import LinkFaults, UdpRelay

from .conftest import FIVE_BALCONIES, ROOT

PY = sys.executable
pytestmark = pytest.mark.slow


def _as_background_job() -> None:
    """In the child: its own session, SIGINT ignored (what it inherits from a background job)."""
    os.setsid()
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Gcs:
    """A ``gcs`` process whose stderr lines are read as they come."""

    def __init__(self, args: list[str]):
        self.p = subprocess.Popen([PY, "-m", "gcs.cli", *args], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True, cwd=ROOT,
                                  preexec_fn=_as_background_job)
        self.lines: list[str] = []
        self._q: queue.Queue[str | None] = queue.Queue()
        self._out: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()
        threading.Thread(target=lambda: self._out.append(self.p.stdout.read()), daemon=True).start()

    def _read(self) -> None:
        for line in self.p.stderr:
            self._q.put(line)
        self._q.put(None)

    def _take(self, pred, timeout_s: float) -> str | None:
        """Lines until one ``pred`` accepts (returned); None at the end of the output or the timeout."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            try:
                line = self._q.get(timeout=0.5)
            except queue.Empty:
                continue
            if line is None:
                return None
            self.lines.append(line)
            if pred(line):
                return line
        return None

    def wait_line(self, pred, timeout_s: float) -> str:
        line = self._take(pred, timeout_s)
        if line is None:
            raise AssertionError("no such line; stderr so far:\n" + "".join(self.lines)[-3000:])
        return line

    def ctrl_c(self) -> None:
        os.killpg(self.p.pid, signal.SIGINT)  # the whole foreground group, as a terminal does

    def finish(self, timeout_s: float) -> tuple[int, str, str]:
        code = self.p.wait(timeout_s)
        self._take(lambda ln: False, 5.0)  # the rest of stderr
        time.sleep(0.2)
        return code, "".join(self._out), "".join(self.lines)

    def kill(self) -> None:
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait()


def _heavy(tmp_path: Path) -> Path:
    """The five-balcony city with 0.1 kg parcels: its first three balconies take two sorties."""
    scen = tmp_path / "heavy.toml"
    scen.write_text(FIVE_BALCONIES.read_text().replace("default_kg = 0.04", "default_kg = 0.1"))
    return scen


def _vehicle_heartbeat(port: int):
    """The vehicle's own HEARTBEAT, asked of it directly (not through the ground station's log)."""
    with MavLink(f"udpout:127.0.0.1:{port}", source_system=254, heartbeat=GCS_HEARTBEAT) as link:
        sub = link.subscribe()
        end = time.monotonic() + 10
        while time.monotonic() < end:
            m = sub.recv(0.5)
            if m is not None and m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1:
                return m
    raise AssertionError("the vehicle sent no HEARTBEAT")


def _armed(hb) -> bool:
    return bool(hb.base_mode & 128)  # MAV_MODE_FLAG_SAFETY_ARMED


def _fly_and_ctrl_c(tmp_path, targets: int, trigger, *, speedup: str = "10", then=None):
    """``gcs fly`` through a slow relay to a real sitl; Ctrl-C at the first ``trigger`` line
    (``then(gcs)`` afterwards, if given). Returns (exit code, stdout, stderr, the vehicle's
    own HEARTBEAT after the command ended, the sitl's console)."""
    scen = _heavy(tmp_path)
    with SitlLauncher(scen, tmp_path / "sitl.log", speedup=speedup, seed=2) as sitl:
        relay = UdpRelay(("127.0.0.1", sitl.port), LinkFaults(delay_s=0.15), seed=1)
        g = Gcs(["fly", str(scen), "--targets", str(targets), "--candidates", "1", "--connect",
                 f"udpout:127.0.0.1:{relay.port}", "--out", str(tmp_path / "o"), "--json"])
        try:
            g.wait_line(trigger, 200)
            g.ctrl_c()
            if then is not None:
                then(g)
            code, out, err = g.finish(200)
        finally:
            g.kill()
            relay.close()
        hb = _vehicle_heartbeat(sitl.port)
    return code, out, err, hb, (tmp_path / "sitl.log").read_text()


def _climbing(line: str) -> bool:
    m = re.search(r"alt\s+([\d.]+) m", line)
    return "ARMED" in line and " AUTO " in line and m is not None and float(m.group(1)) > 8.0


BEFORE_TAKEOFF = {
    # phase: (trigger line, sorties the delivery has)
    "upload": (lambda ln: ln.startswith("uploading "), 1),
    "arming": (lambda ln: ln.strip() == "arming", 1),
    "between_sorties": (lambda ln: "sortie 2: pack swapped" in ln, 2),
}


@pytest.mark.timeout(300)
@pytest.mark.parametrize("phase", list(BEFORE_TAKEOFF))
def test_ctrl_c_before_take_off_stops_with_the_vehicle_disarmed(tmp_path, phase):
    trigger, sorties = BEFORE_TAKEOFF[phase]
    code, out, err, hb, log = _fly_and_ctrl_c(tmp_path, 3 if sorties == 2 else 1, trigger)
    assert code == 130, err[-3000:]
    assert "interrupted by Ctrl-C: stopped" in err and "sending the vehicle home" not in err, err[-3000:]
    assert not _armed(hb)
    summary = json.loads(out)
    if phase == "between_sorties":
        assert summary["sorties_flown"] == 1 and summary["parcels_delivered"] == 2
        assert log.count("Arming motors") == 1  # sortie 2 never armed
        assert (tmp_path / "o" / "sortie1_report.json").is_file()
        assert not (tmp_path / "o" / "sortie2_report.json").exists()
    else:
        assert summary["sorties_flown"] == 0 and "did not take off" in summary["stopped"]
        assert "Reached command" not in log  # never took off
        assert log.count("Arming motors") <= (1 if phase == "arming" else 0)


@pytest.mark.timeout(300)
def test_ctrl_c_in_flight_sends_the_vehicle_home_and_waits_for_the_landing(tmp_path):
    code, out, err, hb, _ = _fly_and_ctrl_c(tmp_path, 1, _climbing)
    assert code == 1, err[-3000:]
    assert "sending the vehicle home (RTL)" in err
    report = json.loads(out)
    assert "RTL" in report["modes"] and report["landed"]
    assert report["parcels_delivered"] == 0 and not report["success"]
    assert not _armed(hb)


@pytest.mark.timeout(300)
def test_a_second_ctrl_c_leaves_at_once(tmp_path):
    left = {}

    def second(g: Gcs) -> None:
        g.wait_line(lambda ln: "sending the vehicle home (RTL)" in ln, 30)
        g.ctrl_c()
        t0 = time.monotonic()
        g.p.wait(30)
        left["s"] = time.monotonic() - t0

    code, _, err, _, _ = _fly_and_ctrl_c(tmp_path, 1, _climbing, speedup="2", then=second)
    assert code == 130, err[-3000:]
    assert "second Ctrl-C: leaving at once" in err
    assert left["s"] < 3.0


def _children(pid: int) -> list[int]:
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat[stat.rindex(")") + 2:].split()[1]) == pid:
                kids.append(int(d.name))
    return kids


@pytest.mark.timeout(300)
def test_ctrl_c_while_planning_stops_the_demo_and_its_sitl(tmp_path):
    g = Gcs(["demo", "--scenario", str(_heavy(tmp_path)), "--targets", "3", "--out", str(tmp_path / "o")])
    try:
        g.wait_line(lambda ln: ln.startswith("planning the delivery"), 200)
        kids = _children(g.p.pid)  # the sitl, started before planning
        g.ctrl_c()
        t0 = time.monotonic()
        code, _, err = g.finish(60)
        took_s = time.monotonic() - t0
    finally:
        g.kill()
    assert code == 130, err[-3000:]
    assert kids and took_s < 30
    time.sleep(1.0)
    for k in kids:  # gone (or a zombie no one waits for)
        assert not Path(f"/proc/{k}").exists() or "State:\tZ" in Path(f"/proc/{k}/status").read_text()
    assert not list((tmp_path / "o").glob("*flight.tlog"))  # no vehicle was ever contacted


@pytest.mark.timeout(300)
def test_ctrl_c_while_the_maps_are_drawn_ends_with_the_outputs_written(tmp_path):
    g = Gcs(["demo", "--scenario", str(_heavy(tmp_path)), "--targets", "3", "--candidates", "1",
             "--out", str(tmp_path / "o"), "--json"])
    try:
        g.wait_line(lambda ln: ln.startswith("drawing the map pictures"), 250)
        g.ctrl_c()
        code, out, err = g.finish(60)
    finally:
        g.kill()
    assert code == 130, err[-3000:]
    assert "interrupted by Ctrl-C" in err
    d = json.loads(out[:out.rindex("}") + 1])
    assert d["sorties_flown"] == 2 and d["landed"]
    for k in (1, 2):
        assert (tmp_path / "o" / f"sortie{k}_map.png").read_bytes().startswith(b"\x89PNG")
    assert (tmp_path / "o" / "report.txt").is_file()


@pytest.mark.timeout(400)
def test_ctrl_c_in_a_fleet_flight_sends_every_airborne_vehicle_home(tmp_path):
    fleet_city = ROOT / "tests" / "gcs" / "data" / "fleet_two_pads.toml"
    out = tmp_path / "o"
    g = Gcs(["demo", "--fleet", "2", "--scenario", str(fleet_city), "--candidates", "1", "--speedup", "10",
             "--out", str(out), "--json"])
    try:
        g.wait_line(lambda ln: ln.startswith("[vehicle ") and "AUTO, mission started" in ln, 300)
        g.ctrl_c()
        code, _, err = g.finish(300)
    finally:
        g.kill()
    assert code == 1, err[-3000:]
    assert "fleet flight stopped by Ctrl-C" in err
    reports = [json.loads(p.read_text()) for p in sorted(out.glob("vehicle*/sortie*_report.json"))]
    assert reports and all(r["landed"] for r in reports), err[-3000:]
    assert any("RTL" in r["modes"] for r in reports)
    fleet = json.loads((out / "fleet.json").read_text())
    flown = sum(r["sorties_flown"] for r in fleet["rows"])
    assert flown < len(fleet["plan"]), "the fleet flew on after the Ctrl-C"
