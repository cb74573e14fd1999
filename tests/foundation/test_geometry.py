"""The shared geometry: rotations, yaw, polylines, capsule pose, free-box check, greedy shortcut."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocol.geometry import (
    capsule_pose,
    greedy_shortcut,
    in_free_box,
    matrix_to_quaternion,
    polyline_length_m,
    quaternion_to_matrix,
    rpy_deg_to_matrix,
    yaw_from_quaternion,
)


def test_quaternion_and_matrix_round_trip_and_rotate_body_into_world():
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        q = q if q[0] >= 0 else -q
        np.testing.assert_allclose(matrix_to_quaternion(quaternion_to_matrix(q)), q, atol=1e-12)
    # 90 degrees about z: body x (forward) points north in ENU.
    q = [math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)]
    np.testing.assert_allclose(quaternion_to_matrix(q) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    assert yaw_from_quaternion(q) == pytest.approx(math.pi / 2)
    assert yaw_from_quaternion([math.cos(0.3), 0.0, 0.0, math.sin(0.3)]) == pytest.approx(0.6)


def test_rpy_is_yaw_after_pitch_after_roll():
    r, p, y = 10.0, 20.0, 30.0
    c = [math.cos(math.radians(v)) for v in (r, p, y)]
    s = [math.sin(math.radians(v)) for v in (r, p, y)]
    rx = np.array([[1, 0, 0], [0, c[0], -s[0]], [0, s[0], c[0]]])
    ry = np.array([[c[1], 0, s[1]], [0, 1, 0], [-s[1], 0, c[1]]])
    rz = np.array([[c[2], -s[2], 0], [s[2], c[2], 0], [0, 0, 1]])
    np.testing.assert_allclose(rpy_deg_to_matrix((r, p, y)), rz @ ry @ rx, atol=1e-12)


def test_polyline_length():
    assert polyline_length_m([(0, 0, 0), (3, 4, 0), (3, 4, 12)]) == pytest.approx(17.0)
    assert polyline_length_m([(1, 2, 3)]) == 0.0
    assert polyline_length_m([]) == 0.0


@pytest.mark.parametrize("b", [(3.0, -2.0, 5.0), (0.0, 0.0, -4.0), (0.0, 0.0, 7.0), (1e-12, 0.0, 0.0)])
def test_capsule_pose_turns_z_onto_the_segment(b):
    a = (1.0, 2.0, 3.0)
    end = tuple(x + d for x, d in zip(a, b, strict=True))
    quat, mid, length = capsule_pose(a, end)
    np.testing.assert_allclose(mid, (np.array(a) + end) / 2)
    assert length == pytest.approx(np.linalg.norm(b))
    if length > 1e-9:
        axis = quaternion_to_matrix(quat) @ [0.0, 0.0, 1.0]
        np.testing.assert_allclose(axis * length, b, atol=1e-9)


def test_free_box_keeps_the_radius_from_every_side_and_is_strict_at_the_ground():
    lo, hi = (0.0, 0.0, 0.0), (10.0, 10.0, 10.0)
    assert in_free_box((5, 5, 5), lo, hi, 1.0)
    assert in_free_box((1, 9, 9), lo, hi, 1.0)  # faces included
    assert not in_free_box((5, 5, 1), lo, hi, 1.0)  # touching the ground is not free
    assert not in_free_box((0.5, 5, 5), lo, hi, 1.0)
    assert not in_free_box((5, 5, 9.5), lo, hi, 1.0)


def test_greedy_shortcut_jumps_to_the_farthest_visible_point():
    pts = [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2)]
    # A wall on the diagonal: from (0, 0) the farthest point seen is (2, 0); from there, the end.
    def free(a, b):
        return not (a == (0, 0) and b[1] > 0)

    assert greedy_shortcut(pts, free) == [(0, 0), (2, 0), (2, 2)]
    assert greedy_shortcut(pts, lambda a, b: True) == [(0, 0), (2, 2)]
    assert greedy_shortcut(pts, lambda a, b: False) == pts
    # A custom search decides the jumps (here: one point at a time).
    assert greedy_shortcut(pts, None, lambda i: i + 1) == pts
