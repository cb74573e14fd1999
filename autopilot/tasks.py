"""Flight tasks: hold, timed hold, climb, follow a polyline, land, and a sequence of them.

Each is a small object with ``update(t_s, estimate) -> (Setpoint, done)`` and
a public ``phase`` (what the vehicle is doing, for EXTENDED_SYS_STATE and the
benchmarks); the mission executor chains them per mission item and the
commander uses them for BRAKE / LOITER / GUIDED / RTL / LAND. Pure logic:
positions in local ENU metres, times in simulated seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from enum import Enum
from typing import Protocol

import numpy as np

from autopilot.messages import Estimate, Setpoint


class FlightPhase(Enum):
    """What the vehicle is doing, as a caller may ask (the task classes stay private to their users)."""

    ON_GROUND = "on_ground"
    TAKEOFF = "takeoff"
    CRUISE = "cruise"
    """Following a path (or a vertical move that is not a takeoff)."""
    HOLD = "hold"
    """Holding a position: BRAKE, LOITER, GUIDED, or a mission waypoint's hold time."""
    LANDING = "landing"


class FlightTask(Protocol):
    phase: FlightPhase

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]: ...


class LandingLimits(Protocol):
    """The landing speeds a LandTask flies (the executor's configuration provides them)."""

    land_speed_mps: float
    land_final_speed_mps: float
    land_slow_height_m: float
    touchdown_time_s: float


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
    # Optional: ``set_vertical_speeds(climb_mps, descent_mps)`` takes DO_CHANGE_SPEED's
    # climb / descent limits for sloped segments.


def takeoff_target_z(altitude_m: float, z_now_m: float) -> float:
    """Where NAV_TAKEOFF climbs to: ``altitude_m`` (ENU z: home's z plus the altitude above
    home the command carries), at least 1 m above here.

    A target below where the vehicle stands (a vehicle launched above its home)
    is taken as a height above the launch point, as a pilot asking for 2.5 m
    means it.
    """
    if altitude_m < z_now_m:
        return z_now_m + max(altitude_m, 1.0)
    return max(altitude_m, z_now_m + 1.0)


def yaw_towards(a: np.ndarray, b: np.ndarray, default: float) -> float:
    d = b[:2] - a[:2]
    if float(np.hypot(d[0], d[1])) < 0.5:
        return default
    return math.atan2(d[1], d[0])


class HoldTask:
    """Hold a position (BRAKE, LOITER, GUIDED). Never done by itself."""

    phase = FlightPhase.HOLD

    def __init__(self, position_m: np.ndarray, yaw_rad: float):
        self.position_m = np.array(position_m, dtype=float)
        self.yaw_rad = yaw_rad

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        return Setpoint(self.position_m.copy(), yaw_rad=self.yaw_rad), False


