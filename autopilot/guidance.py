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
clocks; ``update`` is compiled (numba, ~2 us a call), called at 50 Hz —
the controller extrapolates a held setpoint along its velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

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


# The geometry and the speed profile are compiled (numba): navigation runs them at 50 Hz and
# in Python they were a tenth of the whole simulator's time. Vectors are float 3-tuples.


@njit(cache=True)
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True)
def _add(a, b, k):
    return (a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2])


@njit(cache=True)
def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def _norm(a) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@njit(cache=True)
def _unit(a):
    n = _norm(a)
    if n < 1e-9:
        return (0.0, 0.0, 0.0), 0.0
    return (a[0] / n, a[1] / n, a[2] / n), n


@njit(cache=True)
def _tuple3(x):
    return (float(x[0]), float(x[1]), float(x[2]))


_ZERO = (0.0, 0.0, 0.0)


@njit(cache=True)
def _fillet(a, v, c, tolerance_m, lateral_accel_mps2, cruise_mps):
    """The fillet at vertex ``v`` between A->V and V->C: (ok, t1, t2, center, radius,
    angle, u1, n1, speed); ok False when (nearly) straight or degenerate."""
    z = (0.0, 0.0, 0.0)
    u1, l1 = _unit(_sub(v, a))
    u2, l2 = _unit(_sub(c, v))
    if l1 < 1e-6 or l2 < 1e-6:
        return False, z, z, z, 0.0, 0.0, z, z, 0.0
    cos_th = max(-1.0, min(1.0, _dot(u1, u2)))
    th = math.acos(cos_th)
    if th < 1e-3:
        return False, z, z, z, 0.0, 0.0, z, z, 0.0
    half = 0.5 * th
    n1, nn = _unit(_add(u2, u1, -cos_th))
    if nn < 1e-9:  # a full reversal: turn about any horizontal-ish perpendicular
        if abs(u1[2]) < 0.99:
            n1, _ = _unit((-u1[1], u1[0], 0.0))
        else:
            n1 = (1.0, 0.0, 0.0)
        th = math.pi - 1e-6
        half = 0.5 * th
    r = tolerance_m / (1.0 - math.cos(half))
    r = min(r, 0.5 * min(l1, l2) / math.tan(half))
    d = r * math.tan(half)
    t1 = _add(v, u1, -d)
    t2 = _add(v, u2, d)
    center = _add(t1, n1, r)
    speed = min(cruise_mps, math.sqrt(lateral_accel_mps2 * r))
    return True, t1, t2, center, r, th, u1, n1, speed


@njit(cache=True)
def _arc_closest(p, center, n1, u1, r, angle):
    """(arc length from t1, point, unit tangent) of the arc point closest to ``p``."""
    w = _sub(p, center)
    a = -_dot(w, n1)
    b = _dot(w, u1)
    phi = min(max(math.atan2(b, a), 0.0), angle)
    c, s = math.cos(phi), math.sin(phi)
    pt = (center[0] + r * (-n1[0] * c + u1[0] * s),
          center[1] + r * (-n1[1] * c + u1[1] * s),
          center[2] + r * (-n1[2] * c + u1[2] * s))
    tan = (u1[0] * c + n1[0] * s, u1[1] * c + n1[1] * s, u1[2] * c + n1[2] * s)
    return r * phi, pt, tan


@njit(cache=True)
def _closest_on_segment(p, a, b):
    """(length, distance from a of the closest point, point, unit direction)."""
    u, length = _unit(_sub(b, a))
    if length == 0.0:
        return 0.0, 0.0, a, u
    s = min(max(_dot(_sub(p, a), u), 0.0), length)
    return length, s, _add(a, u, s), u


# The parameter vector the compiled functions read (from GuidanceParams).
_P_ACCEL, _P_LAT, _P_TOL, _P_STOP_GAIN, _P_START, _P_CLIMB, _P_DESCENT, _P_STOP_R, _P_STOP_V = range(9)
# The segment memory: the current segment a -> b (-> c) and the start of the one before.
_S_A, _S_B, _S_C, _S_HAS_CUR, _S_CUR_HAS_C, _S_PREV, _S_HAS_PREV, _S_LEN = 0, 3, 6, 9, 10, 11, 14, 15
# The output vector: setpoint position, velocity, acceleration, path tangent, cross-track.
_O_POS, _O_VEL, _O_ACC, _O_TAN, _O_XTRACK, _O_LEN = 0, 3, 6, 9, 12, 13


