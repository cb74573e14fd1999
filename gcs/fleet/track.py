"""A sortie's planned 4-D track: where the drone is planned to be at each second.

Built from the mission's legs (the same polylines the vehicle flies) with the
flight model's timing (``protocol.flight_model``): each segment takes its
modelled time, each leg is scaled so its total matches the model's leg
prediction (corner and speed-profile costs included), and a balcony adds its
hold and the measured stop overhead as a stop. A hold (at the truck's holding
point, waiting for the column) is a stop inserted at a vertex. Times are
seconds from the sortie's release.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.mission.builder import Mission
from protocol.flight_model import FlightModel


@dataclass(frozen=True)
class Track:
    """Piecewise-linear planned position: ``points_m[k]`` at ``times_s[k]`` (non-decreasing)."""

    times_s: np.ndarray
    points_m: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1] - self.times_s[0])

    def position_at(self, t_s) -> np.ndarray:
        """Planned position(s) at time(s) ``t_s`` (clamped to the track's ends)."""
        t = np.atleast_1d(np.asarray(t_s, float))
        out = np.stack([np.interp(t, self.times_s, self.points_m[:, k]) for k in range(3)], axis=1)
        return out if np.ndim(t_s) else out[0]

    def sampled(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(times, positions) every ``dt_s`` from the start to the end (the end included)."""
        t = np.arange(self.times_s[0], self.times_s[-1], dt_s)
        t = np.append(t, self.times_s[-1])
        return t, self.position_at(t)

    def shifted(self, dt_s: float) -> Track:
        return Track(self.times_s + dt_s, self.points_m)

    def with_stop(self, vertex_index: int, stop_s: float) -> Track:
        """The same path with ``stop_s`` spent at vertex ``vertex_index`` (everything after is later)."""
        if stop_s <= 0:
            return self
        k = vertex_index
        times = np.concatenate([self.times_s[:k + 1], [self.times_s[k] + stop_s],
                                self.times_s[k + 1:] + stop_s])
        points = np.vstack([self.points_m[:k + 1], self.points_m[k:k + 1], self.points_m[k + 1:]])
        return Track(times, points)

    def time_at_vertex(self, vertex_index: int) -> float:
        return float(self.times_s[vertex_index])


def mission_track(mission: Mission, model: FlightModel, cruise_speed_mps: float) -> Track:
    """The planned track of a mission from its release (t = 0 at the takeoff's start).

    Vertex ``k`` of the track is vertex ``k`` of ``mission.polyline_m`` (balcony
    stops add a repeated vertex, see :func:`mission_vertex_index`).
    """
    times = [0.0]
    points = [np.asarray(mission.legs[0].polyline_m[0], float)]
    on_board = mission.payload_kg
    for leg in mission.legs:
        pts = np.asarray(leg.polyline_m, float)
        seg = [model.segment_time_s(a, b, kind, cruise_speed_mps)
               for a, b, kind in zip(pts[:-1], pts[1:], leg.kinds, strict=True)]
        stop = leg.hold_s + model.stop_overhead_s if leg.is_delivery else 0.0
        total, _ = model.predict(pts, leg.kinds, cruise_speed_mps, stop, on_board)
        moving = max(total - stop, 1e-9)
        scale = moving / max(sum(seg), 1e-9)
        for dt, p in zip(seg, pts[1:], strict=True):
            times.append(times[-1] + dt * scale)
            points.append(p)
        if stop > 0:
            times.append(times[-1] + stop)
            points.append(pts[-1])
        on_board = max(0.0, on_board - leg.parcel_kg)
    return Track(np.array(times), np.array(points))


def mission_vertex_index(mission: Mission, point_m, tol_m: float = 0.05) -> int:
    """Index in :func:`mission_track`'s vertices of the last vertex at ``point_m``."""
    track_points = []
    for leg_i, leg in enumerate(mission.legs):
        pts = leg.polyline_m if leg_i == 0 else leg.polyline_m[1:]
        track_points.extend(pts)
        if leg.is_delivery:
            track_points.append(leg.polyline_m[-1])
    d = np.linalg.norm(np.asarray(track_points) - np.asarray(point_m, float), axis=1)
    hits = np.flatnonzero(d < tol_m)
    if not len(hits):
        raise ValueError(f"{np.round(point_m, 1).tolist()} is not a vertex of the mission")
    return int(hits[-1])


__all__ = ["Track", "mission_track", "mission_vertex_index"]
