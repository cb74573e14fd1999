"""``sitl bench``: the reference route's geometry, and a short real run that prints valid JSON."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from protocol.scenario import load_scenario
from protocol.wpl import read_wpl, write_wpl
from sitl.bench import DEFAULT_SCENARIO, REFERENCE_ROUTE, PlannedLines, mission

from .conftest import ROOT

pytestmark = pytest.mark.slow  # sitl bench flights

FIGURES = ("rtf", "rtf_cpu", "us_per_step", "flight_s", "hover_error_max_m", "hover_error_rms_m",
           "cruise_xtrack_max_m", "cruise_xtrack_rms_m", "estimator_error_rms_m", "estimator_error_max_m",
           "parcels", "landing_offset_m", "battery_remaining_pct")


@pytest.fixture(scope="module")
def manhattan():
    return load_scenario(DEFAULT_SCENARIO)


def test_reference_route_is_the_full_delivery_from_the_truck(manhattan):
    items = read_wpl(REFERENCE_ROUTE)
    lines = PlannedLines.from_items(items, manhattan.home)
    truck = np.array(manhattan.truck.position_m)
    assert len(lines.holds) == len(manhattan.targets) == 5
    # Each hold is at its balcony, in delivery order.
    for (_, p), target in zip(sorted(lines.holds.items()), manhattan.targets, strict=True):
        assert np.linalg.norm(p - np.array(target.position_m)) < 0.05
    assert np.linalg.norm(lines.points[0] - truck) < 0.05  # home: the pad
    assert np.linalg.norm(lines.points[-1] - truck) < 0.05  # NAV_LAND on the pad
    assert 9000 < lines.length_m() < 10500  # gcs plan: 9625 m


def test_cross_track_is_distance_from_the_lines_next_to_the_active_leg(manhattan):
    items = mission(manhattan)  # takeoff without a location: placed above the pad
    lines = PlannedLines.from_items(items, manhattan.home)
    truck = np.array(manhattan.truck.position_m)
    assert np.allclose(lines.points[1], truck + [0, 0, 10], atol=0.02)
    over, corner, delivery = lines.points[2:5]
    mid = (over + corner) / 2
    assert lines.cross_track_m(mid, 3) == pytest.approx(0.0, abs=1e-9)
    assert lines.cross_track_m(mid + [3.0, 0.0, 0.0], 3) == pytest.approx(3.0, abs=0.02)
    # Early into the next leg's corner: the previous leg counts.
    assert lines.cross_track_m(corner + [0.0, -2.0, 0.0], 4) == pytest.approx(0.0, abs=0.02)
    assert lines.holds == {4: pytest.approx(delivery)}


def test_a_mission_in_a_non_relative_frame_is_refused(manhattan):
    items = mission(manhattan)
    from dataclasses import replace

    from pymavlink.dialects.v20 import ardupilotmega as mavlink
    items[3] = replace(items[3], frame=mavlink.MAV_FRAME_GLOBAL_INT)
    with pytest.raises(ValueError, match="item 3"):
        PlannedLines.from_items(items, manhattan.home)


@pytest.mark.timeout(60)
def test_bad_mission_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.waypoints"
    bad.write_text("not a mission\n")
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "bench", "--mission", str(bad)],
                       cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "bad.waypoints" in r.stderr


@pytest.mark.timeout(90)
@pytest.mark.parametrize("how", ["route", "file"])
def test_short_run_prints_json_with_every_figure(tmp_path, manhattan, how):
    if how == "route":
        args = ["--route", "short"]
    else:  # the same route as a QGC WPL file: the --mission path
        f = tmp_path / "short.waypoints"
        write_wpl(f, mission(manhattan))
        args = ["--mission", str(f)]
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "bench", *args, "--runs", "1", "--json"],
                       cwd=ROOT, capture_output=True, text=True, timeout=80)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["valid_runs"] == 1 and out["landed_on_truck_all"] is True
    run = out["runs"][0]
    assert run["valid"] and run["problems"] == [] and run["parcels"] == 1 == run["parcels_planned"]
    for k in FIGURES:
        assert isinstance(out["median"][k], float | int) and math.isfinite(out["median"][k]), k
        assert out["median"][k] == run[k]
    # Loose sanity, not a performance target: it hovered and followed the lines.
    assert run["hover_error_max_m"] < 2.0 and run["cruise_xtrack_max_m"] < 3.0
    assert run["estimator_error_rms_m"] < 2.0
