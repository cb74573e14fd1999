"""Mission builder: item layout, round trip through items, energy prediction and refusal."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.mission_builder import (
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
    mission, preds = build_mission(manhattan, route)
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
    em = FlightModel()
    # hover: 4 rotors at w^2 = m g / (4 kF) rpm^2, shaft kM w^3 2pi/60, / 0.7 + 5 W avionics
    assert em.hover_power_w() == pytest.approx(85.66, abs=0.05)
    poly = np.array([[0, 0, 0], [0, 0, 30], [100, 0, 50], [100, 0, 10]], float)
    t, e = em.predict(poly, ("takeoff", "path", "land"), cruise_speed_mps=10.0, hold_s=5.0)
    assert t == pytest.approx(30 / 2.5 + (100**2 + 20**2) ** 0.5 / 10.0 + 35 / 1.5 + 5 / 0.5 + 5.0)
    # a steep segment is limited by the vertical speeds
    assert em.segment_time_s([0, 0, 0], [10, 0, 100], "path", 10.0) == pytest.approx(100 / 2.5)
    assert em.segment_time_s([0, 0, 100], [10, 0, 0], "path", 10.0) == pytest.approx(100 / 1.5)
    climb_wh = 0.5 * GRAVITY_MPS2 * 50 / 0.7 / 3600
    assert e == pytest.approx(em.hover_power_w() * t / 3600 + climb_wh)


@pytest.mark.timeout(30)
def test_reference_route_fits_the_battery():
    """The route `gcs plan missions/manhattan.toml` plans (default seed and candidates) keeps the reserve."""
    from gcs.cli import build_parser, plan_scenario

    from .conftest import MANHATTAN

    args = build_parser().parse_args(["plan", str(MANHATTAN)])
    scenario, route, mission, preds, seed = plan_scenario(args)
    assert [leg.name for leg in route.legs] == ["S->G1", "G1->G2", "G2->G3", "G3->G4", "G4->G5", "G5->S"]
    total = sum(p.energy_wh for p in preds)
    usable = usable_energy_wh(scenario.limits)
    margin = (f"seed {seed}: predicted {total:.2f} Wh of {usable:.1f} Wh usable, "
              f"margin {usable - total:.2f} Wh")
    try:
        check_energy(preds, scenario.limits)
    except EnergyBudgetError as e:
        pytest.fail(f"{e} ({margin})")
    assert 20.0 < total < usable, margin


def test_mission_over_the_energy_budget_is_refused_with_the_excess(manhattan):
    small = dataclasses.replace(manhattan, limits=dataclasses.replace(
        manhattan.limits, battery_capacity_wh=10.0, battery_reserve_pct=20.0))
    _, preds = build_mission(manhattan, straight_route(manhattan))
    total = sum(p.energy_wh for p in preds)
    with pytest.raises(EnergyBudgetError) as e:
        build_mission(small, straight_route(small))
    msg = str(e.value)
    assert "exceeds the usable battery 8.0 Wh" in msg
    assert f"by {total - 8.0:.1f} Wh" in msg


def test_route_not_ending_at_the_truck_is_refused(manhattan):
    route = straight_route(manhattan)
    with pytest.raises(MissionBuildError, match="not above the truck"):
        build_items(manhattan, FakeRoute(route.legs[:-1]))
    with pytest.raises(MissionBuildError, match="no legs"):
        build_items(manhattan, FakeRoute([]))
