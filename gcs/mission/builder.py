"""Planned route -> MAVLink mission items, and the flight time / energy it will cost.

Mission layout (every item in ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``, altitude
= local ENU z above the scenario's home origin, see :mod:`protocol.geodesy`):

* seq 0: the launch point on the truck pad (ArduPilot writes home into item 0),
  the only item with ``current = 1`` (MAVSDK requires exactly one);
* ``NAV_TAKEOFF`` straight up to ``takeoff_altitude_m`` above the pad;
* per delivery leg: the planned path as ``NAV_WAYPOINT``s, then the balcony as
  a ``NAV_WAYPOINT`` with a hold (param1, s) and a small acceptance radius
  (param2, m), then ``DO_GRIPPER`` (param1 gripper 1, param2
  ``GRIPPER_ACTION_RELEASE``);
* the planned path back to above the truck, then ``NAV_LAND`` on the pad.

The same item list is parsed back into legs by :func:`mission_from_items`, so
a mission read from a file, downloaded from the vehicle or found in a tlog is
understood exactly as the one just built.

Payload convention: each ``DO_GRIPPER`` release carries its parcel's mass in
kg in param3 (empty in MAVLink's definition; ArduPilot ignores it), so the
vehicle knows what it carries and a mission read back from the vehicle or a
tlog predicts the same energy as the one built.

Prediction: :class:`protocol.flight_model.FlightModel` per leg (the vehicle
predicts its returns with the same model), for the parcels still on board on
that leg, in the forecast wind; each balcony adds its hold time and
``stop_overhead_s``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.airframe import GRAVITY_MPS2
from protocol.flight_model import FlightModel
from protocol.geodesy import GeoOrigin
from protocol.geometry import polyline_length_m
from protocol.mission_items import MissionItem
from protocol.scenario import FlightLimits, Scenario

G_MPS2 = GRAVITY_MPS2
FRAME = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


class MissionBuildError(ValueError):
    """The route cannot be turned into a mission; the message says why."""


class EnergyBudgetError(MissionBuildError):
    """The predicted energy exceeds the battery capacity minus the reserve."""


class PayloadError(MissionBuildError):
    """The parcels of one flight weigh more than the vehicle can lift with its pack."""


@dataclass(frozen=True)
class MissionConfig:
    """How the builder turns legs into items."""

    hold_s: float = 2.0
    """Hover at each balcony before the release."""
    balcony_acceptance_m: float = 0.5
    gripper_id: int = 1
    energy: FlightModel | None = None
    """None: the scenario's pack and forecast wind (:meth:`FlightModel.for_scenario`)."""


class LegLike(Protocol):
    name: str
    start_m: np.ndarray
    goal_m: np.ndarray
    waypoints_m: np.ndarray


class RouteLike(Protocol):
    legs: Sequence[LegLike]


@dataclass(frozen=True)
class MissionLeg:
    """One leg of a mission as the items describe it."""

    index: int
    name: str
    first_seq: int
    """First item of the leg (takeoff for leg 0)."""
    last_seq: int
    """Last item: the DO_GRIPPER of a delivery leg, NAV_LAND of the return leg."""
    polyline_m: np.ndarray
    """ENU points from the leg's start to its end (k x 3)."""
    kinds: tuple[str, ...]
    """How each segment is flown: "takeoff", "land" or "path" (k - 1 entries)."""
    target_m: np.ndarray | None
    """The balcony for a delivery leg, None for the return leg."""
    balcony_seq: int | None
    gripper_seq: int | None
    hold_s: float
    parcel_kg: float = 0.0
    """The parcel released at the end of a delivery leg (its DO_GRIPPER param3)."""

    @property
    def is_delivery(self) -> bool:
        return self.gripper_seq is not None

    @property
    def length_m(self) -> float:
        return polyline_length_m(self.polyline_m)


@dataclass(frozen=True)
class LegPrediction:
    name: str
    length_m: float
    time_s: float
    energy_wh: float
    payload_kg: float = 0.0
    """Parcels on board during the leg."""


@dataclass(frozen=True)
class Mission:
    items: tuple[MissionItem, ...]
    legs: tuple[MissionLeg, ...]
    origin: GeoOrigin
    truck_m: np.ndarray

    @property
    def delivery_legs(self) -> tuple[MissionLeg, ...]:
        return tuple(leg for leg in self.legs if leg.is_delivery)

    @property
    def polyline_m(self) -> np.ndarray:
        """The whole planned path, pad to pad."""
        pts = [self.legs[0].polyline_m[:1]] + [leg.polyline_m[1:] for leg in self.legs]
        return np.vstack(pts)

    @property
    def payload_kg(self) -> float:
        """Parcels on board at takeoff: every release's declared mass."""
        return sum(leg.parcel_kg for leg in self.legs)

    def predict(self, limits: FlightLimits, energy: FlightModel | None = None) -> list[LegPrediction]:
        """Per leg: the parcels still on board fly it (each release lightens the legs after it)."""
        energy = energy or FlightModel()
        out = []
        on_board = self.payload_kg
        for leg in self.legs:
            hold = leg.hold_s + (energy.stop_overhead_s if leg.is_delivery else 0.0)
            t, e = energy.predict(leg.polyline_m, leg.kinds, limits.cruise_speed_mps, hold, on_board)
            out.append(LegPrediction(leg.name, leg.length_m, t, e, on_board))
            on_board = max(0.0, on_board - leg.parcel_kg)
        return out


