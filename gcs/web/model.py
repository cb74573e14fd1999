"""What the page needs to know of a flight, kept from the ground station's events.

Pure (no sockets, no clocks): :class:`LiveModel` takes :mod:`gcs.events` events and
keeps what a tab that opens (or reloads) mid-flight must be sent to draw the
flight as it stands: the scene, each vehicle's newest state and its trail, the
balconies' status and the recent events. :func:`event_json` is the wire form of
one event (JSON-able dict with its ``kind``).
"""

from __future__ import annotations

import collections
import dataclasses
import math

from gcs.events import Event, ParcelReleased, PlanReady, VehicleState
from gcs.web.scene import scene_dict

TRAIL_STEP_M = 0.5
"""A trail point is kept when the vehicle moved this far from the last one."""
TRAIL_MAX_POINTS = 20000
"""Per vehicle; past it, every other point is dropped (a long flight keeps its whole shape)."""
EVENTS_KEPT = 500
"""Recent non-state events a new tab is sent (the side list)."""
QUIET_KINDS = frozenset({"upload_progress"})
"""Events the page has no use for (the terminal's upload counter): neither kept nor sent."""


def state_json(s: VehicleState) -> dict:
    v = s.velocity_mps
    speed = getattr(s, "speed_mps", None)  # the track's ground speed when the monitor gives it
    if speed is None and v is not None:
        speed = math.sqrt(sum(c * c for c in v))
    return {
        "kind": "vehicle_state", "vehicle_id": s.vehicle_id, "wall_s": s.wall_s, "t_s": s.t_s,
        "position": _rounded(s.position_m), "velocity": _rounded(s.velocity_mps),
        "speed_mps": None if speed is None else round(speed, 2),
        "heading_deg": None if s.heading_deg is None else round(s.heading_deg, 1),
        "mode": s.mode, "armed": s.armed, "battery_pct": s.battery_pct,
        "leg_index": s.leg_index, "leg_name": s.leg_name,
        "to_go_m": None if s.to_go_m is None else round(s.to_go_m, 1), "sortie": s.sortie,
    }


def _rounded(v) -> list | None:
    return None if v is None else [round(float(c), 3) for c in v]


def event_json(e: Event) -> dict:
    """Any event as a JSON-able dict (``kind``, its fields); a plan as its scene."""
    if isinstance(e, VehicleState):
        return state_json(e)
    if isinstance(e, PlanReady):
        return {"kind": "plan_ready", "vehicle_id": e.vehicle_id, "wall_s": e.wall_s,
                "scene": scene_dict(e.scenario, e.sorties)}
    d = {"kind": e.kind}
    for f in dataclasses.fields(e):
        val = getattr(e, f.name)
        if isinstance(val, tuple | list):
            val = [round(c, 3) if isinstance(c, float) else c for c in val]
        elif isinstance(val, float):
            val = round(val, 3) if math.isfinite(val) else None
        elif not isinstance(val, str | int | bool | type(None)):
            val = str(val)
        d[f.name] = val
    return d


class LiveModel:
    """The flight as it stands, for a tab that connects now."""

    def __init__(self, scene: dict | None = None) -> None:
        self.scene = scene
        self.vehicles: dict[int, dict] = {}
        self.trails: dict[int, list[list[float]]] = {}
        self.balconies: dict[str, str] = {}
        self.events: collections.deque[dict] = collections.deque(maxlen=EVENTS_KEPT)

    def apply(self, e: Event) -> dict | None:
        """Take one event; returns its wire form (what the open tabs are sent; None: nothing)."""
        if e.kind in QUIET_KINDS:
            return None
        j = event_json(e)
        if isinstance(e, VehicleState):
            self.vehicles[e.vehicle_id] = j
            if e.position_m is not None:
                self._trail(e.vehicle_id, j["position"])
            return j
        if isinstance(e, PlanReady):
            self.scene = j["scene"]
            self.balconies = {b["name"]: "pending" for b in self.scene["balconies"]}
            return j
        if isinstance(e, ParcelReleased):
            self.balconies[e.target] = "delivered" if e.delivered else "refused"
        self.events.append(j)
        return j

    def _trail(self, vid: int, p: list[float]) -> None:
        t = self.trails.setdefault(vid, [])
        if t and math.dist(t[-1], p) < TRAIL_STEP_M:
            return
        t.append(p)
        if len(t) > TRAIL_MAX_POINTS:
            del t[1:-1:2]

    def snapshot(self) -> dict:
        """Everything a new tab needs, as one message."""
        return {"kind": "snapshot", "scene": self.scene, "vehicles": list(self.vehicles.values()),
                "trails": {str(k): v for k, v in self.trails.items()}, "balconies": dict(self.balconies),
                "events": list(self.events)}
