"""End to end on real processes: `gcs demo` on a sitl subprocess, its tlog, PNG and replay; Ctrl-C -> RTL.

The demo flies the five-balcony test city (tests/gcs/data/five_balconies.toml,
a shortened route) with MAVLink 2 signing on both sides.
"""

from __future__ import annotations

import json
import os
import re
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.flight.sitl_launcher import SitlLauncher
from protocol.wpl import read_wpl

from .conftest import FIVE_BALCONIES, FIVE_BALCONIES_REL, MANHATTAN, ROOT

pytestmark = pytest.mark.slow  # whole demo flights on real processes

PY = sys.executable
MAVLOGDUMP = Path(PY).parent / "mavlogdump.py"


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    key = out.parent / f"{out.name}.key"
    key.write_text("demo signing passphrase\n")
    t0 = time.monotonic()
    # the scenario path relative to the project, as a person runs it from there
    r = subprocess.run([PY, "-m", "gcs.cli", "demo", "--scenario", str(FIVE_BALCONIES_REL), "--out", str(out),
                        "--json", "--signing-key", str(key)],
                       capture_output=True, text=True, timeout=120, cwd=ROOT)
    return out, r, time.monotonic() - t0


@pytest.mark.timeout(150)
def test_demo_delivers_five_parcels_without_collisions(demo):
    out, r, wall_s = demo
    assert r.returncode == 0, r.stderr[-2000:]
    report = json.loads(r.stdout[:r.stdout.rindex("}") + 1])
    assert report["scenario"] == "five_balconies"
    assert report["parcels_planned"] == 5 and report["parcels_delivered"] == 5
    assert report["collisions"] == 0 and report["landed"] and report["success"]
    assert report["mission_completed"]
    assert f"output folder: {out.resolve()}" in r.stdout
    for name in ("flight.tlog", "report.json", "report.txt", "map.png", "mission.waypoints", "sitl.log"):
        assert (out / name).is_file(), name
    # the sitl subprocess is gone
    pid = int(re.search(r"\(pid (\d+)\)", r.stderr).group(1))
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert wall_s < 60


@pytest.mark.timeout(150)
def test_demo_signs_both_ways_with_the_one_key(demo):
    """--signing-key went to the sitl too: the vehicle's packets in the log are signed, and ours."""
    from gcs.logs.tlog import read_tlog

    out, r, _ = demo
    assert r.returncode == 0, r.stderr[-2000:]
    assert "(MAVLink 2 signing)" in r.stderr
    log = read_tlog(out / "flight.tlog")
    signed = mavlink.MAVLINK_IFLAG_SIGNED
    for sysid in (1, 255):
        msgs = [m for m in log.messages if m.get_srcSystem() == sysid]
        assert msgs and all(m.get_header().incompat_flags & signed for m in msgs), sysid


@pytest.mark.timeout(150)
def test_demo_tlog_reads_with_mavlogdump(demo):
    out, r, _ = demo
    dump = subprocess.run([PY, str(MAVLOGDUMP), "--types", "HEARTBEAT,MISSION_ITEM_INT,GLOBAL_POSITION_INT",
                           str(out / "flight.tlog")], capture_output=True, text=True, timeout=60)
    assert dump.returncode == 0
    lines = dump.stdout.splitlines()
    n_items = len(read_wpl(out / "mission.waypoints"))
    assert sum("GLOBAL_POSITION_INT" in ln for ln in lines) > 50
    assert sum("MISSION_ITEM_INT" in ln for ln in lines) >= 2 * n_items  # uploaded and read back
    assert any("HEARTBEAT" in ln for ln in lines)


@pytest.mark.timeout(150)
def test_demo_log_holds_the_track_at_5_hz_of_flight_time(demo):
    """At --speedup max the log still has a position every 0.2 s of the vehicle's clock (issue 21)."""
    from gcs.logs.replay import replay_log

    out, r, _ = demo
    assert r.returncode == 0, r.stderr[-2000:]
    rec = replay_log(out / "flight.tlog", signing_key=None).recorder
    t = [s.t_s for s in rec.track]
    armed_at = next(ts for ts, a in rec.armed_changes if a)
    flying = [b - a for a, b in zip(t, t[1:], strict=False) if a >= armed_at and b <= rec.touchdown_t_s]
    assert len(flying) > 100
    assert max(flying) <= 0.25, f"a {max(flying):.2f} s gap between logged positions"


