"""The commander's one entry point: every typed request gets a verdict, and a refusal changes nothing."""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
from dataclasses import replace

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

import autopilot.node
from autopilot.messages import GuidedTarget
from autopilot.mission import MissionState
from autopilot.requests import (
    ArmRequest,
    ChangeSpeed,
    CommanderStatus,
    EditMission,
    GcsHeartbeat,
    GuidedRequest,
    LoadMission,
    MissionStart,
    Mode,
    PauseContinue,
    ReleaseParcel,
    SetCurrent,
    SetHome,
    SetModeRequest,
    TakeoffRequest,
)

from .kinematic import ORIGIN, TRUCK, Flight, PointMass, delivery_mission, item

W = mavlink.MAV_CMD_NAV_WAYPOINT


def _arm(f: Flight, converged: bool = True):
    return f.c.request(ArmRequest(True, estimate=f.v.estimate(converged=converged), battery_pct=100.0))


def _on_the_pad_with_a_mission() -> Flight:
    f = Flight()
    assert f.c.request(LoadMission(delivery_mission())).ok
    return f


def _flying_auto() -> Flight:
    """The delivery mission flown for 8 s: climbing out in AUTO."""
    f = _on_the_pad_with_a_mission()
    assert _arm(f).ok and f.c.request(SetModeRequest(Mode.AUTO)).ok
    f.run(8.0)
    assert not f.c.status.landed and f.c.status.mission.state == MissionState.ACTIVE
    return f


def _flying_guided() -> Flight:
    """Armed in GUIDED and taken off to 10 m above home, then held there."""
    f = Flight()
    assert f.c.request(SetModeRequest(Mode.GUIDED)).ok and _arm(f).ok
    f.run(0.1)
    assert f.c.request(TakeoffRequest(10.0)).ok
    f.run(12.0)
    return f


def test_the_status_is_a_frozen_snapshot_of_what_the_ground_station_is_told():
    f = _on_the_pad_with_a_mission()
    st = f.c.status
    assert isinstance(st, CommanderStatus)
    assert (st.armed, st.mode, st.landed, st.crashed, st.failsafe) == (False, Mode.LOITER, True, False, None)
    assert st.system_status == mavlink.MAV_STATE_STANDBY
    assert st.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
    assert (st.mission.seq, st.mission.total, st.mission.valid) == (1, 6, True)
    with pytest.raises(AttributeError):
        st.armed = True  # frozen: the node cannot write the commander's state through it
    assert _arm(f).ok
    assert not st.armed and f.c.status.armed  # a snapshot, not a live view
    for name, value in (("armed", False), ("mode", Mode.AUTO), ("landed", False), ("failsafe", "gcs")):
        with pytest.raises(AttributeError):
            setattr(f.c, name, value)  # only requests change the commander's state
    assert f.c.status.armed and f.c.status.mode == Mode.LOITER


def test_arm_request_runs_the_pre_arm_checks_on_the_given_estimate_and_battery():
    f = Flight()
    v = _arm(f, converged=False)
    assert not v.ok and v.reason == "PreArm: estimator not converged"
    v = f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=15.0))
    assert not v.ok and v.reason == "PreArm: battery 15% at or below reserve"
    assert not f.c.status.armed
    assert _arm(f).ok and f.c.status.armed
    assert _arm(f).ok  # already armed: nothing to do
    assert f.c.request(ArmRequest(False)).ok and not f.c.status.armed


def test_disarm_request_in_flight_is_refused_unless_forced():
    f = _flying_guided()
    v = f.c.request(ArmRequest(False))
    assert not v.ok and v.reason == "Disarm refused: flying (force with 21196)" and f.c.status.armed
    assert f.c.request(ArmRequest(False, force=True)).ok and not f.c.status.armed


def test_set_mode_request_refuses_unknown_modes_and_auto_without_a_mission():
    f = Flight()
    v = f.c.request(SetModeRequest(99))
    assert not v.ok and v.reason == "Mode 99 not supported"
    assert _arm(f).ok
    v = f.c.request(SetModeRequest(Mode.AUTO))
    assert not v.ok and v.reason == "Mode change to AUTO failed: no mission"
    assert f.c.status.mode == Mode.LOITER
    assert f.c.request(SetModeRequest(int(Mode.GUIDED))).ok and f.c.status.mode == Mode.GUIDED


def test_guided_request_needs_guided_a_flying_vehicle_and_a_target_inside_the_fence():
    on_pad = Flight()
    assert on_pad.c.request(SetModeRequest(Mode.GUIDED)).ok
    v = on_pad.c.request(GuidedRequest(GuidedTarget(position_m=np.array([0.0, 0.0, 10.0]))))
    assert not v.ok and v.reason == "Guided target refused: take off first"

    f = _flying_guided()
    assert f.c.request(SetModeRequest(Mode.LOITER)).ok
    here = f.v.p.copy()
    v = f.c.request(GuidedRequest(GuidedTarget(position_m=here + (5.0, 0.0, 0.0))))
    assert not v.ok and v.reason == "Guided target ignored: not in GUIDED"
    v = f.c.request(GuidedRequest(GuidedTarget(position_m=np.array([500.0, 0.0, 10.0])), switch_mode=True))
    assert not v.ok and v.reason == "Guided: destination outside fence" and f.c.status.mode == Mode.LOITER
    goal = here + (5.0, 0.0, 0.0)
    assert f.c.request(GuidedRequest(GuidedTarget(position_m=goal), switch_mode=True)).ok
    assert f.c.status.mode == Mode.GUIDED
    f.run(10.0)
    assert np.linalg.norm(f.v.p - goal) < 0.2


