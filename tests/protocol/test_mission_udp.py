"""Mission protocol over real UDP sockets: the blocking wrappers against a served MissionServer."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.link import MavLink
from protocol.mission_client import (
    MissionTransferError,
    TransferParams,
    clear_mission,
    download_mission,
    set_current_mission_item,
    upload_mission,
)
from protocol.mission_items import MissionItem
from protocol.mission_server import MissionServer, MissionServerParams
from tests.protocol.sim import make_items

pytestmark = pytest.mark.timeout(60)

REPO = Path(__file__).resolve().parents[2]


class ServedVehicle:
    """A MissionServer pumped over a listening MavLink by a thread (wall clock)."""

    def __init__(self, server: MissionServer) -> None:
        self.server = server
        self.link = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1)
        self.paused = threading.Event()  # set: the vehicle stops answering (it "vanished")
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            msg = self.link.recv(0.002)
            if self.paused.is_set():
                continue
            now = time.monotonic()
            out = self.server.handle(msg, now) if msg is not None else []
            for m in out + self.server.poll(now):
                self.link.send(m)

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self.link.close()


@pytest.fixture
def vehicle():
    v = ServedVehicle(MissionServer(MissionServerParams(no_progress_timeout_s=1.0)))
    yield v
    v.close()


@pytest.fixture
def gcs(vehicle):
    link = MavLink.connect("127.0.0.1", vehicle.link.local_port)
    yield link
    link.close()


@pytest.mark.parametrize("n", [0, 1, 700])
def test_upload_download_round_trip_over_udp(vehicle, gcs, n):
    items = make_items(n, seed=n)
    progress = []
    upload_mission(gcs, items, progress=lambda a, b: progress.append((a, b)))
    assert vehicle.server.items == tuple(items)
    if n:
        assert progress[-1] == (n, n) and len(progress) == n
    assert download_mission(gcs) == items


def test_clear_and_set_current_over_udp(vehicle, gcs):
    upload_mission(gcs, make_items(5))
    set_current_mission_item(gcs, 2)
    assert vehicle.server.current_seq == 2
    clear_mission(gcs)
    assert vehicle.server.items == () and download_mission(gcs) == []


def test_rejection_names_the_vehicle_result(gcs, vehicle):
    items = make_items(3)
    items[1] = MissionItem(seq=1, command=16, frame=mavlink.MAV_FRAME_LOCAL_ENU)
    expected = "vehicle rejected mission: MAV_MISSION_UNSUPPORTED_FRAME"
    with pytest.raises(MissionTransferError, match=expected) as e:
        upload_mission(gcs, items)
    assert e.value.result == mavlink.MAV_MISSION_UNSUPPORTED_FRAME


@pytest.mark.slow
def test_vehicle_that_vanishes_mid_upload_fails_in_bounded_time(vehicle, gcs):
    old = make_items(4, seed=9)
    upload_mission(gcs, old)
    sent = []

    def progress(done, total):
        sent.append(done)
        if done == 10:
            vehicle.paused.set()

    t0 = time.monotonic()
    notes = []
    # The first attempt stalls after the vehicle had answered: started again once; the second
    # gets no answer at all and ends it.
    with pytest.raises(MissionTransferError, match=r"no answer from vehicle for 1.0 s \(waiting for "
                       r"MISSION_REQUEST_INT 0; \d+ re-sends\) \(attempt 2 of 3\)"):
        upload_mission(gcs, make_items(40), params=TransferParams(stall_timeout_s=1.0), progress=progress,
                       notify=notes.append)
    assert time.monotonic() - t0 < 2 * 1.0 + 1.5
    assert any("starting the upload again (attempt 2 of 3)" in n for n in notes), notes
    vehicle.paused.clear()
    # The vehicle's own retry timer gives up the half upload; its mission is intact.
    deadline = time.monotonic() + 5
    while vehicle.server.upload_in_progress and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not vehicle.server.upload_in_progress
    assert vehicle.server.items == tuple(old)


def test_no_vehicle_at_all_is_a_clear_error():
    silent = MavLink.listen("127.0.0.1", 0)  # a port that never answers
    gcs = MavLink.connect("127.0.0.1", silent.local_port)
    try:
        expected = (r"mission download failed: no answer from vehicle for 0.5 s "
                    r"\(waiting for MISSION_COUNT; \d+ re-sends\)")
        t0 = time.monotonic()
        with pytest.raises(MissionTransferError, match=expected):
            download_mission(gcs, params=TransferParams(stall_timeout_s=0.5))
        assert time.monotonic() - t0 < 1.5  # no answer at all: not started again
    finally:
        gcs.close()
        silent.close()


@pytest.mark.timeout(60)
def test_two_processes_upload_100_items_and_read_them_back():
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen(
        [sys.executable, "-m", "tests.protocol.vehicle_process"], cwd=REPO, env=env,
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        line = proc.stdout.readline()
        assert line.startswith("PORT "), (line, proc.stderr.read() if proc.poll() is not None else "")
        port = int(line.split()[1])
        items = make_items(100, seed=100)
        with MavLink.connect("127.0.0.1", port) as gcs:
            upload_mission(gcs, items)
            assert download_mission(gcs) == items
    finally:
        proc.stdin.close()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0