@njit(cache=True)
def _exit_cap_mps(speed_mps, tangent_length_m, vertex, nxt, start_mps, accel_mps2):
    """A fillet's speed, capped so the vehicle can brake within the segment after it."""
    room = max(_norm(_sub(nxt, vertex)) - tangent_length_m, 0.0)
    return min(speed_mps, math.sqrt(start_mps ** 2 + 2 * accel_mps2 * room))


@njit(cache=True)
def _track_segments(state, a, b, c, has_c) -> None:
    """Remember the segment; a corner flown through keeps the one before (module docstring)."""
    has_cur = state[_S_HAS_CUR] != 0.0
    ca = (state[_S_A], state[_S_A + 1], state[_S_A + 2])
    cb = (state[_S_B], state[_S_B + 1], state[_S_B + 2])
    cc = (state[_S_C], state[_S_C + 1], state[_S_C + 2])
    same = has_cur and ca == a and cb == b
    if not same:
        # A corner flown through: the last segment ended at a and was to continue to b.
        through = (has_cur and state[_S_CUR_HAS_C] != 0.0 and ca != a
                   and _norm(_sub(cb, a)) < 1e-6 and _norm(_sub(cc, b)) < 1e-6)
        state[_S_HAS_PREV] = 1.0 if through else 0.0
        if through:
            state[_S_PREV], state[_S_PREV + 1], state[_S_PREV + 2] = ca
    state[_S_A], state[_S_A + 1], state[_S_A + 2] = a
    state[_S_B], state[_S_B + 1], state[_S_B + 2] = b
    state[_S_C], state[_S_C + 1], state[_S_C + 2] = c
    state[_S_HAS_CUR] = 1.0
    state[_S_CUR_HAS_C] = 1.0 if has_c else 0.0