def test_takeoff_request_needs_guided_and_armed():
    f = Flight()
    v = f.c.request(TakeoffRequest(10.0))
    assert not v.ok and v.reason == "Takeoff refused: disarmed"
    assert _arm(f).ok
    v = f.c.request(TakeoffRequest(10.0))
    assert not v.ok and v.reason == "Takeoff refused: not in GUIDED"
    assert f.c.request(SetModeRequest(Mode.GUIDED)).ok
    v = f.c.request(TakeoffRequest(10.0))
    assert not v.ok and v.reason == "Takeoff refused: already flying"  # no estimate seen yet
    f.run(0.1)
    assert f.c.request(TakeoffRequest(10.0)).ok and not f.c.status.landed


def test_mission_start_request_needs_a_mission_and_no_first_last_items():
    f = Flight()
    v = f.c.request(MissionStart())
    assert not v.ok and v.reason == "Mission start failed: no mission"
    f.c.request(LoadMission(delivery_mission()))
    v = f.c.request(MissionStart(2, 4))
    assert not v.ok and v.reason == "Mission start: first/last item not supported"
    assert _arm(f).ok and f.c.request(MissionStart()).ok
    assert f.c.status.mode == Mode.AUTO and f.c.status.mission.state == MissionState.ACTIVE


def test_pause_continue_request_holds_and_resumes_a_flying_mission():
    on_pad = _on_the_pad_with_a_mission()
    v = on_pad.c.request(PauseContinue(resume=False))
    assert not v.ok and v.reason == "Failed to pause: not flying"
    f = _flying_auto()
    v = f.c.request(PauseContinue(resume=True))
    assert not v.ok and v.reason == "Failed to resume in AUTO: not paused"
    assert f.c.request(PauseContinue(resume=False)).ok
    assert f.c.status.mission.state == MissionState.PAUSED
    assert f.c.request(PauseContinue(resume=True)).ok
    assert f.c.status.mission.state == MissionState.ACTIVE


def test_mission_requests_store_edit_and_jump():
    f = _on_the_pad_with_a_mission()
    items = delivery_mission()
    edited = [*items[:2], item(2, W, (30, -20), 20.0), *items[3:]]
    assert f.c.request(EditMission(edited, 2, 2)).ok
    assert f.c.status.mission.total == 6
    v = f.c.request(SetCurrent(7))
    assert not v.ok and v.reason == "Set current: no mission item 7" and f.c.status.mission.seq == 1
    assert f.c.request(SetCurrent(3)).ok and f.c.status.mission.seq == 3
    assert f.c.request(SetCurrent(0)).ok and f.c.status.mission.seq == 1  # 0 restarts at 1
    assert f.c.request(LoadMission(items[:1])).ok  # home only: nothing to fly
    assert not f.c.status.mission.valid


def test_set_home_request_is_refused_outside_the_fence():
    f = Flight()
    v = f.c.request(SetHome(replace(ORIGIN, home_enu_m=(500.0, 0.0, 0.0))))
    assert not v.ok and v.reason == "Set home: outside the fence"
    assert f.c.request(SetHome(replace(ORIGIN, home_enu_m=(20.0, -20.0, 0.0)))).ok


def test_release_parcel_request_only_in_flight():
    on_pad = Flight()
    v = on_pad.c.request(ReleaseParcel())
    assert not v.ok and v.reason == "Gripper: release refused on the ground"
    assert on_pad.c.status.mission.parcels_delivered == 0
    f = _flying_guided()
    v = f.c.request(ReleaseParcel())
    assert v.ok and v.reason == "Parcel 1 released (command)"
    assert f.c.status.mission.parcels_delivered == 1


def test_change_speed_request_checks_range_and_type():
    f = _on_the_pad_with_a_mission()
    v = f.c.request(ChangeSpeed(0.0))
    assert not v.ok and v.reason == "Speed 0 m/s out of range"
    v = f.c.request(ChangeSpeed(31.0))
    assert not v.ok and v.reason == "Speed 31 m/s out of range"
    v = f.c.request(ChangeSpeed(5.0, 77))
    assert not v.ok and v.reason == "Speed type 77 not supported"
    assert f.c.request(ChangeSpeed(6.5)).ok and f.c.status.mission.cruise_speed_mps == 6.5
    assert f.c.request(ChangeSpeed(1.5, mavlink.SPEED_TYPE_CLIMB_SPEED)).ok
    assert f.c.status.mission.climb_speed_mps == 1.5