def usable_energy_wh(scenario: Scenario) -> float:
    """The pack's nominal energy above the reserve (nominal voltage: conservative by a few %)."""
    return scenario.battery.capacity_wh * (1.0 - scenario.limits.battery_reserve_pct / 100.0)


def check_energy(predictions: Sequence[LegPrediction], scenario: Scenario) -> None:
    """Refuse a mission whose predicted energy exceeds the battery minus the reserve."""
    total = sum(p.energy_wh for p in predictions)
    usable = usable_energy_wh(scenario)
    if total > usable:
        raise EnergyBudgetError(
            f"predicted energy {total:.1f} Wh exceeds the usable battery {usable:.1f} Wh "
            f"({scenario.battery.capacity_wh:.1f} Wh {scenario.battery.name} minus "
            f"{scenario.limits.battery_reserve_pct:g} % reserve) by {total - usable:.1f} Wh")


def check_payload(mission: Mission, scenario: Scenario) -> None:
    """Refuse a flight whose parcels are over the payload limit with the scenario's pack."""
    limit = scenario.payload_limit_kg
    if mission.payload_kg > limit + 1e-9:
        raise PayloadError(
            f"parcels {' '.join(leg.name.split('->')[-1] for leg in mission.delivery_legs)} weigh "
            f"{mission.payload_kg:.3f} kg together, over the payload limit {limit:.3f} kg of the "
            f"{scenario.empty_mass_kg:.3f} kg vehicle with {scenario.battery.name}")


# --------------------------------------------------------------------------
# Building


def _nav(seq: int, command: int, origin: GeoOrigin, p_m, *, current: int = 0,
         p1: float = 0.0, p2: float = 0.0) -> MissionItem:
    lat, lon, alt = origin.to_int(p_m)
    return MissionItem(seq=seq, command=command, frame=FRAME, current=current,
                       param1=_f32(p1), param2=_f32(p2), x=lat, y=lon, z=_f32(alt))


def _f32(v: float) -> float:
    """MISSION_ITEM_INT carries float32: round now so a downloaded mission compares equal."""
    return float(np.float32(v))


def _leg_points(leg: LegLike) -> np.ndarray:
    """The leg's waypoints without its start point and ending exactly at its goal."""
    pts = np.asarray(leg.waypoints_m, float).reshape(-1, 3)
    start = np.asarray(leg.start_m, float)
    goal = np.asarray(leg.goal_m, float)
    if len(pts) and np.linalg.norm(pts[0] - start) < 1e-6:
        pts = pts[1:]
    if not len(pts) or np.linalg.norm(pts[-1] - goal) > 1e-6:
        pts = np.vstack([pts, goal]) if len(pts) else goal[None, :]
    return pts


def build_items(scenario: Scenario, route: RouteLike, config: MissionConfig | None = None
                ) -> list[MissionItem]:
    """The MAVLink items of a planned route (layout in the module docstring)."""
    config = config or MissionConfig()
    lim = scenario.limits
    origin = scenario.home
    truck = np.asarray(scenario.truck.position_m, float)
    above_truck = truck + [0.0, 0.0, lim.takeoff_altitude_m]
    legs = list(route.legs)
    if not legs:
        raise MissionBuildError("route has no legs")
    targets = [np.asarray(t.position_m, float) for t in scenario.targets]

    items: list[MissionItem] = [_nav(0, mavlink.MAV_CMD_NAV_WAYPOINT, origin, truck, current=1)]
    items.append(_nav(1, mavlink.MAV_CMD_NAV_TAKEOFF, origin, above_truck))
    delivered = 0
    for i, leg in enumerate(legs):
        pts = _leg_points(leg)
        goal = pts[-1]
        is_target = any(np.linalg.norm(goal - t) < 1e-3 for t in targets)
        last = i == len(legs) - 1
        if last and np.linalg.norm(goal[:2] - truck[:2]) > 1.0:
            raise MissionBuildError(
                f"route leg {leg.name!r} is the last but ends at {goal.round(1).tolist()}, "
                f"not above the truck at {truck.round(1).tolist()}")
        if last:
            # End above the pad at the takeoff altitude; the column above it is clear.
            if goal[2] < above_truck[2] - 1e-6:
                pts[-1] = above_truck
            for p in pts:
                items.append(_nav(len(items), mavlink.MAV_CMD_NAV_WAYPOINT, origin, p))
            items.append(_nav(len(items), mavlink.MAV_CMD_NAV_LAND, origin, truck))
            break
        if not is_target:
            raise MissionBuildError(f"route leg {leg.name!r} ends at {goal.round(1).tolist()}, "
                                    "which is not a delivery target")
        for p in pts[:-1]:
            items.append(_nav(len(items), mavlink.MAV_CMD_NAV_WAYPOINT, origin, p))
        items.append(_nav(len(items), mavlink.MAV_CMD_NAV_WAYPOINT, origin, goal,
                          p1=config.hold_s, p2=config.balcony_acceptance_m))
        parcel = next(t.parcel_kg for t in scenario.targets
                      if np.linalg.norm(goal - np.asarray(t.position_m, float)) < 1e-3)
        items.append(MissionItem(seq=len(items), command=mavlink.MAV_CMD_DO_GRIPPER, frame=FRAME,
                                 param1=float(config.gripper_id),
                                 param2=float(mavlink.GRIPPER_ACTION_RELEASE), param3=_f32(parcel)))
        delivered += 1
    if items[-1].command != mavlink.MAV_CMD_NAV_LAND:
        raise MissionBuildError("route has no leg back to the truck")
    return items