@njit(cache=True)
def _guide(state, start, end, nxt, has_next, pos, vel_in, cruise, prm, out) -> None:
    """One guidance update into ``out`` (see the _O_* offsets); ``state`` is the segment memory."""
    a, b = _tuple3(start), _tuple3(end)
    c = _tuple3(nxt) if has_next else (0.0, 0.0, 0.0)
    p, vel = _tuple3(pos), _tuple3(vel_in)
    _track_segments(state, a, b, c, has_next)
    tol, lat, acc = prm[_P_TOL], prm[_P_LAT], prm[_P_ACCEL]
    has_prev = state[_S_HAS_PREV] != 0.0
    prev_start = (state[_S_PREV], state[_S_PREV + 1], state[_S_PREV + 2])
    fa = False
    if has_prev:
        fa, fa_t1, fa_t2, fa_c, fa_r, fa_th, fa_u1, fa_n1, fa_v = _fillet(prev_start, a, b, tol, lat, cruise)
    else:
        fa_t1 = fa_t2 = fa_c = fa_u1 = fa_n1 = a
        fa_r = fa_th = fa_v = 0.0
    stop_at_b = (not has_next) or _norm(_sub(c, b)) < 1e-6
    fb = False
    if not stop_at_b:
        fb, fb_t1, _fb_t2, fb_c, fb_r, fb_th, fb_u1, fb_n1, fb_v = _fillet(a, b, c, tol, lat, cruise)
    else:
        fb_t1 = fb_c = fb_u1 = fb_n1 = b
        fb_r = fb_th = fb_v = 0.0
    # Guidance sees one corner ahead, so the waypoint after a corner may be a sharp corner or a
    # stop: leave a corner no faster than can still brake by the end of the segment that follows
    # it (a short segment between two corners would otherwise be entered too fast and its
    # second corner cut).
    fa_len = fa_r * fa_th
    va = _exit_cap_mps(fa_v, fa_r * math.tan(0.5 * fa_th), a, b, prm[_P_START], acc) if fa else 0.0
    vb = _exit_cap_mps(fb_v, fb_r * math.tan(0.5 * fb_th), b, c, prm[_P_START], acc) if fb else 0.0

    # Pieces of the local path, in order, with their path-length offsets.
    s0 = fa_t2 if fa else a
    s1 = fb_t1 if fb else b
    best_d = math.inf
    sigma = 0.0
    point = a
    tangent = (0.0, 0.0, 0.0)
    piece = -1
    sigma0 = 0.0
    if fa:
        l0, s, pt, u = _closest_on_segment(p, prev_start, fa_t1)
        best_d, sigma, point, tangent, piece = _norm(_sub(p, pt)), s, pt, u, 0
        sigma0 = l0
        s_arc, pt, u = _arc_closest(p, fa_c, fa_n1, fa_u1, fa_r, fa_th)
        d = _norm(_sub(p, pt))
        if d <= best_d:
            best_d, sigma, point, tangent, piece = d, sigma0 + s_arc, pt, u, 1
        sigma0 += fa_len
    sig_a_end = sigma0
    l2, s, pt, u_seg = _closest_on_segment(p, s0, s1)
    d = _norm(_sub(p, pt))
    if piece < 0 or d <= best_d:
        best_d, sigma, point, tangent, piece = d, sigma0 + s, pt, u_seg, 2
    sig_b = sigma0 + l2
    if u_seg == (0.0, 0.0, 0.0):
        u_seg, _ = _unit(_sub(b, a))
    if fb:
        s_arc, pt, u = _arc_closest(p, fb_c, fb_n1, fb_u1, fb_r, fb_th)
        d = _norm(_sub(p, pt))
        if d <= best_d:
            best_d, sigma, point, tangent, piece = d, sig_b + s_arc, pt, u, 3
    if tangent == (0.0, 0.0, 0.0):
        tangent = u_seg

    # Speed profile along the path: the lowest of the limits, with its along-path acceleration.
    v = cruise
    a_t = 0.0
    if fa:
        if piece == 0:
            cap, accel = math.sqrt(va ** 2 + 2 * acc * max(sig_a_end - fa_len - sigma, 0.0)), -acc
        elif piece == 1:
            cap, accel = va, 0.0
        else:
            cap, accel = math.sqrt(va ** 2 + 2 * acc * max(sigma - sig_a_end, 0.0)), acc
        if cap < v:
            v, a_t = cap, accel
    elif not has_prev:
        # From a standstill at a: accelerate; a vehicle already moving may keep its speed.
        along_now = max(0.0, _dot(vel, u_seg))
        ramp = math.sqrt(prm[_P_START] ** 2 + 2 * acc * max(sigma - sig_a_end, 0.0))
        if ramp >= along_now:
            cap, accel = ramp, acc
        else:
            cap, accel = along_now, 0.0
        if cap < v:
            v, a_t = cap, accel
    if fb:
        if piece == 3:
            cap, accel = vb, 0.0
        else:
            cap, accel = math.sqrt(vb ** 2 + 2 * acc * max(sig_b - sigma, 0.0)), -acc
        if cap < v:
            v, a_t = cap, accel
    elif stop_at_b:
        rest = max(sig_b - sigma, 0.0)
        brake = math.sqrt(2 * acc * rest)
        final = prm[_P_STOP_GAIN] * rest
        if final <= brake:
            cap, accel = final, -prm[_P_STOP_GAIN] * final
        else:
            cap, accel = brake, -acc
        if cap < v:
            v, a_t = cap, accel
    # Vertical speed limits along sloped directions.
    if tangent[2] > 1e-6:
        cap = prm[_P_CLIMB] / tangent[2]
        if cap < v:
            v, a_t = cap, 0.0
    elif tangent[2] < -1e-6:
        cap = prm[_P_DESCENT] / -tangent[2]
        if cap < v:
            v, a_t = cap, 0.0

    acc_ff = (tangent[0] * a_t, tangent[1] * a_t, tangent[2] * a_t)
    if (piece == 1 or piece == 3) and v > 0:
        # Centripetal acceleration towards the fillet's centre.
        centre, radius = (fa_c, fa_r) if piece == 1 else (fb_c, fb_r)
        w, _ = _unit(_sub(centre, point))
        acc_ff = _add(acc_ff, w, v * v / radius)
    for i in range(3):
        out[_O_POS + i] = point[i]
        out[_O_VEL + i] = tangent[i] * v
        out[_O_ACC + i] = acc_ff[i]
        out[_O_TAN + i] = tangent[i]
    out[_O_XTRACK] = best_d


@njit(cache=True)
def _reached(start, end, nxt, has_next, pos, vel, cruise, prm) -> bool:
    p, b = _tuple3(pos), _tuple3(end)
    c = _tuple3(nxt) if has_next else b
    if not has_next or _norm(_sub(c, b)) < 1e-6:
        return _norm(_sub(p, b)) <= prm[_P_STOP_R] and _norm(_tuple3(vel)) <= prm[_P_STOP_V]
    a = _tuple3(start)
    ok, t1, _t2, centre, r, th, u1, n1, _v = _fillet(a, b, c, prm[_P_TOL], prm[_P_LAT], cruise)
    if not ok:
        u, length = _unit(_sub(b, a))
        return length == 0.0 or _dot(_sub(p, a), u) >= length
    s_arc, _, _ = _arc_closest(p, centre, n1, u1, r, th)
    u, length = _unit(_sub(t1, a))
    return s_arc >= 0.5 * r * th or _dot(_sub(p, a), u) > length + r * math.tan(0.5 * th)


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
        return _arc_closest(_vec(p), self.center, self.n1, self.u1, self.radius_m, self.angle_rad)


