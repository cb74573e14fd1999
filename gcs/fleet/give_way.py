"""Giving way to a drone on its failsafe: move a standing drone off the returning drone's way home.

A drone returning on its own failsafe (RTL, SMART_RTL, LAND: low battery, say)
cannot be paused, and a drone the ground station stopped (at its holding
point, waiting for the column the returning drone has claimed) cannot stop any
further: when the way home passes the standing drone, stopping nothing keeps
them apart (two campaign flights of an earlier build: a SmartRTL passed 9.96 m
and 9.51 m from a drone waiting at its holding point). An operator would move
the waiting drone; so does the ground station here, with the commands an
operator has in MAVProxy or QGC: ``MAV_CMD_DO_REPOSITION`` (GUIDED, "go to
location") to a **give-way point** straight above it, then back to AUTO (the
mission resumes at its current item) once the way is clear.

Pure logic. The way home is predicted two ways and the nearer counts: the
returning drone's velocity held for ``lookahead_s``, and the straight line from
where it is to above its pad and down (RTL and SmartRTL both end above the
launch point, a SmartRTL's shortcuts make its path close to that line near the
truck; a LAND comes straight down where it is). A standing drone nearer than
``clear_m`` to that way gives way to the lowest climb of ``CLIMBS_M`` that is
``clear_m`` from it (the climb itself
checked against the city by the caller's ``segment_free``); it returns to its
mission when its own stand point is ``clear_m`` from what is left of the way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

CLIMBS_M: tuple[float, ...] = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
"""Give-way points tried above the standing drone, lowest first (an open street above a holding point
is the one direction known free of the other drone's way, which comes down to the truck)."""

LOOKAHEAD_S = 20.0
"""How far ahead the returning drone's velocity is held: a climb of 15 m takes the Hummingbird about
8 s (2.5 m/s), so the give-way starts while the returning drone is still 200 m out at 10 m/s."""


@dataclass(frozen=True)
class GiveWay:
    """A standing drone sent off the way of a returning one."""

    vehicle: int
    other: int
    """The returning drone."""
    stand_m: tuple[float, float, float]
    """Where it stood (its mission resumes from near there)."""
    target_m: tuple[float, float, float]
    """The give-way point."""
    distance_m: float
    """Least distance of the stand point to the predicted way when it gave way."""


def segment_distance_m(p, a, b) -> float:
    """Distance of point ``p`` from segment ``a``-``b``."""
    p, a, b = (np.asarray(v, float) for v in (p, a, b))
    ab = b - a
    L2 = float(ab @ ab)
    s = 0.0 if L2 < 1e-12 else min(max(float((p - a) @ ab) / L2, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + s * ab)))


def way_home(position_m, velocity_mps, pad_m, pad_top_z_m: float, lookahead_s: float = LOOKAHEAD_S,
             landing_here: bool = False) -> list[tuple[np.ndarray, np.ndarray]]:
    """The returning drone's predicted way as segments: its velocity held ``lookahead_s``, and the
    straight line to above its pad (at ``pad_top_z_m`` or its own height if higher) and down;
    ``landing_here`` (LAND: it comes down where it is): straight down to the pad's height instead."""
    p = np.asarray(position_m, float)
    v = np.asarray(velocity_mps if velocity_mps is not None else (0.0, 0.0, 0.0), float)
    pad = np.asarray(pad_m, float)
    if landing_here:
        return [(p, p + v * lookahead_s), (p, np.array([p[0], p[1], pad[2]]))]
    above = np.array([pad[0], pad[1], max(pad_top_z_m, p[2])])
    return [(p, p + v * lookahead_s), (p, above), (above, pad)]


def distance_to_way_m(point_m, way: Sequence[tuple[np.ndarray, np.ndarray]]) -> float:
    return min(segment_distance_m(point_m, a, b) for a, b in way)


def give_way_point(stand_m, way: Sequence[tuple[np.ndarray, np.ndarray]], clear_m: float,
                   segment_free: Callable[[np.ndarray, np.ndarray], bool] | None = None,
                   climbs_m: Sequence[float] = CLIMBS_M) -> np.ndarray | None:
    """The lowest climb above ``stand_m`` at least ``clear_m`` from ``way`` whose climb is free of the
    city; else the free climb farthest from the way if it is farther than the stand point; else None."""
    stand = np.asarray(stand_m, float)
    here = distance_to_way_m(stand, way)
    best, best_d = None, here
    for dz in climbs_m:
        q = stand + [0.0, 0.0, dz]
        if segment_free is not None and not segment_free(stand, q):
            break  # something overhead: no higher point is reachable straight up either
        d = distance_to_way_m(q, way)
        if d >= clear_m:
            return q
        if d > best_d:
            best, best_d = q, d
    return best


__all__ = ["CLIMBS_M", "LOOKAHEAD_S", "GiveWay", "distance_to_way_m", "give_way_point",
           "segment_distance_m", "way_home"]
