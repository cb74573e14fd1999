"""Commander and mission executor logic on a point-mass vehicle (pure, fast)."""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.commander import CommanderConfig, FlightPhase, Mode, Motors
from autopilot.mission import MissionState
from autopilot.mission_validation import validate_item, validate_mission
from autopilot.notices import CurrentChanged, ItemReached, ParcelReleased
from autopilot.requests import (
    ArmRequest,
    GcsHeartbeat,
    LoadMission,
    MissionStart,
    SetModeRequest,
    TakeoffRequest,
)
from autopilot.smart_rtl import BreadcrumbTrail, prune_loops, simplify_polyline
from protocol.mission_items import MissionItem

from .kinematic import ORIGIN, TRUCK, Flight, delivery_mission, item

W = mavlink.MAV_CMD_NAV_WAYPOINT


def _landed_on_truck(f: Flight) -> bool:
    return (not f.c.armed and f.c.landed
            and np.linalg.norm(f.v.p[:2] - TRUCK[:2]) < 0.5 and abs(f.v.p[2] - TRUCK[2]) < 0.05)


def test_delivery_mission_runs_every_item_in_order_and_lands_on_the_truck():
    f = Flight()
    f.c.request(LoadMission(delivery_mission()))
    assert f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0)).ok
    assert f.c.request(SetModeRequest(Mode.AUTO)).ok
    assert f.run(300, until=lambda f: f.c.mission_status.state == MissionState.COMPLETE and not f.c.armed)
    reached = [n.seq for n in f.notices if isinstance(n, ItemReached)]
    assert reached == [1, 2, 3, 4, 5, 6]
    texts = f.texts()
    for n in (1, 2, 3, 5, 6):
        assert f"Reached command #{n}" in texts
    parcels = [n for n in f.notices if isinstance(n, ParcelReleased)]
    assert len(parcels) == 1 and f.c.mission_status.parcels_delivered == 1
    assert (parcels[0].seq, parcels[0].count) == (4, 1)  # the node says it (protocol.vehicle_texts)
    # Released at the balcony: within 0.3 m of it.
    it = delivery_mission()[3]
    balcony = ORIGIN.from_int(it.x, it.y, it.z)
    assert np.linalg.norm(np.array(parcels[0].position_m) - balcony) <= 0.3
    assert _landed_on_truck(f)
    assert [n.seq for n in f.notices if isinstance(n, CurrentChanged)][:2] == [1, 2]


def test_delivery_waypoint_waits_for_0p3_m_and_0p1_mps_before_the_hold():
    f = Flight()
    f.c.request(LoadMission(delivery_mission()))
    f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0))
    f.c.request(SetModeRequest(Mode.AUTO))
    seen = []

    it = delivery_mission()[3]
    balcony = ORIGIN.from_int(it.x, it.y, it.z)

    def watch(f):
        if f.c.mission_status.seq == 3 and f.c.phase == FlightPhase.HOLD:
            e = f.last_estimate  # what the arrival check saw
            seen.append((np.linalg.norm(e.position_m - balcony), np.linalg.norm(e.velocity_mps)))
        return bool(seen)

    assert f.run(200, until=watch)
    dist, speed = seen[0]
    assert dist <= 0.3 and speed <= 0.1 + 1e-6


def test_arming_in_auto_starts_the_mission_at_seq_1():
    f = Flight()
    f.c.request(LoadMission(delivery_mission()))
    assert f.c.request(SetModeRequest(Mode.AUTO)).ok  # disarmed: allowed, nothing flies
    f.run(1)
    assert f.c.mission_status.state == MissionState.NOT_STARTED
    assert f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0)).ok
    f.run(1)
    assert f.c.mission_status.state == MissionState.ACTIVE and f.c.mission_status.seq == 1
    assert f.v.p[2] > TRUCK[2]


def test_mission_start_while_running_does_not_restart():
    f = Flight()
    f.c.request(LoadMission(delivery_mission()))
    f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0))
    f.c.request(SetModeRequest(Mode.AUTO))
    f.run(30, until=lambda f: f.c.mission_status.seq >= 2)
    assert f.c.request(MissionStart(0)).ok
    assert f.c.mission_status.seq == 2


@pytest.mark.parametrize(
    "setup, reason",
    [
        (lambda f: setattr(f, "converged", False), "estimator not converged"),
        (lambda f: setattr(f, "battery", 15.0), "reserve"),
        (lambda f: f.c.request(SetModeRequest(Mode.AUTO)), "AUTO needs a mission"),
        (lambda f: f.c.request(SetModeRequest(Mode.RTL)), "cannot arm in RTL"),
    ],
)
def test_arming_checks_refuse_with_a_reason(setup, reason):
    f = Flight()
    f.converged = True
    setup(f)
    v = f.c.request(ArmRequest(True, estimate=f.v.estimate(converged=f.converged), battery_pct=f.battery))
    assert not v.ok and reason in v.reason
    assert any(reason in t for t in f.texts() + [n.text for n in f.c.take_notices()])
    assert not f.c.armed


