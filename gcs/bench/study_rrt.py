"""The study's own planner, ported: its RRT* (PythonRobotics', altered) and its two samplers.

A line-by-line port of the study's published code (``sion559/PDM-python-RRT``:
``Code/rrt.py``, ``Code/rrt_star.py``, the retry loop of ``Code/quad_sim.py``),
so that ``gcs bench planner --study`` reruns its Fig. 4 experiment as that code
ran it, not as its text describes it. It is a benchmark of the study, not a
planner to fly with (no clearance, 5 m collision resolution, boxes as given).

Units are the study's: the 1:100 model (x100 for metres), because its
constants are written in them (steer 1.5, resolution 0.05, the sampling cube
[-15, 15]^3) and its floating-point steps are reproduced exactly: with the
same ``random`` seed this port grows the same tree as the study's code.

What the code does (and :data:`CODE_VS_TEXT` lists where it differs from the
study's text):

- steering: a new node moves at most ``expand_dis`` from its nearest node
  towards the sample in ``path_resolution`` steps; every step's point must lie
  outside every box (inclusive bounds) and the node above z = 0;
- goal test after every iteration: the cheapest node within ``expand_dis`` of
  the goal whose straight connection is free; the first solution ends the leg
  (``search_until_max_iter = False``);
- RRT*: near radius ``connect_circle_dist * sqrt(log n / n)`` (n = nodes + 1)
  capped at ``expand_dis``; ``choose_parent`` and ``rewire`` as PythonRobotics
  (rewiring may move a node by the steer's rounding, as there);
- uniform sampler: the cube [-15, 15]^3;
- funnel sampler: the goal on every fifth call (a counter kept by the planner
  object across legs and retries, as the study's one object per run did);
  otherwise ``L`` uniform in [0, reach], reach ``1.1 d * i / 200 +
  connect_circle_dist`` for i < 200 and ``1.1 d`` after (d the start-goal
  distance); ``L < connect_circle_dist``: a sample of the cube of that
  half-edge round the start; else ``r`` uniform in [0, L tan(az / 2)] (az the
  goal's azimuth ``atan2(dy, dx)``) and ``alpha`` uniform in [0, 6.28], the
  point ``R_y(el) R_z(az) (L, r cos alpha, r sin alpha)`` from the start;
- on failure (``quad_sim.plan``): ``searchTheta += 0.3`` (never read by the
  sampler) and ``max_iter += 1000`` for the rest of the run, and the leg is
  planned again from a new tree. The study retried without end; here at most
  ``max_attempts`` times.

Recorded per leg as the study's ``iteration_data``: the successful attempt's
wall time, its node count and its iteration *index* (``nr_iterations = i``,
one less than the iterations run). Failed attempts are not in the study's
figures; they are counted here separately.
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass

import numpy as np

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class StudyRRTConfig:
    """The constants of the study's code (``RRTStar.__init__`` defaults), model units (1:100)."""

    expand_dis_u: float = 1.5
    """Longest steer (150 m)."""
    path_resolution_u: float = 0.05
    """Collision-check step along an edge (5 m)."""
    goal_sample_rate: int = 4
    """The funnel returns the goal once, then samples this many times, and so on."""
    max_iter: int = 10_000
    """Iteration budget of the first attempt."""
    connect_circle_dist_u: float = 4.0
    """Rewire constant; also the funnel's start-cube half-edge and reach offset (400 m)."""
    search_theta_rad: float = 3.14 / 4
    """``searchTheta``: the funnel angle of the text; the code only widens it, never reads it."""
    theta_growth_rad: float = 0.3
    budget_growth: int = 1000
    uniform_half_edge_u: float = 15.0
    """The uniform sampler's cube [-15, 15]^3 (1500 m), below ground included."""
    goal_dist_factor: float = 1.1
    reach_growth_iterations: int = 200
    alpha_max_rad: float = 6.28
    max_attempts: int = 6
    """Attempts per leg before the leg counts as failed (the study: unbounded)."""
    model_scale_m: float = 100.0
    """Metres per model unit."""


@dataclass
class StudyLeg:
    """One leg as the study recorded it, plus what it did not record."""

    path_u: list[Vec] | None
    planning_time_s: float
    """Wall time of the successful attempt (the study's figure)."""
    planning_cpu_s: float
    """This process's CPU time for it (on a shared machine, closer to a quiet machine's wall time)."""
    tree_nodes: int
    iterations: int
    """The study's ``nr_iterations``: the zero-based index of the solving iteration."""
    attempts: int
    total_time_s: float
    """All attempts, failed ones included."""
    total_iterations: int
    max_iter: int
    """The budget of the last attempt."""


