"""Mission transfers through a lossy relay against a real sitl: intact, and started again when cancelled."""

from __future__ import annotations

import json
import subprocess
import sys
import threading

import pytest

from gcs.cli import main
from gcs.flight.fly import GroundStation, LinkConfig
from protocol.mission_client import download_mission
from protocol.mission_server import MissionServerParams
from protocol.relay import LinkFaults, UdpRelay
from protocol.wpl import read_wpl

from .conftest import ROOT

WEAK_RADIO = LinkFaults(drop=0.3, duplicate=0.1, reorder=0.1)


@pytest.fixture(scope="module")
def items(five_plan):
    return read_wpl(five_plan / "mission.waypoints")


@pytest.mark.timeout(60)
@pytest.mark.slow
def test_upload_through_30_percent_loss_arrives_identical(items, sitl_port):
    with UdpRelay(("127.0.0.1", sitl_port), WEAK_RADIO, seed=3) as relay:
        with GroundStation(LinkConfig(f"udpout:127.0.0.1:{relay.port}")) as gs:
            gs.wait_vehicle()
            check = gs.upload_and_verify(items)
        st = relay.stats()
    assert check.ok and check.notes == []
    assert st["up"].dropped > 0 and st["down"].dropped > 0 and st["up"].duplicated > 0
    with GroundStation(LinkConfig(f"udpout:127.0.0.1:{sitl_port}")) as clean:
        clean.wait_vehicle()
        assert download_mission(clean.link) == items


@pytest.mark.timeout(60)
@pytest.mark.slow
def test_an_upload_the_vehicle_cancels_is_started_again(items):
    """Cut the uplink mid-upload until the vehicle gives up: the GCS starts again and gets through."""
    from .fake_vehicle import FakeVehicle

    with FakeVehicle(server_params=MissionServerParams(no_progress_timeout_s=0.5)) as veh, \
            UdpRelay(("127.0.0.1", veh.port)) as relay, \
            GroundStation(LinkConfig(f"udpout:127.0.0.1:{relay.port}")) as gs:
        gs.wait_vehicle()
        notes = []

        def progress(done, total):
            if done == 5 and not notes:
                relay.set_faults(LinkFaults(drop=1.0), direction="up")
                threading.Timer(1.0, lambda: relay.set_faults(LinkFaults(), direction="up")).start()

        gs.upload_and_verify(items, progress=progress, notify=notes.append)
        assert veh.server.items == tuple(items)
    assert any("MAV_MISSION_OPERATION_CANCELLED" in n and "starting the upload again (attempt 2 of 3)" in n
               for n in notes), notes


@pytest.mark.timeout(90)
@pytest.mark.slow
def test_gcs_relay_command_carries_an_upload_and_counts_the_faults(five_plan, sitl_port, capsys):
    cmd = [sys.executable, "-m", "gcs.cli", "relay", "--to", f"udpout:127.0.0.1:{sitl_port}",
           "--listen", "udpin:127.0.0.1:0", "--drop", "0.2", "--dup", "0.1", "--seed", "5"]
    relay = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = relay.stdout.readline()
        assert line.startswith("relaying udpin:127.0.0.1:"), (line, relay.stderr.read())
        port = int(line.split()[1].rsplit(":", 1)[1])
        assert main(["upload", str(five_plan / "mission.waypoints"), "--connect",
                     f"udpout:127.0.0.1:{port}"]) == 0
        assert "verified them by download" in capsys.readouterr().out
    finally:
        relay.terminate()
        out, _ = relay.communicate(timeout=10)
    assert relay.returncode == 0
    up = next(s for s in out.splitlines() if s.startswith("up: "))
    assert " dropped" in up and not up.startswith("up: 0 in")


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_bench_link_reports_intact_uploads_as_json(capsys, tmp_path):
    code = main(["bench", "link", "--uploads", "2", "--items", "20-60", "--drop", "0.3", "--dup", "0.1",
                 "--reorder", "0.1", "--seed", "2", "--json", "--out", str(tmp_path),
                 "--scenario", str(ROOT / "tests/gcs/data/five_balconies.toml")])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert (report["runs"], report["identical"], report["failed"], report["hangs"]) == (2, 2, 0, 0)
    assert report["upload_median_s"] > 0 and report["relay"]["up"]["dropped"] > 0
    assert all(20 <= u["items"] <= 60 for u in report["uploads"])
