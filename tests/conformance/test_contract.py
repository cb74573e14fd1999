"""The contract gcs relies on, checked against both vehicles (fidelity sitl, real ArduCopter).

Each check is parametrised over ``fidelity`` (always) and ``arducopter`` (the real ArduCopter
4.5.5 SITL binary when it is there, else skipped with the reason; marked slow). Every vehicle is
started fresh, in its own scratch directory and ports, with gcs going at once (no wait for the
vehicle to boot), and is killed at the end. What each vehicle does in its first seconds, and
where in ArduPilot's source that comes from: autopilot/ardupilot_boot.py.
"""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.flight.fly import (
    MODE_AUTO,
    MODE_GUIDED,
    GroundStation,
    LinkConfig,
    VehicleError,
    arm_with_position,
    disarm_on_pad,
    wait_position,
)
from gcs.logs.report import FlightRecorder
from gcs.logs.tlog import read_tlog
from protocol.scenario import load_scenario
from protocol.wpl import read_wpl

from .conftest import KINDS, gcs
from .vehicles import SCENARIO

pytestmark = [pytest.mark.timeout(180), pytest.mark.slow]  # real vehicle processes, both kinds

MODE_STABILIZE = 0
_ACM_LAND = 9  # ArduCopter's LAND


@pytest.mark.parametrize("kind", KINDS)
def test_upload_right_after_boot_is_retried_until_the_vehicle_is_ready(kind, launch, sortie1_mission):
    """At 1x the boot window (NO_SPACE for ~1.2 s) is always met: ArduCopter over TCP finishes
    booting only once connected (its SERIAL0 waits), the fidelity sitl's clock starts at our
    first packet."""
    v = launch(kind, speedup=1, tcp=True) if kind == "arducopter" else launch(kind, speedup=1)
    r = gcs("upload", str(sortie1_mission), "--connect", v.connect, "--timeout", "30")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "MAV_MISSION_NO_SPACE: the vehicle may still be booting" in r.stderr
    assert "verified them by download" in r.stdout


@pytest.mark.parametrize("kind", KINDS)
def test_read_back_is_accepted_with_the_ways_ardupilot_stores_a_mission(kind, launch, sortie1_mission):
    v = launch(kind)
    items = read_wpl(sortie1_mission)
    with GroundStation(LinkConfig(v.connect, heartbeat_timeout_s=30.0)) as gs:
        gs.wait_vehicle()
        check = gs.upload_and_verify(items)
    assert check.ok
    notes = " ".join(check.notes)
    assert "DO_GRIPPER param3 not kept by ArduCopter" in notes  # AP_Mission keeps no parcel mass
    assert "item 0 read back as the vehicle's home" in notes


def _pump_until(gs: GroundStation, rec: FlightRecorder, done, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while not done() and time.monotonic() < end:
        gs.pump(rec, 0.1)
        gs.keep_link()
    return bool(done())


@pytest.mark.parametrize("kind", KINDS)
def test_a_paused_mission_goes_guided_straight_up_and_resumes_in_auto(kind, launch):
    """The fleet's give-way (gcs/fleet/give_way.py), as an operator does it in QGC: a mission paused
    in AUTO (DO_PAUSE_CONTINUE 0) is sent to a point 10 m straight up (DO_REPOSITION as COMMAND_INT
    with the change-mode flag: GUIDED), holds there without going on, and set back to AUTO resumes
    at its current item (ArduCopter: ModeAuto::init, mission.start_or_resume)."""
    from gcs.mission.builder import FRAME
    from protocol.mission_items import MissionItem

    scenario = load_scenario(SCENARIO)
    home = scenario.home
    pad = np.asarray(home.home_enu_m, float)

    def item(seq, cmd, up_m, current=0):
        lat, lon, alt = home.to_int(pad + [0.0, 0.0, up_m])
        return MissionItem(seq=seq, command=cmd, frame=FRAME, current=current, x=lat, y=lon, z=float(alt))

    items = [item(0, mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, current=1),
             item(1, mavlink.MAV_CMD_NAV_TAKEOFF, 10.0),
             item(2, mavlink.MAV_CMD_NAV_WAYPOINT, 60.0), item(3, mavlink.MAV_CMD_NAV_WAYPOINT, 20.0)]
    v = launch(kind)
    rec = FlightRecorder(origin=home)
    up = lambda: rec.track[-1].position_m[2] - pad[2] if rec.track else 0.0  # noqa: E731
    with GroundStation(LinkConfig(v.connect, heartbeat_timeout_s=30.0)) as gs:
        gs.wait_vehicle()
        gs.request_streams()
        gs.upload_and_verify(items)
        deadline = time.monotonic() + 90.0
        wait_position(gs, rec, deadline, lambda s: None)
        arm_with_position(gs, rec, deadline, lambda s: None)
        gs.set_mode(MODE_AUTO)
        gs.mission_start()
        assert _pump_until(gs, rec, lambda: up() > 25.0, 60.0), "no climb towards item 2"
        gs.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 0.0, what="pause")
        gs.pump(rec, 1.0)
        target = np.asarray(rec.track[-1].position_m, float) + [0.0, 0.0, 10.0]
        lat, lon, alt = home.to_int(target)
        gs.command(mavlink.MAV_CMD_DO_REPOSITION, -1.0, float(mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE),
                   0.0, float("nan"), lat, lon, alt, what="reposition", use_int=True)
        assert _pump_until(gs, rec, lambda: rec.mode == MODE_GUIDED, 10.0)
        assert _pump_until(gs, rec, lambda: abs(up() - (target[2] - pad[2])) < 1.0, 30.0), up()
        gs.pump(rec, 2.0)
        assert np.linalg.norm(np.asarray(rec.track[-1].position_m) - target) < 1.5  # holds there
        assert 2 not in rec.reached  # the mission waits
        gs.set_mode(MODE_AUTO)
        assert _pump_until(gs, rec, lambda: 3 in rec.reached, 60.0), "the mission did not resume"
        assert rec.mode == MODE_AUTO and rec.reached[2] < rec.reached[3]
        gs.set_mode(_ACM_LAND)
        _pump_until(gs, rec, lambda: not rec.armed, 60.0)


