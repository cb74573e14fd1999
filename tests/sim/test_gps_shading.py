"""The city shades the GPS: constellation geometry, line of sight through buildings, lost fixes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from protocol.geodesy import GeoOrigin
from protocol.obstacles import ObstacleSet
from protocol.scenario import Bounds, BuildingMesh, GpsConfig, Scenario, Target, Truck
from sitl.gnss import ELEVATION_MASK_DEG, MIN_SATELLITES, CitySky, dops, satellite_directions_enu
from sitl.sensors import SensorSuite
from sitl.simulation import Simulation
from sitl.state import VehicleState

LAT, LON = 60.17, 24.94


def _block(name, lo, hi) -> BuildingMesh:
    m = trimesh.creation.box(np.subtract(hi, lo))
    m.apply_translation((np.add(lo, hi)) / 2)
    return BuildingMesh(name, np.asarray(m.vertices), np.asarray(m.faces, np.int32), True)


def _street(width_m: float, height_m: float) -> list[BuildingMesh]:
    """Two 300 m long walls along y, ``width_m`` apart, centred on x = 0."""
    w = width_m / 2
    return [_block("west", (-w - 20, -150, 0), (-w, 150, height_m)),
            _block("east", (w, -150, 0), (w + 20, 150, height_m))]


def _still(p) -> VehicleState:
    return VehicleState(0.0, np.asarray(p, float), np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(3),
                        np.zeros(4), np.array([0.0, 0.0, 9.80665]))


def test_constellation_open_sky_counts_and_dop_over_a_day():
    counts, hdops = [], []
    for t in range(0, 86_400, 900):
        d = satellite_directions_enu(LAT, LON, t)
        assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
        up = d[d[:, 2] >= math.sin(math.radians(ELEVATION_MASK_DEG))]
        counts.append(len(up))
        hdops.append(dops(up)[0])
    assert 7 <= min(counts) and max(counts) <= 14  # 30 GPS satellites, one constellation
    assert max(hdops) < 2.0 and np.median(hdops) < 1.1
    # the satellites move: the sky an hour later is another one
    assert not np.allclose(satellite_directions_enu(LAT, LON, 0), satellite_directions_enu(LAT, LON, 3600))


def test_dop_needs_four_and_grows_when_the_sky_narrows():
    d = satellite_directions_enu(LAT, LON, 0.0)
    up = d[d[:, 2] > 0.1]
    assert dops(up[:3])[0] == math.inf
    wide = dops(up)[0]
    narrow = dops(up[np.argsort(-up[:, 2])[:5]])[0]  # only the highest five: a canyon's sky
    assert narrow > wide


def test_a_street_canyon_hides_satellites_and_an_open_square_does_not():
    oset = ObstacleSet(_street(10.0, 25.0))
    sky = CitySky(oset, LAT, LON)
    street = sky.compute(np.array([0.0, 0.0, 2.0]), 0.0)
    square = sky.compute(np.array([300.0, 0.0, 2.0]), 0.0)
    assert square.in_view == square.above_mask >= 7
    assert street.above_mask == square.above_mask
    assert street.in_view < square.above_mask and street.hidden_fraction > 0.3
    # every satellite in view in the street is one whose line of sight leaves through the gap
    d = satellite_directions_enu(LAT, LON, 0.0)
    up = d[d[:, 2] >= math.sin(math.radians(ELEVATION_MASK_DEG))]
    gap = [u for u in up if abs(u[0]) * (25.0 - 2.0) / max(u[2], 1e-9) < 5.0]  # leaves between the roofs
    assert street.in_view == len(gap)


def test_receiver_loses_its_fix_in_a_slot_and_reports_a_worse_one_in_a_street():
    slot = SensorSuite(seed=2, sky=CitySky(ObstacleSet(_street(2.0, 60.0)), LAT, LON))
    street = SensorSuite(seed=2, sky=CitySky(ObstacleSet(_street(50.0, 15.0)), LAT, LON))  # a wide street
    open_ = SensorSuite(seed=2, sky=CitySky(ObstacleSet(_street(12.0, 25.0)), LAT, LON))
    out = {}
    places = (("slot", slot, (0, 0, 2)), ("street", street, (0, 0, 2)), ("open", open_, (400, 0, 2)))
    for name, s, p in places:
        fixes = []
        for k in range(600):
            fixes += [g for g in s.sample(_still(p), k * 0.1) if hasattr(g, "fix_type")]
        out[name] = fixes
    assert all(g.fix_type == 1 and g.satellites < MIN_SATELLITES for g in out["slot"][5:])
    assert all(np.isnan(g.position_m).all() for g in out["slot"][5:])
    o, st = out["open"][-1], out["street"][-1]
    assert o.fix_type == 3 and st.fix_type == 3
    assert st.satellites < o.satellites and st.eph_m > 2 * o.eph_m
    err = {k: np.sqrt(np.mean([np.sum((g.position_m[:2] - np.array(p)) ** 2) for g in out[k][10:]]))
           for k, p in (("street", (0, 0)), ("open", (400, 0)))}
    assert err["street"] > 2 * err["open"]


def _scenario(gps: GpsConfig) -> Scenario:
    return Scenario("s", GeoOrigin(LAT, LON), Truck((200.0, 0.0, 1.0)), (Target("G", (0.0, 0.0, 5.0)),),
                    tuple(_street(12.0, 25.0)), Bounds((-300, -300, 0), (300, 300, 100)), gps=gps)


@pytest.mark.parametrize("shaded", [True, False])
def test_simulation_builds_the_sky_when_the_scenario_asks(shaded):
    sim = Simulation(_scenario(GpsConfig(city_shading=shaded)), seed=1)
    assert (sim.sensors.sky is not None) == shaded
