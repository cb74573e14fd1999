"""A sortie's mission flown from one of the truck's pads, and the same sortie at another altitude.

Sorties are planned from the truck point (``gcs.mission.sorties``); a fleet's
drone flies one from its own pad. The pad's mission is the planned one with:

* item 0 and the takeoff on the pad (straight up to ``takeoff_altitude_m``),
  then a hop, inside the column, to the planned takeoff point above the truck;
* the return ending at the pad's **holding point** instead of above the truck,
  then above the pad and ``NAV_LAND`` on it: a drone that finds the column busy
  is held at the holding point (``MAV_CMD_DO_PAUSE_CONTINUE``), outside the
  column and never over another drone (each pad has its own point, 15 m or
  more from the others, ``protocol.scenario``).

New segments are checked against the city with the planner's collision world
(python-fcl swept spheres); a blocked one is a :class:`PadMissionError`.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.mission.builder import FRAME, Mission, MissionBuildError, mission_from_items
from gcs.planning.collision_world import CollisionWorld
from protocol.mission_items import MissionItem
from protocol.scenario import Scenario

NAV = {mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_LAND}


class PadMissionError(MissionBuildError):
    """A pad's mission cannot be built (a new segment is blocked); the message says which."""


def _item(seq: int, command: int, scenario: Scenario, p_m, current: int = 0) -> MissionItem:
    lat, lon, alt = scenario.home.to_int(p_m)
    return MissionItem(seq=seq, command=command, frame=FRAME, current=current,
                       x=lat, y=lon, z=float(np.float32(alt)))


def _renumber(items: list[MissionItem]) -> tuple[MissionItem, ...]:
    return tuple(dataclasses.replace(it, seq=i, current=1 if i == 0 else 0) for i, it in enumerate(items))


def _pos(scenario: Scenario, it: MissionItem) -> np.ndarray:
    return scenario.home.from_int(it.x, it.y, it.z)


def holding_point_m(scenario: Scenario, pad_index: int) -> np.ndarray | None:
    """Pad ``pad_index``'s holding point (ENU m), None for a truck without holding points."""
    points = scenario.truck.holding_points_m
    if not points:
        return None
    return np.asarray(points[pad_index % len(points)], float)


def mission_for_pad(mission: Mission, scenario: Scenario, pad_index: int,
                    world: CollisionWorld | None = None) -> Mission:
    """``mission`` (planned from the truck point) flown from pad ``pad_index`` (module docstring)."""
    truck = scenario.truck
    if not 0 <= pad_index < len(truck.pads_m):
        raise PadMissionError(f"pad {pad_index}: the truck has {len(truck.pads_m)} pad(s)")
    world = world or CollisionWorld.from_scenario(scenario)
    items = list(mission.items)
    if items[-1].command != mavlink.MAV_CMD_NAV_LAND or items[1].command != mavlink.MAV_CMD_NAV_TAKEOFF:
        raise PadMissionError("mission does not start with a takeoff and end with NAV_LAND")
    pad = np.asarray(truck.pad_position_m(pad_index), float)
    up = scenario.limits.takeoff_altitude_m
    above_pad = pad + [0.0, 0.0, up]
    above_truck = _pos(scenario, items[1])
    out = [_item(0, mavlink.MAV_CMD_NAV_WAYPOINT, scenario, pad, current=1),
           _item(1, mavlink.MAV_CMD_NAV_TAKEOFF, scenario, above_pad)]
    if np.linalg.norm(above_truck - above_pad) > 0.05:
        out.append(_item(2, mavlink.MAV_CMD_NAV_WAYPOINT, scenario, above_truck))
    body = items[2:-1]
    hold = holding_point_m(scenario, pad_index)
    if hold is not None:
        # Leave the route before its last waypoint above the truck: fly to the holding point.
        nav_idx = [i for i, it in enumerate(body) if it.command in NAV]
        last = body[nav_idx[-1]] if nav_idx else None
        near = last is not None and (np.linalg.norm(_pos(scenario, last)[:2] - above_truck[:2])
                                     < truck.column_radius_m)
        if near:
            prev = _pos(scenario, body[nav_idx[-2]]) if len(nav_idx) > 1 else above_truck
            if world.segment_free(prev, hold):
                body = body[:nav_idx[-1]] + body[nav_idx[-1] + 1:]
            elif not world.segment_free(_pos(scenario, last), hold):
                raise PadMissionError(f"pad {pad_index}: the holding point {hold.round(1).tolist()} "
                                      "cannot be reached from the route's end without touching the city")
        body = [*body, _item(0, mavlink.MAV_CMD_NAV_WAYPOINT, scenario, hold)]
        if not world.segment_free(hold, above_pad):
            raise PadMissionError(f"pad {pad_index}: holding point {hold.round(1).tolist()} -> above the "
                                  "pad is blocked")
    out += body
    out.append(_item(0, mavlink.MAV_CMD_NAV_WAYPOINT, scenario, above_pad))
    out.append(_item(0, mavlink.MAV_CMD_NAV_LAND, scenario, pad))
    return _parse(_renumber(out), scenario, mission)


