"""Sorties from the truck, end to end: heavy parcels split into flights, each landing on the truck,
the pack swapped (MAV_CMD_BATTERY_RESET) and the next parcels loaded; the report has a row per sortie."""
# (The Manhattan demo's figures per sortie and leg are in docs/PHYSICS.md; this city is small enough
# for the suite.)

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from .conftest import FIVE_BALCONIES

pytestmark = pytest.mark.slow  # a two-sortie demo flight

PY = sys.executable


@pytest.fixture(scope="module")
def heavy_demo(tmp_path_factory):
    """The five-balcony city with 0.1 kg parcels to its first three balconies: 0.2 kg a flight -> two
    sorties."""
    out = tmp_path_factory.mktemp("sorties")
    scen = out / "heavy.toml"
    scen.write_text(FIVE_BALCONIES.read_text().replace("default_kg = 0.04", "default_kg = 0.1"))
    r = subprocess.run([PY, "-m", "gcs.cli", "demo", "--scenario", str(scen), "--out", str(out / "o"),
                        "--candidates", "1", "--targets", "3", "--json"],
                       capture_output=True, text=True, timeout=240)
    return out / "o", r


@pytest.mark.timeout(300)
def test_heavy_parcels_fly_as_sorties_with_a_pack_swap_between(heavy_demo):
    out, r = heavy_demo
    assert r.returncode == 0, r.stderr[-3000:]
    d = json.loads(r.stdout[:r.stdout.rindex("}") + 1])
    assert d["sorties_planned"] == 2 and d["sorties_flown"] == 2
    assert d["parcels_planned"] == 3 and d["parcels_delivered"] == 3 and d["success"]
    assert [row["targets"] for row in d["rows"]] == [["G1", "G2"], ["G3"]]
    for row in d["rows"]:
        assert row["landed"] and row["payload_kg"] <= 0.2 + 1e-9
        assert row["battery_remaining_pct"] >= 20  # every sortie lands with the reserve
        # short legs in a small city: accelerations the model leaves out weigh more than in Manhattan
        assert abs(row["energy_error_pct"]) < 25, row
        assert row["flown_time_s"] > 0 and abs(row["time_error_pct"]) < 35, row
    for rep in d["reports"]:
        assert all(leg["flown_time_s"] and leg["flown_time_s"] > 0 for leg in rep["legs"])
    log = (out / "sitl.log").read_text()
    assert log.count("Battery reset to 100%") == 1 and log.count("Arming motors") == 2
    assert "stderr" not in log
    for k in (1, 2):
        assert (out / f"sortie{k}.waypoints").is_file() and (out / f"sortie{k}_flight.tlog").is_file()
    text = (out / "report.txt").read_text()
    assert "Delivery in 2 sorties from the truck" in text and "RESULT: all deliveries done" in text
    assert "2 sorties from the truck" in r.stderr  # the plan says so


@pytest.mark.timeout(120)
def test_a_sortie_log_replays_with_its_sortie_number(heavy_demo, tmp_path):
    out, r = heavy_demo
    assert r.returncode == 0
    rr = subprocess.run([PY, "-m", "gcs.cli", "replay", str(out / "sortie2_flight.tlog"), "--out",
                         str(tmp_path), "--json", "--scenario", str(out.parent / "heavy.toml")],
                        capture_output=True, text=True, timeout=60)
    assert rr.returncode == 0, rr.stderr
    rep = json.loads(rr.stdout)
    assert rep["sortie"] == 2 and rep["parcels_delivered"] == 1
    live = json.loads((out / "sortie2_report.json").read_text())
    assert rep["energy_used_wh"] == live["energy_used_wh"]
