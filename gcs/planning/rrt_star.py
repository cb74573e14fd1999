"""RRT*: one tree between two points, grown call by call until a termination condition.

Textbook RRT* (Karaman and Frazzoli) with the study's samples: each call
draws its samples from the sampler it is given (a sample depends on the
iteration but never on the tree, so they are drawn at once, see
:mod:`gcs.planning.sampling`), steers from the nearest node
(:class:`gcs.planning.neighbours.PendingNearest`) by at most ``step_m``; the
steered edge must be free; choose-parent over the near set, cheapest first
(the first free edge wins); rewiring with radius
``min(gamma * (log n / n)^(1/3), step)`` and cost changes propagated to every
descendant; the edge to the goal is tried from every new node within
``connect_m`` of it. A call stops at the goal or at its
:class:`gcs.planning.termination.TerminationCondition` (deadline checked
every 64 iterations, iteration and node budgets); the tree is kept, so the
next call (a wider funnel, the whole city) grows the same tree.

Deterministic for a given seed: all randomness is the sampler's and no
decision depends on the clock but the deadline.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from gcs.planning.neighbours import NodeIndex, PendingNearest
from gcs.planning.prerejection import InteriorGrid
from gcs.planning.sampling import Sampler
from gcs.planning.termination import TerminationCondition

Point = tuple[float, float, float]


class SegmentChecker(Protocol):
    """What the search asks of the world: is the straight motion of a sphere free."""

    def segment_free(self, a: Sequence[float], b: Sequence[float], radius_m: float | None = None) -> bool: ...


def rewire_gamma_m(volume_m3: float) -> float:
    """The RRT* bound gamma > 2 (1 + 1/d)^(1/d) (V / unit-ball volume)^(1/d) for d = 3 (metres)."""
    return 2.0 * (4.0 / 3.0) ** (1 / 3) * (volume_m3 / (4.0 / 3.0 * math.pi)) ** (1 / 3)


@dataclass(frozen=True)
class GrowResult:
    """What one call of :meth:`TreeSearch.grow` found and why it stopped."""

    path: list[Point] | None
    """Tree path start -> goal (None: the goal is not in the tree)."""
    iterations: int
    stopped_by: str
    """"goal" (reached), "time" (the deadline), "iterations" or "nodes" (a budget)."""

    @property
    def timed_out(self) -> bool:
        return self.stopped_by == "time"


class _Tree:
    """RRT* tree: parent, cost-to-come and children, with cost propagation."""

    def __init__(self, root: Point, index: NodeIndex):
        self.index = index
        self.points: list[Point] = []
        self.parent: list[int] = []
        self.cost = np.empty(len(index.pos))
        self.children: list[list[int]] = []
        self.add(root, -1, 0.0)

    def add(self, p: Point, parent: int, cost: float) -> int:
        i = self.index.add(p)
        if i == len(self.cost):
            self.cost = np.concatenate([self.cost, np.empty_like(self.cost)])
        self.points.append(p)
        self.parent.append(parent)
        self.cost[i] = cost
        self.children.append([])
        if parent >= 0:
            self.children[parent].append(i)
        return i

    def reparent(self, i: int, new_parent: int, new_cost: float) -> None:
        old = self.parent[i]
        if old >= 0:
            self.children[old].remove(i)
        self.parent[i] = new_parent
        self.children[new_parent].append(i)
        delta = new_cost - self.cost[i]
        subtree, stack = [], [i]
        while stack:  # every descendant's cost-to-come changes by the same amount
            k = stack.pop()
            subtree.append(k)
            stack.extend(self.children[k])
        self.cost[subtree] += delta

    def path_to(self, i: int) -> list[Point]:
        out = []
        while i >= 0:
            out.append(self.points[i])
            i = self.parent[i]
        return out[::-1]


def _dist(a: Sequence[float], b: Sequence[float]) -> float:
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


class TreeSearch:
    """One RRT* tree rooted at ``start``, grown towards ``goal`` (see the module docstring)."""

    def __init__(
        self,
        world: SegmentChecker,
        index: NodeIndex,
        start: Point,
        goal: Point,
        radius_m: float,
        *,
        step_m: float,
        gamma_m: float,
        interior: InteriorGrid | None = None,
    ):
        """``index`` (empty) will hold the tree's nodes; ``interior`` pre-rejects steered edges."""
        if index.n:
            raise ValueError("TreeSearch: the node index must be empty")
        self.world, self.goal, self.radius_m = world, goal, radius_m
        self.step_m, self.gamma_m = step_m, gamma_m
        self.interior = interior if interior is not None and interior.any else None
        self.tree = _Tree(start, index)
        self.goal_i = -1

    @property
    def node_count(self) -> int:
        """Nodes in the tree (the start and, once reached, the goal included)."""
        return self.tree.index.n

    def grow(self, sampler: Sampler, until: TerminationCondition, connect_m: float) -> GrowResult:
        """Grow the tree with ``sampler``'s samples until the goal is reached or ``until`` says stop.

        ``until.max_iterations`` is the number of samples drawn (the sampler's
        budget). Most iterations add no node (most steered edges in a city
        collide), so the per-iteration work is kept small: the call's samples
        are drawn at once, the nearest node of every pending sample is kept
        up to date as nodes are added, and samples inside a building are
        flagged at once (a steered edge that reaches its sample there collides).
        """
        if until.max_iterations is None:
            raise ValueError("TreeSearch.grow: the termination condition needs an iteration budget")
        tree, g, r = self.tree, self.goal, self.radius_m
        max_nodes = until.max_nodes
        if max_nodes is not None and tree.index.n >= max_nodes:
            return GrowResult(self._path(), 0, "nodes")
        budget = until.max_iterations
        seg_free = self.world.segment_free
        interior = self.interior
        step, gamma = self.step_m, self.gamma_m
        qs = sampler.samples(budget)
        samples = qs.tolist()
        blocked = interior.inside_many(qs).tolist() if interior is not None else [False] * budget
        nearest = PendingNearest(tree.index, qs)  # the tree is not empty on a later call
        near_i, near_d2 = nearest.node, nearest.d2

        iterations, stopped_by = 0, "iterations"
        deadline = until.deadline_s
        for it in range(1, budget + 1):
            iterations = it
            if deadline is not None and not it & 63 and until.time_up():
                stopped_by = "time"  # OMPL-style termination: checked every 64 iterations
                break
            # --- steer from the nearest node
            d2 = float(near_d2[it - 1])
            if d2 < 1e-12:
                continue
            d = math.sqrt(d2)
            if d <= step:
                if blocked[it - 1]:
                    continue  # the steered edge ends at its sample, inside a building: it collides
                xp: Point = tuple(samples[it - 1])
                i_near = int(near_i[it - 1])
                pts = tree.points
            else:
                i_near = int(near_i[it - 1])
                pts = tree.points
                qx, qy, qz = samples[it - 1]
                px, py, pz = pts[i_near]
                f = step / d
                xp = (px + f * (qx - px), py + f * (qy - py), pz + f * (qz - pz))
                if interior is not None and interior.inside(xp):
                    continue  # the steered edge ends inside a building: it collides (no query needed)
            if not seg_free(pts[i_near], xp, r):  # textbook RRT*: the steered edge must be free
                continue
            # --- choose parent among the near set: cheaper candidates first, nearest as fallback
            n = tree.index.n
            radius = min(gamma * (math.log(n + 1) / (n + 1)) ** (1 / 3), step)
            idx, dist = tree.index.near(xp, radius)
            costs = tree.cost
            parent, new_cost = i_near, float(costs[i_near]) + min(step, d)
            via = costs[idx] + dist
            better = np.flatnonzero(via < new_cost - 1e-9)
            if len(better):
                for b in better[np.argsort(via[better])].tolist():
                    j = int(idx[b])
                    if seg_free(pts[j], xp, r):
                        parent, new_cost = j, float(via[b])
                        break
            k = tree.add(xp, parent, new_cost)
            nearest.added(k, it)
            costs = tree.cost
            # --- rewire the near set through the new node
            through = new_cost + dist
            for b in np.flatnonzero(through < costs[idx] - 1e-9).tolist():
                j = int(idx[b])
                if j != parent and j != 0 and seg_free(xp, pts[j], r):
                    tree.reparent(j, k, float(through[b]))
            # --- connect to the goal
            dg = _dist(xp, g)
            if dg <= connect_m:
                c = new_cost + dg
                if (self.goal_i < 0 or c < costs[self.goal_i] - 1e-9) and seg_free(xp, g, r):
                    if self.goal_i < 0:
                        self.goal_i = tree.add(g, k, c)
                        nearest.added(self.goal_i, it)
                    else:
                        tree.reparent(self.goal_i, k, c)
            if self.goal_i >= 0:
                break
            if max_nodes is not None and tree.index.n >= max_nodes:
                stopped_by = "nodes"
                break
        if self.goal_i >= 0 and stopped_by != "time":
            stopped_by = "goal"
        return GrowResult(self._path(), iterations, stopped_by)

    def _path(self) -> list[Point] | None:
        return None if self.goal_i < 0 else self.tree.path_to(self.goal_i)