def test_boot_mode_is_armable_and_brake_is_accepted_while_disarmed():
    f = Flight()
    assert f.c.mode == Mode.LOITER
    assert f.c.request(SetModeRequest(Mode.BRAKE)).ok and f.c.mode == Mode.BRAKE
    assert f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0)).ok
    out = f.c.update(0.0, 0.0, f.v.estimate(), 100.0)
    assert out.motors == Motors.IDLE and out.setpoint is None


def test_disarm_in_flight_needs_force():
    f = Flight()
    f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0))
    f.c.request(SetModeRequest(Mode.GUIDED))
    f.run(0.1)
    assert f.c.request(TakeoffRequest(10.0)).ok
    f.run(5)
    assert not f.c.request(ArmRequest(False)).ok and f.c.armed
    assert f.c.request(ArmRequest(False, force=True)).ok and not f.c.armed


def _fly_out(f: Flight):
    f.c.request(LoadMission(delivery_mission()))
    f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0))
    f.c.request(SetModeRequest(Mode.AUTO))
    assert f.run(100, until=lambda f: f.c.mission_status.seq == 3 and f.v.p[1] > 0)


def test_gcs_heartbeat_loss_brakes_then_returns_and_lands_in_wall_time():
    cfg = CommanderConfig(gcs_timeout_s=2.0, gcs_hold_s=1.0)
    f = Flight(cfg)
    f.c.request(GcsHeartbeat(0.0))
    _fly_out(f)
    f.c.request(GcsHeartbeat(f.wall))
    # No heartbeat any more; wall time runs 10x slower than flight time.
    assert f.run(30, until=lambda f: f.c.mode == Mode.BRAKE, wall_per_step=0.002)
    assert f.c.failsafe == "gcs" and "GCS failsafe: link lost, holding" in f.texts()
    t_brake = f.wall
    assert f.run(30, until=lambda f: f.c.mode == Mode.RTL, wall_per_step=0.002)
    assert f.wall - t_brake == pytest.approx(1.0, abs=0.01)
    assert f.run(300, until=_landed_on_truck, wall_per_step=0.002)


def test_gcs_loss_never_triggers_without_a_gcs_having_been_heard():
    f = Flight(CommanderConfig(gcs_timeout_s=1.0))
    _fly_out(f)
    f.run(5, wall_per_step=1.0)
    assert f.c.failsafe is None and f.c.mode == Mode.AUTO


def test_battery_reserve_returns_and_lands_on_the_truck():
    f = Flight(CommanderConfig(battery_reserve_pct=25.0))
    _fly_out(f)
    f.battery = 24.0
    f.run(1)
    assert f.c.mode == Mode.RTL and f.c.failsafe == "battery"
    assert f.run(300, until=_landed_on_truck)
    assert any("Battery failsafe" in t for t in f.texts())


def test_geofence_breach_holds_then_returns_inside_and_lands():
    f = Flight(CommanderConfig(fence_hold_s=2.0))
    f.c.request(LoadMission([
        item(0, W, (0, 0), 0.0),
        item(1, mavlink.MAV_CMD_NAV_TAKEOFF, None, 12.0),
        item(2, W, (30, -20), 12.0),
        item(3, W, (30, -20), 80.0),  # above the 60 m ceiling
        item(4, mavlink.MAV_CMD_NAV_LAND, (10, -20), 0.0),
    ]))
    f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0))
    f.c.request(SetModeRequest(Mode.AUTO))
    assert f.run(100, until=lambda f: f.c.mode == Mode.BRAKE)
    assert f.c.failsafe == "fence" and any("Fence breach" in t for t in f.texts())
    t0 = f.v.t
    assert f.run(10, until=lambda f: f.c.mode == Mode.RTL)
    assert f.v.t - t0 == pytest.approx(2.0, abs=0.05)
    assert f.run(300, until=_landed_on_truck)


def _dist_to_polyline(p, poly):
    best = np.inf
    for a, b in zip(poly[:-1], poly[1:], strict=True):
        ab = b - a
        s = np.clip((p - a) @ ab / max(ab @ ab, 1e-12), 0, 1)
        best = min(best, float(np.linalg.norm(p - (a + s * ab))))
    return best


def test_rtl_returns_along_the_flown_path_not_straight():
    f = Flight()
    _fly_out(f)
    assert f.run(30, until=lambda f: f.c.phase == FlightPhase.HOLD)
    out_track = np.array(f.track)
    assert f.c.request(SetModeRequest(Mode.RTL)).ok
    f.run(0.02)
    path = f.c.last_return.path_m  # no map: the trail as recorded, simplified
    # Densely sampled, the return path never leaves the flown track by more than the simplification.
    for a, b in zip(path[:-1], path[1:], strict=True):
        for s in np.linspace(0, 1, 20):
            assert _dist_to_polyline(a + s * (b - a), out_track[::10]) < 0.5
    # ...where the straight line home would have cut the corner by metres.
    mid = (f.v.p + TRUCK) / 2
    assert _dist_to_polyline(mid, out_track[::10]) > 10
    assert f.run(300, until=_landed_on_truck)