def _vec(p) -> Vec:
    return (float(p[0]), float(p[1]), float(p[2]))


def corner_fillet(a, v, c, tolerance_m: float, lateral_accel_mps2: float,
                  cruise_mps: float) -> Fillet | None:
    """The fillet at vertex ``v`` between A->V and V->C; None when (nearly) straight or degenerate."""
    ok, *rest = _fillet(_vec(a), _vec(v), _vec(c), float(tolerance_m), float(lateral_accel_mps2),
                        float(cruise_mps))
    return Fillet(*rest) if ok else None


def _as_point(p) -> np.ndarray:
    return p if type(p) is np.ndarray and p.dtype == np.float64 else np.asarray(p, dtype=float)


class Guidance:
    """Turns the current mission segment into setpoints; remembers the previous segment."""

    def __init__(self, params: GuidanceParams | None = None):
        self.params = params or GuidanceParams()
        self._state = np.zeros(_S_LEN)
        self._yaw: float | None = None
        self.last_cross_track_m = 0.0
        """Distance of the vehicle from the path at the last update (diagnostic)."""

    @property
    def params(self) -> GuidanceParams:
        return self._params

    @params.setter
    def params(self, p: GuidanceParams) -> None:
        self._params = p
        self._prm = np.array([p.accel_mps2, p.lateral_accel_mps2, p.corner_tolerance_m, p.stop_gain_1ps,
                              p.start_speed_mps, p.climb_speed_mps, p.descent_speed_mps, p.stop_radius_m,
                              p.stop_speed_mps])

    def set_vertical_speeds(self, climb_mps: float, descent_mps: float) -> None:
        """New climb / descent limits for sloped segments (DO_CHANGE_SPEED)."""
        self.params = replace(self.params, climb_speed_mps=climb_mps, descent_speed_mps=descent_mps)

    def reset(self) -> None:
        """Forget the previous segment and held yaw (a new flight task)."""
        self._state[:] = 0.0
        self._yaw = None

    # The executor's PathFollower protocol (autopilot.mission).
    def setpoint(self, estimate: Estimate, start_m, end_m, next_m, speed_mps: float) -> Setpoint:
        return self.update(estimate.t_s, estimate, start_m, end_m, next_m, speed_mps)

    def update(self, t_s: float, estimate: Estimate, start_m, end_m, next_m,
               cruise_speed_mps: float) -> Setpoint:
        """Setpoint for flying segment ``start_m`` -> ``end_m`` then towards ``next_m`` (None: stop)."""
        if not (math.isfinite(cruise_speed_mps) and cruise_speed_mps > 0):
            raise ValueError(f"Guidance.update cruise_speed_mps = {cruise_speed_mps!r}: must be > 0")
        end = _as_point(end_m)
        out = np.empty(_O_LEN)
        _guide(self._state, _as_point(start_m), end, end if next_m is None else _as_point(next_m),
               next_m is not None, _as_point(estimate.position_m), _as_point(estimate.velocity_mps),
               float(cruise_speed_mps), self._prm, out)
        self.last_cross_track_m = float(out[_O_XTRACK])
        tx, ty = float(out[_O_TAN]), float(out[_O_TAN + 1])
        if math.hypot(tx, ty) >= self._params.yaw_min_horizontal:
            self._yaw = math.atan2(ty, tx)
        elif self._yaw is None:
            self._yaw = yaw_from_quaternion(estimate.quaternion)
        return Setpoint(out[_O_POS:_O_POS + 3], out[_O_VEL:_O_VEL + 3], out[_O_ACC:_O_ACC + 3],
                        float(self._yaw))

    def reached(self, estimate: Estimate, start_m, end_m, next_m, cruise_speed_mps: float) -> bool:
        """Is ``end_m`` done? A stop: within stop_radius below stop_speed. A corner: past the
        fillet's middle (or past ``end_m`` along-track when there is no fillet)."""
        end = _as_point(end_m)
        return bool(_reached(_as_point(start_m), end, end if next_m is None else _as_point(next_m),
                             next_m is not None, _as_point(estimate.position_m),
                             _as_point(estimate.velocity_mps), float(cruise_speed_mps), self._prm))