class StudyRRTStar:
    """The study's ``RRTStar`` for one run: legs planned in order on one object."""

    def __init__(self, boxes_u: np.ndarray, use_funnel: bool, rng: random.Random,
                 config: StudyRRTConfig = StudyRRTConfig()) -> None:
        """``boxes_u``: (n, 6) rows ``min_x, min_y, min_z, len_x, len_y, len_z`` in model units."""
        b = np.asarray(boxes_u, dtype=float).reshape(-1, 6)
        self._lo = b[:, :3].copy()
        self._len = b[:, 3:].copy()
        self.cfg = config
        self.use_funnel = use_funnel
        self.rng = rng
        self.max_iter = config.max_iter
        self.search_theta = config.search_theta_rad
        self._goal_sample = 0
        self.collision_checks = 0

    # --- geometry, exactly as rrt.py computes it -------------------------------------------------

    @staticmethod
    def _dist_angles(a: Vec, b: Vec) -> tuple[float, float, float]:
        dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
        d = math.sqrt(dx**2 + dy**2 + dz**2)
        return d, math.atan2(dy, dx), math.atan2(dz, math.hypot(dx, dy))

    def _steer(self, a: Vec, b: Vec, extend: float = math.inf) -> tuple[Vec, list[Vec]]:
        """``RRT.steer``: the new node and the points of its edge (``path_x/y/z``)."""
        res = self.cfg.path_resolution_u
        d, theta, phi = self._dist_angles(a, b)
        x, y, z = a
        path = [(x, y, z)]
        if extend > d:
            extend = d
        for _ in range(math.floor(extend / res)):
            x += res * math.cos(theta) * math.cos(phi)
            y += res * math.sin(theta) * math.cos(phi)
            z += res * math.sin(phi)
            path.append((x, y, z))
        d, _, _ = self._dist_angles((x, y, z), b)
        if d <= res:
            path.append(b)
            x, y, z = b
        return (x, y, z), path

    def _free(self, node: Vec, path: list[Vec]) -> bool:
        """``RRT.check_collision``: the node above ground, no edge point in a box (bounds inclusive)."""
        self.collision_checks += 1
        if node[2] <= 0:
            return False
        e = np.asarray(path)[:, None, :] - self._lo[None, :, :]
        inside = ((e >= 0) & (e <= self._len[None, :, :])).all(axis=2)
        return not inside.any()

    def goal_in_box(self, goal: Vec) -> bool:
        e = np.asarray(goal) - self._lo
        return bool(((e >= 0) & (e <= self._len)).all(axis=1).any())

    # --- samplers ---------------------------------------------------------------------------------

    def _pre_plan(self, start: Vec, goal: Vec) -> None:
        """``RRT.prePlan``: the funnel's frame, as the code computes it."""
        self.start, self.end = start, goal
        d, az, el = self._dist_angles(start, goal)
        self.goal_dist = d * self.cfg.goal_dist_factor
        ct, cp, st, sp = math.cos(az), math.cos(el), math.sin(az), math.sin(el)
        r_z = np.array([[ct, -st, 0], [st, ct, 0], [0, 0, 1]])
        r_y = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
        self.rot = np.matmul(r_y, r_z)
        self.tan_half = math.tan(az / 2)

    def _sample(self, it: int) -> Vec:
        rng, cfg = self.rng, self.cfg
        if not self.use_funnel:
            h = cfg.uniform_half_edge_u
            return (rng.uniform(-h, h), rng.uniform(-h, h), rng.uniform(-h, h))
        if self._goal_sample == 0:
            self._goal_sample = cfg.goal_sample_rate
            return self.end
        self._goal_sample -= 1
        ccd = cfg.connect_circle_dist_u
        dist = self.goal_dist
        if it < cfg.reach_growth_iterations:
            dist = (self.goal_dist * it) / cfg.reach_growth_iterations + ccd
        length = rng.uniform(0, dist)
        s = self.start
        if length < ccd:
            return (rng.uniform(s[0] - ccd, s[0] + ccd), rng.uniform(s[1] - ccd, s[1] + ccd),
                    rng.uniform(s[2] - ccd, s[2] + ccd))
        r = rng.uniform(0, length * self.tan_half)
        p = rng.uniform(0, cfg.alpha_max_rad)
        v = np.matmul(self.rot, np.array([length, r * math.cos(p), r * math.sin(p)]))
        return (float(v[0]) + s[0], float(v[1]) + s[1], float(v[2]) + s[2])

    # --- RRT* -------------------------------------------------------------------------------------

    def _sqdist(self, q: Vec) -> np.ndarray:
        n = self._n
        dx = self._x[:n] - q[0]
        dy = self._y[:n] - q[1]
        dz = self._z[:n] - q[2]
        return dx**2 + dy**2 + dz**2

    def _pos(self, i: int) -> Vec:
        return (float(self._x[i]), float(self._y[i]), float(self._z[i]))

    def _set(self, i: int, p: Vec, cost: float, parent: int) -> None:
        if i >= len(self._x):
            grow = len(self._x)
            self._x = np.concatenate([self._x, np.empty(grow)])
            self._y = np.concatenate([self._y, np.empty(grow)])
            self._z = np.concatenate([self._z, np.empty(grow)])
            self._cost = np.concatenate([self._cost, np.empty(grow)])
            self._parent = np.concatenate([self._parent, np.full(grow, -1)])
        self._x[i], self._y[i], self._z[i] = p
        self._cost[i] = cost
        self._parent[i] = parent

    @staticmethod
    def _first_occurrence(values: np.ndarray, idx: np.ndarray) -> list[int]:
        """``[dist_list.index(v) for v in dist_list if ...]``: equal values map to the first."""
        if len(idx) < 2:
            return [int(i) for i in idx]
        _, first, inverse = np.unique(values[idx], return_index=True, return_inverse=True)
        return [int(i) for i in idx[first][inverse.reshape(-1)]]

    def _near(self, p: Vec) -> list[int]:
        nnode = self._n + 1
        r = self.cfg.connect_circle_dist_u * math.sqrt(math.log(nnode) / nnode)
        r = min(r, self.cfg.expand_dis_u)
        d = self._sqdist(p)
        return self._first_occurrence(d, np.flatnonzero(d <= r**2))

    def _choose_parent(self, p: Vec, near: list[int]) -> tuple[Vec, float, int] | None:
        if not near:
            return None
        costs = []
        for i in near:
            q = self._pos(i)
            t, path = self._steer(q, p)
            if self._free(t, path):
                costs.append(float(self._cost[i]) + self._dist_angles(q, p)[0])
            else:
                costs.append(math.inf)
        min_cost = min(costs)
        if min_cost == math.inf:
            return None
        k = near[costs.index(min_cost)]
        node, _ = self._steer(self._pos(k), p)
        return node, min_cost, k

    def _rewire(self, new: int, near: list[int]) -> None:
        """``RRTStar.rewire``; ``new`` is stored at index n but not yet counted in the tree."""
        p = self._pos(new)
        for i in near:
            q = self._pos(i)
            edge, path = self._steer(p, q)
            edge_cost = float(self._cost[new]) + self._dist_angles(p, q)[0]
            if self._free(edge, path) and float(self._cost[i]) > edge_cost:
                self._set(i, edge, edge_cost, new)
                self._propagate(new)

    def _propagate(self, root: int) -> None:
        stack, visits = [root], 0
        while stack:
            par = stack.pop()
            visits += 1
            if visits > self._n + 1:  # the study's recursion would not end either
                raise RuntimeError("study RRT*: a rewire made a cycle in the tree")
            pp = self._pos(par)
            for c in np.flatnonzero(self._parent[: self._n] == par):
                c = int(c)
                self._cost[c] = float(self._cost[par]) + self._dist_angles(pp, self._pos(c))[0]
                stack.append(c)

    def _best_goal(self) -> int | None:
        """``search_best_goal_node``; a node's free-connection answer is kept while it stays put."""
        n, g = self._n, self.end
        d = np.hypot(np.hypot(self._x[:n] - g[0], self._y[:n] - g[1]), self._z[:n] - g[2])
        cand = np.flatnonzero(d <= self.cfg.expand_dis_u)
        if len(cand) == 0:
            return None
        safe = []
        for i in self._first_occurrence(d, cand):
            p = self._pos(i)
            known = self._goal_free.get(i)
            if known is None or known[0] != p:
                t, path = self._steer(p, g)
                known = (p, self._free(t, path))
                self._goal_free[i] = known
            if known[1]:
                safe.append(i)
        if not safe:
            return None
        costs = [float(self._cost[i]) for i in safe]
        return safe[costs.index(min(costs))]

    def _planning(self, start: Vec, goal: Vec) -> tuple[list[Vec] | None, int, int]:
        """``RRTStar.planning``: (path start..goal or None, iteration index, nodes)."""
        self._pre_plan(start, goal)
        if self.goal_in_box(goal):
            return None, 0, 1
        cap = 1024
        self._x, self._y, self._z = np.empty(cap), np.empty(cap), np.empty(cap)
        self._cost, self._parent = np.empty(cap), np.full(cap, -1)
        self._n = 0
        self._goal_free: dict[int, tuple[Vec, bool]] = {}
        self._set(0, start, 0.0, -1)
        self._n = 1
        expand = self.cfg.expand_dis_u
        i = 0
        for i in range(self.max_iter):
            rnd = self._sample(i)
            nearest = int(np.argmin(self._sqdist(rnd)))
            q = self._pos(nearest)
            new, path = self._steer(q, rnd, expand)
            new_cost = float(self._cost[nearest]) + self._dist_angles(q, new)[0]
            if self._free(new, path):
                near = self._near(new)
                chosen = self._choose_parent(new, near)
                n = self._n
                if chosen:
                    self._set(n, chosen[0], chosen[1], chosen[2])
                    self._rewire(n, near)
                else:
                    self._set(n, new, new_cost, nearest)
                self._n = n + 1
            last = self._best_goal()
            if last is not None:
                return self._course(last), i, self._n
        return None, i, self._n

    def _course(self, k: int) -> list[Vec]:
        path = [self.end]
        while self._parent[k] >= 0:
            path.append(self._pos(k))
            k = int(self._parent[k])
        path.append(self._pos(k))
        path.reverse()
        return path

    def plan_leg(self, start: Vec, goal: Vec) -> StudyLeg:
        """``quadsim_P2P.plan`` for one leg: plan, and on failure widen and plan again."""
        total_t, total_it = 0.0, 0
        for attempt in range(1, self.cfg.max_attempts + 1):
            t0, c0 = time.perf_counter(), time.process_time()
            path, it, nodes = self._planning(start, goal)
            dt, dc = time.perf_counter() - t0, time.process_time() - c0
            total_t += dt
            total_it += it + 1
            if path is not None:
                return StudyLeg(path, dt, dc, nodes, it, attempt, total_t, total_it, self.max_iter)
            self.search_theta += self.cfg.theta_growth_rad
            self.max_iter += self.cfg.budget_growth
        return StudyLeg(None, 0.0, 0.0, nodes, it, self.cfg.max_attempts, total_t, total_it, self.max_iter)


