"""Mission executor: runs the stored MissionItems as ArduCopter's AUTO mode does.

Pure logic: ``update(t_s, estimate)`` returns a setpoint plus notices (items
reached, parcels released, text for the ground station); nothing here reads a
clock or a socket. Positions are local ENU metres about the scenario home;
item lat/lon (1e-7 deg, ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``) are converted
with :mod:`protocol.geodesy` once, when the mission is loaded.

Flight tasks (hold, climb, follow a polyline, land) are small objects with
``update(t_s, estimate) -> (Setpoint, done)``; the executor chains them per
mission item and the commander reuses them for BRAKE/LOITER/RTL/LAND.

Item semantics (ArduPilot's, where it has one):

* item 0 is home and is never flown; a mission starts at seq 1;
* ``NAV_TAKEOFF`` climbs vertically to ``z`` above home, at least 1 m (a ``z`` below
  the vehicle is a height above the launch point: :func:`takeoff_target_z`);
* ``NAV_WAYPOINT`` follows the line from the previous waypoint (cross-track
  control in the guidance), slows before turns, is reached inside ``param2``
  (acceptance radius, 0 -> the default) and then holds ``param1`` seconds.
  A waypoint followed by ``DO_GRIPPER`` release is a *delivery*: it is reached
  only within 0.3 m at under 0.1 m/s;
* ``DO_GRIPPER`` (param2 = ``GRIPPER_ACTION_RELEASE``) releases a parcel; its
  param3, empty in MAVLink's definition (ArduPilot ignores it), is this
  project's convention for the parcel's mass in kg (0: not declared), so the
  vehicle knows what it carries (:meth:`MissionExecutor.declared_payload_kg`);
* ``DO_CHANGE_SPEED`` (param2 m/s) changes the cruise speed;
* ``NAV_RETURN_TO_LAUNCH`` flies back along the path flown (SmartRTL), shortcut
  where the vehicle's city map shows a straight segment clear with the safety
  margin (:func:`shortcut_return`), and lands;
* ``NAV_LAND`` flies level to above the point (lat/lon 0: here), descends
  vertically, detects touchdown and disarms.

MISSION_ITEM_REACHED is sent when an item completes (after its hold), with the
STATUSTEXT "Reached command #N" for NAV items, as ArduCopter does.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.messages import Estimate, Setpoint
from protocol.geodesy import GeoOrigin
from protocol.mission_items import MissionItem
from protocol.obstacles import ObstacleSet
from protocol.scenario import Bounds, Scenario

# --------------------------------------------------------------------------
# Notices: what the executor and commander tell the node to report


@dataclass(frozen=True)
class StatusText:
    severity: int
    """MAV_SEVERITY_*."""
    text: str


@dataclass(frozen=True)
class ItemReached:
    seq: int


@dataclass(frozen=True)
class CurrentChanged:
    seq: int


@dataclass(frozen=True)
class ParcelReleased:
    seq: int
    count: int
    position_m: tuple[float, float, float]
    mass_kg: float = 0.0
    """The mass the mission declared for it (DO_GRIPPER param3; 0: not declared)."""


@dataclass(frozen=True)
class LandedAndDisarm:
    """Touchdown detected at the end of a landing: the commander disarms."""


Notice = StatusText | ItemReached | CurrentChanged | ParcelReleased | LandedAndDisarm


# --------------------------------------------------------------------------
# Parameters


@dataclass(frozen=True)
class ExecutorConfig:
    cruise_speed_mps: float = 10.0
    climb_speed_mps: float = 2.5
    land_speed_mps: float = 1.5
    """Descent speed until ``land_slow_height_m`` above the expected ground."""
    land_final_speed_mps: float = 0.5
    land_slow_height_m: float = 5.0
    waypoint_radius_m: float = 2.0
    """Acceptance radius when an item's param2 is 0 (ArduCopter WPNAV_RADIUS)."""
    delivery_radius_m: float = 0.3
    delivery_speed_mps: float = 0.1
    takeoff_tolerance_m: float = 0.5
    touchdown_time_s: float = 1.0
    """Descent stalled this long (while commanding descent) = touchdown."""


# --------------------------------------------------------------------------
# Guidance interface (implemented by autopilot.guidance)


class PathFollower(Protocol):
    """Turns a segment of the path into a setpoint (cross-track control, slowing for turns)."""

    def setpoint(
        self,
        estimate: Estimate,
        start_m: np.ndarray,
        end_m: np.ndarray,
        next_m: np.ndarray | None,
        speed_mps: float,
    ) -> Setpoint:
        """``next_m`` is the point after ``end_m`` (None: stop at ``end_m``)."""
        ...

    # Optional: ``reached(estimate, start_m, end_m, next_m, speed_mps) -> bool`` says a corner
    # has been rounded; a PathTask then moves on even outside its acceptance radius.


