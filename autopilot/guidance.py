"""Path following: a mission segment (A -> B, then C) into a position/velocity/acceleration setpoint.

The study's PID flew straight at each waypoint, rounded corners at speed and
sometimes hit buildings. Here the flown path is the planned polyline with
each corner replaced by a circular fillet that stays within
``corner_tolerance_m`` of the planned lines, and the speed is planned along
it:

* **Corner fillet** at B between directions u1 = A->B and u2 = B->C, turn
  angle theta: radius ``r = tol / (1 - cos(theta/2))`` (the arc's largest
  distance from the two lines is ``r (1 - cos(theta/2))``), shrunk so the
  tangent length ``r tan(theta/2)`` is at most half of either segment. Speed
  on the arc ``min(cruise, sqrt(lateral_accel * r))`` with the centripetal
  acceleration as feed-forward. A 90 degree corner with 0.4 m tolerance:
  r = 1.37 m, 2.0 m/s.
* **Speed profile**: the setpoint speed at path distance d before a slower
  point is ``sqrt(v_slow^2 + 2 a d)`` (braking at ``accel_mps2``), and after
  it ``sqrt(v_slow^2 + 2 a d)`` again (accelerating). A stop point (``next_m``
  None: a delivery or landing point) ends in ``min(sqrt(2 a d), k d)``, an
  exponential final approach that arrives within 0.3 m below 0.1 m/s.
* **Cross-track control**: the position setpoint is the closest point of the
  path to the vehicle, the velocity setpoint is along the path's tangent
  there; the controller's position loop removes the cross-track error and
  the along-track speed comes from the profile.
* **Yaw** follows the path's horizontal direction; on (nearly) vertical
  segments (takeoff, landing) it is held.
* Sloped segments keep their vertical speed within ``climb_speed_mps`` /
  ``descent_speed_mps``.

The follower remembers the previous segment: when the executor switches to
B -> C early (inside its acceptance radius) the vehicle is still on the
fillet around B, and the follower keeps flying that fillet. (Only when the
previous call was told B was a corner towards C; after a stop at B the new
segment starts from rest at B.) Pure logic: no
clocks; ``update`` costs ~10 us (plain floats), so call it at 50-100 Hz —
the controller extrapolates a held setpoint along its velocity.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from autopilot.messages import Estimate, Setpoint
from protocol.geometry import yaw_from_quaternion

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class GuidanceParams:
    accel_mps2: float = 2.5
    """Along-path acceleration and braking of the speed profile."""
    lateral_accel_mps2: float = 3.0
    """Centripetal acceleration on corner fillets."""
    corner_tolerance_m: float = 0.4
    """Largest distance of a fillet from the planned lines."""
    stop_gain_1ps: float = 0.8
    """Final approach to a stop point: speed <= gain * distance."""
    start_speed_mps: float = 0.5
    """Profile speed at the start of a segment flown from a standstill."""
    climb_speed_mps: float = 2.5
    descent_speed_mps: float = 1.5
    stop_radius_m: float = 0.3
    stop_speed_mps: float = 0.1
    yaw_min_horizontal: float = 0.3
    """Horizontal share of the path direction below which yaw is held."""

    def __post_init__(self):
        for name in ("accel_mps2", "lateral_accel_mps2", "corner_tolerance_m", "stop_gain_1ps",
                     "climb_speed_mps", "descent_speed_mps", "stop_radius_m", "stop_speed_mps"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"GuidanceParams.{name} = {v!r}: must be positive and finite")


def _sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _add(a: Vec, b: Vec, k: float = 1.0) -> Vec:
    return (a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2])


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a: Vec) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def _unit(a: Vec) -> tuple[Vec, float]:
    n = _norm(a)
    if n < 1e-9:
        return (0.0, 0.0, 0.0), 0.0
    return (a[0] / n, a[1] / n, a[2] / n), n


def _vec(p) -> Vec:
    return (float(p[0]), float(p[1]), float(p[2]))


@dataclass(frozen=True)
class Fillet:
    """The circular arc replacing the corner at ``vertex``."""

    t1: Vec
    """Start (on the incoming line)."""
    t2: Vec
    """End (on the outgoing line)."""
    center: Vec
    radius_m: float
    angle_rad: float
    u1: Vec
    n1: Vec
    """Unit vector from t1 towards the centre."""
    speed_mps: float

    @property
    def length_m(self) -> float:
        return self.radius_m * self.angle_rad

    @property
    def tangent_length_m(self) -> float:
        return self.radius_m * math.tan(0.5 * self.angle_rad)

    def deviation_m(self) -> float:
        """Largest distance of the arc from the two lines."""
        return self.radius_m * (1.0 - math.cos(0.5 * self.angle_rad))

    def closest(self, p: Vec) -> tuple[float, Vec, Vec]:
        """(arc length from t1, point, unit tangent) of the arc point closest to ``p``."""
        w = _sub(p, self.center)
        a = -_dot(w, self.n1)
        b = _dot(w, self.u1)
        phi = min(max(math.atan2(b, a), 0.0), self.angle_rad)
        c, s = math.cos(phi), math.sin(phi)
        r = self.radius_m
        pt = (self.center[0] + r * (-self.n1[0] * c + self.u1[0] * s),
              self.center[1] + r * (-self.n1[1] * c + self.u1[1] * s),
              self.center[2] + r * (-self.n1[2] * c + self.u1[2] * s))
        tan = (self.u1[0] * c + self.n1[0] * s, self.u1[1] * c + self.n1[1] * s,
               self.u1[2] * c + self.n1[2] * s)
        return r * phi, pt, tan


@functools.lru_cache(maxsize=16)  # the same few corners are asked for at every 50 Hz update
def corner_fillet(a: Vec, v: Vec, c: Vec, tolerance_m: float, lateral_accel_mps2: float,
                  cruise_mps: float) -> Fillet | None:
    """The fillet at vertex ``v`` between A->V and V->C; None when (nearly) straight or degenerate."""
    u1, l1 = _unit(_sub(v, a))
    u2, l2 = _unit(_sub(c, v))
    if l1 < 1e-6 or l2 < 1e-6:
        return None
    cos_th = max(-1.0, min(1.0, _dot(u1, u2)))
    th = math.acos(cos_th)
    if th < 1e-3:
        return None
    half = 0.5 * th
    n_raw = _add(u2, u1, -cos_th)
    n1, nn = _unit(n_raw)
    if nn < 1e-9:  # a full reversal: turn about any horizontal-ish perpendicular
        n1, _ = _unit((-u1[1], u1[0], 0.0)) if abs(u1[2]) < 0.99 else ((1.0, 0.0, 0.0), 1.0)
        th = math.pi - 1e-6
        half = 0.5 * th
    r = tolerance_m / (1.0 - math.cos(half))
    r = min(r, 0.5 * min(l1, l2) / math.tan(half))
    d = r * math.tan(half)
    t1 = _add(v, u1, -d)
    t2 = _add(v, u2, d)
    center = _add(t1, n1, r)
    speed = min(cruise_mps, math.sqrt(lateral_accel_mps2 * r))
    return Fillet(t1, t2, center, r, th, u1, n1, speed)


def _closest_on_segment(p: Vec, a: Vec, b: Vec) -> tuple[float, float, Vec, Vec]:
    """(length, distance from a of the closest point, point, unit direction)."""
    u, length = _unit(_sub(b, a))
    if length == 0.0:
        return 0.0, 0.0, a, u
    s = min(max(_dot(_sub(p, a), u), 0.0), length)
    return length, s, _add(a, u, s), u


class Guidance:
    """Turns the current mission segment into setpoints; remembers the previous segment."""

    def __init__(self, params: GuidanceParams | None = None):
        self.params = params or GuidanceParams()
        self._cur: tuple[Vec, Vec, Vec | None] | None = None
        self._prev: tuple[Vec, Vec] | None = None
        self._yaw: float | None = None
        self.last_cross_track_m = 0.0
        """Distance of the vehicle from the path at the last update (diagnostic)."""

    def set_vertical_speeds(self, climb_mps: float, descent_mps: float) -> None:
        """New climb / descent limits for sloped segments (DO_CHANGE_SPEED)."""
        self.params = replace(self.params, climb_speed_mps=climb_mps, descent_speed_mps=descent_mps)

    def reset(self) -> None:
        """Forget the previous segment and held yaw (a new flight task)."""
        self._cur = None
        self._prev = None
        self._yaw = None

    def _exit_cap_mps(self, fillet, vertex: Vec, nxt: Vec) -> float:
        """A fillet's speed, capped so the vehicle can brake within the segment after it."""
        pr = self.params
        room = max(_norm(_sub(nxt, vertex)) - fillet.tangent_length_m, 0.0)
        return min(fillet.speed_mps, math.sqrt(pr.start_speed_mps ** 2 + 2 * pr.accel_mps2 * room))

    def _track_segments(self, a: Vec, b: Vec, c: Vec | None) -> None:
        cur = self._cur
        if cur is not None and cur[0] == a and cur[1] == b:
            self._cur = (a, b, c)
            return
        # A corner flown through: the last segment ended at a and was to continue to b.
        through = (cur is not None and cur[2] is not None and cur[0] != a
                   and _norm(_sub(cur[1], a)) < 1e-6 and _norm(_sub(cur[2], b)) < 1e-6)
        self._prev = (cur[0], cur[1]) if through else None
        self._cur = (a, b, c)

    # The executor's PathFollower protocol (autopilot.mission).
    def setpoint(self, estimate: Estimate, start_m, end_m, next_m, speed_mps: float) -> Setpoint:
        return self.update(estimate.t_s, estimate, start_m, end_m, next_m, speed_mps)

    def update(self, t_s: float, estimate: Estimate, start_m, end_m, next_m,
               cruise_speed_mps: float) -> Setpoint:
        """Setpoint for flying segment ``start_m`` -> ``end_m`` then towards ``next_m`` (None: stop)."""
        if not (math.isfinite(cruise_speed_mps) and cruise_speed_mps > 0):
            raise ValueError(f"Guidance.update cruise_speed_mps = {cruise_speed_mps!r}: must be > 0")
        pr = self.params
        a, b = _vec(start_m), _vec(end_m)
        c = None if next_m is None else _vec(next_m)
        p = _vec(estimate.position_m)
        vel = _vec(estimate.velocity_mps)
        self._track_segments(a, b, c)
        tol, lat, acc = pr.corner_tolerance_m, pr.lateral_accel_mps2, pr.accel_mps2
        fa = None
        prev_start = None
        if self._prev is not None:
            prev_start = self._prev[0]
            fa = corner_fillet(prev_start, a, b, tol, lat, cruise_speed_mps)
        stop_at_b = c is None or _norm(_sub(c, b)) < 1e-6
        fb = None if stop_at_b else corner_fillet(a, b, c, tol, lat, cruise_speed_mps)
        # Guidance sees one corner ahead, so the waypoint after a corner may be a sharp
        # corner or a stop: leave a corner no faster than can still brake by the end of
        # the segment that follows it (a short segment between two corners would
        # otherwise be entered too fast and its second corner cut).
        va = None if fa is None else self._exit_cap_mps(fa, a, b)
        vb = None if fb is None else self._exit_cap_mps(fb, b, c)

        # Pieces of the local path, in order, with their path-length offsets.
        s0 = fa.t2 if fa is not None else a
        s1 = fb.t1 if fb is not None else b
        best = None  # (distance, sigma, point, tangent, piece)
        sigma0 = 0.0
        if fa is not None:
            l0, s, pt, u = _closest_on_segment(p, prev_start, fa.t1)
            best = (_norm(_sub(p, pt)), s, pt, u, 0)
            sigma0 = l0
            s_arc, pt, u = fa.closest(p)
            d = _norm(_sub(p, pt))
            if d <= best[0]:
                best = (d, sigma0 + s_arc, pt, u, 1)
            sigma0 += fa.length_m
        sig_a_end = sigma0
        l2, s, pt, u_seg = _closest_on_segment(p, s0, s1)
        d = _norm(_sub(p, pt))
        if best is None or d <= best[0]:
            best = (d, sigma0 + s, pt, u_seg, 2)
        sig_b = sigma0 + l2
        if u_seg == (0.0, 0.0, 0.0):
            u_seg, _ = _unit(_sub(b, a))
        if fb is not None:
            s_arc, pt, u = fb.closest(p)
            d = _norm(_sub(p, pt))
            if d <= best[0]:
                best = (d, sig_b + s_arc, pt, u, 3)
        dist, sigma, point, tangent, piece = best
        self.last_cross_track_m = dist
        if tangent == (0.0, 0.0, 0.0):
            tangent = u_seg

        # Speed profile along the path.
        v = cruise_speed_mps
        a_t = 0.0  # along-path acceleration feed-forward

        def limit(cap: float, accel: float) -> None:
            nonlocal v, a_t
            if cap < v:
                v, a_t = cap, accel

        if fa is not None:
            if piece == 0:
                limit(math.sqrt(va ** 2 + 2 * acc * max(sig_a_end - fa.length_m - sigma, 0.0)),
                      -acc)
            elif piece == 1:
                limit(va, 0.0)
            else:
                limit(math.sqrt(va ** 2 + 2 * acc * max(sigma - sig_a_end, 0.0)), acc)
        elif self._prev is None:
            # From a standstill at a: accelerate; a vehicle already moving may keep its speed.
            along_now = max(0.0, _dot(vel, u_seg))
            ramp = math.sqrt(pr.start_speed_mps ** 2 + 2 * acc * max(sigma - sig_a_end, 0.0))
            if ramp >= along_now:
                limit(ramp, acc)
            else:
                limit(along_now, 0.0)
        if fb is not None:
            if piece == 3:
                limit(vb, 0.0)
            else:
                limit(math.sqrt(vb ** 2 + 2 * acc * max(sig_b - sigma, 0.0)), -acc)
        elif stop_at_b:
            rest = max(sig_b - sigma, 0.0)
            brake = math.sqrt(2 * acc * rest)
            final = pr.stop_gain_1ps * rest
            if final <= brake:
                limit(final, -pr.stop_gain_1ps * final)
            else:
                limit(brake, -acc)
        # Vertical speed limits along sloped directions.
        if tangent[2] > 1e-6:
            limit(pr.climb_speed_mps / tangent[2], 0.0)
        elif tangent[2] < -1e-6:
            limit(pr.descent_speed_mps / -tangent[2], 0.0)

        acc_ff = (tangent[0] * a_t, tangent[1] * a_t, tangent[2] * a_t)
        arc = fa if piece == 1 else fb if piece == 3 else None
        if arc is not None and v > 0:
            # Centripetal acceleration towards the fillet's centre.
            w, _ = _unit(_sub(arc.center, point))
            k = v * v / arc.radius_m
            acc_ff = _add(acc_ff, w, k)

        horiz = math.hypot(tangent[0], tangent[1])
        if horiz >= pr.yaw_min_horizontal:
            self._yaw = math.atan2(tangent[1], tangent[0])
        elif self._yaw is None:
            self._yaw = yaw_from_quaternion(estimate.quaternion)
        return Setpoint(np.array(point), np.array((tangent[0] * v, tangent[1] * v, tangent[2] * v)),
                        np.array(acc_ff), float(self._yaw))

    def reached(self, estimate: Estimate, start_m, end_m, next_m, cruise_speed_mps: float) -> bool:
        """Is ``end_m`` done? A stop: within stop_radius below stop_speed. A corner: past the
        fillet's middle (or past ``end_m`` along-track when there is no fillet)."""
        p = _vec(estimate.position_m)
        b = _vec(end_m)
        pr = self.params
        if next_m is None or _norm(_sub(_vec(next_m), b)) < 1e-6:
            return (_norm(_sub(p, b)) <= pr.stop_radius_m
                    and _norm(_vec(estimate.velocity_mps)) <= pr.stop_speed_mps)
        a = _vec(start_m)
        f = corner_fillet(a, b, _vec(next_m), pr.corner_tolerance_m, pr.lateral_accel_mps2,
                          cruise_speed_mps)
        if f is None:
            u, length = _unit(_sub(b, a))
            return length == 0.0 or _dot(_sub(p, a), u) >= length
        s_arc, _, _ = f.closest(p)
        u, length = _unit(_sub(f.t1, a))
        return s_arc >= 0.5 * f.length_m or _dot(_sub(p, a), u) > length + f.tangent_length_m
