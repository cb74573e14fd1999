"""Small worlds the planner tests share."""

from __future__ import annotations

import numpy as np

from protocol.scenario import Box


def closed_room(lo_m=(80.0, -20.0, 30.0), size_m: float = 40.0, wall_m: float = 1.0) -> list[Box]:
    """The six walls of a closed cube-shaped room (default: 40 m, 1 m walls, round (100, 0, 50))."""
    lo = np.array(lo_m, dtype=float)
    walls = []
    for axis in range(3):
        for side in (0.0, size_m - wall_m):
            mn = lo.copy()
            mn[axis] += side
            sz = np.full(3, size_m)
            sz[axis] = wall_m
            walls.append(Box(tuple(mn), tuple(sz)))
    return walls