def takeoff_target_z(altitude_m: float, z_now_m: float) -> float:
    """Where NAV_TAKEOFF climbs to: its altitude above home, at least 1 m above here.

    An altitude below where the vehicle stands cannot mean "above home" (home is
    the scenario origin, the truck may stand higher), so it is taken as a height
    above the launch point, as a pilot asking MAVSDK for 2.5 m means it.
    """
    if altitude_m < z_now_m:
        return z_now_m + max(altitude_m, 1.0)
    return max(altitude_m, z_now_m + 1.0)


def _yaw_towards(a: np.ndarray, b: np.ndarray, default: float) -> float:
    d = b[:2] - a[:2]
    if float(np.hypot(d[0], d[1])) < 0.5:
        return default
    return math.atan2(d[1], d[0])


def yaw_of(estimate: Estimate) -> float:
    """ENU yaw (rad) of an estimate's quaternion [w, x, y, z]."""
    w, x, y, z = (float(v) for v in estimate.quaternion)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


# --------------------------------------------------------------------------
# Flight tasks


class HoldTask:
    """Hold a position (BRAKE, LOITER, waypoint hold). Never done by itself."""

    def __init__(self, position_m: np.ndarray, yaw_rad: float):
        self.position_m = np.array(position_m, dtype=float)
        self.yaw_rad = yaw_rad

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        return Setpoint(self.position_m.copy(), yaw_rad=self.yaw_rad), False


class ClimbTask:
    """Vertical climb (or descent) at ``speed_mps`` to ``target_z_m`` over a fixed point."""

    def __init__(self, xy_m: np.ndarray, start_z_m: float, target_z_m: float, speed_mps: float,
                 yaw_rad: float, tolerance_m: float, t0_s: float):
        self.xy = np.array(xy_m[:2], dtype=float)
        self.z0, self.z1 = float(start_z_m), float(target_z_m)
        self.speed = speed_mps
        self.yaw = yaw_rad
        self.tol = tolerance_m
        self.t0 = t0_s

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        # A moving setpoint with a feed-forward velocity: a smooth climb, not a step.
        dz = self.z1 - self.z0
        travelled = min(abs(dz), self.speed * max(0.0, t_s - self.t0))
        z = self.z0 + math.copysign(travelled, dz)
        vz = 0.0 if travelled >= abs(dz) else math.copysign(self.speed, dz)
        sp = Setpoint(np.array([self.xy[0], self.xy[1], z]), np.array([0.0, 0.0, vz]), yaw_rad=self.yaw)
        done = travelled >= abs(dz) and abs(float(estimate.position_m[2]) - self.z1) < self.tol
        return sp, done


class PathTask:
    """Follow a polyline; done within ``final_radius_m`` of the last point below ``final_speed_mps``."""

    def __init__(self, points: Sequence[np.ndarray], follower: PathFollower, speed_mps: float,
                 radius_m: float, final_radius_m: float, final_speed_mps: float = math.inf,
                 next_after_m: np.ndarray | None = None, yaw_rad: float = 0.0):
        self.points = [np.array(p, dtype=float) for p in points]
        if len(self.points) < 2:
            self.points = [self.points[0], self.points[0]]
        self.follower = follower
        self.speed = speed_mps
        self.radius = radius_m
        self.final_radius = final_radius_m
        self.final_speed = final_speed_mps
        self.next_after = next_after_m
        self.i = 0
        self.yaw = yaw_rad
        self._reached = getattr(follower, "reached", None)

    def _advance(self, estimate: Estimate, p: np.ndarray) -> None:
        # Next segment when inside the radius of this segment's end, past it along-track, or
        # (guidance) round its corner: a sharp turn's fillet never comes near the vertex.
        while self.i < len(self.points) - 2:
            a, b, c = self.points[self.i], self.points[self.i + 1], self.points[self.i + 2]
            ab = b - a
            L2 = float(ab @ ab)
            past = L2 > 0 and float((p - a) @ ab) / L2 >= 1.0
            if (past or float(np.linalg.norm(p - b)) <= self.radius
                    or (self._reached is not None and self._reached(estimate, a, b, c, self.speed))):
                self.i += 1
            else:
                break

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        p = np.asarray(estimate.position_m, dtype=float)
        self._advance(estimate, p)
        a, b = self.points[self.i], self.points[self.i + 1]
        last = self.i == len(self.points) - 2
        nxt = self.next_after if last else self.points[self.i + 2]
        sp = self.follower.setpoint(estimate, a, b, nxt, self.speed)
        if not last:
            return sp, False
        if nxt is not None and self._reached is not None and self._reached(estimate, a, b, nxt, self.speed):
            # A corner the path rounds (a fillet may pass farther from the vertex than a small radius).
            return sp, True
        done = (
            float(np.linalg.norm(p - b)) <= self.final_radius
            and float(np.linalg.norm(estimate.velocity_mps)) <= self.final_speed
        )
        return sp, done


