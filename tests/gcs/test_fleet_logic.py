"""Fleet logic without processes: pads, the truck's column, deconfliction, assignment, separation.

The fleet scenario (missions/manhattan_fleet.toml) is planned for real (funnel RRT*, python-fcl);
the synthetic tracks are straight lines whose meeting points are known by construction.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from gcs.fleet.assignment import assign_sorties
from gcs.fleet.column import ColumnGate, ColumnSchedule, column_groups
from gcs.fleet.deconfliction import Candidate, DeconflictionError, first_conflict, resolve, volume
from gcs.fleet.pad_mission import holding_point_m, mission_for_pad
from gcs.fleet.planner import FleetPlanner, audit, replay_column
from gcs.fleet.routes import fleet_sorties
from gcs.fleet.rules import SeparationRules
from gcs.fleet.separation import Fix, SeparationMonitor, closest_approach_m
from gcs.fleet.track import Track, mission_track
from gcs.planning.collision_world import CollisionWorld
from protocol.flight_model import FlightModel
from protocol.scenario import Truck, load_scenario

ROOT = Path(__file__).resolve().parents[2]
FLEET = ROOT / "missions" / "manhattan_fleet.toml"
RULES = SeparationRules()


@pytest.fixture(scope="module")
def fleet():
    scenario = load_scenario(FLEET)
    return scenario, fleet_sorties(scenario, seed=1)


def _line(a, b, speed_mps=10.0, t0=0.0) -> Track:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return Track(np.array([t0, t0 + np.linalg.norm(b - a) / speed_mps]), np.vstack([a, b]))


# -- the column -------------------------------------------------------------

def test_close_pads_share_one_column_and_far_pads_have_their_own():
    close = Truck((0.0, 0.0, 2.0), pads_m=((0.0, 0.0), (0.0, 3.5), (0.0, 7.0)))
    assert column_groups(close, 10.0) == (0, 0, 0)
    far = Truck((0.0, 0.0, 2.0), pads_m=((0.0, 0.0), (0.0, 30.0), (0.0, 3.5)))
    assert column_groups(far, 10.0) == (0, 1, 0)


def test_a_booked_column_gives_the_next_free_slot_and_refuses_an_overlap():
    col = ColumnSchedule((0, 0, 1))
    col.book(0, 10.0, 20.0, vehicle=0, what="takeoff")
    assert col.earliest_s(1, 5.0, 10.0) == 30.0  # pad 1 shares pad 0's column
    assert col.earliest_s(1, 0.0, 10.0) == 0.0  # fits before
    assert col.earliest_s(2, 12.0, 10.0) == 12.0  # pad 2 has its own column
    with pytest.raises(ValueError, match="booked"):
        col.book(1, 25.0, 10.0, vehicle=1, what="landing")


def test_the_live_gate_serves_the_first_drone_and_frees_on_release():
    gate = ColumnGate((0, 0))
    assert gate.request(1, 0, "landing")
    assert not gate.request(2, 1, "takeoff") and gate.held_by(1) == (1, "landing")
    gate.release(1)
    assert gate.request(2, 1, "takeoff")


def test_the_live_gate_lands_before_it_lets_a_takeoff_in_and_lands_in_the_order_asked():
    gate = ColumnGate((0, 0, 0, 0))
    assert gate.request(1, 0, "takeoff")
    assert not gate.request(2, 1, "landing") and not gate.request(3, 2, "landing")  # in line: 2, 3
    gate.release(1)
    assert not gate.request(4, 3, "takeoff")  # a landing waits: no takeoff
    assert not gate.request(3, 2, "landing")  # not its turn yet
    assert gate.request(2, 1, "landing")
    assert not gate.request(4, 3, "landing", urgent=True)  # a failsafe return: next, ahead of 3
    gate.release(2)
    assert not gate.request(3, 2, "landing") and gate.request(4, 3, "landing")
    gate.release(4)
    assert gate.request(3, 2, "landing")
    gate.release(3)
    assert gate.request(1, 0, "takeoff")
    # two failsafe returns asking again and again keep their order; a drone still braking towards its
    # holding point (queue=False) does not keep a takeoff out
    assert not gate.request(2, 1, "landing", urgent=True) and not gate.request(3, 2, "landing", urgent=True)
    for _ in range(3):
        gate.request(3, 2, "landing", urgent=True)
        gate.request(2, 1, "landing", urgent=True)
    assert gate.waiting[0] == [2, 3]
    for v in (1, 2, 3):
        gate.release(v)
    assert gate.request(1, 0, "takeoff")
    assert not gate.request(4, 3, "landing", queue=False) and gate.waiting[0] == []
    gate.release(1)
    assert gate.request(2, 1, "takeoff")


def test_the_plan_books_nothing_the_live_gate_would_order_otherwise():
    col = ColumnSchedule((0, 0))
    col.book(0, 100.0, 20.0, vehicle=0, what="takeoff")
    col.book(1, 120.0, 30.0, vehicle=1, what="landing", requested_s=105.0)  # waited 15 s at its point
    assert col.out_of_order(0, "takeoff", 110.0, 110.0)  # the landing waits from 105: it goes first
    # a drone that reached its point at 102 lands after the one that came at 105: the gate says first
    assert col.out_of_order(0, "landing", 102.0, 150.0)
    assert not col.out_of_order(0, "landing", 108.0, 150.0)  # came later: after it, as the gate does
    # a takeoff starting while a landing waits (from 160, for a column booked until 170)
    col.book(0, 170.0, 20.0, vehicle=0, what="landing", requested_s=160.0)
    assert col.out_of_order(0, "takeoff", 165.0, 165.0)
    assert not col.out_of_order(0, "takeoff", 195.0, 195.0)


# -- pads and planned tracks ----------------------------------------------

def test_a_pad_mission_takes_off_from_its_pad_returns_via_its_holding_point_and_lands_on_it(fleet):
    scenario, sorties = fleet
    world = CollisionWorld.from_scenario(scenario)
    for pad in range(4):
        m = mission_for_pad(sorties[0].mission, scenario, pad, world)
        poly = m.polyline_m
        assert np.allclose(poly[0], scenario.truck.pad_position_m(pad), atol=0.01)
        assert np.allclose(poly[-1], scenario.truck.pad_position_m(pad), atol=0.01)
        hold = holding_point_m(scenario, pad)
        assert min(np.linalg.norm(poly - hold, axis=1)) < 0.05
        assert world.path_free(poly[1:-1].tolist())  # every segment between the climb and the landing
        assert [leg.name for leg in m.legs] == [leg.name for leg in sorties[0].mission.legs]


def test_a_mission_track_lasts_what_the_flight_model_predicts(fleet):
    scenario, sorties = fleet
    model = FlightModel.for_scenario(scenario)
    for s in sorties[:3]:
        track = mission_track(s.mission, model, scenario.limits.cruise_speed_mps)
        assert track.duration_s == pytest.approx(s.time_s, rel=1e-6)
        assert np.allclose(track.position_at(0.0), scenario.truck.position_m)


# -- strategic deconfliction ----------------------------------------------

def test_volumes_that_cross_at_the_same_time_meet_and_far_apart_in_time_do_not():
    a = _line((-200, 0, 50), (200, 0, 50))  # passes (0, 0, 50) at t = 20 s
    b = _line((0, -200, 50), (0, 200, 50))
    va, vb = volume(0, "a", a, 0.0, RULES), volume(1, "b", b, 0.0, RULES)
    c = first_conflict(va, vb, RULES)
    assert c is not None and c.vehicle == 1 and abs(c.t_s - 20.0) < 3.0
    # 40 s later the crossing drone is long gone, even with both clocks' uncertainty
    assert first_conflict(volume(0, "a", a, 40.0, RULES), vb, RULES) is None
    # 10 s later: inside the timing uncertainty (5 s each at release): still a conflict
    assert first_conflict(volume(0, "a", a, 10.0, RULES), vb, RULES) is not None


def test_resolve_waits_when_that_is_cheapest_and_climbs_when_that_is():
    filed = [volume(1, "b", _line((0, -200, 50), (0, 200, 50)), 0.0, RULES)]
    low = _line((-200, 0, 50), (200, 0, 50))
    high = _line((-200, 0, 80), (200, 0, 80))
    tracks = {"planned": low, "altitude +30 m": high}

    def file(c, release):
        return volume(0, c.strategy, tracks[c.strategy], release, RULES)

    dear = [Candidate("planned", 0.0, 0.0), Candidate("altitude +30 m", 500.0, 2.0)]
    r = resolve(dear, 0.0, filed, file, RULES)
    assert r.candidate.strategy == "planned" and r.delay_s > 0 and r.avoided
    assert r.strategy.startswith("waited")
    cheap = [Candidate("planned", 0.0, 0.0), Candidate("altitude +30 m", 4.0, 0.1)]
    r = resolve(cheap, 0.0, filed, file, RULES)
    assert r.candidate.strategy == "altitude +30 m" and r.delay_s == 0 and r.strategy == "altitude +30 m"
    free = resolve(cheap, 100.0, filed, file, RULES)
    assert free.strategy == "none needed" and free.release_s == 100.0


def test_a_sortie_that_can_never_be_released_is_an_error_naming_what_it_met():
    rules = dataclasses.replace(RULES, max_release_delay_s=30.0)
    forever = volume(1, "hover", Track(np.array([0.0, 5000.0]), np.array([[0, 0, 50.0], [0, 0, 50.0]])),
                     0.0, rules)
    line = _line((-100, 0, 50), (100, 0, 50))
    with pytest.raises(DeconflictionError, match="vehicle 1"):
        resolve([Candidate("planned", 0, 0)], 0.0, [forever],
                lambda c, t: volume(0, "a", line, t, rules), rules, what="drone 1 sortie 1")


# -- assignment -------------------------------------------------------------

def test_assignment_gives_every_sortie_once_in_delivery_order_and_balances_the_queues():
    sorties = [SimpleNamespace(index=i + 1, time_s=t)
               for i, t in enumerate([301, 423, 328, 153, 510, 463, 660, 384, 286, 590])]
    queues = assign_sorties(sorties, 4, [(0, 0)] * 4, pack_swap_s=60.0)
    assert sorted(s.index for q in queues for s in q) == list(range(1, 11))
    assert all([s.index for s in q] == sorted(s.index for s in q) for q in queues)
    loads = [sum(s.time_s + 60 for s in q) for q in queues]
    assert max(loads) <= 1200  # LPT alone: 1352 s
    with pytest.raises(ValueError, match="one drone per pad"):
        assign_sorties(sorties, 5, [(0, 0)] * 4)


# -- the fleet plan ---------------------------------------------------------

@pytest.mark.slow
def test_the_fleet_plan_books_the_column_once_at_a_time_and_keeps_its_volumes_apart(fleet):
    scenario, sorties = fleet
    planner = FleetPlanner(scenario)
    plan = planner.plan(sorties, 4)
    assert sorted(f.sortie.index for f in plan.flights) == [s.index for s in sorties]
    bookings = sorted((b for f in plan.flights for b in (f.takeoff, f.landing)), key=lambda b: b.start_s)
    for a, b in zip(bookings, bookings[1:], strict=False):  # one shared column: never two at once
        assert a.end_s <= b.start_s + 1e-6, (a, b)
    for f in plan.flights:  # a drone flies again only after its landing and the pack swap
        later = [g for g in plan.flights if g.vehicle == f.vehicle and g.release_s > f.release_s]
        assert all(g.release_s >= f.landed_s + scenario.truck.pack_swap_s - 1e-6 for g in later)
    vols = [f.resolution.volume for f in plan.flights]
    for i, v in enumerate(vols):
        for w in vols[:i]:
            if v.vehicle != w.vehicle:
                assert first_conflict(v, w, planner.rules) is None
    a = audit(plan, planner)
    assert a.losses_of_separation == 0 and a.collisions == 0
    assert a.min_separation_m >= planner.rules.min_separation_m
    lim = scenario.limits
    assert a.min_building_clearance_m >= lim.vehicle_radius_m + lim.safety_margin_m - 0.01
    one = FleetPlanner(scenario).plan(sorties, 1)
    assert plan.parcels == one.parcels == sum(len(s.targets) for s in sorties)
    assert plan.parcels_per_hour > 2.5 * one.parcels_per_hour


def test_a_returning_drone_holds_at_its_holding_point_while_the_column_is_booked(fleet):
    scenario, sorties = fleet
    planner = FleetPlanner(scenario)
    plan = planner.plan(sorties[:2], 2)
    first, second = sorted(plan.flights, key=lambda f: f.landing.start_s)
    # book the column across the second's planned landing and plan it again: it must hold
    col = ColumnSchedule(planner.groups)
    col.book(0, first.takeoff.start_s, first.takeoff.end_s - first.takeoff.start_s, 0, "takeoff")
    col.book(0, second.landing.start_s - 5.0, 60.0, 0, "landing")
    f = planner._release(second.vehicle, second.sortie, second.ready_s, col, [])
    assert f.hold_s > 0
    hold = holding_point_m(scenario, second.vehicle)
    at = f.track.position_at(f.landing.start_s - 1.0)
    assert np.linalg.norm(at - hold) < 0.5  # waiting at its own point, outside the column
    assert f.landing.start_s >= second.landing.start_s + 55.0 - 1e-6



def test_a_hold_that_would_eat_the_reserve_is_waited_out_on_the_pad(fleet):
    from gcs.mission.builder import usable_energy_wh

    scenario, sorties = fleet
    planner = FleetPlanner(scenario)
    plan = planner.plan(sorties[:2], 2)
    first, second = sorted(plan.flights, key=lambda f: f.landing.start_s)

    def column():
        col = ColumnSchedule(planner.groups)
        col.book(0, first.takeoff.start_s, first.takeoff.end_s - first.takeoff.start_s, 0, "takeoff")
        col.book(0, second.landing.start_s - 5.0, 60.0, 0, "landing")
        return col

    held = planner._release(second.vehicle, second.sortie, second.ready_s, column(), [])
    hover_wh_per_s = planner.model.hover_power_w() / 3600.0
    assert held.hold_s > 50.0  # with the pack as it is, the drone holds in the air
    assert held.energy_wh == pytest.approx(second.energy_wh + held.hold_s * hover_wh_per_s, rel=1e-6)
    # a pack with room for only 10 s of that hold: the release waits on the pad instead
    room_wh = second.energy_wh + 10.0 * hover_wh_per_s
    reserve = scenario.limits.battery_reserve_pct / 100.0
    mah = room_wh / (1.0 - reserve) / scenario.battery.nominal_voltage_v * 1000.0
    small = dataclasses.replace(scenario, battery=dataclasses.replace(scenario.battery, capacity_mah=mah))
    tight = FleetPlanner(small)
    assert usable_energy_wh(small) == pytest.approx(room_wh)
    f = tight._release(second.vehicle, second.sortie, second.ready_s, column(), [])
    assert f.hold_s <= 10.0 + 1e-6 and f.energy_wh <= usable_energy_wh(small) + 1e-9
    assert f.release_s > second.ready_s + 40.0  # the waiting moved to the pad

# -- tactical separation ----------------------------------------------------

def test_closest_approach_of_two_drones_head_on():
    a = Fix(1, 0.0, (0.0, 0.0, 50.0), (5.0, 0.0, 0.0))
    b = Fix(2, 0.0, (40.0, 3.0, 50.0), (-5.0, 0.0, 0.0))
    d, t = closest_approach_m(a, b, 10.0)
    assert d == pytest.approx(3.0) and t == pytest.approx(4.0)
    d, t = closest_approach_m(a, b, 2.0)  # beyond the look-ahead: only as close as in 2 s
    assert d == pytest.approx(math.hypot(20.0, 3.0)) and t == 2.0


def _fly_pair(mon, pa, va, pb, vb, rank, until_s=20.0, dt=0.2):
    """Two drones at constant velocity; a held one stands still (as a paused vehicle does)."""
    events, t = [], 0.0
    pa, va, pb, vb = (np.asarray(x, float) for x in (pa, va, pb, vb))
    while t < until_s:
        fixes = {1: Fix(1, t, tuple(pa), tuple(np.zeros(3) if 1 in mon.held else va)),
                 2: Fix(2, t, tuple(pb), tuple(np.zeros(3) if 2 in mon.held else vb))}
        events += mon.update(fixes, rank, t)
        pa = pa + (0 if 1 in mon.held else 1) * va * dt
        pb = pb + (0 if 2 in mon.held else 1) * vb * dt
        t += dt
    return events


def test_the_monitor_holds_the_lower_priority_drone_and_resumes_it_when_clear():
    mon = SeparationMonitor(RULES, min_hold_s=1.0)
    # crossing paths: drone 1 east along y = 0, drone 2 north along x = 40, both at (40, 0) at t = 4 s
    events = _fly_pair(mon, (0, 0, 50), (10, 0, 0), (40, -40, 50), (0, 10, 0), rank={1: 2.0, 2: 1.0})
    kinds = [(e.kind, e.vehicle, e.other) for e in events]
    assert ("hold", 2, 1) in kinds and ("resume", 2, 1) in kinds
    assert not any(e.kind == "hold" and e.vehicle == 1 for e in events)
    hold = next(e for e in events if e.kind == "hold")
    assert hold.predicted_m < RULES.min_separation_m <= hold.distance_m
    resume = next(e for e in events if e.kind == "resume")
    assert resume.t_s >= hold.t_s + 1.0
    assert resume.distance_m >= RULES.min_separation_m + RULES.resume_margin_m
    assert mon.losses == 0 and mon.least_m >= RULES.min_separation_m
    # without the monitor's hold they would have met
    assert closest_approach_m(Fix(1, 0, (0, 0, 50), (10, 0, 0)), Fix(2, 0, (40, -40, 50), (0, 10, 0)),
                              10.0)[0] < 1.0


def test_a_loss_of_separation_is_reported_with_both_drones_and_the_distance():
    mon = SeparationMonitor(RULES)
    # head-on on one line: holding one cannot separate them (the strategic volumes must), and the
    # monitor says so: one hold, then a loss with both vehicles and the distance
    events = _fly_pair(mon, (0, 0, 50), (10, 0, 0), (60, 2, 50), (-10, 0, 0), rank={1: 2.0, 2: 1.0},
                       until_s=8.0)
    loss = [e for e in events if e.kind == "loss"]
    assert len(loss) == 1 and (loss[0].vehicle, loss[0].other) == (2, 1)
    assert loss[0].distance_m < RULES.min_separation_m and mon.losses == 1


def test_pairs_both_in_the_column_or_on_the_ground_are_left_alone():
    mon = SeparationMonitor(RULES)
    fixes = {1: Fix(1, 0, (0, 0, 60), (0, 0, 1), in_column=True),
             2: Fix(2, 0, (0, 3, 60), (0, 0, -1), in_column=True),
             3: Fix(3, 0, (0, 1, 52), (0, 0, 0), airborne=False)}
    assert mon.update(fixes, {}, 0.0) == [] and not mon.held


# -- the live supervisor ----------------------------------------------------

def test_the_supervisor_pauses_a_drone_at_its_holding_point_while_another_lands_then_continues_it(fleet):
    from gcs.fleet.supervisor import DroneState, FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario)
    world = CollisionWorld.from_scenario(scenario)
    missions = {1: mission_for_pad(sorties[0].mission, scenario, 0, world),
                2: mission_for_pad(sorties[1].mission, scenario, 1, world)}
    assert sup.request_takeoff(1, 0) and not sup.request_takeoff(2, 1)  # one shared column
    sup.start_sortie(1, 0, missions[1], released_s=0.0)
    above = tuple(np.array(scenario.truck.pad_position_m(0)) + [0, 0, 10])
    out = (above[0] + 40.0, above[1], above[2] + 30.0)  # out of the column's protection zone
    sup.update({1: DroneState(10.0, out, (8.0, 0.0, 0.0), True, 0, 500.0)}, 10.0)
    assert sup.request_takeoff(2, 1)  # drone 1 left the zone: the column is free for drone 2
    sup.start_sortie(2, 1, missions[2], released_s=20.0)
    sup.update({2: DroneState(40.0, out, (8.0, 0.0, 0.0), True, 0, 500.0)}, 40.0)
    # drone 1 comes home first: it reaches its holding point and takes the column to land
    h1, h2 = holding_point_m(scenario, 0), holding_point_m(scenario, 1)
    last1, last2 = len(missions[1].legs) - 1, len(missions[2].legs) - 1
    to_go1 = sup.sortie(1).hold_to_go_m
    to_go2 = sup.sortie(2).hold_to_go_m
    cmds = sup.update({1: DroneState(300.0, tuple(h1), (0.0, 0.0, 0.0), True, last1, to_go1),
                       2: DroneState(300.0, (out[0] + 200, out[1], out[2]), (5.0, 0.0, 0.0), True, 0, 900.0)},
                      300.0)
    assert cmds == [] and sup.gate.held_by(0) == (1, "landing")
    # drone 2 arrives at its holding point while drone 1 is landing: paused there
    cmds = sup.update({1: DroneState(310.0, above, (0.0, 0.0, -1.5), True, last1, 8.0),
                       2: DroneState(310.0, tuple(h2), (2.0, 0.0, 0.0), True, last2, to_go2 + 3.0)}, 310.0)
    assert [(c.action, c.vehicle, c.reason, c.other) for c in cmds] == [("pause", 2, "column", 1)]
    assert cmds[0].distance_m == pytest.approx(float(np.linalg.norm(np.array(above) - h2)), abs=0.01)
    # drone 1 reports itself down and disarmed on its pad: the column is free, drone 2 goes on
    pad1 = tuple(scenario.truck.pad_position_m(0))
    cmds = sup.update({1: DroneState(325.0, pad1, (0.0, 0.0, 0.0), False, last1, 0.0),
                       2: DroneState(325.0, tuple(h2), (0.0, 0.0, 0.0), True, last2, to_go2 + 1.0)}, 325.0)
    assert sup.gate.held_by(1) == (2, "landing")  # freed by the telemetry, before the sortie's files
    sup.end_sortie(1)
    cmds += sup.update({2: DroneState(330.0, tuple(h2), (0.0, 0.0, 0.0), True, last2, to_go2 + 1.0)}, 330.0)
    assert [(c.action, c.vehicle, c.reason) for c in cmds] == [("continue", 2, "column")]
    assert sup.gate.held_by(1) == (2, "landing")


def test_a_drone_lost_in_flight_keeps_its_column_until_it_should_be_down(fleet):
    from gcs.fleet.supervisor import FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario)
    m = mission_for_pad(sorties[0].mission, scenario, 0)
    assert sup.request_takeoff(1, 0)
    sup.start_sortie(1, 0, m, released_s=0.0)
    sup.link_lost(1, 0, until_s=500.0)  # it flies home on its own failsafe and lands on pad 0
    assert sup.gate.held_by(2) == (1, "landing") and not sup.request_takeoff(2, 2)
    sup.update({}, 499.0)
    assert not sup.request_takeoff(2, 2)
    sup.update({}, 500.0)
    assert sup.request_takeoff(2, 2)


def test_a_ground_station_that_looks_less_often_than_planned_predicts_further_ahead(fleet):
    """Under load the supervisor's looks come further apart than its 5 Hz: it measures the gap and
    holds a look earlier, where the planned look-ahead would have seen the crossing too late."""
    from gcs.fleet.supervisor import MAX_LOOK_STRETCH, DroneState, FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario, status_period_s=1.0)
    for v in (1, 2):
        m = mission_for_pad(sorties[v - 1].mission, scenario, v - 1)
        sup.start_sortie(v, v - 1, m, released_s=float(v))
    # crossing far from the truck, both at 10 m/s, at the same point at t = 13 s
    meet = np.array([300.0, 300.0, 80.0])
    va, vb = np.array([10.0, 0.0, 0.0]), np.array([0.0, 10.0, 0.0])
    pauses = []
    for t in (0.0, 5.0, 10.0):
        pa, pb = meet + va * (t - 13.0), meet + vb * (t - 13.0)
        cmds = sup.update({1: DroneState(t, tuple(pa), tuple(va), True, 0, 900.0),
                           2: DroneState(t, tuple(pb), tuple(vb), True, 0, 900.0)}, t)
        pauses += [(c.t_s, c.vehicle) for c in cmds if c.action == "pause"]
    assert sup.look_period_s == 5.0
    assert pauses[0] == (5.0, 2)  # drone 2 (released later) held 8 s before the crossing
    # the planned 6 s look-ahead would not have seen it at t = 5 s, only 3 s before (braking takes 4 s)
    at5 = (Fix(1, 5, tuple(meet - 8 * va), tuple(va)), Fix(2, 5, tuple(meet - 8 * vb), tuple(vb)))
    assert closest_approach_m(*at5, RULES.lookahead_s)[0] > RULES.min_separation_m
    # a stall counts only up to MAX_LOOK_STRETCH periods
    sup.update({}, 200.0)
    assert sup.look_period_s == MAX_LOOK_STRETCH * 1.0


def test_near_the_truck_only_anchored_drones_are_left_to_the_column(fleet):
    """Two drones moving through the column's protection zone (one from its holding point into the
    column, one to its own holding point) are deconflicted like any pair: a flight of an earlier
    build passed 6.6 m apart there. Two drones holding at their points, or one holding while the
    other is in the column, are the truck's geometry's job (15 m apart by construction), and two in
    the one column the booking's."""
    scenario, _ = fleet
    planner = FleetPlanner(scenario)
    h = [holding_point_m(scenario, i) for i in range(3)]
    pad = np.asarray(scenario.truck.pad_position_m(2), float)
    above = pad + [0.0, 0.0, scenario.limits.takeoff_altitude_m]
    # drone 3 leaves its holding point for the column while drone 2 arrives at its own across that path
    mid = 0.5 * (h[2] + above)
    leave = _line(h[2], above, speed_mps=3.0)
    start = mid + 0.5 * (mid - h[1])  # drone 2 passes mid when drone 3 does
    arrive = _line(start, h[1], speed_mps=3.0,
                   t0=leave.duration_s / 2.0 - float(np.linalg.norm(start - mid)) / 3.0)
    assert planner.in_column(1)(mid) and planner.in_column(2)(mid)  # inside both protection zones
    assert not planner.anchored(1)(mid) and not planner.anchored(2)(mid)
    va = volume(2, "drone 3 landing", leave, 0.0, planner.rules, planner.anchored(2))
    vb = volume(1, "drone 2 arriving", arrive, 0.0, planner.rules, planner.anchored(1))
    assert first_conflict(va, vb, planner.rules) is not None
    # both anchored (in the one column above their pads 3.5 m apart): the booking's job, not a conflict
    above_2 = np.asarray(scenario.truck.pad_position_m(1), float) + [0.0, 0.0, 5.0]
    in_3 = Track(np.array([0.0, 60.0]), np.vstack([above, above]))
    in_2 = Track(np.array([0.0, 60.0]), np.vstack([above_2, above_2]))
    assert np.linalg.norm(above - above_2) < planner.rules.min_separation_m
    va = volume(2, "a", in_3, 0.0, planner.rules, planner.anchored(2))
    vb = volume(1, "b", in_2, 0.0, planner.rules, planner.anchored(1))
    assert first_conflict(va, vb, planner.rules) is None
    # a drone holding at its point is anchored too
    assert planner.anchored(1)(h[1]) and not planner.anchored(1)(h[1] + [0.0, 3.0, 0.0])