@pytest.mark.timeout(150)
def test_demo_picture_is_a_valid_png(demo):
    import matplotlib.image as mpimg

    out, _, _ = demo
    data = (out / "map.png").read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n")
    img = mpimg.imread(out / "map.png")
    assert img.shape[0] > 400 and img.shape[1] > 800


@pytest.mark.timeout(150)
def test_replay_reproduces_the_report(demo, tmp_path):
    out, _, _ = demo
    r = subprocess.run([PY, "-m", "gcs.cli", "replay", str(out / "flight.tlog"), "--out", str(tmp_path),
                        "--json"], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    replayed = json.loads(r.stdout)
    live = json.loads((out / "report.json").read_text())
    for d in (replayed, live):
        d.pop("log", None)
        d.pop("files", None)
    assert replayed == live
    assert (tmp_path / "map.png").read_bytes().startswith(b"\x89PNG")


@pytest.mark.timeout(120)
def test_ctrl_c_sends_the_vehicle_home_and_waits_for_landing(tmp_path):
    with SitlLauncher(MANHATTAN, tmp_path / "sitl.log", speedup="20", seed=3) as sitl:
        p = subprocess.Popen([PY, "-m", "gcs.cli", "fly", str(MANHATTAN), "--targets", "1", "--connect",
                              f"udpout:127.0.0.1:{sitl.port}", "--out", str(tmp_path), "--json"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
        err_lines = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = p.stderr.readline()
            err_lines.append(line)
            if "alt" in line and "ARMED" in line and " AUTO " in line:
                m = re.search(r"alt\s+([\d.]+) m", line)
                if m and float(m.group(1)) > 70.0:  # airborne, climbing to G1
                    break
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=90)
    err = "".join(err_lines) + err
    assert p.returncode == 1, err[-2000:]
    assert "sending the vehicle home (RTL)" in err
    report = json.loads(out)
    assert "RTL" in report["modes"] and report["landed"]
    assert report["parcels_delivered"] == 0 and not report["success"]


@pytest.mark.timeout(60)
def test_replay_streams_the_vehicle_telemetry_to_another_station(demo, tmp_path):
    import socket

    out, _, _ = demo
    watcher = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    watcher.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    watcher.bind(("127.0.0.1", 0))
    watcher.settimeout(0.5)
    port = watcher.getsockname()[1]
    datagrams = []
    try:
        p = subprocess.Popen([PY, "-m", "gcs.cli", "replay", str(out / "flight.tlog"), "--out", str(tmp_path),
                              "--stream", f"udpout:127.0.0.1:{port}", "--rate", "20"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
        deadline = time.monotonic() + 50
        while time.monotonic() < deadline:
            try:
                datagrams.append(watcher.recv(65535))
            except TimeoutError:
                if p.poll() is not None:
                    break
        _, err = p.communicate(timeout=30)
    finally:
        watcher.close()
    parser = mavlink.MAVLink(None)
    got = [m for d in datagrams for m in (parser.parse_buffer(d) or [])]
    assert p.returncode == 0, err
    n_sent = int(re.search(r"sent (\d+) packets", err).group(1))
    assert len(got) == n_sent > 100
    assert {m.get_srcSystem() for m in got} == {1}  # the vehicle's packets only
    assert any(m.get_type() == "GLOBAL_POSITION_INT" for m in got)


@pytest.mark.timeout(120)
def test_vehicle_lost_in_flight_is_a_clear_error(tmp_path):
    sitl = SitlLauncher(FIVE_BALCONIES, tmp_path / "sitl.log", speedup="20", seed=4)
    sitl.start()
    try:
        p = subprocess.Popen([PY, "-m", "gcs.cli", "fly", str(FIVE_BALCONIES_REL), "--connect",
                              f"udpout:127.0.0.1:{sitl.port}", "--out", str(tmp_path)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = p.stderr.readline()
            if "AUTO, mission started" in line:
                break
        sitl.stop()  # the vehicle vanishes mid-flight
        t_lost = time.monotonic()
        _, err = p.communicate(timeout=60)
    finally:
        sitl.stop()
    assert p.returncode == 3, err[-1500:]
    assert "vehicle stopped answering: nothing heard for 5 s" in err
    assert time.monotonic() - t_lost < 20
    assert "Traceback" not in err
    assert (tmp_path / "report.txt").is_file() and (tmp_path / "flight.tlog").is_file()


@pytest.mark.timeout(60)
def test_replay_of_a_cut_log_reports_where_it_stopped(demo, tmp_path):
    out, _, _ = demo
    from gcs.logs.tlog import read_tlog

    data = (out / "flight.tlog").read_bytes()
    whole = read_tlog(out / "flight.tlog")
    # Cut inside the payload of the record 60 % into the log (past its 8-byte time and
    # 10-byte header): a cut in the signature block instead frames a valid packet, which only
    # the key can tell (test below).
    at = whole.messages[int(whole.count * 0.6)]._offset + 8 + 10 + 3
    cut = tmp_path / "cut.tlog"
    cut.write_bytes(data[:at] + b"\x07garbage")
    r = subprocess.run([PY, "-m", "gcs.cli", "replay", str(cut), "--out", str(tmp_path / "r"), "--json"],
                       capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert r.returncode == 1  # the log ends mid-flight: the deliveries are not all there
    rep = json.loads(r.stdout)
    assert "log damaged" in rep["log"] and "stopped at byte" in rep["log"]
    assert "stopped at byte" in r.stderr
    assert not rep["landed"] and rep["track_samples"] > 10


@pytest.mark.timeout(60)
def test_a_record_damaged_in_its_signature_is_found_with_the_key(demo, tmp_path):
    """The CRC does not cover the signature block: without the key the damaged record reads
    as a packet; with the flight's key (gcs replay --signing-key) the reader stops there, in a
    stream whose earlier records verified."""
    from gcs.logs.tlog import read_tlog
    from protocol.link import load_signing_key

    out, _, _ = demo
    key = load_signing_key(path=out.parent / f"{out.name}.key")
    whole = read_tlog(out / "flight.tlog", key)
    assert whole.complete and whole.count > 100
    assert all(m.get_msgbuf()[2] & 0x01 for m in whole.messages[:50])  # the demo signs
    victim = whole.messages[whole.count // 2]
    end = victim._offset + 8 + len(victim.get_msgbuf())
    data = bytearray((out / "flight.tlog").read_bytes())
    data[end - 6:end] = b"\x07garbg"  # the signature's 6-byte hash, CRC still good
    cut = tmp_path / "resigned.tlog"
    cut.write_bytes(bytes(data))
    assert read_tlog(cut).complete  # no key: nothing can tell
    res = read_tlog(cut, key)
    assert res.count == whole.count // 2 and res.stopped_at_byte == victim._offset
    assert "signature does not verify" in res.damage
    r = subprocess.run([PY, "-m", "gcs.cli", "replay", str(cut), "--out", str(tmp_path / "r"), "--json",
                        "--signing-key", str(out.parent / f"{out.name}.key")],
                       capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert f"stopped at byte {victim._offset}" in r.stderr, r.stderr[-2000:]
    # another key: nothing verifies, so it is not damage but records signed with another key
    wrong = tmp_path / "wrong.key"
    wrong.write_text("not the flight's passphrase\n")
    res = read_tlog(out / "flight.tlog", load_signing_key(path=wrong))
    signed = sum(1 for m in whole.messages if m.get_msgbuf()[2] & 0x01)
    assert res.complete and res.count == whole.count and res.unverified == signed > 100
    assert f"{signed} signed records do not verify with the given key" in res.summary()


@pytest.mark.timeout(60)
def test_a_cut_packet_header_followed_by_garbage_is_damage_not_a_message(demo, tmp_path):
    """A record cut after a short packet's first header bytes, then garbage: the bytes frame a
    MAVLink 2 packet of an id the dialect lacks (pymavlink cannot check its CRC); the reader
    calls it damage instead of a message."""
    from gcs.logs.tlog import read_tlog, tlog_records

    out, _, _ = demo
    records = tlog_records(out / "flight.tlog")[:3]
    good = b"".join(struct.pack(">Q", int(t * 1e6)) + pkt for t, pkt in records)
    stamp = struct.pack(">Q", int(records[-1][0] * 1e6))
    cut = tmp_path / "cut.tlog"
    cut.write_bytes(good + stamp + bytes([0xFD, 0x01, 0x00, 0x00, 0x2F]) + b"\x07garbage")
    res = read_tlog(cut)
    assert res.count == 3 and res.stopped_at_byte == len(good)
    assert "not in the MAVLink dialect" in res.damage
