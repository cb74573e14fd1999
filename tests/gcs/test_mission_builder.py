"""Mission builder: item layout, round trip through items, energy prediction and refusal."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.mission.builder import (
    EnergyBudgetError,
    MissionBuildError,
    MissionConfig,
    build_items,
    build_mission,
    check_energy,
    mission_from_items,
    usable_energy_wh,
)
from protocol.airframe import GRAVITY_MPS2
from protocol.flight_model import FlightModel

from .conftest import FakeRoute, straight_route


def test_items_follow_the_delivery_layout(manhattan):
    route = straight_route(manhattan, n_mid=2)
    items = build_items(manhattan, route, MissionConfig(hold_s=3.0, balcony_acceptance_m=0.4))
    cmds = [it.command for it in items]
    assert [it.seq for it in items] == list(range(len(items)))
    assert sum(it.current for it in items) == 1 and items[0].current == 1
    assert all(it.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT for it in items)
    assert cmds[1] == mavlink.MAV_CMD_NAV_TAKEOFF
    assert cmds[-1] == mavlink.MAV_CMD_NAV_LAND
    grippers = [i for i, c in enumerate(cmds) if c == mavlink.MAV_CMD_DO_GRIPPER]
    assert len(grippers) == len(manhattan.targets) == 5
    for g, target in zip(grippers, manhattan.targets, strict=True):
        stop = items[g - 1]
        assert stop.command == mavlink.MAV_CMD_NAV_WAYPOINT
        assert stop.param1 == 3.0 and stop.param2 == pytest.approx(0.4)
        p = manhattan.home.from_int(stop.x, stop.y, stop.z)
        assert np.linalg.norm(p - target.position_m) < 0.02
        assert items[g].param1 == 1 and items[g].param2 == mavlink.GRIPPER_ACTION_RELEASE
    truck = np.array(manhattan.truck.position_m)
    home = manhattan.home.from_int(items[0].x, items[0].y, items[0].z)
    assert np.linalg.norm(home - truck) < 0.02
    takeoff = manhattan.home.from_int(items[1].x, items[1].y, items[1].z)
    assert takeoff[2] == pytest.approx(truck[2] + manhattan.limits.takeoff_altitude_m)
    land = manhattan.home.from_int(items[-1].x, items[-1].y, items[-1].z)
    assert np.linalg.norm(land[:2] - truck[:2]) < 0.02
    # 2 midpoints per leg, 5 balconies + home + takeoff + return + land
    assert len(items) == 2 + 5 * (2 + 2) + 3 + 1


def test_items_parse_back_into_the_same_legs(manhattan):
    route = straight_route(manhattan, n_mid=3)
    mission, preds = build_mission(manhattan, route, check_budget=False)
    again = mission_from_items(mission.items, manhattan.home,
                               target_names={t.position_m: t.name for t in manhattan.targets})
    assert [leg.name for leg in again.legs] == ["S->G1", "G1->G2", "G2->G3", "G3->G4", "G4->G5", "G5->S"]
    assert len(again.delivery_legs) == 5 and not again.legs[-1].is_delivery
    for a, b in zip(again.legs, mission.legs, strict=True):
        assert np.allclose(a.polyline_m, b.polyline_m, atol=0.02)
        assert (a.first_seq, a.last_seq, a.gripper_seq) == (b.first_seq, b.last_seq, b.gripper_seq)
    # the leg polylines join up pad to pad
    poly = again.polyline_m
    assert np.linalg.norm(poly[0] - manhattan.truck.position_m) < 0.02
    assert np.linalg.norm(poly[-1] - manhattan.truck.position_m) < 0.02
    assert len(preds) == 6


def test_prediction_follows_the_documented_model(manhattan):
    from protocol.airframe import DRIVE_EFFICIENCY, rotor_shaft_power_w

    em = FlightModel()
    # hover: Table I rotors at m g, / drive efficiency + avionics, + I^2 R in the pack
    load = rotor_shaft_power_w(0.5 * GRAVITY_MPS2) / DRIVE_EFFICIENCY + 3.0
    i = load / 11.1
    assert em.hover_power_w() == pytest.approx(load + i * i * 0.06, rel=5e-3)
    assert em.hover_power_w() == pytest.approx(72.8, abs=1.0)  # 23.3 Wh in ~19 min (nominal Wh)
    poly = np.array([[0, 0, 0], [0, 0, 30], [100, 0, 50], [100, 0, 10]], float)
    t, e = em.predict(poly, ("takeoff", "path", "land"), cruise_speed_mps=10.0, hold_s=5.0)
    # + accelerating from the hover after the takeoff (v / 2a) + the stop before the landing (4 s)
    assert t == pytest.approx(30 / 2.5 + (100**2 + 20**2) ** 0.5 / 10.0 + 35 / 1.5 + 5 / 0.5 + 5.0
                              + 10.0 / (2 * 2.5) + 4.0)
    # a right-angle corner: fillet r = 0.4 / (1 - cos 45 deg) = 1.37 m, 2.0 m/s; braking to it and
    # accelerating again at 2.5 m/s^2 costs (10 - 2.0)^2 / (2.5 * 10) s over flying straight
    v_c = (3.0 * 0.4 / (1 - np.cos(np.pi / 4))) ** 0.5
    assert em.corner_time_s([0, 0, 50], [100, 0, 50], [100, 100, 50], 10.0) == pytest.approx(
        (10.0 - v_c) ** 2 / 25.0)
    assert em.corner_time_s([0, 0, 50], [100, 0, 50], [200, 0, 50], 10.0) == 0.0
    # a steep segment is limited by the vertical speeds
    assert em.segment_time_s([0, 0, 0], [10, 0, 100], "path", 10.0) == pytest.approx(100 / 2.5)
    assert em.segment_time_s([0, 0, 100], [10, 0, 0], "path", 10.0) == pytest.approx(100 / 1.5)
    # climbing costs at least m g v_z more shaft power (plus drag and pack heat); descending
    # gives some back
    up = em.power_w(0.5, (0.0, 0.0, 2.5)) - em.hover_power_w()
    climb_w = 0.5 * GRAVITY_MPS2 * 2.5 / DRIVE_EFFICIENCY
    assert climb_w < up < 1.35 * climb_w
    assert em.power_w(0.5, (0.0, 0.0, -1.5)) < em.hover_power_w()
    # parcels on board cost power (~ m^1.5); a headwind more than a tailwind
    assert em.hover_power_w(0.7) / em.hover_power_w(0.5) == pytest.approx(1.6, abs=0.1)
    windy = dataclasses.replace(em, wind_mps=(-5.0, 0.0, 0.0))
    assert windy.power_w(0.5, (10.0, 0.0, 0.0)) > windy.power_w(0.5, (-10.0, 0.0, 0.0))
    assert windy.hover_power_w() > em.hover_power_w()
    _, e_parcel = em.predict(poly, ("takeoff", "path", "land"), 10.0, 5.0, payload_kg=0.2)
    assert e_parcel > 1.4 * e


@pytest.mark.timeout(60)
def test_reference_delivery_splits_into_sorties_that_fit_the_stock_pack():
    """`gcs plan missions/manhattan.toml`: every sortie within the payload and the usable pack."""
    from gcs.mission.delivery_plan import CityOptions, PlanOptions, load_city, plan_delivery

    from .conftest import MANHATTAN

    scenario = load_city(CityOptions(str(MANHATTAN)))
    sorties = plan_delivery(scenario, PlanOptions())  # gcs plan's defaults: seed 1, 4 candidates
    assert [t.name for s in sorties for t in s.targets] == ["G1", "G2", "G3", "G4", "G5"]
    assert len(sorties) > 1  # 0.51 kg of parcels, 0.2 kg payload
    usable = usable_energy_wh(scenario)
    for s in sorties:
        names = [leg.name for leg in s.route.legs]
        assert names[0].startswith("S->") and names[-1].endswith("->S")
        assert s.payload_kg <= scenario.payload_limit_kg + 1e-9
        assert 0 < s.energy_wh <= usable, (s.index, s.energy_wh, usable)
        check_energy(list(s.predictions), scenario)
        # the mission declares its parcels: DO_GRIPPER param3
        assert s.mission.payload_kg == pytest.approx(s.payload_kg, abs=1e-6)


def test_mission_over_the_energy_budget_is_refused_with_the_excess(manhattan):
    from protocol.airframe import STOCK_PACK

    one = dataclasses.replace(manhattan, targets=manhattan.targets[:1])
    _, preds = build_mission(one, straight_route(one))
    total = sum(p.energy_wh for p in preds)
    small = dataclasses.replace(one, battery=dataclasses.replace(STOCK_PACK, capacity_mah=450.0))
    with pytest.raises(EnergyBudgetError) as e:
        build_mission(small, straight_route(small))
    msg = str(e.value)
    usable = small.battery.capacity_wh * 0.8
    assert f"exceeds the usable battery {usable:.1f} Wh" in msg
    assert f"by {total - usable:.1f} Wh" in msg


def test_parcels_over_the_payload_are_refused_naming_them(manhattan):
    from gcs.mission.builder import PayloadError

    with pytest.raises(PayloadError) as e:
        build_mission(manhattan, straight_route(manhattan))
    assert "parcels G1 G2 G3 G4 G5 weigh 0.510 kg together, over the payload limit 0.200 kg" in str(e.value)


def test_the_lighter_vehicle_flies_the_legs_after_each_release(manhattan):
    two = dataclasses.replace(manhattan, targets=manhattan.targets[:2])
    mission, preds = build_mission(two, straight_route(two))
    assert [p.payload_kg for p in preds] == pytest.approx([0.2, 0.08, 0.0], abs=1e-6)
    grippers = [it for it in mission.items if it.command == mavlink.MAV_CMD_DO_GRIPPER]
    assert [g.param3 for g in grippers] == pytest.approx([0.12, 0.08], abs=1e-6)


def test_route_not_ending_at_the_truck_is_refused(manhattan):
    route = straight_route(manhattan)
    with pytest.raises(MissionBuildError, match="not above the truck"):
        build_items(manhattan, FakeRoute(route.legs[:-1]))
    with pytest.raises(MissionBuildError, match="no legs"):
        build_items(manhattan, FakeRoute([]))