def test_two_drones_in_their_column_bookings_are_left_to_the_live_column(fleet):
    """One climbing out through the protection zone (its takeoff booking), one leaving its holding
    point for the column (its landing booking): the ground station gives the column to one at a time,
    so the two are never flown at once, however late either is. Without the booking (a drone flying to
    its holding point) the same pair is a conflict."""
    scenario, _ = fleet
    planner = FleetPlanner(scenario)
    top = scenario.limits.takeoff_altitude_m
    pad3 = np.asarray(scenario.truck.pad_position_m(2), float)
    out = _line(pad3 + [0.0, 0.0, top], pad3 + [20.0, 0.0, top], speed_mps=4.0)  # leaving east
    h2 = holding_point_m(scenario, 1)
    pad2_top = np.asarray(scenario.truck.pad_position_m(1), float) + [0.0, 0.0, top]
    leave = _line(h2, pad2_top, speed_mps=4.0)
    assert min(np.linalg.norm(p - q) for p in out.sampled(0.5)[1] for q in leave.sampled(0.5)[1]) \
        < planner.rules.strategic_distance_m
    va = volume(2, "drone 3 takeoff", out, 0.0, planner.rules, planner.anchored(2), [(0.0, out.duration_s)])
    vb = volume(1, "drone 2 landing", leave, 0.0, planner.rules, planner.anchored(1),
                [(0.0, leave.duration_s)])
    assert first_conflict(va, vb, planner.rules) is None
    unbooked = volume(1, "drone 2 arriving", leave, 0.0, planner.rules, planner.anchored(1))
    assert first_conflict(va, unbooked, planner.rules) is not None