class LandTask:
    """Vertical descent over ``xy_m``; done on touchdown (descent stalled while commanded).

    The vehicle cannot see the ground, so touchdown is what a land detector
    sees: a descent commanded for ``touchdown_time_s`` with the estimated
    vertical speed near zero, after the descent had a chance to start.
    """

    def __init__(self, xy_m: np.ndarray, ground_z_m: float, cfg: ExecutorConfig, yaw_rad: float,
                 t0_s: float, start_z_m: float):
        self.xy = np.array(xy_m[:2], dtype=float)
        self.ground_z = ground_z_m
        self.cfg = cfg
        self.yaw = yaw_rad
        self.t0 = t0_s
        self.z_sp = float(start_z_m)
        self.t_last = t0_s
        self.stall_since: float | None = None

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        dt = max(0.0, t_s - self.t_last)
        self.t_last = t_s
        z = float(estimate.position_m[2])
        height = z - self.ground_z
        v = self.cfg.land_speed_mps if height > self.cfg.land_slow_height_m else self.cfg.land_final_speed_mps
        # The setpoint leads the vehicle by at most 1 m so it cannot wind far into the ground.
        self.z_sp = max(self.z_sp - v * dt, z - 1.0)
        sp = Setpoint(np.array([self.xy[0], self.xy[1], self.z_sp]), np.array([0.0, 0.0, -v]),
                      yaw_rad=self.yaw)
        vz = float(estimate.velocity_mps[2])
        stalled = abs(vz) < 0.1 and t_s - self.t0 > 2.0
        if stalled:
            if self.stall_since is None:
                self.stall_since = t_s
        else:
            self.stall_since = None
        done = self.stall_since is not None and t_s - self.stall_since >= self.cfg.touchdown_time_s
        return sp, done


class SequenceTask:
    """Run tasks one after another; done when the last is."""

    def __init__(self, factories: Sequence[Callable[[float, Estimate], object]]):
        self.factories = list(factories)
        self.task = None

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        while True:
            if self.task is None:
                self.task = self.factories.pop(0)(t_s, estimate)
            sp, done = self.task.update(t_s, estimate)
            if not done:
                return sp, False
            if not self.factories:
                return sp, True
            self.task = None


# --------------------------------------------------------------------------
# The SmartRTL trail


def simplify_polyline(points: np.ndarray, tolerance_m: float) -> np.ndarray:
    """Ramer-Douglas-Peucker: keep the points needed to stay within ``tolerance_m`` of the track."""
    pts = np.asarray(points, dtype=float)
    n = len(pts)
    if n <= 2:
        return pts
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = pts[i], pts[j]
        ab = b - a
        L2 = float(ab @ ab)
        seg = pts[i + 1:j]
        if L2 == 0.0:
            d = np.linalg.norm(seg - a, axis=1)
        else:
            s = np.clip((seg - a) @ ab / L2, 0.0, 1.0)
            d = np.linalg.norm(seg - (a + s[:, None] * ab), axis=1)
        k = int(np.argmax(d))
        if d[k] > tolerance_m:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return pts[keep]


class _LoopPruner:
    """Cuts loops as points arrive (SmartRTL's loop pruning), O(1) per point.

    A new point within ``reach_m`` of an earlier kept point (not one of the last
    two) drops every point in between: the shortcut is at most ``reach_m`` long
    between two points that were both flown, so it stays in the free space the
    vehicle just crossed. Earlier points are found in a hash grid of
    ``reach_m`` cells, so a long trail costs no more per point than a short one
    (a scan of the whole trail per point made a 9 km trail take a second).
    Works on ``points`` in place.
    """

    def __init__(self, reach_m: float, points: list[np.ndarray]):
        self.reach_m = float(reach_m)
        self.points = points
        self._serials: list[int] = []
        self._cells: dict[tuple[int, int, int], list[tuple[int, int]]] = {}
        self._next_serial = 0
        kept = list(points)
        points.clear()
        for p in kept:
            self.add(p)

    def _cell(self, p) -> tuple[int, int, int]:
        r = self.reach_m
        return (math.floor(float(p[0]) / r), math.floor(float(p[1]) / r), math.floor(float(p[2]) / r))

    def loop_start(self, p) -> int | None:
        """Index of the nearest earlier point within reach (not the last two), or None."""
        m = len(self.points) - 2
        if m <= 0:
            return None
        px, py, pz = float(p[0]), float(p[1]), float(p[2])
        cx, cy, cz = self._cell(p)
        best, best_d2 = None, self.reach_m * self.reach_m
        serials, pts = self._serials, self.points
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for idx, serial in self._cells.get((cx + dx, cy + dy, cz + dz), ()):
                        if idx >= m or serials[idx] != serial:
                            continue  # one of the last two, or cut out by an earlier loop
                        q = pts[idx]
                        d2 = (float(q[0]) - px) ** 2 + (float(q[1]) - py) ** 2 + (float(q[2]) - pz) ** 2
                        if d2 < best_d2 or (d2 == best_d2 and (best is None or idx < best)):
                            best, best_d2 = idx, d2
        return best

    def add(self, p: np.ndarray) -> None:
        k = self.loop_start(p)
        if k is not None:
            del self.points[k + 1:]
            del self._serials[k + 1:]
        idx, serial = len(self.points), self._next_serial
        self._next_serial += 1
        self.points.append(p)
        self._serials.append(serial)
        self._cells.setdefault(self._cell(p), []).append((idx, serial))

    def clear(self) -> None:
        self.points.clear()
        self._serials.clear()
        self._cells.clear()