class TimedHoldTask(HoldTask):
    """Hold a position until ``until_s`` (a waypoint's hold time)."""

    def __init__(self, position_m: np.ndarray, yaw_rad: float, until_s: float):
        super().__init__(position_m, yaw_rad)
        self.until_s = until_s

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        sp, _ = super().update(t_s, estimate)
        return sp, t_s >= self.until_s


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

    @property
    def phase(self) -> FlightPhase:
        return FlightPhase.TAKEOFF if self.z1 > self.z0 else FlightPhase.CRUISE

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

    phase = FlightPhase.CRUISE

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
        # Plain floats: this runs at the 50 Hz navigation rate.
        px, py, pz = float(p[0]), float(p[1]), float(p[2])
        while self.i < len(self.points) - 2:
            a, b, c = self.points[self.i], self.points[self.i + 1], self.points[self.i + 2]
            ax, ay, az = float(a[0]), float(a[1]), float(a[2])
            bx, by, bz = float(b[0]), float(b[1]), float(b[2])
            abx, aby, abz = bx - ax, by - ay, bz - az
            L2 = abx * abx + aby * aby + abz * abz
            past = L2 > 0 and ((px - ax) * abx + (py - ay) * aby + (pz - az) * abz) / L2 >= 1.0
            if (past or math.dist((px, py, pz), (bx, by, bz)) <= self.radius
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
        v = estimate.velocity_mps
        done = (
            math.dist((float(p[0]), float(p[1]), float(p[2])), (float(b[0]), float(b[1]), float(b[2])))
            <= self.final_radius
            and math.hypot(float(v[0]), float(v[1]), float(v[2])) <= self.final_speed
        )
        return sp, done


class LandTask:
    """Vertical descent over ``xy_m``; done on touchdown (descent stalled while commanded).

    The vehicle cannot see the ground, so touchdown is what a land detector
    sees: a descent commanded for ``touchdown_time_s`` with the estimated
    vertical speed near zero, after the descent had a chance to start.
    """

    phase = FlightPhase.LANDING

    def __init__(self, xy_m: np.ndarray, ground_z_m: float, limits: LandingLimits, yaw_rad: float,
                 t0_s: float, start_z_m: float):
        self.xy = np.array(xy_m[:2], dtype=float)
        self.ground_z = ground_z_m
        self.cfg = limits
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


class VelocityTask:
    """Fly a constant ENU velocity from ``start_m`` for ``duration_s``, then hold (GUIDED velocity).

    The setpoint moves along the velocity from where the previous one was, so a
    stream of velocity targets flies a smooth line instead of restarting from
    the (lagging) estimate each time.
    """

    phase = FlightPhase.CRUISE

    def __init__(self, start_m: np.ndarray, velocity_mps: np.ndarray, t0_s: float, duration_s: float,
                 yaw_rad: float):
        self.start = np.array(start_m, dtype=float)
        self.velocity = np.array(velocity_mps, dtype=float)
        self.t0 = t0_s
        self.duration = duration_s
        self.yaw = yaw_rad

    def position_at(self, t_s: float) -> np.ndarray:
        return self.start + self.velocity * min(max(0.0, t_s - self.t0), self.duration)

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        moving = t_s - self.t0 < self.duration
        v = self.velocity.copy() if moving else np.zeros(3)
        return Setpoint(self.position_at(t_s), v, yaw_rad=self.yaw), False


class SequenceTask:
    """Run tasks one after another; done when the last is."""

    def __init__(self, factories: Sequence[Callable[[float, Estimate], FlightTask]]):
        self.factories = list(factories)
        self.task: FlightTask | None = None

    @property
    def phase(self) -> FlightPhase:
        """The running task's phase (before the first update: cruising towards it)."""
        return self.task.phase if self.task is not None else FlightPhase.CRUISE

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


class BalconyTask:
    """Fly the final approach to a balcony and hold there, on a good position fix only.

    The approach runs inside the planner's safety margin (a balcony is a metre or two
    from its wall) and ends in the release; dead reckoning on IMU and barometer drifts
    about a metre in ten seconds. So while the estimate is unhealthy (no GPS fix fused
    within the estimator's timeout) for ``lost_s``, the vehicle backs off along the
    approach to its start, which the planner placed with the full margin, and holds
    there; once the estimate has been healthy for ``back_s`` it flies the approach again
    and the hold at the balcony starts over. The release that follows this task comes
    only after a whole hold on a good fix. (ArduCopter's EKF failsafe would land
    instead, next to the wall.)
    """

    def __init__(self, first: FlightTask, approach: Callable[[np.ndarray], FlightTask],
                 hold: Callable[[float], FlightTask] | None, start_m: np.ndarray,
                 back_off: Callable[[np.ndarray, np.ndarray], FlightTask], say: Callable[[str], None],
                 lost_s: float = 1.0, back_s: float = 2.0):
        """``first``: the approach from its start; ``approach(here)`` one again from here;
        ``hold(t)`` the hold at the balcony (None: none); ``back_off(here, start)`` flies back
        and holds (never done); ``say`` tells the ground station."""
        self._approach, self._hold, self._back_off, self._say = approach, hold, back_off, say
        self.start = np.array(start_m, dtype=float)
        self.lost_s, self.back_s = lost_s, back_s
        self.task: FlightTask = first
        self.state = "approach"  # approach -> hold (-> back_off -> approach ...)
        self._since: float | None = None  # when the estimate's health last changed the way that counts

    @property
    def phase(self) -> FlightPhase:
        return self.task.phase

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, bool]:
        here = np.asarray(estimate.position_m, dtype=float)
        backing = self.state == "back_off"
        if estimate.healthy == backing:  # lost while approaching/holding, or back while backing off
            if self._since is None:
                self._since = t_s
            if not backing and t_s - self._since >= self.lost_s:
                self._say("Position fix lost near the balcony: backing off to the approach start")
                self.state, self.task, self._since = "back_off", self._back_off(here, self.start), None
            elif backing and t_s - self._since >= self.back_s:
                self._say("Position fix back: approaching the balcony again")
                self.state, self.task, self._since = "approach", self._approach(here), None
        else:
            self._since = None
        sp, done = self.task.update(t_s, estimate)
        if done and self.state == "approach" and self._hold is not None:
            self.state, self.task = "hold", self._hold(t_s)
            return self.task.update(t_s, estimate)[0], False
        return sp, done and self.state != "back_off"


__all__ = ["BalconyTask", "ClimbTask", "FlightPhase", "FlightTask", "HoldTask", "LandTask", "LandingLimits",
           "PathFollower", "PathTask", "SequenceTask", "TimedHoldTask", "VelocityTask", "takeoff_target_z",
           "yaw_towards"]
