"""Where the tree samples: the study's funnel and cube, or the whole city.

- eq. (8), the funnel (:class:`FunnelSampler`): a sample lies in the cone
  with its apex at the start, its axis towards the goal and apex (full
  opening) angle ``theta`` (the angle between sample - start and goal -
  start is at most theta / 2), no farther from the start than the reach
  ``l = L * i / i_lim`` clamped to ``[l_min, l_max]`` (``L`` the start-goal
  distance, ``i`` the iteration, ``i_lim`` the call's iteration budget).
  Samples fill the cone's volume uniformly (the study's own l, r, alpha
  draw is ported in ``gcs/bench/study_rrt.py``); samples outside the city
  are redrawn.
- eq. (9), the cube: with probability ``cube_probability`` the sample is
  drawn instead from the axis-aligned cube centred on the start with
  half-edge ``l`` (clipped to the bounds), so the tree can get round a wall
  the funnel faces.
- :class:`UniformSampler`: the whole city volume (the ablation, and the
  search's last phase), or the informed ellipsoid once a path is known.
- both: with probability ``goal_bias`` the sample is the goal; with a
  ``mirror`` normal, samples on that side of the start-goal line are
  mirrored to the other (the second candidate tree tries the other way round).

A sample depends on the iteration number but never on the tree, so a
sampler draws all ``budget`` samples of a search call at once (row i for
iteration i + 1). All randomness comes from the generator it is given.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from gcs.planning.planner_config import PlannerConfig
from protocol.scenario import Bounds

Point = tuple[float, float, float]


@dataclass(frozen=True, eq=False)
class SampleSpace:
    """A leg's sampling geometry: its ends, the flyable box for its clearance and the funnel's frame."""

    start: Point
    goal: Point
    lo: tuple[float, float, float]
    """Lowest corner a sample may take (the bounds shrunk by the clearance, above the ground)."""
    hi: tuple[float, float, float]
    length_m: float
    """Start-goal distance L."""
    frame: np.ndarray
    """Rows: the funnel axis (start to goal) and two unit vectors perpendicular to it."""

    @classmethod
    def between(cls, start: Point, goal: Point, bounds: Bounds, radius_m: float) -> SampleSpace:
        lo = np.array(bounds.min_m, dtype=float) + radius_m
        hi = np.array(bounds.max_m, dtype=float) - radius_m
        lo[2] = max(lo[2], 0.0) + radius_m + 1e-6
        sa, ga = np.array(start), np.array(goal)
        length = float(np.linalg.norm(ga - sa))
        axis = (ga - sa) / length
        helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        n1 = np.cross(axis, helper)
        n1 /= np.linalg.norm(n1)
        n2 = np.cross(axis, n1)
        frame = np.array([[float(v) for v in axis], [float(v) for v in n1], [float(v) for v in n2]])
        return cls(
            tuple(start), tuple(goal), tuple(float(v) for v in lo), tuple(float(v) for v in hi), length, frame
        )

    @property
    def diagonal_m(self) -> float:
        """Length of the flyable box's diagonal (the farthest any sample can be from the start)."""
        return float(np.linalg.norm(np.array(self.hi) - np.array(self.lo)))

    @property
    def volume_m3(self) -> float:
        return float(np.prod(np.array(self.hi) - np.array(self.lo)))


class Sampler(Protocol):
    """Draws the samples of one search call."""

    def samples(self, budget: int) -> np.ndarray:
        """``budget`` x 3 array of points (row i for iteration i + 1)."""
        ...


def _finish(space: SampleSpace, q: np.ndarray, u0: np.ndarray, goal_bias: float, mirror) -> np.ndarray:
    """Mirror to the other side (if asked), clip to the flyable box, set the goal-biased rows."""
    lo, hi = np.array(space.lo), np.array(space.hi)
    if mirror is not None:  # keep to the other side of the start-goal line
        off = (q - np.array(space.start)) @ mirror
        q -= np.maximum(off, 0.0)[:, None] * 2.0 * mirror
    q = np.clip(q, lo, hi)
    q[u0 < goal_bias] = space.goal
    return q