@pytest.mark.parametrize("kind", KINDS)
def test_arming_needs_a_position_in_the_modes_gcs_uses(kind, launch):
    """Before its position: GUIDED is entered but arming there is refused; STABILIZE arms, and
    then AUTO is refused (the trap gcs fell into); positions of lat/lon 0 meanwhile. Once it has
    a position, GUIDED and arming succeed."""
    # slow enough that the first seconds without a position last a few wall seconds
    v = launch(kind, speedup=10 if kind == "arducopter" else 2)
    rec = FlightRecorder(origin=load_scenario(SCENARIO).home)
    with GroundStation(LinkConfig(v.connect, heartbeat_timeout_s=30.0)) as gs:
        gs.wait_vehicle()
        gs.request_streams()
        assert _pump_until(gs, rec, lambda: rec.mode is not None, 10.0)
        assert rec.mode == MODE_STABILIZE  # ArduCopter boots in STABILIZE
        gs.set_mode(MODE_GUIDED)  # disarmed: any mode is accepted
        with pytest.raises(VehicleError, match="refused arming"):
            gs.arm()  # ... but not armed there without a position
        gs.set_mode(MODE_STABILIZE)
        rec.prearm_ok = None  # a SYS_STATUS from STABILIZE, not the GUIDED one
        assert _pump_until(gs, rec, lambda: rec.prearm_ok, 30.0), "no pre-arm OK in STABILIZE"
        assert rec.position_missing(), "the vehicle had a position too early for this check"
        gs.arm()  # STABILIZE: no position needed
        try:
            with pytest.raises(VehicleError, match="refused mode AUTO"):
                gs.set_mode(MODE_AUTO)
        finally:
            assert disarm_on_pad(gs, rec) == "the vehicle was disarmed on the pad"
        assert rec.no_fix_positions > 0  # GLOBAL_POSITION_INT at lat/lon 0 before the fix
        said: list[str] = []
        deadline = time.monotonic() + 60.0
        wait_position(gs, rec, deadline, said.append)
        arm_with_position(gs, rec, deadline, said.append)
        assert "armed" in said and "GUIDED (a mode that needs a position)" in said
        disarm_on_pad(gs, rec)
        assert _pump_until(gs, rec, lambda: not rec.armed, 10.0)
    assert all(abs(s.position_m[0]) < 1e3 for s in rec.track)  # no sample at lat/lon 0


def test_delivery_is_flown_exit_0_every_parcel_delivered(flight):
    assert flight.code == 0, flight.stderr[-3000:]
    for sortie in (1, 2):
        r = flight.report(sortie)
        assert r["parcels_delivered"] == r["parcels_planned"] == 1
        assert "AUTO" in r["modes"]
        assert all(leg["completed"] for leg in r["legs"])  # progress seen on every leg


def test_landing_and_disarm_count_as_a_completed_mission(flight):
    for sortie in (1, 2):
        r = flight.report(sortie)
        assert r["landed"] and r["mission_completed"], (sortie, r)


def test_second_sortie_after_battery_reset(flight):
    """MAV_CMD_BATTERY_RESET to 100 % is accepted on the pad and the battery monitor starts again."""
    msgs = read_tlog(flight.tlog(2)).messages
    i = next(i for i, m in enumerate(msgs) if m.get_type() == "COMMAND_ACK"
             and m.command == mavlink.MAV_CMD_BATTERY_RESET)
    assert msgs[i].result == mavlink.MAV_RESULT_ACCEPTED
    after = next(m for m in msgs[i:] if m.get_type() == "BATTERY_STATUS" and m.id == 0)
    assert after.battery_remaining >= 99
    assert flight.report(1)["battery_remaining_pct"] < after.battery_remaining  # sortie 1 used some


def test_no_flight_leaves_the_vehicle_armed(flight):
    for sortie in (1, 2):
        beats = [m for m in read_tlog(flight.tlog(sortie)).messages
                 if m.get_type() == "HEARTBEAT" and m.type != mavlink.MAV_TYPE_GCS]
        assert beats and not beats[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def test_replay_gives_the_live_report(flight):
    for sortie in (1, 2):
        r = gcs("replay", str(flight.tlog(sortie)), "--scenario", str(SCENARIO), "--json",
                "--out", str(flight.out / f"replay{sortie}"))
        assert r.returncode == 0, r.stderr[-2000:]
        replayed = json.loads(r.stdout)
        live = flight.report(sortie)
        differ = {k for k in live if k != "log" and replayed.get(k) != live[k]}
        assert not differ, {k: (live[k], replayed.get(k)) for k in differ}


@pytest.mark.parametrize("kind", KINDS)
def test_tcp_connect(kind, launch, sortie1_mission):
    if kind == "fidelity":
        pytest.skip("the fidelity sitl serves UDP only (sitl --listen udpin:); tcp: is ArduPilot SITL's")
    v = launch(kind, tcp=True)
    r = gcs("upload", str(sortie1_mission), "--connect", v.connect, "--timeout", "30")
    assert r.returncode == 0, r.stderr[-2000:]
    assert v.connect.startswith("tcp:")