def path_length_u(path: list[Vec]) -> float:
    return float(np.linalg.norm(np.diff(np.asarray(path), axis=0), axis=1).sum())


def funnel_axis_error_deg(start: Vec, goal: Vec) -> float:
    """Angle between the code's funnel axis ``R_y R_z x`` and the start-goal direction."""
    d = np.subtract(goal, start)
    az, el = math.atan2(d[1], d[0]), math.atan2(d[2], math.hypot(d[0], d[1]))
    axis = np.array([math.cos(el) * math.cos(az), math.sin(az), -math.sin(el) * math.cos(az)])
    c = float(axis @ d / np.linalg.norm(d) / np.linalg.norm(axis))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


CODE_VS_TEXT = (
    "funnel angle: the text's apex angle theta (pi/4, +0.3 rad per failed attempt) is never read; "
    "r is drawn in [0, L tan(az/2)] with az the goal's azimuth atan2(dy, dx) (negative or huge on "
    "some legs)",
    "funnel axis: the code rotates by R_y(el) R_z(az) ('WRONG ROTATION MATRIX, just for magical "
    "fixes'), whose x axis is not the start-goal direction (angle per leg below)",
    "reach (eq. 8): l = L i / i_lim clamped to [l_min, l_max] in the text; the code grows the reach "
    "as 1.1 d i / 200 + 400 m for 200 iterations, then 1.1 d, and draws L uniform in [0, reach]",
    "cube (eq. 9): the text's cube of half-edge l round the start; the code's is fixed (400 m half-"
    "edge) and is drawn whenever L < 400 m, not with a set probability",
    "goal bias: every fifth sample is the goal (a counter carried across legs and retries), not a "
    "probability",
    "alpha uniform in [0, 6.28], not [0, 2 pi)",
    "widening on failure: only max_iter += 1000 has an effect; the tree starts again from scratch",
    "iterations: the study records the index of the solving iteration (one less than run) and only "
    "the successful attempt's time, nodes and iterations",
    "uniform sampling: the code's cube [-15, 15]^3 (1500 m round the model's origin, half of it below "
    "ground, where no node can be), not the city's volume",
    "collision: edge points every 5 m inside a box (inclusive), no clearance; the boxes as the study's "
    "CSV gives them (44 of 68 float 2.5-27.5 m above the ground; nothing is extended down)",
)
"""Where the study's code and its text (and the project's reading of eqs. 8, 9) differ."""