@pytest.mark.slow
def test_the_audit_replays_the_plan_with_the_column_given_live(fleet):
    """Unperturbed, the replay is the plan; released early or late and flown slower or faster, a
    takeoff waits on its pad and a returning drone at its holding point while another holds the
    column, so no two column uses overlap and each drone's next sortie follows its landing and swap."""
    scenario, sorties = fleet
    planner = FleetPlanner(scenario)
    plan = planner.plan(sorties[:6], 4)
    for f, r in zip(plan.flights, replay_column(plan), strict=True):
        assert np.allclose(r.track.times_s, f.track.times_s)
        assert np.allclose(r.track.points_m, f.track.points_m)
    rng = np.random.default_rng(3)
    n = len(plan.flights)
    waited = 0
    for _ in range(10):
        shift = rng.uniform(-60.0, 60.0, n)  # far beyond the volumes' 5 s: the column must sort it out
        scale = 1.0 + rng.uniform(-0.1, 0.1, n)
        flown = replay_column(plan, scale, shift)
        uses = sorted(u for r in flown for u in (r.takeoff, r.landing) if u[1] > u[0])
        for a, b in zip(uses, uses[1:], strict=False):
            assert a[1] <= b[0] + 1e-6, (a, b)
        for k, (f, r) in enumerate(zip(plan.flights, flown, strict=True)):
            assert r.track.times_s[0] >= f.release_s + shift[k] - 1e-6
            waited += r.track.times_s[0] > f.release_s + shift[k] + 1e-6 or r.hold_s > 0
            later = [j for j, g in enumerate(plan.flights)
                     if g.vehicle == f.vehicle and g.release_s > f.release_s]
            down = r.track.times_s[-1] + plan.pack_swap_s
            assert all(flown[j].track.times_s[0] >= down - 1e-6 for j in later)
    assert waited  # the column did sort some out