def test_gcs_heartbeat_request_is_accepted_and_arms_the_link_loss_failsafe():
    f = _flying_guided()
    assert f.c.request(GcsHeartbeat(f.wall)).ok
    assert f.run(30, until=lambda f: f.c.status.failsafe == "gcs", wall_per_step=0.05)
    assert f.c.status.mode == Mode.BRAKE
    assert f.c.request(GcsHeartbeat(f.wall)).ok and f.c.status.failsafe is None


ON_PAD = PointMass(TRUCK).estimate()
OUTSIDE = GuidedTarget(position_m=np.array([0.0, 900.0, 20.0]))
REFUSED = {
    # On the pad (mission stored, AUTO), then armed and flown for 5 s:
    "arm with no converged estimate": ("pad", ArmRequest(True, estimate=None, battery_pct=100.0)),
    "arm at the battery reserve": ("pad", ArmRequest(True, estimate=ON_PAD, battery_pct=20.0)),
    "pause on the ground": ("pad", PauseContinue(resume=False)),
    "release on the ground": ("pad", ReleaseParcel()),
    # Climbing out in AUTO, then flown on for 5 s:
    "disarm in flight": ("air", ArmRequest(False)),
    "unknown mode": ("air", SetModeRequest(42)),
    "guided target outside the fence": ("air", GuidedRequest(OUTSIDE, switch_mode=True)),
    "takeoff in flight": ("air", TakeoffRequest(30.0)),
    "mission start with first/last": ("air", MissionStart(1, 3)),
    "resume while running": ("air", PauseContinue(resume=True)),
    "set current out of range": ("air", SetCurrent(40)),
    "home outside the fence": ("air", SetHome(replace(ORIGIN, home_enu_m=(0.0, -900.0, 0.0)))),
    "speed out of range": ("air", ChangeSpeed(45.0)),
    "unsupported speed type": ("air", ChangeSpeed(5.0, 9)),
}


def _start(where: str) -> Flight:
    if where == "air":
        return _flying_auto()
    f = _on_the_pad_with_a_mission()
    assert f.c.request(SetModeRequest(Mode.AUTO)).ok
    f.run(1.0)
    return f


@pytest.mark.parametrize("name", list(REFUSED))
def test_a_refused_request_changes_nothing(name):
    """The same flight with and without the refused request: same status, then the same track."""
    where, req = REFUSED[name]
    ref, f = _start(where), _start(where)
    before = f.c.status
    v = f.c.request(req)
    assert not v.ok and v.reason
    assert f.c.status == before == ref.c.status
    for g in (ref, f):
        if where == "pad":
            assert _arm(g).ok
        g.run(5.0)
    assert f.c.status == ref.c.status
    assert np.array_equal(np.array(f.track), np.array(ref.track))
    assert f.v.p[2] > TRUCK[2] + 1.0  # flying the mission


def test_anything_else_is_a_clear_error():
    f = Flight()
    with pytest.raises(TypeError, match=r"Commander\.request: GuidedTarget is not a commander request"):
        f.c.request(GuidedTarget(position_m=np.zeros(3)))
    with pytest.raises(TypeError, match="str is not a commander request"):
        f.c.request("ARM")
    assert not f.c.status.armed


NODE_MAY_USE = {"request", "status", "take_notices", "arm_checks"}
"""The commander's surface for the node: requests in, the status snapshot, notices and the pre-arm query."""


def _commander_uses(source: str) -> set[str]:
    """Every attribute a module's code reads or calls on ``self.commander`` (or a local bound to it)."""

    def is_commander(v) -> bool:  # self.commander in a method, node.commander in a command handler
        return (isinstance(v, ast.Attribute) and v.attr == "commander"
                and isinstance(v.value, ast.Name) and v.value.id in ("self", "node"))

    used: set[str] = set()
    for fn in ast.walk(ast.parse(source)):
        if not isinstance(fn, ast.FunctionDef):
            continue
        aliases = {t.id for n in ast.walk(fn) if isinstance(n, ast.Assign) and is_commander(n.value)
                   for t in n.targets if isinstance(t, ast.Name)}
        used |= {n.attr for n in ast.walk(fn) if isinstance(n, ast.Attribute)
                 and (is_commander(n.value) or (isinstance(n.value, ast.Name) and n.value.id in aliases))}
    return used


def test_the_node_uses_only_the_commanders_request_surface():
    modules = [importlib.import_module(f"autopilot.node.{m.name}")
               for m in pkgutil.iter_modules(autopilot.node.__path__)]
    assert {m.__name__.rsplit(".", 1)[1] for m in modules} >= {"node", "commands", "builders"}
    for module in modules:
        assert _commander_uses(inspect.getsource(module)) <= NODE_MAY_USE, module.__name__
    planted = "def f(self):\n    c = self.commander\n    c.set_mode(3)\n    return self.commander.mode\n"
    assert _commander_uses(planted) == {"set_mode", "mode"}
