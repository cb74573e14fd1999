"""A delivery's verdict through a lossy link in wind is the vehicle's own record of where it released.

One campaign flight on real processes (a sitl at full speed in 5 m/s of wind, the seeded lossy
relay of protocol/relay.py dropping 10 % of the datagrams both ways, ``gcs fly``): the report's
release distance for every balcony must be the one the vehicle printed on its console (its own
release texts, protocol.vehicle_texts), and so must the verdict.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gcs.campaign.flight import run_flight
from gcs.campaign.matrix import Fault, FlightSpec
from gcs.logs.report import ReportConfig
from protocol.scenario import load_scenario
from protocol.vehicle_texts import ParcelReleasedText, parse, parse_console_line

from ..gcs.conftest import FIVE_BALCONIES


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize("seed", [21, 22])
def test_verdict_through_10_percent_loss_in_wind_is_the_vehicles_own_release(tmp_path, seed):
    spec = FlightSpec(index=1, scenario=str(Path(FIVE_BALCONIES).resolve()), seed=seed, wind_mps=5.0,
                      wind_from_deg=250.0, fault=Fault("lossy_link", drop=0.1, duplicate=0.0, reorder=0.0),
                      targets=5, candidates=1, flight_timeout_s=600.0)
    result = run_flight(spec.to_dict(), str(tmp_path))
    out = tmp_path / spec.name
    assert result["relay"]["down"]["dropped"] > 0 and result["relay"]["up"]["dropped"] > 0
    scenario = load_scenario(spec.scenario)
    # the vehicle's own record: its console (every STATUSTEXT it sent, before any loss)
    own = {}
    for line in (out / "sitl.log").read_text(encoding="utf-8").splitlines():
        said = parse_console_line(line)
        r = parse(said[2]) if said is not None else None
        if isinstance(r, ParcelReleasedText):
            own[r.count] = scenario.home.to_enu(r.lat_deg, r.lon_deg, r.alt_m)
    rep = json.loads((out / "report.json").read_text(encoding="utf-8"))
    legs = [leg for r in (rep.get("reports") or [rep]) for leg in r["legs"] if leg["delivery"]]
    assert len(own) == len(legs) == 5, (own, result)
    targets = {t.name: np.array(t.position_m, dtype=float) for t in scenario.targets}
    tolerance = ReportConfig().delivery_tolerance_m
    for k, leg in enumerate(legs, start=1):
        own_err = float(np.linalg.norm(own[k] - targets[leg["name"].split("->")[-1]]))
        assert leg["release_error_m"] == pytest.approx(own_err, abs=0.1), (leg, own_err)
        assert leg["delivered"] == (own_err <= tolerance)
    assert result["parcels_delivered"] == sum(leg["delivered"] for leg in legs)
