"""Geometry both processes use, written once: yaw, rotations, polylines, bounds, shortcutting.

Frames as everywhere in the project: local ENU metres, body FLU, quaternions
``[w, x, y, z]`` rotating body vectors into the world. Rotations go through
``scipy.spatial.transform.Rotation`` (scalar-last), converted here at the
boundary; numba kernels keep their own inline arithmetic because they cannot
call scipy.

The simulator's truth does not use these helpers for its sensor models
(``sitl.sensors`` has its own), so a frame error here cannot cancel out
between the simulated world and the vehicle's estimate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy.spatial.transform import Rotation


def yaw_from_quaternion(q: Sequence[float]) -> float:
    """Yaw (rad, about world z, from east counter-clockwise) of a body->world quaternion [w, x, y, z]."""
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def rotation_from_quaternion(q: Sequence[float]) -> Rotation:
    """scipy Rotation of a quaternion written [w, x, y, z]."""
    w, x, y, z = (float(v) for v in q)
    return Rotation.from_quat([x, y, z, w])


def quaternion_from_rotation(r: Rotation) -> np.ndarray:
    """[w, x, y, z] of a scipy Rotation, with w >= 0."""
    x, y, z, w = r.as_quat()
    q = np.array([w, x, y, z])
    return -q if q[0] < 0 else q


def quaternion_to_matrix(q: Sequence[float]) -> np.ndarray:
    """Rotation matrix (body -> world) of a quaternion [w, x, y, z]."""
    return rotation_from_quaternion(q).as_matrix()


def matrix_to_quaternion(matrix: np.ndarray) -> np.ndarray:
    """[w, x, y, z] (w >= 0) of a rotation matrix."""
    return quaternion_from_rotation(Rotation.from_matrix(np.asarray(matrix, dtype=float)))


def rpy_to_matrix(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """Rotation matrix of roll, pitch, yaw about the fixed x, y, z axes (R = Rz Ry Rx)."""
    return Rotation.from_euler("xyz", [roll_rad, pitch_rad, yaw_rad]).as_matrix()


def polyline_length_m(points: Sequence[Sequence[float]]) -> float:
    """Sum of the segment lengths of a polyline (0 for fewer than two points)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def capsule_pose(a: Sequence[float], b: Sequence[float]) -> tuple[np.ndarray, np.ndarray, float]:
    """(centre, rotation matrix taking z onto a->b, length) of the capsule swept along a->b."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    d = b - a
    length = float(np.linalg.norm(d))
    centre = 0.5 * (a + b)
    if length < 1e-12:
        return centre, np.eye(3), 0.0
    z = d / length
    # The shortest rotation taking +z onto the segment (align_vectors is exact for one pair).
    if z[2] < -1.0 + 1e-12:
        return centre, np.diag([1.0, -1.0, -1.0]), length
    r, _ = Rotation.align_vectors([z], [[0.0, 0.0, 1.0]])
    return centre, r.as_matrix(), length


def inside_box(p: Sequence[float], lo: Sequence[float], hi: Sequence[float], margin_m: float = 0.0) -> bool:
    """``p`` inside the axis-aligned box [lo, hi] shrunk by ``margin_m`` on every side (faces included)."""
    return all(lo[i] + margin_m <= p[i] <= hi[i] - margin_m for i in range(3))


def greedy_shortcut(points: Sequence[Sequence[float]], segment_free: Callable[[int, int], bool]) -> list[int]:
    """Indices kept by the greedy shortcut: from each kept point jump to the farthest free one.

    ``segment_free(i, j)`` says the straight segment between points ``i`` and
    ``j`` is usable; the scan goes back from the end, so the first free point
    found is the farthest. Both ends are always kept; where nothing farther is
    free the next point is (the polyline's own segment is assumed flyable).
    """
    n = len(points)
    if n <= 2:
        return list(range(n))
    keep = [0]
    i = 0
    while i < n - 1:
        j = n - 1
        while j > i + 1 and not segment_free(i, j):
            j -= 1
        keep.append(j)
        i = j
    return keep


__all__ = [
    "capsule_pose", "greedy_shortcut", "inside_box", "matrix_to_quaternion", "polyline_length_m",
    "quaternion_from_rotation", "quaternion_to_matrix", "rotation_from_quaternion", "rpy_to_matrix",
    "yaw_from_quaternion",
]