def build_mission(scenario: Scenario, route: RouteLike, config: MissionConfig | None = None,
                  check_budget: bool = True) -> tuple[Mission, list[LegPrediction]]:
    """Items + parsed legs + per-leg predictions; raises EnergyBudgetError when over budget."""
    config = config or MissionConfig()
    items = build_items(scenario, route, config)
    # Leg names come from the items (as for a downloaded or logged mission), so a live
    # report and a replayed one name legs the same way.
    mission = mission_from_items(items, scenario.home, target_names=_target_names(scenario))
    predictions = mission.predict(scenario.limits, config.energy or FlightModel.for_scenario(scenario))
    if check_budget:
        check_payload(mission, scenario)
        check_energy(predictions, scenario)
    return mission, predictions


def _target_names(scenario: Scenario) -> dict[tuple[float, float, float], str]:
    return {tuple(float(v) for v in t.position_m): t.name for t in scenario.targets}


# --------------------------------------------------------------------------
# Parsing


def mission_from_items(items: Sequence[MissionItem], origin: GeoOrigin,
                       target_names: dict | None = None, leg_names: Sequence[str] | None = None
                       ) -> Mission:
    """Split an item list of the layout above into legs (names from targets when known)."""
    items = tuple(items)
    if len(items) < 3:
        raise MissionBuildError(f"mission has {len(items)} items; needs home, takeoff and land")
    for i, it in enumerate(items):
        if it.seq != i:
            raise MissionBuildError(f"mission item {i} has seq {it.seq}")
    truck = origin.from_int(items[0].x, items[0].y, items[0].z)
    nav_cmds = {mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_LAND}

    legs: list[MissionLeg] = []
    pts = [truck]
    kinds: list[str] = []
    first = 1
    last_nav_seq: int | None = None
    hold_s = 0.0
    for it in items[1:]:
        if it.command in nav_cmds:
            pts.append(origin.from_int(it.x, it.y, it.z))
            kinds.append({mavlink.MAV_CMD_NAV_TAKEOFF: "takeoff",
                          mavlink.MAV_CMD_NAV_LAND: "land"}.get(it.command, "path"))
            last_nav_seq = it.seq
            hold_s = it.param1 if it.command == mavlink.MAV_CMD_NAV_WAYPOINT else 0.0
        is_gripper = (it.command == mavlink.MAV_CMD_DO_GRIPPER
                      and int(it.param2) == mavlink.GRIPPER_ACTION_RELEASE)
        if is_gripper or it.command == mavlink.MAV_CMD_NAV_LAND:
            target = pts[-1] if is_gripper else None
            idx = len(legs)
            name = _leg_name(idx, target, legs, target_names, leg_names)
            legs.append(MissionLeg(
                index=idx, name=name, first_seq=first, last_seq=it.seq,
                polyline_m=np.array(pts), kinds=tuple(kinds), target_m=target,
                balcony_seq=last_nav_seq if is_gripper else None,
                gripper_seq=it.seq if is_gripper else None,
                hold_s=hold_s if is_gripper else 0.0,
                parcel_kg=max(0.0, float(it.param3)) if is_gripper else 0.0))
            pts = [pts[-1]]
            kinds = []
            first = it.seq + 1
            if it.command == mavlink.MAV_CMD_NAV_LAND:
                break
    if not legs or legs[-1].is_delivery:
        raise MissionBuildError("mission does not end with NAV_LAND")
    return Mission(items=items, legs=tuple(legs), origin=origin, truck_m=truck)


def _leg_name(idx, target, legs, target_names, leg_names) -> str:
    if leg_names is not None and idx < len(leg_names):
        return leg_names[idx]

    def label(p):
        if p is None:
            return "S"
        for pos, name in (target_names or {}).items():
            if np.linalg.norm(np.asarray(pos) - p) < 0.05:
                return name
        return f"D{sum(1 for leg in legs if leg.is_delivery) + 1}"

    prev = legs[-1].target_m if legs else None
    if not legs:
        return f"S->{label(target)}"
    prev_label = legs[-1].name.split("->")[-1] if prev is not None else "S"
    return f"{prev_label}->{label(target)}"