def test_the_supervisor_watches_drones_in_the_protection_zone_outside_the_column(fleet):
    from gcs.fleet.supervisor import DroneState, FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario)
    for v in (1, 2):
        m = mission_for_pad(sorties[v - 1].mission, scenario, v - 1)
        sup.start_sortie(v, v - 1, m, released_s=float(v))
    # 12 m beside the column, 6 m apart: both in the column's protection zone, neither in the column
    h2 = np.asarray(scenario.truck.pad_position_m(0), float) + [12.0, 0.0, 10.0]
    p1 = h2 + [0.0, 6.0, 0.0]
    assert sup.in_column(1, p1) and sup.in_column(2, h2)
    assert not sup.in_column_cylinder(1, p1) and not sup.in_column_cylinder(2, h2)
    sup.update({1: DroneState(10.0, tuple(p1), (0.0, 0.0, 0.0), True, 0, 900.0),
                2: DroneState(10.0, tuple(h2), (0.0, 0.0, 0.0), True, 0, 900.0)}, 10.0)
    losses = [e for e in sup.monitor.events if e.kind == "loss"]
    assert len(losses) == 1 and losses[0].distance_m == pytest.approx(6.0, abs=0.01)
    assert sup.monitor.least_m == pytest.approx(6.0, abs=0.01)