def prune_loops(points: np.ndarray, reach_m: float) -> np.ndarray:
    """Cut out loops: where the track comes back within ``reach_m`` of an earlier point, skip between.

    The shortcut is at most ``reach_m`` long between two points that were both
    flown, so it stays in the free space the vehicle just crossed (SmartRTL's
    loop pruning; :class:`_LoopPruner`).
    """
    out: list[np.ndarray] = []
    pruner = _LoopPruner(reach_m, out)
    for p in np.asarray(points, dtype=float):
        pruner.add(p)
    return np.asarray(out)


@dataclass
class BreadcrumbTrail:
    """The flown track, recorded every ``spacing_m`` (SmartRTL's SRTL_ACCURACY), loops pruned as it goes."""

    spacing_m: float = 2.0
    simplify_m: float = 0.1
    """Largest departure of the return path from the flown track (balconies are 0.8 m from walls)."""
    points: list[np.ndarray] = field(default_factory=list)
    _pruner: _LoopPruner = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._pruner = _LoopPruner(self.spacing_m * 0.75, self.points)

    def record(self, position_m: np.ndarray) -> None:
        if self.points:
            last = self.points[-1]
            dx, dy, dz = (float(position_m[0] - last[0]), float(position_m[1] - last[1]),
                          float(position_m[2] - last[2]))
            if dx * dx + dy * dy + dz * dz < self.spacing_m * self.spacing_m:
                return
        self._pruner.add(np.array(position_m, dtype=float))

    def clear(self) -> None:
        self._pruner.clear()

    def return_path(self, here_m: np.ndarray) -> np.ndarray:
        """From here back along the track to its first point (the launch point)."""
        here = np.array(here_m, dtype=float)
        k = self._pruner.loop_start(here)
        track = [*(self.points if k is None else self.points[:k + 1]), here]
        return simplify_polyline(np.asarray(track)[::-1], self.simplify_m)


# --------------------------------------------------------------------------
# The return path: the trail, shortcut through the free space the map shows


def polyline_length_m(points: Sequence[Sequence[float]]) -> float:
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


@dataclass(frozen=True)
class ReturnMap:
    """What the vehicle knows of the city for its return (the scenario's obstacles and bounds).

    A straight segment is usable when a sphere of ``radius_m`` (vehicle radius
    + safety margin) swept along it touches no obstacle (one exact capsule
    query, :meth:`protocol.obstacles.ObstacleSet.segment_free`), stays inside
    the bounds under the ceiling and above the ground (z = 0). The free box
    left by bounds and ground is convex, so that part checks end points only.
    """

    obstacles: ObstacleSet
    bounds: Bounds
    radius_m: float
    max_queries: int = 256
    """Segment queries allowed per return (10-40 us each in Manhattan, 0.5 ms at worst)."""

    def __post_init__(self) -> None:
        if not (self.radius_m > 0 and math.isfinite(self.radius_m)):
            raise ValueError(f"ReturnMap.radius_m = {self.radius_m!r}: must be a positive number")
        if self.max_queries < 1:
            raise ValueError(f"ReturnMap.max_queries = {self.max_queries!r}: must be at least 1")

    @classmethod
    def from_scenario(cls, scenario: Scenario, max_queries: int = 256) -> ReturnMap:
        """The scenario's obstacles with the truck pad, bounds, and its vehicle radius + safety margin."""
        lim = scenario.limits
        return cls(ObstacleSet(scenario.all_obstacles), scenario.bounds,
                   lim.vehicle_radius_m + lim.safety_margin_m, max_queries)

    def segment_free(self, a: Sequence[float], b: Sequence[float]) -> bool:
        r = self.radius_m
        lo, hi = self.bounds.min_m, self.bounds.max_m
        ground = max(lo[2], 0.0)
        for p in (a, b):
            if not (lo[0] + r <= p[0] <= hi[0] - r and lo[1] + r <= p[1] <= hi[1] - r
                    and ground + r < p[2] <= hi[2] - r):
                return False
        return self.obstacles.segment_free(a, b, r)


