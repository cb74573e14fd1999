"""``gcs campaign --fleet 2``: a fleet flight is one Dask task (two sitl + one gcs fly), the fault on drone 1.

The fleet test city (tests/gcs/data/fleet_two_pads.toml); a GPS outage on drone 1: every parcel is
delivered, both vehicles land on their own pads, and the verdict carries the separation figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FLEET_CITY = ROOT / "tests" / "gcs" / "data" / "fleet_two_pads.toml"


def _campaign_of_one(tmp_path: Path, fault: str) -> dict:
    """``gcs campaign --fleet 2`` of one flight with ``fault`` on drone 1: its JSON summary."""
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "campaign", str(FLEET_CITY), "--fleet", "2",
                        "--flights", "1", "--faults", fault, "--workers", "1", "--candidates", "1",
                        "--out", str(tmp_path / "c"), "--json"],
                       capture_output=True, text=True, timeout=550, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout)


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_a_fleet_campaign_flight_is_judged_per_vehicle_and_by_separation(tmp_path):
    d = _campaign_of_one(tmp_path, "gps_outage")
    assert d["flights"] == 1 and not d["failed"] and d["collisions"] == 0
    sep = d["separation"]
    assert sep["losses_of_separation"] == 0 and (sep["least_separation_m"] is None
                                                 or sep["least_separation_m"] >= 10.0)
    assert sep["landed_on_pads"] == sep["vehicles"] == 2
    res = d["results"][0]
    assert res["drones"] == 2 and res["fault"]["kind"] == "gps_outage"
    assert [v["fault"] for v in res["vehicles"]] == ["gps_outage", "none"]
    assert all(v["verdict"] == "delivered" and v["on_pad"] for v in res["vehicles"])
    assert res["parcels_delivered"] == res["parcels_planned"] == 5
    # the fleet's energy and landings, as a one-vehicle flight reports them (the outage's EKF hold
    # costs energy the plan did not have: more than predicted, never much less)
    assert res["energy_used_wh"] > 0 and -10.0 < res["energy_error_pct"] < 30.0
    assert res["landing_offset_m"] < 0.5
    # the flight's folder: both vehicles' logs and the fleet summary
    out = Path(res["out"])
    assert (out / "fleet.json").is_file() and (out / "vehicle1").is_dir() and (out / "vehicle2").is_dir()


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_a_fleet_campaign_link_loss_sends_drone_1_home_on_its_failsafe_and_the_other_delivers(tmp_path):
    d = _campaign_of_one(tmp_path, "link_loss")
    res = d["results"][0]
    assert not d["failed"] and d["collisions"] == 0, res
    assert res["link_loss_started"] and res["link_loss_how"] == "relay uplink dropped"
    v1, v2 = res["vehicles"]
    assert v1["fault"] == "link_loss" and v2["fault"] == "none"
    assert v2["verdict"] == "delivered" and v2["on_pad"]
    assert v1["verdict"] in ("returned", "delivered") and v1["on_pad"]  # home on its own, or done first
    assert res["losses_of_separation"] == 0
