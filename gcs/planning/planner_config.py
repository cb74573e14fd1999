"""Every constant of the leg planner, in one frozen dataclass.

The defaults are measured on the reference route, not copied (the study's
constants other than theta are not in the repository): ``l_min = L``
because a reach growing from 0.2 L made the route 15-20 times slower; the
goal connection only from nodes within 500 m, because connecting from
anywhere commits early to a way in over the roofs; up to three candidate
trees while the path is longer than 1.2 x the straight line, because the
first tree often goes round the wrong side of a building (G1->G2: north
1.10 x the best known path, south 1.05 x; the first tree goes north 60 % of
the time, so the second tries the other side).

The study's own planner is a standalone port (``gcs/bench/study_rrt.py``),
not a configuration of this one: the product always tries the straight
segment first, pulls tree paths taut, tries the other side with its second
tree and keeps searching after the funnel attempts (see
:mod:`gcs.planning.funnel_rrt_star`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class PlannerConfig:
    """Every constant of the planner (lengths in metres, angles in radians)."""

    sampler: str = "funnel"
    """"funnel" (the study's eqs. (8), (9)) or "uniform" over the city volume (ablation)."""
    theta_rad: float = 0.25 * math.pi
    """Funnel apex angle of eq. (8) (full opening angle) on the first attempt."""
    reach_min_frac: float = 1.0
    """l_min of eq. (8) as a fraction of the start-goal distance L."""
    reach_max_frac: float = 1.2
    """l_max of eq. (8) as a fraction of L."""
    cube_probability: float = 0.2
    """Share of samples drawn from the eq. (9) cube around the start (half-edge: the reach l)."""
    goal_bias: float = 0.1
    """Share of samples that are the goal itself."""
    step_m: float = 250.0
    """Longest edge added per iteration (RRT steer distance); also caps the rewire radius.
    Metres: the default suits a city of 100-400 m blocks."""
    max_iterations: int = 500
    """Iteration budget i_lim of the first attempt."""
    max_attempts: int = 4
    """Attempts in all; each widens theta and grows the budget."""
    theta_growth: float = 2.0
    budget_growth: float = 2.0
    goal_connect_radius_m: float = 500.0
    """Try the edge to the goal from every new node this close to it (inf: always; metres).
    Connecting only from nearby nodes makes the tree explore the goal's
    surroundings before committing to a way in; doubled on every retry."""
    shortcut_trials: int = 300
    """Random partial-shortcut trials after the solution (0: greedy shortcutting only)."""
    shortcut_patience: int = 40
    """Stop shortcutting after this many failed trials in a row."""
    corner_tol_frac: float = 0.4
    """Corner sliding places corners to this fraction of the clearance radius."""
    rough_corner_tol_frac: float = 1.0
    """The same for the first, rough sliding of a tree path (before the partial shortcuts;
    the final sliding refines it): measured on Manhattan, 1.0 with 2 passes costs 9 % fewer
    queries than 0.4 with 8 for the same path lengths."""
    rough_corner_passes: int = 2
    """Most passes of the first, rough corner sliding."""
    candidates: int = 3
    """Most independent trees per leg; the shortest after shortcutting wins."""
    candidate_attempts: int = 2
    """Most attempts of a candidate tree after the first (it only improves a path already
    found). The reference route's candidates never need a third attempt (20 seeds); in the
    city zoo a third and fourth attempt of an extra candidate cost up to 9 s per leg."""
    candidate_detour_ratio: float = 1.2
    """Grow a further candidate only while the best path is longer than this times the
    straight line (0: always grow all ``candidates``)."""
    other_side_offset_frac: float = 0.2
    """The second candidate tries the other way round the obstacle the first path went round.

    When the first path passes clearly to one side of the start-goal line
    (its mean horizontal offset exceeds ``other_side_offset_frac`` x the
    straight-line length: a detour round a building, not over it), the
    second tree's funnel and cube samples on that side are mirrored across
    the vertical plane through the line. With both ways round tried, no
    further candidate is grown: a third independent tree would most likely
    repeat one of them. Measured on Manhattan G1->G2 (two ways round one
    tower, 1.05 and 1.10 x the best known path): two trees, one per side,
    find the shorter way about as often as three independent ones. The value: the first
    path's mean horizontal offset, as a fraction of the leg's straight line, above which it
    counts as going round one side."""
    graph_after_attempts: int = 2
    """Ask the visibility graph over box edges after this many failed funnel attempts
    (box cities; more than ``max_attempts``: after the widened attempt).
    Measured on a dead-end street: the funnel's attempts 3 and 4 and the widened attempt
    (11500 iterations) cost 8 s and found nothing; the graph found the way in 0.3 s. The
    reference route never needs a third attempt (20 seeds), so it is never asked there."""
    graph_detour_ratio: float = 2.0
    """After the candidate trees, a path longer than this times the straight line is
    compared with the visibility graph's (box cities) and the shorter kept.
    Measured in the city zoo: a dead-end street entered from its far side made a leg 1.5 x
    the graph's; the reference route's longest detour is 1.49 x, so it never asks."""
    whole_city_iterations: int = 64_000
    """Iteration budget of the whole-city sampling that ends the search."""
    time_limit_s: float | None = 30.0
    """Wall-time limit per leg, OMPL-style: checked between iterations and phases; at the
    limit the best path so far is returned, or PlanningError when there is none. None: no
    limit (the iteration budgets alone bound the work)."""

    def __post_init__(self) -> None:
        if self.sampler not in ("funnel", "uniform"):
            raise ValueError(f"PlannerConfig.sampler = {self.sampler!r}: must be 'funnel' or 'uniform'")
        v = self.time_limit_s
        if v is not None and not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"PlannerConfig.time_limit_s = {v!r}: must be a positive number or None")
        positive = (
            "theta_rad", "reach_max_frac", "step_m", "theta_growth", "budget_growth", "corner_tol_frac",
            "rough_corner_tol_frac", "graph_detour_ratio",
        )
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in positive and not (isinstance(v, int | float) and v > 0):
                raise ValueError(f"PlannerConfig.{f.name} = {v!r}: must be positive")
        for name in ("cube_probability", "goal_bias", "other_side_offset_frac"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"PlannerConfig.{name} = {v!r}: must be within [0, 1]")
        if self.cube_probability + self.goal_bias > 1.0:
            raise ValueError("PlannerConfig.cube_probability + goal_bias must not exceed 1")
        if not 0.0 <= self.reach_min_frac <= self.reach_max_frac:
            raise ValueError(
                f"PlannerConfig.reach_min_frac = {self.reach_min_frac!r}: must be within "
                f"[0, reach_max_frac = {self.reach_max_frac!r}]"
            )
        positive_ints = (
            "max_iterations", "max_attempts", "candidates", "rough_corner_passes", "graph_after_attempts",
            "candidate_attempts",
        )
        for name in positive_ints:
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"PlannerConfig.{name} = {v!r}: must be an integer >= 1")
        for name in ("shortcut_trials", "shortcut_patience", "whole_city_iterations"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 0):
                raise ValueError(f"PlannerConfig.{name} = {v!r}: must be an integer >= 0")