def test_a_drone_flying_at_one_standing_at_its_holding_point_is_the_one_held():
    """The lower-priority drone stands (held at its holding point for the column); the other flies
    straight at it. Holding the standing one changes nothing: the flying one is stopped (a campaign
    flight of an earlier build passed 2.9 m from a drone holding at its point)."""
    mon = SeparationMonitor(RULES, min_hold_s=1.0)
    events = _fly_pair(mon, (0, 0, 70), (10, 0, 0), (60, 1, 70), (0, 0, 0), rank={1: 2.0, 2: 1.0},
                       until_s=10.0)
    holds = [(e.vehicle, e.other) for e in events if e.kind == "hold"]
    assert holds and holds[0] == (1, 2)
    assert mon.losses == 0 and mon.least_m >= RULES.min_separation_m


def test_a_drone_returning_on_its_failsafe_is_never_the_one_held():
    """A drone in RTL refuses a pause (ArduCopter: "Failed to pause in RTL"): the other drone of the
    pair is held, whatever the priority (a campaign flight's low-battery return came 6.9 m close)."""
    mon = SeparationMonitor(RULES, min_hold_s=1.0)
    events, t = [], 0.0
    pa, va = np.array([0.0, 0.0, 50.0]), np.array([10.0, 0.0, 0.0])  # returning in RTL, low priority
    pb, vb = np.array([40.0, -40.0, 50.0]), np.array([0.0, 10.0, 0.0])
    while t < 20.0:
        fixes = {1: Fix(1, t, tuple(pa), tuple(va), holdable=False),
                 2: Fix(2, t, tuple(pb), tuple(np.zeros(3) if 2 in mon.held else vb))}
        events += mon.update(fixes, {1: 1.0, 2: 2.0}, t)
        pa = pa + va * 0.2
        pb = pb + (0 if 2 in mon.held else 1) * vb * 0.2
        t += 0.2
    holds = [(e.vehicle, e.other) for e in events if e.kind == "hold"]
    assert holds and all(h == (2, 1) for h in holds)
    assert mon.losses == 0 and mon.least_m >= RULES.min_separation_m