def shortcut_return(points: Sequence[Sequence[float]], segment_free: Callable[[tuple, tuple], bool],
                    max_queries: int, candidates: int = 8) -> tuple[np.ndarray, int, bool]:
    """Greedy shortcut of a polyline: from each kept point jump to the farthest point seen free.

    ``points`` runs from here to home along the trail; the result keeps both
    ends and a subsequence of the points between, so where no shortcut is
    found the vehicle flies the trail segment it already flew. Per jump, while
    the budget left is at least twice the points left: the exact farthest free
    point, scanning back from the end; otherwise the end point, then
    ``candidates`` points spread over what is left (farthest first), then a
    binary search between the farthest free candidate and the next blocked one.
    A point whose own sphere is not free (a balcony approach, flown with a
    smaller margin) is left along the trail at the cost of one query. At most
    ``max_queries`` segment queries in all (the search runs inside the control
    loop when a return starts); when they run out, the rest of the trail is
    kept as it is.

    Returns the path, the number of queries made and whether the budget ran out.
    """
    pts = [tuple(float(v) for v in p) for p in points]
    n = len(pts)
    if n <= 2:
        return np.asarray(pts, dtype=float).reshape(-1, 3), 0, False
    queries = 0

    def free(i: int, j: int) -> bool:
        nonlocal queries
        queries += 1
        return segment_free(pts[i], pts[j])

    keep = [0]
    i = 0
    exhausted = False
    while i < n - 2:
        if queries >= max_queries:
            exhausted = True
            break
        best = i + 1
        if not free(i, i):  # this point sits inside the margin: follow the trail out
            keep.append(best)
            i = best
            continue
        left = n - 2 - i  # points strictly between here and the end
        if left <= (max_queries - queries) // 2:
            # Budget to spare: the exact farthest free point, scanning back from the end.
            for j in range(n - 1, i + 1, -1):
                if queries >= max_queries:
                    break
                if free(i, j):
                    best = j
                    break
        elif queries < max_queries and free(i, n - 1):
            best = n - 1
        else:
            # Farthest-first candidates; hi is the nearest blocked point beyond the best free one.
            step = max(1, (n - 1 - (i + 1)) // candidates)
            hi = n - 1
            for j in range(n - 1 - step, i + 1, -step):
                if queries >= max_queries:
                    break
                if free(i, j):
                    best = j
                    break
                hi = j
            while hi - best > 1 and queries < max_queries:
                mid = (best + hi) // 2
                if free(i, mid):
                    best = mid
                else:
                    hi = mid
        keep.append(best)
        i = best
    keep.extend(range(keep[-1] + 1, n))
    return np.asarray([pts[k] for k in keep], dtype=float), queries, exhausted


@dataclass(frozen=True)
class ReturnPlan:
    """The path a return flies, what the plain trail would have been, and what the search cost."""

    path_m: np.ndarray
    trail_m: np.ndarray
    queries: int
    budget_exhausted: bool

    @property
    def length_m(self) -> float:
        return polyline_length_m(self.path_m)

    @property
    def trail_length_m(self) -> float:
        return polyline_length_m(self.trail_m)


# --------------------------------------------------------------------------
# Validation at upload

_NAV = {
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_LAND,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
}
_DO = {mavlink.MAV_CMD_DO_GRIPPER, mavlink.MAV_CMD_DO_CHANGE_SPEED}
SUPPORTED_COMMANDS = frozenset(_NAV | _DO)
_POSITION_FRAMES = {
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL,
}
_ANY_FRAME = {*_POSITION_FRAMES, mavlink.MAV_FRAME_MISSION}


def validate_item(item: MissionItem) -> int:
    """MAV_MISSION_ACCEPTED or the MAV_MISSION_RESULT that names what is wrong with one item."""
    if item.mission_type != mavlink.MAV_MISSION_TYPE_MISSION:
        return mavlink.MAV_MISSION_UNSUPPORTED
    if item.seq == 0:
        return mavlink.MAV_MISSION_ACCEPTED  # home: stored, never flown
    if item.command not in SUPPORTED_COMMANDS:
        return mavlink.MAV_MISSION_UNSUPPORTED
    params = (item.param1, item.param2, item.param3, item.param4, item.z)
    if not all(math.isfinite(v) for v in params):
        bad = next(i for i, v in enumerate(params) if not math.isfinite(v))
        return (mavlink.MAV_MISSION_INVALID_PARAM1, mavlink.MAV_MISSION_INVALID_PARAM2,
                mavlink.MAV_MISSION_INVALID_PARAM3, mavlink.MAV_MISSION_INVALID_PARAM4,
                mavlink.MAV_MISSION_INVALID_PARAM7)[bad]
    if item.command in _NAV:
        if item.frame not in _POSITION_FRAMES:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        if not -900_000_000 <= item.x <= 900_000_000:
            return mavlink.MAV_MISSION_INVALID_PARAM5_X
        if not -1_800_000_000 <= item.y <= 1_800_000_000:
            return mavlink.MAV_MISSION_INVALID_PARAM6_Y
    elif item.frame not in _ANY_FRAME:
        return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    if item.command == mavlink.MAV_CMD_NAV_WAYPOINT:
        if item.param1 < 0:
            return mavlink.MAV_MISSION_INVALID_PARAM1
        if item.param2 < 0:
            return mavlink.MAV_MISSION_INVALID_PARAM2
    if item.command == mavlink.MAV_CMD_DO_GRIPPER and item.param2 not in (
        mavlink.GRIPPER_ACTION_RELEASE, mavlink.GRIPPER_ACTION_GRAB
    ):
        return mavlink.MAV_MISSION_INVALID_PARAM2
    if item.command == mavlink.MAV_CMD_DO_CHANGE_SPEED and not (item.param2 == -1 or 0 < item.param2 <= 30):
        return mavlink.MAV_MISSION_INVALID_PARAM2
    return mavlink.MAV_MISSION_ACCEPTED


def validate_mission(items: Sequence[MissionItem]) -> int:
    """Every item valid and seqs 0..n-1 in order."""
    for i, it in enumerate(items):
        if it.seq != i:
            return mavlink.MAV_MISSION_INVALID_SEQUENCE
        r = validate_item(it)
        if r != mavlink.MAV_MISSION_ACCEPTED:
            return r
    return mavlink.MAV_MISSION_ACCEPTED


# --------------------------------------------------------------------------
# The executor


class MissionState:
    """MISSION_STATE_* values MISSION_CURRENT carries."""

    NO_MISSION = mavlink.MISSION_STATE_NO_MISSION
    NOT_STARTED = mavlink.MISSION_STATE_NOT_STARTED
    ACTIVE = mavlink.MISSION_STATE_ACTIVE
    PAUSED = mavlink.MISSION_STATE_PAUSED
    COMPLETE = mavlink.MISSION_STATE_COMPLETE


class MissionExecutor:
    """Runs the stored mission in AUTO. ``return_path(here)`` gives the SmartRTL trail.

    With a ``return_map`` the trail is shortcut through the free space the map
    shows (:func:`shortcut_return`); without one it is flown as recorded.
    ``last_return`` is the latest return's plan (the commander reports it).
    """

    def __init__(self, origin: GeoOrigin, follower: PathFollower, cfg: ExecutorConfig,
                 truck_m: np.ndarray, truck_pad_half_m: tuple[float, float],
                 return_path: Callable[[np.ndarray], np.ndarray],
                 return_map: ReturnMap | None = None):
        self.origin = origin
        self.return_map = return_map
        self.last_return: ReturnPlan | None = None
        self.follower = follower
        self.cfg = cfg
        self.truck_m = np.asarray(truck_m, dtype=float)
        self.pad_half = truck_pad_half_m
        self.return_path = return_path
        self.items: list[MissionItem] = []
        self.positions: list[np.ndarray | None] = []
        self.seq = 0
        self.state = MissionState.NO_MISSION
        self.task = None
        self.cruise_speed_mps = cfg.cruise_speed_mps
        self.parcels_delivered = 0
        self._last_nav_m: np.ndarray | None = None
        self._notices: list[Notice] = []

    # -- mission storage -------------------------------------------------

    def load(self, items: Sequence[MissionItem]) -> None:
        """A new mission (validated by the upload); resets progress."""
        self.items = list(items)
        self.positions = [self._position(it) for it in self.items]
        self.seq = 0
        self.task = None
        self.state = MissionState.NOT_STARTED if len(self.items) > 1 else MissionState.NO_MISSION

    @property
    def valid(self) -> bool:
        return len(self.items) > 1

    def releases(self) -> list[tuple[int, np.ndarray | None, float]]:
        """Every parcel release in the mission: (seq, the balcony before it, declared kg)."""
        out = []
        last = None
        for it, pos in zip(self.items, self.positions, strict=True):
            if pos is not None:
                last = pos
            if it.command == mavlink.MAV_CMD_DO_GRIPPER and it.param2 == mavlink.GRIPPER_ACTION_RELEASE:
                out.append((it.seq, last, max(0.0, float(it.param3))))
        return out

    def declared_payload_kg(self) -> float:
        """What the mission says the vehicle carries at takeoff: its parcels' declared masses."""
        return sum(m for _, _, m in self.releases())

    @property
    def total(self) -> int:
        """MISSION_CURRENT.total: the item count without home."""
        return max(0, len(self.items) - 1)

    def ground_z_at(self, p: np.ndarray) -> float:
        """The ground the autopilot knows: the truck pad's top over the pad, else z = 0."""
        dx, dy = abs(p[0] - self.truck_m[0]), abs(p[1] - self.truck_m[1])
        if dx <= self.pad_half[0] and dy <= self.pad_half[1]:
            return float(self.truck_m[2])
        return 0.0

    def _position(self, it: MissionItem) -> np.ndarray | None:
        if it.command not in _NAV or (it.x == 0 and it.y == 0):
            return None
        p = self.origin.from_int(it.x, it.y, it.z)
        if it.frame in (mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL):
            p[2] = self.origin.up_from_amsl_m(it.z)  # the item's altitude is AMSL, not above home
        return p

    # -- control ------------------------------------------------------------

    def start(self, seq: int = 1) -> list[Notice]:
        """Start (or restart) at ``seq`` (MISSION_START, entering AUTO)."""
        if not self.valid:
            return []
        self.seq = min(max(1, seq), len(self.items) - 1)
        self.task = None
        self._last_nav_m = None
        self.state = MissionState.ACTIVE
        return [CurrentChanged(self.seq)]

    def resume(self) -> list[Notice]:
        """Continue the current item from here (re-entering AUTO mid-mission)."""
        if self.state in (MissionState.PAUSED, MissionState.ACTIVE):
            self.task = None
            self._last_nav_m = None
            self.state = MissionState.ACTIVE
            return [CurrentChanged(self.seq)]
        return self.start(1)

    def pause(self) -> None:
        if self.state == MissionState.ACTIVE:
            self.state = MissionState.PAUSED
            self.task = None

    def set_current(self, seq: int) -> bool:
        """MISSION_SET_CURRENT: jump to ``seq`` (False when out of range)."""
        if not 0 <= seq < len(self.items):
            return False
        self.seq = max(1, seq)
        self.task = None
        self._last_nav_m = None
        if self.state == MissionState.COMPLETE:
            self.state = MissionState.PAUSED
        return True

    @property
    def in_progress(self) -> bool:
        return self.state in (MissionState.ACTIVE, MissionState.PAUSED)

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, list[Notice]]:
        """One step in AUTO. Call only while ACTIVE (after ``start``/``resume``)."""
        notices, self._notices = self._notices, []
        for _ in range(len(self.items) + 1):  # DO items complete instantly; bounded loop
            if self.state != MissionState.ACTIVE:
                break
            if self.task is None:
                self.task = self._make_task(t_s, estimate)
                if self.task is None:  # a DO item, done on the spot
                    notices += self._complete_item(t_s, estimate)
                    continue
            sp, done = self.task.update(t_s, estimate)
            if not done:
                return sp, notices
            notices += self._complete_item(t_s, estimate)
        # Complete (or nothing to do): hold where we are.
        return Setpoint(np.array(estimate.position_m, dtype=float), yaw_rad=yaw_of(estimate)), notices

    # -- items ----------------------------------------------------------------

    def _is_delivery(self, seq: int) -> bool:
        nxt = seq + 1
        return (
            nxt < len(self.items)
            and self.items[nxt].command == mavlink.MAV_CMD_DO_GRIPPER
            and self.items[nxt].param2 == mavlink.GRIPPER_ACTION_RELEASE
        )

    def _next_nav_position(self, seq: int) -> np.ndarray | None:
        """Where the path turns after ``seq`` (None: it stops there)."""
        it = self.items[seq]
        if it.param1 > 0 or self._is_delivery(seq):
            return None
        for k in range(seq + 1, len(self.items)):
            if self.items[k].command == mavlink.MAV_CMD_NAV_WAYPOINT:
                return self.positions[k]
            if self.items[k].command in _NAV:
                return None
        return None

    def _make_task(self, t_s: float, est: Estimate):
        it = self.items[self.seq]
        here = np.array(est.position_m, dtype=float)
        yaw = yaw_of(est)
        cfg = self.cfg
        cmd = it.command
        if cmd == mavlink.MAV_CMD_NAV_TAKEOFF:
            target = takeoff_target_z(it.z, here[2])
            self._last_nav_m = np.array([here[0], here[1], target])
            return ClimbTask(here, here[2], target, cfg.climb_speed_mps, yaw, cfg.takeoff_tolerance_m, t_s)
        if cmd == mavlink.MAV_CMD_NAV_WAYPOINT:
            goal = self.positions[self.seq]
            if goal is None:
                goal = np.array([here[0], here[1], it.z])
            start = self._last_nav_m if self._last_nav_m is not None else here
            delivery = self._is_delivery(self.seq)
            if delivery:
                radius, speed = cfg.delivery_radius_m, cfg.delivery_speed_mps
            else:
                radius, speed = (it.param2 if it.param2 > 0 else cfg.waypoint_radius_m), math.inf
            if it.param1 > 0:
                speed = min(speed, 0.5)  # a hold starts from (near) rest
            nxt = self._next_nav_position(self.seq)
            self._last_nav_m = goal
            path = PathTask([start, goal], self.follower, self.cruise_speed_mps, radius, radius, speed,
                            next_after_m=nxt, yaw_rad=yaw)
            hold_s = it.param1
            if hold_s <= 0:
                return path
            return SequenceTask([
                lambda t, e: path,
                lambda t, e: _TimedHold(goal, _yaw_towards(start, goal, yaw), t + hold_s),
            ])
        if cmd == mavlink.MAV_CMD_NAV_LAND:
            goal = self.positions[self.seq]
            return self.land_task(here, goal, yaw)
        if cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return self.rtl_task(t_s, est)
        if cmd == mavlink.MAV_CMD_DO_GRIPPER:
            if it.param2 == mavlink.GRIPPER_ACTION_RELEASE:
                self.parcels_delivered += 1
                p = tuple(round(float(v), 2) for v in here)
                self._notices.append(ParcelReleased(self.seq, self.parcels_delivered, p,
                                                    max(0.0, float(it.param3))))
                self._notices.append(StatusText(
                    mavlink.MAV_SEVERITY_INFO,
                    f"Parcel {self.parcels_delivered} released (cmd #{self.seq})"))
            return None
        if cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            if it.param2 > 0:
                self.cruise_speed_mps = float(it.param2)
            elif it.param2 == -1:
                self.cruise_speed_mps = cfg.cruise_speed_mps
            return None
        return None  # validated at upload; unreachable

    def land_task(self, here: np.ndarray, goal_m: np.ndarray | None, yaw: float):
        """Level to above ``goal_m`` (None: here), vertical descent, touchdown (also LAND mode)."""
        xy = here if goal_m is None else goal_m
        over = np.array([xy[0], xy[1], here[2]])
        ground = self.ground_z_at(over)
        factories = []
        if float(np.linalg.norm(over[:2] - here[:2])) > self.cfg.delivery_radius_m:
            factories.append(lambda t, e: PathTask([here, over], self.follower, self.cruise_speed_mps,
                                                   1.0, 0.5, 0.3, yaw_rad=yaw))
        factories.append(lambda t, e: LandTask(over, ground, self.cfg, yaw, t, float(e.position_m[2])))
        return SequenceTask(factories)

    def return_plan(self, here_m: np.ndarray) -> ReturnPlan:
        """From here along the trail (shortcut with the map) to above the launch point."""
        here = np.array(here_m, dtype=float)
        path = np.asarray(self.return_path(here), dtype=float).reshape(-1, 3)
        end = path[-1].copy()
        # Land on the truck when the track began there.
        if float(np.linalg.norm(end[:2] - self.truck_m[:2])) < 5.0:
            end[:2] = self.truck_m[:2]
        end[2] = max(end[2], self.ground_z_at(end) + 2.0)
        trail = np.asarray([here, end] if len(path) == 1 else [*path[:-1], end], dtype=float)
        if self.return_map is None:
            return ReturnPlan(trail, trail, 0, False)
        m = self.return_map
        short, queries, exhausted = shortcut_return(trail, m.segment_free, m.max_queries)
        return ReturnPlan(short, trail, queries, exhausted)

    def rtl_task(self, t_s: float, est: Estimate):
        """SmartRTL: back along the flown path (shortcut where the map allows) to above the
        launch point, then land (also RTL mode). The search runs once, here."""
        yaw = yaw_of(est)
        plan = self.last_return = self.return_plan(est.position_m)
        pts = list(plan.path_m)
        end = pts[-1]
        factories = [
            lambda t, e: PathTask(pts, self.follower, self.cruise_speed_mps, self.cfg.waypoint_radius_m,
                                  0.5, 0.3, yaw_rad=yaw),
            lambda t, e: LandTask(end, self.ground_z_at(end), self.cfg, yaw, t, float(e.position_m[2])),
        ]
        return SequenceTask(factories)

    def _complete_item(self, t_s: float, est: Estimate) -> list[Notice]:
        it = self.items[self.seq]
        notices: list[Notice] = [ItemReached(self.seq)]
        if it.command in _NAV:
            notices.append(StatusText(mavlink.MAV_SEVERITY_INFO, f"Reached command #{self.seq}"))
        if it.command in (mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH):
            notices.append(LandedAndDisarm())
        self.task = None
        if self.seq + 1 >= len(self.items) or it.command in (
            mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
        ):
            self.state = MissionState.COMPLETE
            notices.append(StatusText(mavlink.MAV_SEVERITY_INFO, "Mission complete"))
            notices.append(CurrentChanged(self.seq))
        else:
            self.seq += 1
            notices.append(CurrentChanged(self.seq))
        return notices


class _TimedHold(HoldTask):
    def __init__(self, position_m: np.ndarray, yaw_rad: float, until_s: float):
        super().__init__(position_m, yaw_rad)
        self.until_s = until_s

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        sp, _ = super().update(t_s, estimate)
        return sp, t_s >= self.until_s
