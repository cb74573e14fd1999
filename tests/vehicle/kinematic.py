"""A point-mass stand-in for the flown vehicle, for the pure commander/executor tests.

The real loop (dynamics, sensors, EKF, PID) is exercised by the process tests;
here the executor's logic is checked fast and deterministically.
"""

from __future__ import annotations

import math

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.commander import Commander, CommanderConfig, Mode, Motors
from autopilot.messages import Estimate, Setpoint
from autopilot.notices import StatusText
from autopilot.site import Site
from protocol.geodesy import GeoOrigin
from protocol.mission_items import MissionItem
from protocol.scenario import Bounds

ORIGIN = GeoOrigin(40.758, -73.9855, 0.0)
TRUCK = np.array([10.0, -20.0, 2.0])
BOUNDS = Bounds((-200.0, -200.0, 0.0), (200.0, 200.0, 60.0))
SITE = Site(ORIGIN, TRUCK, (1.5, 1.5), BOUNDS)
"""No city map: returns fly the trail as recorded."""


class LineFollower:
    """Carrot on the segment, speed limited to stop at the end when there is no next point."""

    def setpoint(self, estimate, start_m, end_m, next_m, speed_mps):
        p = np.asarray(estimate.position_m, dtype=float)
        ab = end_m - start_m
        L = float(np.linalg.norm(ab))
        if L < 1e-9:
            return Setpoint(np.array(end_m, dtype=float))
        u = ab / L
        s = float(np.clip((p - start_m) @ u, 0.0, L))
        left = L - s
        # Slow to 1 m/s at a corner and to a stop at the end (what the real guidance does, roughly).
        v_end = 1.0 if next_m is not None else 0.0
        v = min(speed_mps, math.sqrt(v_end**2 + 2 * 1.0 * left), v_end + 1.5 * left)
        target = start_m + u * min(L, s + 0.5 * v + 0.05)
        return Setpoint(target, u * v)


class PointMass:
    def __init__(self, position_m, max_speed_mps: float = 12.0, max_accel_mps2: float = 4.0):
        self.p = np.array(position_m, dtype=float)
        self.v = np.zeros(3)
        self.vmax = max_speed_mps
        self.amax = max_accel_mps2
        self.t = 0.0

    def estimate(self, converged: bool = True) -> Estimate:
        return Estimate(self.t, self.p.copy(), self.v.copy(), np.array([1.0, 0, 0, 0]), np.zeros(3),
                        0.1, converged)

    def step(self, sp: Setpoint | None, motors: Motors, dt: float, ground_z: float) -> None:
        self.t += dt
        if sp is None or motors != Motors.FLY:
            self.v[:] = 0.0
            return
        want = sp.velocity_mps + 2.0 * (sp.position_m - self.p)
        n = float(np.linalg.norm(want))
        if n > self.vmax:
            want *= self.vmax / n
        dv = want - self.v
        dn = float(np.linalg.norm(dv))
        if dn > self.amax * dt:
            dv *= self.amax * dt / dn
        self.v += dv
        self.p += self.v * dt
        if self.p[2] < ground_z:
            self.p[2] = ground_z
            self.v[2] = 0.0


def item(seq, command, x_m=None, z=0.0, p1=0.0, p2=0.0, frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
    if x_m is None:
        lat = lon = 0
    else:
        lat, lon, _ = ORIGIN.to_int((x_m[0], x_m[1], 0.0))
    return MissionItem(seq, command, frame=frame, param1=p1, param2=p2, x=lat, y=lon, z=z)


def delivery_mission() -> list[MissionItem]:
    """Truck -> climb -> corner -> balcony (hold, release) -> back -> land on the truck."""
    W, G = mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_DO_GRIPPER
    return [
        item(0, W, (0, 0), 0.0),
        item(1, mavlink.MAV_CMD_NAV_TAKEOFF, None, 12.0),
        item(2, W, (40, -20), 12.0),
        item(3, W, (40, 20), 15.0, p1=1.0),
        item(4, G, None, 0.0, p1=1, p2=mavlink.GRIPPER_ACTION_RELEASE, frame=mavlink.MAV_FRAME_MISSION),
        item(5, W, (10, -20), 12.0),
        item(6, mavlink.MAV_CMD_NAV_LAND, (10, -20), 0.0),
    ]


def make_commander(cfg: CommanderConfig | None = None, site: Site = SITE) -> Commander:
    return Commander(cfg or CommanderConfig(), site, LineFollower())


class Flight:
    """Commander + point mass, stepped at 50 Hz; collects notices."""

    def __init__(self, cfg: CommanderConfig | None = None, start=TRUCK, site: Site = SITE):
        self.c = make_commander(cfg, site)
        self.v = PointMass(start)
        self.notices = []
        self.wall = 0.0
        self.battery = 100.0
        self.crash = False
        self.track = []

    def run(self, seconds: float, until=None, dt: float = 0.02, wall_per_step: float = 0.0):
        for _ in range(int(seconds / dt)):
            est = self.v.estimate()
            self.last_estimate = est
            out = self.c.update(self.v.t, self.wall, est, self.battery, self.crash, "test wall")
            self.notices += out.notices
            self.notices += self.c.take_notices()
            ground = self.c.site.ground_z_at(self.v.p)
            self.v.step(out.setpoint, out.motors, dt, ground)
            self.track.append(self.v.p.copy())
            self.wall += wall_per_step
            if until is not None and until(self):
                return True
        return False

    def texts(self):
        return [n.text for n in self.notices if isinstance(n, StatusText)]


__all__ = ["Flight", "Mode", "delivery_mission", "item", "make_commander", "ORIGIN", "TRUCK", "BOUNDS",
           "SITE"]