def test_a_drone_returning_on_its_failsafe_claims_its_column_and_keeps_takeoffs_out(fleet):
    """A low-battery RTL comes home off the plan: the column is its own once free, so a drone due to
    take off waits (a campaign flight's takeoff met an RTL coming in, 6.2 m)."""
    from gcs.fleet.supervisor import DroneState, FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario)
    m = mission_for_pad(sorties[0].mission, scenario, 0)
    assert sup.request_takeoff(1, 0)
    sup.start_sortie(1, 0, m, released_s=0.0)
    far = (float(scenario.truck.position_m[0]) + 300.0, float(scenario.truck.position_m[1]), 80.0)
    sup.update({1: DroneState(20.0, far, (8.0, 0.0, 0.0), True, 1, 900.0)}, 20.0)  # out: column free
    assert sup.gate.held_by(0) is None
    sup.update({1: DroneState(60.0, far, (-8.0, 0.0, 0.0), True, 1, 900.0, mode="RTL")}, 60.0)
    assert sup.gate.held_by(0) == (1, "landing") and not sup.request_takeoff(2, 1)
    pad = tuple(scenario.truck.pad_position_m(0))
    sup.update({1: DroneState(120.0, pad, (0.0, 0.0, 0.0), False, 1, 0.0, mode="RTL")}, 120.0)
    assert sup.request_takeoff(2, 1)  # down and disarmed: the column is free again


def test_a_stopped_drone_in_the_way_of_a_failsafe_return_climbs_out_of_it_and_back_to_its_mission(fleet):
    """Drone 1 comes home in SMART_RTL straight over where drone 2 waits, paused before its holding
    point for the column drone 1 has claimed. Stopping changes nothing for either (drone 1 refuses a
    pause): drone 2 is sent straight up out of the way (DO_REPOSITION), and back to AUTO (paused
    again there: the column is still taken) once drone 1 is past (two campaign flights of an earlier
    build: a SmartRTL passed 9.96 m and 9.51 m from a drone waiting at its holding point)."""
    from gcs.fleet.give_way import distance_to_way_m, way_home
    from gcs.fleet.supervisor import DroneState, FleetSupervisor

    scenario, sorties = fleet
    world = CollisionWorld.from_scenario(scenario)
    sup = FleetSupervisor(scenario, segment_free=world.segment_free)
    for v in (1, 2):
        m = mission_for_pad(sorties[v - 1].mission, scenario, v - 1)
        sup.start_sortie(v, v - 1, m, released_s=float(v))
        sup.sortie(v).phase = "cruise"
    last = sup.sortie(2).last_leg
    h2 = holding_point_m(scenario, 1)
    pad1 = np.asarray(scenario.truck.pad_position_m(0), float)
    top = sup.column_top_m
    toward = (pad1 + [0.0, 0.0, top - pad1[2]]) - h2
    toward /= np.linalg.norm(toward)
    start = h2 - 150.0 * toward  # drone 1 flies home along the line through drone 2's stand point
    v1 = tuple(8.0 * toward)
    stand = tuple(h2)
    to_go = sup.sortie(2).hold_to_go_m

    def states(t, p1, mode2="AUTO"):
        return {1: DroneState(t, tuple(p1), v1, True, 1, 900.0, mode="SMART_RTL"),
                2: DroneState(t, stand, (0.0, 0.0, 0.0), True, last, to_go, mode=mode2)}

    cmds = sup.update(states(11.0, start + 8.0 * toward), 11.0)
    assert sup.gate.held_by(0) == (1, "landing")
    (c,) = cmds  # it would be paused for the column: it gives way instead, in the same look
    assert (c.action, c.vehicle, c.reason, c.other) == ("reposition", 2, "give way", 1)
    target = np.asarray(c.target_m)
    assert np.allclose(target[:2], h2[:2]) and target[2] > h2[2]  # straight up
    clear = sup.rules.min_separation_m + sup.rules.resume_margin_m
    assert distance_to_way_m(target, way_home(start + 8.0 * toward, v1, pad1, top)) >= clear
    assert world.segment_free(h2, target)
    # while it climbs (GUIDED) nothing else is sent to it, however the column stands
    assert sup.update(states(12.0, start + 16.0 * toward, mode2="GUIDED"), 12.0) == []
    # drone 1 past it, over the column: back to AUTO, paused again there for the column
    over = pad1 + [0.0, 0.0, top - pad1[2] + 5.0]
    cmds = sup.update({1: DroneState(40.0, tuple(over), (0.0, 0.0, -1.0), True, 1, 900.0, mode="SMART_RTL"),
                       2: DroneState(40.0, tuple(target), (0.0, 0.0, 0.0), True, last, to_go, mode="GUIDED")},
                      40.0)
    assert [(c.action, c.vehicle) for c in cmds] == [("auto", 2), ("pause", 2)]
    assert not sup.giving_way
    # the mode change lost: still GUIDED three looks later -> sent again (and paused again)
    still = {1: DroneState(60.0, tuple(pad1), (0.0, 0.0, 0.0), True, 1, 900.0, mode="SMART_RTL"),
             2: DroneState(60.0, tuple(target), (0.0, 0.0, 0.0), True, last, to_go, mode="GUIDED")}
    assert [(c.action, c.vehicle) for c in sup.update(still, 60.0)] == [("auto", 2), ("pause", 2)]


