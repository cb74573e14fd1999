"""The campaign's pure parts: the seeded flight matrix, the verdict of a flight, the summary, bad input."""

from __future__ import annotations

import subprocess
import sys

import pytest

from gcs.campaign.flight import sitl_fault_args, sitl_flags
from gcs.campaign.matrix import (
    FAULT_KINDS,
    CampaignError,
    MatrixConfig,
    ScenarioFacts,
    failsafes_in,
    judge,
    make_flights,
    parse_faults,
    parse_winds,
    summarize,
    unavailable_faults,
)

from ..gcs.conftest import FIVE_BALCONIES, ROOT

CITY = ScenarioFacts("/city.toml", targets=5, battery_reserve_pct=20.0, mission_energy_pct=10.0,
                     mission_time_s=200.0)


def matrix(**kw) -> MatrixConfig:
    return MatrixConfig(scenarios=(CITY,), **({"faults": FAULT_KINDS, "winds_mps": (0.0, 5.0)} | kw))


def test_same_arguments_give_the_same_flights():
    assert make_flights(matrix(seed=7)) == make_flights(matrix(seed=7))
    assert make_flights(matrix(seed=7)) != make_flights(matrix(seed=8))


def test_flight_i_is_the_same_whatever_the_number_of_flights():
    few, many = make_flights(matrix(flights=5)), make_flights(matrix(flights=40))
    assert many[:5] == few
    assert [f.seed for f in many] == list(range(1, 41))
    assert len({(f.wind_mps, f.fault.kind) for f in many}) == 2 * len(FAULT_KINDS)  # every cell flown


def test_fault_parameters_lie_in_their_documented_ranges():
    for f in make_flights(matrix(flights=120)):
        k = f.fault
        if k.kind == "gps_outage":
            assert 20.0 <= k.start_s <= 120.0 and 5.0 <= k.duration_s <= 20.0
        elif k.kind == "link_loss":
            assert 1 <= k.after_parcel <= 3 and 18.0 <= k.duration_s <= 24.0
        elif k.kind == "lossy_link":
            assert 0.05 <= k.drop <= 0.2 and k.duplicate == k.reorder == 0.05
        elif k.kind == "low_battery":
            assert 23.0 <= k.battery_pct <= 27.0  # reserve + 30..70 % of the 10 % the delivery needs
        elif k.kind == "turbulence":
            assert 0.5 <= k.turbulence_mps <= 1.5
        assert 0.0 <= f.wind_from_deg < 360.0
    for f in make_flights(matrix(flights=12, winds_mps=(None,))):
        assert f.wind_mps is None and f.wind_from_deg is None  # the scenario's own wind


@pytest.mark.slow
def test_sitl_offers_the_fault_flags_the_campaign_passes():
    flags = sitl_flags()
    for f in make_flights(MatrixConfig((CITY,), faults=("gps_outage", "low_battery"))):
        args = sitl_fault_args(f)
        assert args[0] in flags
        r = subprocess.run([sys.executable, "-m", "sitl.cli", str(FIVE_BALCONIES), *args, "--help"],
                           capture_output=True, text=True, timeout=60, cwd=ROOT)
        assert r.returncode == 0, r.stderr


def test_missing_pieces_are_named():
    flights = make_flights(matrix(flights=12))
    missing = unavailable_faults(flights, sitl_flags=set())
    assert not any(m.startswith("lossy_link") for m in missing)  # the relay is ours, always there
    assert not any(m.startswith("link_loss") for m in missing)  # it freezes the ground station instead
    assert any(m.startswith("wind: needs the sitl's --wind-speed") for m in missing)
    every = {"--wind-speed", "--turbulence", "--gps-outage", "--battery-pct"}
    assert unavailable_faults(flights, every) == []


@pytest.mark.parametrize("text", ["", "none,bogus", "gps"])
def test_unknown_faults_are_refused_by_name(text):
    with pytest.raises(CampaignError, match="--faults"):
        parse_faults(text)


@pytest.mark.parametrize("text", ["", "fast", "-1", "nan", "40"])
def test_bad_winds_are_refused(text):
    with pytest.raises(CampaignError, match="--wind"):
        parse_winds(text)
    assert parse_winds("0,2.5,5") == (0.0, 2.5, 5.0) and parse_winds(None) == (None,)


def verdict(kind="none", planned=5, delivered=5, completed=True, collisions=0, at_truck=True, failsafes=()):
    return judge(kind, parcels_planned=planned, parcels_delivered=delivered, mission_completed=completed,
                 collisions=collisions, landed_at_truck=at_truck, failsafes=failsafes)


