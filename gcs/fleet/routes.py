"""The fleet's sorties and their alternative routes, planned with the product planner.

The delivery is cut into sorties as for one drone (``gcs.mission.sorties``,
funnel RRT* per leg, the least-energy of ``candidates`` seeds); an alternative
route for a conflicting sortie is the same sortie planned again with a fresh
seed (``replanner``), which the deconfliction may take instead of waiting.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from gcs.mission.builder import Mission, build_mission
from gcs.mission.sorties import Sortie, plan_sorties
from gcs.planning.funnel_rrt_star import PlannerConfig
from gcs.planning.route import plan_route
from protocol.scenario import Scenario

REPLAN_SEED_BASE = 1000
"""Alternative routes use seeds from here on (never the seeds the sorties were cut with)."""


def _plan(scenario: Scenario, seed: int, candidates: int, time_limit_s: float):
    config = PlannerConfig(time_limit_s=time_limit_s)
    best = None
    for k in range(candidates):
        route = plan_route(scenario, config, seed + k)
        mission, preds = build_mission(scenario, route, check_budget=False)
        energy = sum(p.energy_wh for p in preds)
        if best is None or energy < best[0]:
            best = (energy, route, mission, preds, seed + k)
    assert best is not None
    return best[1:]


def fleet_sorties(scenario: Scenario, seed: int = 1, candidates: int = 1, time_limit_s: float = 30.0,
                  log: Callable[[str], None] | None = None) -> list[Sortie]:
    """The scenario's deliveries cut into sorties that each fit the pack and the payload."""

    def plan(sub, round_index):
        return _plan(sub, seed + round_index * candidates, candidates, time_limit_s)

    return plan_sorties(scenario, plan, log=log)


def replanner(scenario: Scenario, time_limit_s: float = 30.0) -> Callable[[Sortie, int], Mission | None]:
    """(sortie, k) -> the sortie's mission planned with the k-th alternative seed."""

    def replan(sortie: Sortie, k: int) -> Mission | None:
        sub = dataclasses.replace(scenario, targets=sortie.targets)
        try:
            _, mission, _, _ = _plan(sub, REPLAN_SEED_BASE + 97 * sortie.index + k, 1, time_limit_s)
        except Exception:  # noqa: BLE001 - an alternative that cannot be planned is simply not offered
            return None
        return mission

    return replan


__all__ = ["REPLAN_SEED_BASE", "fleet_sorties", "replanner"]