def test_a_drone_giving_way_gives_the_column_back_and_is_left_to_its_own_failsafe(fleet):
    """A drone granted its landing that is stopped outside the column and then gives way cannot land
    from up there: the column goes to the drone on its failsafe. If its own failsafe (RTL) takes it
    while it gives way, it is not put back into AUTO."""
    from gcs.fleet.supervisor import DroneState, FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario)
    for v in (1, 2):
        m = mission_for_pad(sorties[v - 1].mission, scenario, v - 1)
        sup.start_sortie(v, v - 1, m, released_s=float(v))
    assert sup.gate.request(2, 1, "landing")
    sup.sortie(2).phase = "landing"
    sup.sortie(2).paused = True  # held for separation outside the column
    h2 = holding_point_m(scenario, 1)
    pad1 = np.asarray(scenario.truck.pad_position_m(0), float)
    toward = pad1 + [0.0, 0.0, sup.column_top_m - pad1[2]] - h2
    toward /= np.linalg.norm(toward)
    p1 = h2 - 100.0 * toward
    last = sup.sortie(2).last_leg
    cmds = sup.update({1: DroneState(10.0, tuple(p1), tuple(8.0 * toward), True, 1, 900.0, mode="RTL"),
                       2: DroneState(10.0, tuple(h2), (0.0, 0.0, 0.0), True, last, 40.0)}, 10.0)
    assert ("reposition", 2) in [(c.action, c.vehicle) for c in cmds]
    assert sup.gate.held_by(0) is None  # given back ...
    p1 = p1 + 8.0 * toward
    sup.update({1: DroneState(11.0, tuple(p1), tuple(8.0 * toward), True, 1, 900.0, mode="RTL"),
                2: DroneState(11.0, tuple(h2 + [0, 0, 3.0]), (0.0, 0.0, 2.0), True, last, 40.0,
                              mode="GUIDED")},
               11.0)
    assert sup.gate.held_by(0) == (1, "landing")  # ... and taken by the failsafe return
    # its own battery failsafe while it climbs: RTL; the way clears; nothing is sent to it
    gone = {1: DroneState(60.0, tuple(pad1), (0.0, 0.0, 0.0), False, 1, 0.0, mode="RTL"),
            2: DroneState(60.0, tuple(h2 + [0, 0, 20.0]), (0.0, 0.0, 0.0), True, last, 40.0, mode="RTL")}
    assert [c for c in sup.update(gone, 60.0) if c.vehicle == 2 and c.action in ("auto", "continue")] == []
    assert not sup.giving_way


def test_a_drone_giving_way_while_it_climbs_out_keeps_its_takeoff_and_gives_it_back_out_of_the_zone(fleet):
    """Stopped while climbing out (the failsafe return cannot be), it gives way; its column is still
    its takeoff's, given back once it is out of the zone as for any takeoff, never kept as a landing."""
    from gcs.fleet.supervisor import DroneState, FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario)
    for v in (1, 2):
        m = mission_for_pad(sorties[v - 1].mission, scenario, v - 1)
        sup.start_sortie(v, v - 1, m, released_s=float(v))
    sup.sortie(1).phase = "cruise"
    assert sup.request_takeoff(2, 1)
    sup.sortie(2).paused = True  # held for separation, 8 m out of the column, in its zone
    pad2 = np.asarray(scenario.truck.pad_position_m(1), float)
    p2 = pad2 + [8.0, 0.0, sup.column_top_m - pad2[2]]
    p1 = p2 + [120.0, 0.0, 0.0]
    v1 = (-8.0, 0.0, 0.0)
    cmds = sup.update({1: DroneState(10.0, tuple(p1), v1, True, 1, 900.0, mode="SMART_RTL"),
                       2: DroneState(10.0, tuple(p2), (0.0, 0.0, 0.0), True, 1, 900.0)}, 10.0)
    assert ("reposition", 2) in [(c.action, c.vehicle) for c in cmds]
    assert sup.gate.held_by(1) == (2, "takeoff") and sup.sortie(2).phase == "takeoff"
    # the return down on its pad: back to AUTO, and well above the zone the takeoff's column is given back
    high = p2 + [0.0, 0.0, 30.0]
    pad1 = tuple(scenario.truck.pad_position_m(0))
    sup.update({1: DroneState(60.0, pad1, (0.0, 0.0, 0.0), False, 1, 0.0, mode="LAND"),
                2: DroneState(60.0, tuple(high), (0.0, 0.0, 0.0), True, 1, 900.0, mode="GUIDED")}, 60.0)
    assert not sup.giving_way
    sup.update({1: DroneState(61.0, pad1, (0.0, 0.0, 0.0), False, 1, 0.0, mode="LAND"),
                2: DroneState(61.0, tuple(high), (0.0, 0.0, 0.0), True, 1, 900.0)}, 61.0)
    assert sup.sortie(2).phase == "cruise" and sup.gate.held_by(1) is None


def test_a_vehicle_lost_in_the_air_gets_the_column_after_the_drone_in_it_and_before_the_line(fleet):
    from gcs.fleet.supervisor import FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario)
    assert sup.gate.request(2, 1, "landing")  # drone 2 is landing
    assert not sup.gate.request(3, 2, "landing")  # drone 3 waits at its point
    sup.link_lost(1, 0, until_s=500.0)
    assert sup.gate.held_by(0) == (2, "landing")  # not taken from the drone in it
    sup.gate.release(2)
    sup.update({}, 20.0)
    assert sup.gate.held_by(0) == (1, "landing") and not sup.gate.request(3, 2, "landing")
    sup.update({}, 501.0)  # its margin is over
    assert sup.gate.request(3, 2, "landing")


def test_the_way_home_of_a_landing_drone_is_straight_down_and_a_give_way_climb_stops_under_a_roof():
    from gcs.fleet.give_way import distance_to_way_m, give_way_point, way_home

    pad = (0.0, 0.0, 50.0)
    rtl = way_home((100.0, 0.0, 80.0), (0.0, 0.0, 0.0), pad, 60.0)
    land = way_home((100.0, 0.0, 80.0), (0.0, 0.0, 0.0), pad, 60.0, landing_here=True)
    halfway = (50.0, 0.0, 80.0)
    assert distance_to_way_m(halfway, rtl) < 1.0 and distance_to_way_m(halfway, land) == pytest.approx(50.0)
    # standing 5 m under the RTL's line: the lowest climb 15 m clear of it
    stand = np.array([50.0, 0.0, 75.0])
    q = give_way_point(stand, rtl, 15.0)
    assert q is not None and np.allclose(q, stand + [0.0, 0.0, 20.0])
    # a roof 17 m above: no climb reaches 15 m clear; the best reachable one (15 m up, 10 m off) is taken
    roofed = give_way_point(stand, rtl, 15.0, segment_free=lambda a, b: b[2] - stand[2] < 17.0)
    assert roofed is not None and np.allclose(roofed, stand + [0.0, 0.0, 15.0])
    # under a roof 12 m above nothing reachable is farther from the way than where it stands
    assert give_way_point(stand, rtl, 15.0, segment_free=lambda a, b: b[2] - stand[2] < 12.0) is None
    assert give_way_point(stand, rtl, 15.0, segment_free=lambda a, b: False) is None