def _parse(items, scenario: Scenario, like: Mission) -> Mission:
    names = {tuple(float(v) for v in t.position_m): t.name for t in scenario.targets}
    return mission_from_items(items, scenario.home, target_names=names,
                              leg_names=[leg.name for leg in like.legs])


def mission_at_altitude(mission: Mission, scenario: Scenario, offset_m: float,
                        world: CollisionWorld | None = None) -> Mission | None:
    """The same sortie with its cruise points ``offset_m`` higher; None where the city is in the way.

    The takeoff, the balconies with their straight approaches (the waypoint before
    each balcony) and the column (the truck's takeoff point, holding point, above
    the pad, landing) stay where they are: only the waypoints between them move,
    and every segment that changes is checked with the planner's swept-sphere query.
    """
    world = world or CollisionWorld.from_scenario(scenario)
    items = list(mission.items)
    fixed = {0, 1, len(items) - 1, len(items) - 2}
    nav = [i for i, it in enumerate(items) if it.command in NAV]
    for leg in mission.legs:
        if leg.balcony_seq is not None:
            fixed.add(leg.balcony_seq)
            before = [i for i in nav if i < leg.balcony_seq]
            if before:
                fixed.add(before[-1])
            after = [i for i in nav if i > leg.balcony_seq]
            if after:
                fixed.add(after[0])
    if len(nav) >= 3:
        fixed.add(nav[1])
        fixed.add(nav[2])  # the hop to above the truck / the route's first point
        fixed.add(nav[-3])  # the holding point
    moved = False
    new = []
    for i, it in enumerate(items):
        if it.command == mavlink.MAV_CMD_NAV_WAYPOINT and i not in fixed:
            p = _pos(scenario, it) + [0.0, 0.0, offset_m]
            lat, lon, alt = scenario.home.to_int(p)
            it = dataclasses.replace(it, x=lat, y=lon, z=float(np.float32(alt)))
            moved = True
        new.append(it)
    if not moved:
        return None
    pts = [_pos(scenario, it) for it in new if it.command in NAV]
    radius = world.radius_m
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        if not world.segment_free(a, b, radius_m=min(radius, scenario.limits.vehicle_radius_m
                                                     + scenario.limits.balcony_margin_m)
                                  if _near_target(scenario, a, b) else radius):
            return None
    return _parse(tuple(new), scenario, mission)


def _near_target(scenario: Scenario, a, b) -> bool:
    """A segment that ends at a balcony is its approach (flown with the balcony margin)."""
    return any(min(np.linalg.norm(np.asarray(t.position_m) - a), np.linalg.norm(np.asarray(t.position_m) - b))
               < 1e-2 for t in scenario.targets)


__all__ = ["PadMissionError", "holding_point_m", "mission_at_altitude", "mission_for_pad"]
