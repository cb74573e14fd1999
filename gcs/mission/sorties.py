"""Sorties from the truck: the deliveries split into flights that each fit the pack and the payload.

The vehicle carries at most its payload limit (airframe + pack + parcels
within the maximum take-off mass, ``protocol.airframe``) and must land back
on the truck with the reserve, so the delivery order is cut into sorties,
each truck -> balconies -> truck, greedily: a sortie takes the next balcony
while its parcels stay within the payload limit and the planned route's
predicted energy (:class:`protocol.flight_model.FlightModel`, forecast wind
and the mass on board per leg) stays within the usable pack. Between sorties
the vehicle lands on the truck, the crew swaps the pack and loads the next
parcels. When everything fits, the one sortie is the study's single pass.

The planner minimises length, and routes of nearly the same length differ
by up to ~30 % in predicted energy (one climbs over a block, another goes
round it), so a seed's best route alone can miss the pack where another
seed's fits. Before a balcony is refused, its lone sortie is planned again
with fresh seeds (``REPLAN_ROUNDS`` more rounds of candidates), as the study's
planner widens its search on a failure. A balcony that no sortie can serve
even then is a :class:`SortieError` naming it and the energy it needs.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from gcs.mission.builder import LegPrediction, Mission, MissionBuildError, usable_energy_wh
from protocol.scenario import Scenario, Target


class SortieError(MissionBuildError):
    """A delivery cannot be flown by any sortie; the message names it and why."""


@dataclass(frozen=True)
class Sortie:
    index: int
    """1-based."""
    targets: tuple[Target, ...]
    route: object
    """The planned route (``gcs.planning.route.RoutePlan``)."""
    mission: Mission
    predictions: tuple[LegPrediction, ...]
    seed: int

    @property
    def name(self) -> str:
        return f"sortie {self.index}"

    @property
    def energy_wh(self) -> float:
        return sum(p.energy_wh for p in self.predictions)

    @property
    def time_s(self) -> float:
        return sum(p.time_s for p in self.predictions)

    @property
    def length_m(self) -> float:
        return sum(p.length_m for p in self.predictions)

    @property
    def payload_kg(self) -> float:
        return sum(t.parcel_kg for t in self.targets)


PlanFn = Callable[[Scenario, int], tuple[object, Mission, list[LegPrediction], int]]
"""Plans and builds one route for a scenario's targets in round ``r`` (0 first; each round
plans with seeds no earlier round used): (route, mission, predictions, seed)."""
REPLAN_ROUNDS = 4
"""More rounds of fresh seeds for a balcony whose lone sortie does not fit the pack."""


def plan_sorties(scenario: Scenario, plan: PlanFn, log: Callable[[str], None] | None = None
                 ) -> list[Sortie]:
    """Cut the scenario's deliveries, in order, into sorties that fit (module docstring)."""
    usable = usable_energy_wh(scenario)
    limit = scenario.payload_limit_kg
    targets = list(scenario.targets)
    sorties: list[Sortie] = []
    i = 0
    while i < len(targets):
        best = _plan(scenario, targets[i:i + 1], plan)
        r = 0
        while best[0] > usable and r < REPLAN_ROUNDS:
            r += 1
            trial = _plan(scenario, targets[i:i + 1], plan, r)
            if trial[0] < best[0]:
                best = trial
        if r and log is not None:
            log(f"{targets[i].name} alone: {r} more planning round(s), best {best[0]:.1f} Wh of "
                f"{usable:.1f} Wh usable")
        if best[0] > usable:
            t = targets[i]
            raise SortieError(
                f"target {t.name}: no sortie can reach it with the reserve: truck -> {t.name} -> truck "
                f"alone needs {best[0]:.1f} Wh (best of {REPLAN_ROUNDS + 1} planning rounds), "
                f"the usable pack is {usable:.1f} Wh "
                f"({scenario.battery.capacity_wh:.1f} Wh {scenario.battery.name} minus "
                f"{scenario.limits.battery_reserve_pct:g} % reserve)")
        k = i + 1
        while k < len(targets):
            group = targets[i:k + 1]
            if sum(t.parcel_kg for t in group) > limit + 1e-9:
                break
            trial = _plan(scenario, group, plan)
            if trial[0] > usable:
                break
            best = trial
            k += 1
        _, route, mission, preds, seed = best
        sorties.append(Sortie(len(sorties) + 1, tuple(targets[i:k]), route, mission, tuple(preds), seed))
        i = k
    if log is not None and len(sorties) > 1:
        log(f"{len(sorties)} sorties from the truck (payload limit {limit:.2f} kg, usable pack "
            f"{usable:.1f} Wh): " + "; ".join(
                f"{' '.join(t.name for t in s.targets)} ({s.payload_kg:.2f} kg, {s.energy_wh:.1f} Wh)"
                for s in sorties))
    return sorties


def _plan(scenario: Scenario, group: list[Target], plan: PlanFn, round_index: int = 0):
    sub = dataclasses.replace(scenario, targets=tuple(group))
    route, mission, preds, seed = plan(sub, round_index)
    return sum(p.energy_wh for p in preds), route, mission, preds, seed