def test_a_drone_granted_the_column_waits_while_a_stopped_drone_stands_in_its_way_which_climbs_out(fleet):
    """Drone 1 was stopped for the column a braking distance before its own holding point, which put
    it beside drone 3's holding point; drone 3, granted the column, would fly from there into it (a
    campaign flight, lossy link on drone 1: 2.4 m). Drone 3 is kept back, drone 1 climbs out of its
    way, then drone 3 goes, and drone 1 returns to its mission once drone 3 is past."""
    from gcs.fleet.supervisor import DroneState, FleetSupervisor

    scenario, sorties = fleet
    world = CollisionWorld.from_scenario(scenario)
    sup = FleetSupervisor(scenario, segment_free=world.segment_free)
    for v in (1, 2, 3):
        m = mission_for_pad(sorties[v - 1].mission, scenario, v - 1)
        sup.start_sortie(v, v - 1, m, released_s=float(v))
    assert sup.request_takeoff(2, 1)  # drone 2 takes off: the column is its
    h3 = holding_point_m(scenario, 2)
    stand3 = h3 + [9.0, 0.0, 5.0]
    stand1 = h3 + [-1.5, 0.3, 1.8]
    pad2 = np.asarray(scenario.truck.pad_position_m(1), float)
    in_col = tuple(pad2 + [0.0, 0.0, 5.0])

    def st(t, p1, p2, p3, mode1="AUTO", v2=(0.0, 0.0, 2.0)):
        return {1: DroneState(t, tuple(p1), (0.0, 0.0, 0.0), True, sup.sortie(1).last_leg,
                              sup.sortie(1).hold_to_go_m + 25.0, mode=mode1),
                2: DroneState(t, tuple(p2), v2, True, 0, 900.0),
                3: DroneState(t, tuple(stand3), (0.0, 0.0, 0.0), True, sup.sortie(3).last_leg,
                              sup.sortie(3).hold_to_go_m + 9.0)}

    sup.sortie(3).phase = "home"
    sup.sortie(1).phase = "cruise"
    far1 = stand1 + [0.0, -200.0, 0.0]
    cmds = sup.update(st(8.0, far1, in_col, stand3), 8.0)
    assert [(c.action, c.vehicle) for c in cmds] == [("pause", 3)]  # waits for the column, first in line
    sup.sortie(1).phase = "home"
    cmds = sup.update(st(10.0, stand1, in_col, stand3), 10.0)
    assert [(c.action, c.vehicle) for c in cmds] == [("pause", 1)]  # second in line
    # drone 2 out of the zone: the column is drone 3's (it came first), but drone 1 is in its way
    out = pad2 + [0.0, 0.0, 60.0]
    cmds = sup.update(st(12.0, stand1, out, stand3), 12.0)
    assert sup.gate.held_by(2) == (3, "landing")
    acts = [(c.action, c.vehicle, c.reason) for c in cmds]
    assert ("reposition", 1, "give way") in acts and not any(a[:2] == ("continue", 3) for a in acts)
    target = np.asarray(next(c.target_m for c in cmds if c.action == "reposition"))
    # drone 1 up at its give-way point: drone 3 goes
    cmds = sup.update(st(16.0, target, out, stand3, mode1="GUIDED"), 16.0)
    assert ("continue", 3) in [(c.action, c.vehicle) for c in cmds]
    # drone 3 past its holding point, over its pad: drone 1 goes back to its mission (and waits there)
    above3 = np.asarray(scenario.truck.pad_position_m(2), float) + [0.0, 0.0, 8.0]
    states = st(30.0, target, out, stand3, mode1="GUIDED")
    states[3] = DroneState(30.0, tuple(above3), (0.0, 0.0, -1.0), True, sup.sortie(3).last_leg, 8.0)
    cmds = sup.update(states, 30.0)
    assert [(c.action, c.vehicle) for c in cmds] == [("auto", 1), ("pause", 1)]


def test_a_takeoff_that_leaves_the_zone_below_the_column_top_gives_the_column_back(fleet):
    """A route may leave the protection zone descending towards a low balcony: the column is given
    back there, as the plan's booking ends there (a campaign drone that left it 7 m above the truck
    kept the column for its whole sortie), but not on a position from before it took off."""
    from gcs.fleet.supervisor import DroneState, FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario)
    m = mission_for_pad(sorties[0].mission, scenario, 0)
    assert sup.request_takeoff(1, 0)
    sup.start_sortie(1, 0, m, released_s=0.0)
    truck = np.asarray(scenario.truck.position_m, float)
    far_low = tuple(truck + [80.0, -50.0, 7.0])
    sup.update({1: DroneState(1.0, far_low, (0.0, 0.0, 0.0), False, 0, 900.0)}, 1.0)  # stale, disarmed
    assert sup.gate.held_by(0) == (1, "takeoff")
    climbing = tuple(np.asarray(scenario.truck.pad_position_m(0), float) + [0.0, 0.0, 5.0])
    sup.update({1: DroneState(5.0, climbing, (0.0, 0.0, 2.0), True, 0, 900.0)}, 5.0)
    assert sup.gate.held_by(0) == (1, "takeoff")
    sup.update({1: DroneState(20.0, far_low, (8.0, -5.0, -0.5), True, 1, 800.0)}, 20.0)
    assert sup.gate.held_by(0) is None and sup.request_takeoff(2, 1)


def test_a_drone_about_to_be_stopped_in_the_way_of_a_failsafe_return_gives_way_in_the_same_look(fleet):
    """A campaign flight (low battery on drone 1): drone 2 was paused for the column its SmartRTL had
    claimed, gave way a look later, and the RTL passed 9.97 m from it. Now the give-way goes out in the
    look that would have paused it."""
    from gcs.fleet.supervisor import DroneState, FleetSupervisor

    scenario, sorties = fleet
    sup = FleetSupervisor(scenario, segment_free=CollisionWorld.from_scenario(scenario).segment_free)
    for v in (1, 2):
        m = mission_for_pad(sorties[v - 1].mission, scenario, v - 1)
        sup.start_sortie(v, v - 1, m, released_s=float(v))
        sup.sortie(v).phase = "cruise"
    h2 = holding_point_m(scenario, 1)
    pad1 = np.asarray(scenario.truck.pad_position_m(0), float)
    toward = pad1 + [0.0, 0.0, sup.column_top_m - pad1[2]] - h2
    toward /= np.linalg.norm(toward)
    last = sup.sortie(2).last_leg
    cmds = sup.update({1: DroneState(10.0, tuple(h2 - 60.0 * toward), tuple(8.0 * toward), True, 1, 900.0,
                                     mode="SMART_RTL"),
                       2: DroneState(10.0, tuple(h2), (0.0, 0.0, 0.0), True, last,
                                     sup.sortie(2).hold_to_go_m)}, 10.0)
    assert [(c.action, c.vehicle) for c in cmds] == [("reposition", 2)]