def test_crash_cuts_the_motors_disarms_and_is_reported_as_emergency():
    f = Flight()
    _fly_out(f)
    f.crash = True
    f.run(0.1)
    assert f.c.crashed and not f.c.armed
    assert f.c.system_status == mavlink.MAV_STATE_EMERGENCY
    assert any(t.startswith("CRASH") for t in f.texts())
    out = f.c.update(f.v.t, 0, f.v.estimate(), 100.0, True)
    assert out.motors == Motors.OFF
    assert not f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0)).ok


def test_validate_item_names_the_problem():
    ok = mavlink.MAV_MISSION_ACCEPTED
    assert validate_item(item(1, W, (1, 1), 10.0)) == ok
    loiter = item(1, mavlink.MAV_CMD_NAV_LOITER_TURNS, (1, 1), 10)
    assert validate_item(loiter) == mavlink.MAV_MISSION_UNSUPPORTED
    assert validate_item(item(1, W, (1, 1), 10, frame=mavlink.MAV_FRAME_LOCAL_NED)) == \
        mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    assert validate_item(item(1, W, (1, 1), 10, p1=-1)) == mavlink.MAV_MISSION_INVALID_PARAM1
    gripper = item(1, mavlink.MAV_CMD_DO_GRIPPER, None, 0, p2=7)
    assert validate_item(gripper) == mavlink.MAV_MISSION_INVALID_PARAM2
    assert validate_item(MissionItem(1, W, x=950_000_000)) == mavlink.MAV_MISSION_INVALID_PARAM5_X
    assert validate_item(item(0, 12345)) == ok  # home is never flown
    assert validate_mission(delivery_mission()) == ok
    bad = [it.with_seq(0) for it in delivery_mission()[:2]]
    assert validate_mission(bad) == mavlink.MAV_MISSION_INVALID_SEQUENCE


def test_trail_simplification_and_loop_pruning():
    line = np.array([[x, 0.01 * (x % 2), 10.0] for x in range(50)], dtype=float)
    assert len(simplify_polyline(line, 0.3)) == 2
    # Out 20 m, a 10 m loop back to (10, 0), then on: the loop is cut.
    loop = np.array([[0, 0, 0], [10, 0, 0], [20, 0, 0], [20, 10, 0], [10, 10, 0], [10, 0.5, 0], [10, -10, 0]],
                    dtype=float)
    pruned = prune_loops(loop, 1.0)
    assert not any(np.allclose(p, q) for p in pruned for q in loop[2:5])
    assert np.allclose(pruned[-1], [10, -10, 0])
    t = BreadcrumbTrail(spacing_m=2.0)
    for x in np.linspace(0, 20, 201):
        t.record([x, 0.0, 5.0])
    assert len(t.points) == 11
    back = t.return_path(np.array([21.0, 0.0, 5.0]))
    assert np.allclose(back[0], [21, 0, 5]) and np.allclose(back[-1], [0, 0, 5])


def test_takeoff_altitude_below_the_vehicle_is_a_height_above_the_launch_point():
    from autopilot.tasks import takeoff_target_z

    assert takeoff_target_z(62.5, 52.5) == 62.5  # 10 m above a home on the 52.5 m truck
    assert takeoff_target_z(2.5, 52.5) == 55.0  # MAVSDK's default 2.5 m from a 52.5 m truck
    assert takeoff_target_z(52.8, 52.5) == 53.5  # at least 1 m
    f = Flight()
    f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0))
    f.c.request(SetModeRequest(Mode.GUIDED))
    f.run(0.1)
    assert f.c.request(TakeoffRequest(1.5)).ok
    f.run(20)
    assert f.v.p[2] == pytest.approx(TRUCK[2] + 1.5, abs=0.1)


def test_gcs_link_back_during_the_hold_cancels_the_return():
    cfg = CommanderConfig(gcs_timeout_s=2.0, gcs_hold_s=5.0)
    f = Flight(cfg)
    f.c.request(GcsHeartbeat(0.0))
    _fly_out(f)
    f.c.request(GcsHeartbeat(f.wall))
    assert f.run(30, until=lambda f: f.c.mode == Mode.BRAKE, wall_per_step=0.01)
    f.c.request(GcsHeartbeat(f.wall))  # the operator is back: the vehicle holds for them
    assert "GCS link regained" in [n.text for n in f.c.take_notices()]
    for _ in range(60):  # 12 wall seconds with heartbeats: no RTL
        f.run(0.2, wall_per_step=0.01)
        f.c.request(GcsHeartbeat(f.wall))
    assert f.c.mode == Mode.BRAKE and f.c.failsafe is None
    assert f.c.request(SetModeRequest(Mode.AUTO)).ok  # and can resume the mission
    assert f.run(300, until=_landed_on_truck)


def test_arming_refused_while_the_estimate_is_degraded():
    """converged stays True for seconds into a GPS loss; healthy drops within 0.5 s."""
    from dataclasses import replace

    f = Flight()
    degraded = replace(f.v.estimate(converged=True), healthy=False)
    v = f.c.request(ArmRequest(True, estimate=degraded, battery_pct=100.0))
    assert not v.ok and "degraded" in v.reason
    assert not f.c.armed
