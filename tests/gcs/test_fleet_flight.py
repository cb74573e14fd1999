"""A fleet for real: two sitl processes (system ids 1 and 2, each its own port and pad) and one gcs.

The fleet test city (tests/gcs/data/fleet_two_pads.toml): three sorties, one shared column,
a holding point per pad. ``gcs demo --fleet 2`` plans the fleet, flies both vehicles from one
process and one event stream, writes per-vehicle tlogs/reports/maps and the fleet summary;
``gcs replay FOLDER`` rebuilds the reports and the separation from the tlogs alone. Then one
vehicle boots on a low pack (``sitl --battery-pct``): its battery failsafe ends its own queue,
the other vehicle flies on (``gcs fly --connect A --connect B``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import mavutil

from gcs.flight.sitl_launcher import SitlLauncher

from .conftest import ROOT

PY = sys.executable
FLEET_CITY = Path(__file__).resolve().parent / "data" / "fleet_two_pads.toml"


def _json(stdout: str) -> dict:
    return json.loads(stdout[:stdout.rindex("}") + 1])


@pytest.fixture(scope="module")
def fleet_demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("fleet")
    r = subprocess.run([PY, "-m", "gcs.cli", "demo", "--fleet", "2", "--scenario", str(FLEET_CITY),
                        "--candidates", "1", "--speedup", "10", "--out", str(out), "--json"],
                       capture_output=True, text=True, timeout=400, cwd=ROOT)
    return out, r


@pytest.mark.slow
@pytest.mark.timeout(500)
def test_two_sitl_vehicles_deliver_everything_from_one_gcs_with_separation_kept(fleet_demo):
    out, r = fleet_demo
    assert r.returncode == 0, r.stderr[-3000:]
    d = _json(r.stdout)
    assert d["success"] and d["parcels_delivered"] == d["parcels_planned"] == 5
    assert sorted(row["system_id"] for row in d["rows"]) == [1, 2]
    assert all(row["sorties_flown"] == row["sorties_planned"] >= 1 for row in d["rows"])
    # in this small city the near-truck paths of the one column's two pads conflict for most of a
    # short sortie, so the plan may fly them one after the other (None: never both up at once)
    assert d["losses_of_separation"] == 0 and (d["least_separation_m"] is None
                                               or d["least_separation_m"] >= 10.0)
    for e in d["events"]:  # every hold and resume names its vehicle, why, and when
        assert e["vehicle"] in (1, 2) and e["reason"] in ("column", "separation") and e["t_s"] >= 0
        if e["action"] == "pause":
            assert e["other"] in (1, 2) and e["other"] != e["vehicle"] and e["distance_m"] > 0
    # per vehicle: its own tlog per sortie, report and map; each vehicle one system id, component 1
    for row in d["rows"]:
        for files in row["files"]:
            for key in ("tlog", "report_json", "report_txt", "map"):
                assert Path(files[key]).is_file(), files[key]
            log = mavutil.mavlink_connection(files["tlog"])
            hb = log.recv_match(type="HEARTBEAT", condition="HEARTBEAT.type != 6", blocking=False)
            assert hb is not None and hb.get_srcSystem() == row["system_id"] and hb.get_srcComponent() == 1
        assert (out / f"vehicle{row['vehicle']}" / "report.json").is_file()
    assert (out / "fleet.json").is_file() and "plan:" in (out / "fleet.txt").read_text()
    # one map of the whole fleet: a PNG beside the summary
    assert d["map"] == str(out / "fleet_map.png")
    assert (out / "fleet_map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the event stream: each vehicle's lines, one process
    assert "[vehicle 1]" in r.stderr and "[vehicle 2]" in r.stderr


@pytest.mark.slow
@pytest.mark.timeout(200)
def test_replay_of_the_fleet_folder_agrees_with_the_live_flight(fleet_demo):
    out, r = fleet_demo
    assert r.returncode == 0, r.stderr[-3000:]
    live = _json(r.stdout)
    rep = subprocess.run([PY, "-m", "gcs.cli", "replay", str(out), "--json"], capture_output=True, text=True,
                         timeout=150, cwd=ROOT)
    assert rep.returncode == 0, rep.stderr[-2000:]
    d = json.loads(rep.stdout)
    assert d["parcels_delivered"] == live["parcels_delivered"] == 5
    assert d["losses_of_separation"] == 0
    if live["least_separation_m"] is None:  # never both airborne outside the column at once
        assert d["least_separation_m"] is None or d["least_separation_m"] >= 10.0
    else:
        assert d["least_separation_m"] >= 10.0
        assert abs(d["least_separation_m"] - live["least_separation_m"]) < 5.0


@pytest.mark.slow
@pytest.mark.timeout(500)
def test_one_vehicle_on_a_low_pack_returns_and_the_other_flies_on(tmp_path):
    scen = tmp_path / "fleet.toml"
    scen.write_text(FLEET_CITY.read_text())
    common = ("--wait-gcs", "--telemetry-wall-hz", "50")
    low = SitlLauncher(scen, tmp_path / "sitl1.log", speedup="10", seed=1, start_timeout_s=180,
                      extra_args=(*common, "--sysid", "1", "--pad", "0", "--battery-pct", "20.6"))
    ok = SitlLauncher(scen, tmp_path / "sitl2.log", speedup="10", seed=2, start_timeout_s=180,
                     extra_args=(*common, "--sysid", "2", "--pad", "1"))
    low.launch()
    ok.launch()
    try:
        ports = [low.wait_port(), ok.wait_port()]
        r = subprocess.run([PY, "-m", "gcs.cli", "fly", str(scen), "--candidates", "1", "--speedup", "10",
                            "--connect", f"udpout:127.0.0.1:{ports[0]}", "--connect",
                            f"udpout:127.0.0.1:{ports[1]}", "--out", str(tmp_path / "out"), "--json"],
                           capture_output=True, text=True, timeout=400, cwd=ROOT)
    finally:
        low.stop()
        ok.stop()
    assert r.returncode != 0  # not everything was delivered ...
    d = _json(r.stdout)
    rows = {row["system_id"]: row for row in d["rows"]}
    assert not rows[1]["success"] and rows[1]["error"]  # ... vehicle 1 came back on its failsafe
    assert "Battery failsafe" in (tmp_path / "sitl1.log").read_text()
    assert rows[2]["success"] and rows[2]["sorties_flown"] == rows[2]["sorties_planned"]  # vehicle 2 flew on
    assert d["losses_of_separation"] == 0