def test_verdicts():
    assert verdict() == ("delivered", "")
    assert verdict("low_battery", delivered=2, completed=False, failsafes=["battery"]) == ("returned", "")
    assert verdict("link_loss", delivered=3, completed=False, failsafes=["gcs", "battery"])[0] == "returned"
    # a failsafe the fault does not demand, a collision, a landing beside the truck: failed
    assert verdict("gps_outage", delivered=1, completed=False, failsafes=["battery"])[0] == "failed"
    assert verdict("low_battery", delivered=2, completed=False, failsafes=["fence"])[0] == "failed"
    assert verdict(collisions=1) == ("failed", "1 collision(s)")
    assert verdict(at_truck=False) == ("failed", "did not land on the truck")
    assert verdict(delivered=4)[0] == "failed"


def test_failsafes_are_read_from_the_vehicle_warnings():
    warnings = ["t=80.1 s Battery failsafe: 19.9% < 20.0%: RTL", "t=3.0 s PreArm: estimator not converged"]
    assert failsafes_in(warnings) == ["battery"]
    assert failsafes_in(["t=1 s GCS failsafe: link lost, holding"]) == ["gcs"]


def test_summary_counts_and_lists_failures_with_seed_fault_and_reason():
    base = {"scenario": "c", "wind_mps": 0.0, "fault_text": "x", "parcels_planned": 2, "collisions": 0}
    results = [
        base | {"flight": 1, "seed": 2, "fault": {"kind": "low_battery", "battery_pct": 25.0},
                "verdict": "returned", "reason": "", "landed_at_truck": True, "failsafes": ["battery"],
                "min_clearance_m": 1.5, "landing_offset_m": 0.1, "energy_error_pct": None, "cpu_s": 3.0},
        base | {"flight": 0, "seed": 1, "fault": {"kind": "none"}, "verdict": "delivered", "reason": "",
                "landed_at_truck": True, "failsafes": [], "min_clearance_m": 2.5, "landing_offset_m": 0.3,
                "energy_error_pct": 4.0, "cpu_s": 2.0},
        base | {"flight": 2, "seed": 3, "fault": {"kind": "none"}, "verdict": "failed",
                "reason": "did not land on the truck", "landed_at_truck": False, "failsafes": [],
                "collisions": 1, "min_clearance_m": 0.1, "landing_offset_m": 9.0, "cpu_s": 1.0},
    ]
    s = summarize(results, wall_time_s=60.0)
    counts = (s["flights"], s["delivered"], s["returned"], s["collisions"], s["landed_at_truck"])
    assert counts == (3, 1, 1, 1, 2)
    assert s["failed"] == [{"flight": 2, "seed": 3, "scenario": "c", "faults": {"kind": "none"},
                            "wind_mps": 0.0, "reason": "did not land on the truck"}]
    assert [r["flight"] for r in s["results"]] == [0, 1, 2]
    assert s["min_clearance_m"]["min"] == 0.1 and s["energy_error_pct"]["n"] == 1
    assert s["failsafes"]["battery"] == 1 and s["cpu_time_s"] == 6.0 and s["flights_per_wall_hour"] == 180.0


def run_gcs(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "gcs.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


@pytest.mark.slow
def test_cli_refuses_bad_campaigns_with_a_named_error(tmp_path):
    r = run_gcs("campaign", str(FIVE_BALCONIES), "--faults", "none,meteor", "--out", str(tmp_path))
    assert r.returncode == 2 and "unknown fault meteor" in r.stderr
    r = run_gcs("campaign", str(tmp_path / "nope.toml"), "--out", str(tmp_path))
    assert r.returncode == 2 and "nope.toml" in r.stderr
    r = run_gcs("campaign", str(FIVE_BALCONIES), "--scheduler", "http://host", "--out", str(tmp_path))
    assert r.returncode == 2 and "tcp://HOST:PORT" in r.stderr
    r = run_gcs("campaign", str(FIVE_BALCONIES), "--workers", "0", "--out", str(tmp_path))
    assert r.returncode == 2 and "--workers" in r.stderr


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_cli_names_a_scheduler_that_does_not_answer(tmp_path):
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    r = run_gcs("campaign", str(FIVE_BALCONIES), "--targets", "1", "--scheduler", f"tcp://127.0.0.1:{port}",
                "--connect-timeout", "3", "--out", str(tmp_path))
    assert r.returncode == 3, r.stderr
    assert f"--scheduler tcp://127.0.0.1:{port}: no Dask scheduler answered" in r.stderr
