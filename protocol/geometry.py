"""Geometry both processes use, written once: yaw, rotations, polylines, capsules, bounds, shortcuts.

Frames as everywhere in the project: local ENU metres, body FLU, quaternions
``[w, x, y, z]`` rotating body vectors into the world. Rotations go through
``scipy.spatial.transform.Rotation`` (scalar-last), converted here at the
boundary, and imported where used: ``scipy.spatial`` costs about 0.3 s to
import and most users of this module (``gcs plan``'s scenario loader) rotate
nothing; numba kernels keep their own inline arithmetic because they cannot
call scipy.

The simulator's truth does not use these helpers for its sensor models
(``sitl.sensors`` has its own), so a frame error here cannot cancel out
between the simulated world and the vehicle's estimate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np

P = TypeVar("P")


def yaw_from_quaternion(q: Sequence[float]) -> float:
    """Yaw (rad, about world z, from east counter-clockwise) of a body->world quaternion [w, x, y, z]."""
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_to_matrix(q: Sequence[float]) -> np.ndarray:
    """Rotation matrix (body -> world) of a quaternion [w, x, y, z]."""
    from scipy.spatial.transform import Rotation

    w, x, y, z = (float(v) for v in q)
    return Rotation.from_quat([x, y, z, w]).as_matrix()


def matrix_to_quaternion(matrix: np.ndarray) -> np.ndarray:
    """[w, x, y, z] (w >= 0) of a rotation matrix."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(matrix, dtype=float)).as_quat()
    q = np.array([w, x, y, z])
    return -q if q[0] < 0 else q


def rpy_deg_to_matrix(rpy_deg: Sequence[float]) -> np.ndarray:
    """Roll, pitch, yaw (degrees; R = Rz(yaw) Ry(pitch) Rx(roll)) -> rotation matrix body -> world."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("xyz", [float(v) for v in rpy_deg], degrees=True).as_matrix()


def polyline_length_m(points: Sequence[Sequence[float]]) -> float:
    """Sum of the segment lengths of a polyline (0 for fewer than two points)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def capsule_pose(a: Sequence[float], b: Sequence[float]) -> tuple[tuple, tuple, float]:
    """Quaternion [w, x, y, z] turning +z onto b - a, the midpoint, and the length (a capsule's pose).

    Plain float arithmetic on purpose: collision queries call this once per
    segment, and numpy's per-call overhead would cost more than the query.
    """
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    mid = ((a[0] + b[0]) * 0.5, (a[1] + b[1]) * 0.5, (a[2] + b[2]) * 0.5)
    if length < 1e-9:
        return (1.0, 0.0, 0.0, 0.0), mid, 0.0
    dx, dy, dz = dx / length, dy / length, dz / length
    w = 1.0 + dz  # half-way quaternion between +z and the direction
    if w < 1e-9:  # pointing straight down: half a turn about x
        return (0.0, 1.0, 0.0, 0.0), mid, length
    n = math.sqrt(w * w + dx * dx + dy * dy)
    return (w / n, -dy / n, dx / n, 0.0), mid, length


def in_free_box(p: Sequence[float], lo: Sequence[float], hi: Sequence[float], radius_m: float) -> bool:
    """A sphere of ``radius_m`` at ``p`` inside the box [lo, hi] (lo[2] the ground: strictly above it).

    The box is the flyable volume left by the fence and the ground. It is
    convex, so a segment is inside exactly when both its ends are.
    """
    r = radius_m
    return (lo[0] + r <= p[0] <= hi[0] - r and lo[1] + r <= p[1] <= hi[1] - r
            and lo[2] + r < p[2] <= hi[2] - r)


def greedy_shortcut(points: Sequence[P], segment_free: Callable[[P, P], bool] | None,
                    farthest_free: Callable[[int], int] | None = None) -> list[P]:
    """Keep only the points needed: from each kept point jump to the farthest later point it sees.

    ``segment_free(a, b)`` says the straight segment is usable; the default
    search scans back from the end, so the first free point is the farthest.
    ``farthest_free(i)`` replaces that search (a budgeted one, say); it returns
    an index after ``i`` whose segment from ``i`` is usable, ``i + 1`` when
    none is (the polyline's own segment is taken as flyable). Both ends are
    always kept and the kept points stay in order.
    """
    pts = list(points)
    n = len(pts)
    if n <= 2:
        return pts

    def scan_back(i: int) -> int:
        j = n - 1
        while j > i + 1 and not segment_free(pts[i], pts[j]):
            j -= 1
        return j

    find = farthest_free or scan_back
    out = [pts[0]]
    i = 0
    while i < n - 1:
        i = find(i)
        out.append(pts[i])
    return out


__all__ = [
    "capsule_pose", "greedy_shortcut", "in_free_box", "matrix_to_quaternion", "polyline_length_m",
    "quaternion_to_matrix", "rpy_deg_to_matrix", "yaw_from_quaternion",
]
