"""Where the truck should stop: the candidate stop on open ground with the shortest makespan.

Candidates are the scenario's ``[[truck.candidates]]`` or, when it gives none,
points proposed on the street grid: a square grid (``spacing_m``) around the
scenario's stop, at its height, kept where the whole truck could stand
there (every check the scenario loader makes of a truck: pads clear of the
buildings, holding points clear and in bounds, ``protocol.scenario.check_points``)
and its takeoff point is free; of those, ``count`` spread out by
farthest-point sampling from the scenario's stop. Each stop is dispatched
(``gcs.dispatch.plan``) and the one of least makespan is chosen; the
scenario's own stop is always among those compared.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from gcs.dispatch.legs import LegSettings, build_leg_table, truck_at
from gcs.dispatch.plan import Dispatch, dispatch
from gcs.dispatch.solver import SolverSettings
from gcs.planning.collision_world import CollisionWorld
from protocol.scenario import Scenario, ScenarioError, check_points


@dataclass(frozen=True)
class StopChoice:
    stop_m: tuple[float, float, float]
    source: str
    """"scenario" (its own stop), "candidate" ([[truck.candidates]]) or "proposed" (street grid)."""
    dispatch: Dispatch

    @property
    def makespan_s(self) -> float:
        return self.dispatch.makespan_s


def proposed_stops(scenario: Scenario, count: int = 12, radius_m: float = 600.0, spacing_m: float = 50.0
                   ) -> list[tuple[float, float, float]]:
    """Up to ``count`` stops on open ground between buildings (module docstring)."""
    x0, y0, z0 = scenario.truck.position_m
    lim = scenario.limits
    world = CollisionWorld.from_scenario(scenario)
    k = int(radius_m // spacing_m)
    ok = []
    for i in range(-k, k + 1):
        for j in range(-k, k + 1):
            if (i == 0 and j == 0) or math.hypot(i, j) * spacing_m > radius_m:
                continue
            p = (x0 + i * spacing_m, y0 + j * spacing_m, z0)
            try:
                check_points(truck_at(scenario, p))
            except ScenarioError:
                continue
            if not world.point_free((p[0], p[1], p[2] + lim.takeoff_altitude_m)):
                continue
            ok.append(p)
    chosen: list[tuple[float, float, float]] = []
    if not ok:
        return chosen
    pts = np.array(ok)
    d = np.linalg.norm(pts[:, :2] - np.array([x0, y0]), axis=1)
    while len(chosen) < count and np.isfinite(d).any() and d.max() > 0:
        i = int(np.argmax(d))
        chosen.append(tuple(float(v) for v in pts[i]))
        d = np.minimum(d, np.linalg.norm(pts[:, :2] - pts[i, :2], axis=1))
        d[i] = -np.inf
    return chosen


def candidate_stops(scenario: Scenario, count: int = 12) -> list[tuple[tuple[float, float, float], str]]:
    """The scenario's own stop first, then its candidates or (none given) the proposed ones."""
    own = tuple(float(v) for v in scenario.truck.position_m)
    given = [tuple(float(v) for v in c) for c in scenario.truck.candidates_m]
    others = [(c, "candidate") for c in given] if given else \
        [(c, "proposed") for c in proposed_stops(scenario, count)]
    return [(own, "scenario"), *others]


def choose_stop(scenario: Scenario, n_drones: int, mode: str = "optimised",
                settings: SolverSettings | None = None, legs: LegSettings | None = None,
                cache_dir=None, memory: dict | None = None, count: int = 12,
                stops: Sequence[tuple[tuple[float, float, float], str]] | None = None,
                log: Callable[[str], None] | None = None, workers: int | None = None) -> list[StopChoice]:
    """Every candidate stop dispatched; best (least makespan) first (``workers``: see
    :func:`gcs.dispatch.legs.build_leg_table`)."""
    stops = list(stops) if stops is not None else candidate_stops(scenario, count)
    table = build_leg_table(scenario, [s for s, _ in stops], legs, cache_dir, memory, log, workers)
    out = []
    for s, source in stops:
        try:
            d = dispatch(scenario, table, s, n_drones, mode, settings)
        except ValueError as e:  # a stop some balcony cannot be reached from (with the reserve)
            if log is not None:
                log(f"truck stop {list(s)} ({source}) left out: {e}")
            continue
        out.append(StopChoice(s, source, d))
    out.sort(key=lambda c: (c.makespan_s, c.source != "scenario"))
    return out


__all__ = ["StopChoice", "candidate_stops", "choose_stop", "proposed_stops"]