@dataclass(frozen=True, eq=False)
class FunnelSampler:
    """The study's eqs. (8) and (9) with goal bias (see the module docstring)."""

    space: SampleSpace
    rng: np.random.Generator
    theta_rad: float
    """Full apex angle of the funnel (2 pi or more: every direction)."""
    reach_min_frac: float
    reach_max_frac: float
    """l_min and l_max of eq. (8) as fractions of L."""
    cube_probability: float
    goal_bias: float
    mirror: np.ndarray | None = None
    """Unit normal: samples with (q - start) . mirror > 0 are mirrored to the other side."""

    @classmethod
    def from_config(
        cls,
        space: SampleSpace,
        config: PlannerConfig,
        rng: np.random.Generator,
        theta_rad: float,
        reach_max_frac: float | None = None,
        mirror: np.ndarray | None = None,
    ) -> FunnelSampler:
        """The configured funnel at apex angle ``theta_rad`` (l_max: ``reach_max_frac`` or the config's)."""
        return cls(
            space,
            rng,
            theta_rad,
            config.reach_min_frac,
            config.reach_max_frac if reach_max_frac is None else reach_max_frac,
            config.cube_probability,
            config.goal_bias,
            mirror,
        )

    def samples(self, budget: int) -> np.ndarray:
        """Goal, cube or funnel samples; funnel samples out of bounds are redrawn (16 times, then clamped)."""
        sp, rng = self.space, self.rng
        lo, hi = np.array(sp.lo), np.array(sp.hi)
        u = rng.random((budget, 4))
        u0 = u[:, 0]
        it = np.arange(1, budget + 1, dtype=float)
        length = sp.length_m
        reach = np.clip(length * it / budget, self.reach_min_frac * length, self.reach_max_frac * length)
        q = np.empty((budget, 3))
        cube = u0 < self.goal_bias + self.cube_probability
        if cube.any():  # the cube clipped to the bounds is a box: sample it directly
            h = reach[cube]
            sa = np.array(sp.start)
            c0 = np.maximum(sa - h[:, None], lo)
            c1 = np.minimum(sa + h[:, None], hi)
            q[cube] = c0 + u[cube, 1:] * (c1 - c0)
        funnel = np.flatnonzero(~cube)
        uf = u[funnel, 1:]
        for _ in range(16):
            q[funnel] = self._funnel_points(reach[funnel], uf)
            out = ((q[funnel] < lo) | (q[funnel] > hi)).any(axis=1)
            if not out.any():
                break
            funnel = funnel[out]
            uf = rng.random((len(funnel), 3))
        return _finish(sp, q, u0, self.goal_bias, self.mirror)

    def _funnel_points(self, reach: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Points of the cone of eq. (8), uniform in its volume: apex the start, axis to the goal."""
        half = 0.5 * self.theta_rad
        psi = 2.0 * math.pi * u[:, 1]
        start, frame = np.array(self.space.start), self.space.frame
        cos_phi = 1.0 - u[:, 0] * (1.0 - math.cos(half))  # uniform in the cone's volume
        dist = reach * np.cbrt(u[:, 2])
        sin_phi = np.sqrt(np.maximum(0.0, 1.0 - cos_phi * cos_phi))
        local = np.stack([dist * cos_phi, dist * sin_phi * np.cos(psi), dist * sin_phi * np.sin(psi)], axis=1)
        return start + local @ frame


@dataclass(frozen=True, eq=False)
class UniformSampler:
    """The whole flyable volume, or the informed ellipsoid of a known path, with goal bias."""

    space: SampleSpace
    rng: np.random.Generator
    goal_bias: float
    mirror: np.ndarray | None = None
    informed_cost_m: float | None = None
    """Length of a path already known: samples come from the ellipsoid of points that could
    shorten it (informed sampling); None: the whole volume."""

    def samples(self, budget: int) -> np.ndarray:
        u = self.rng.random((budget, 4))
        q = self._volume(u[:, 1:])
        return _finish(self.space, q, u[:, 0], self.goal_bias, self.mirror)

    def _volume(self, u: np.ndarray) -> np.ndarray:
        """Uniform points of the flyable box, or of the informed ellipsoid once a path is known.

        The informed set (Gammell et al.): points q with |q - s| + |q - g| < c,
        a prolate spheroid with foci s and g; samples outside the bounds are
        redrawn (up to 16 times, then taken from the whole box).
        """
        sp = self.space
        lo, hi = np.array(sp.lo), np.array(sp.hi)
        c = self.informed_cost_m
        if c is None or c <= sp.length_m * (1 + 1e-9):
            return lo + u * (hi - lo)
        centre = 0.5 * (np.array(sp.start) + np.array(sp.goal))
        radii = np.array([0.5 * c] + [0.5 * math.sqrt(c * c - sp.length_m**2)] * 2)
        rng = self.rng

        def ball(n: int) -> np.ndarray:
            x = rng.normal(size=(n, 3))
            x /= np.linalg.norm(x, axis=1)[:, None]
            return x * np.cbrt(rng.random(n))[:, None]

        q = np.empty_like(u)
        todo = np.arange(len(u))
        for _ in range(16):
            q[todo] = centre + (ball(len(todo)) * radii) @ sp.frame
            out = ((q[todo] < lo) | (q[todo] > hi)).any(axis=1)
            todo = todo[out]
            if not len(todo):
                return q
        q[todo] = lo + u[todo] * (hi - lo)
        return q


def side_normal(path: Sequence[Point] | None, s: Point, g: Point, offset_m: float) -> np.ndarray | None:
    """Horizontal unit normal of the start-goal line pointing to the side ``path`` passes on.

    The mirror of the second candidate tree's sampler. None when there is no
    path, the line is vertical, or the path's mean horizontal offset
    (vertices weighted by their adjacent segment lengths) is within
    ``offset_m`` of the line (it goes over or under, not round).
    """
    if path is None:
        return None
    axis = np.subtract(g, s, dtype=float)
    h = np.array([-axis[1], axis[0], 0.0])  # axis x up: horizontal, perpendicular to the line
    if np.linalg.norm(h) < 1e-9 * max(1.0, float(np.linalg.norm(axis))):
        return None
    h /= np.linalg.norm(h)
    pts = np.asarray(path, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    weight = np.zeros(len(pts))
    weight[:-1] += seg
    weight[1:] += seg
    if weight.sum() <= 0:
        return None
    offset = float(((pts - np.asarray(s)) @ h) @ weight / weight.sum())
    if abs(offset) <= offset_m:
        return None
    return h if offset > 0 else -h
