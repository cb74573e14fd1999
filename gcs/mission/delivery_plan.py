"""Plan a delivery: the city scenario, the forecast wind, the least-energy route per sortie.

The use case behind ``gcs plan`` (and the planning half of ``gcs fly`` / ``demo``, of
a campaign's facts, of a fleet dispatcher): typed options in, :class:`~gcs.mission.sorties.Sortie`
objects out, a :class:`~gcs.events.PlanReady` on the bus when one is given. Errors a
person causes (a box CSV given as the scenario, a city file that is missing, more
targets than balconies) are :class:`DeliveryPlanError` naming what is wrong.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from gcs.events import EventBus, PlanReady
from missions import MANHATTAN

Log = Callable[[str], None]


class DeliveryPlanError(ValueError):
    """The delivery cannot be planned as asked (bad city, targets or wind); the message says why."""


@dataclass(frozen=True)
class CityOptions:
    """Which city the delivery flies in: the scenario file, optionally its buildings replaced."""

    scenario_path: str
    city_csv: str | None = None
    """Box CSV (min_x,min_y,min_z,len_x,len_y,len_z per line) replacing the scenario's buildings."""
    city_mesh: str | None = None
    """OBJ/STL mesh replacing the buildings."""
    scale: float = 1.0
    """Scale of the city file's coordinates to metres (the study's CSV: 100)."""
    targets: int | None = None
    """Deliver to the first N balconies only (None: all)."""


@dataclass(frozen=True)
class WindOptions:
    """The forecast: each field that is not None replaces one field of the scenario's ``[wind]``."""

    speed_mps: float | None = None
    from_deg: float | None = None
    """Direction the wind blows from, degrees clockwise from north."""
    turbulence_mps: float | None = None


@dataclass(frozen=True)
class PlanOptions:
    seed: int = 1
    """Planner seed: candidates use seed .. seed + candidates - 1 (fresh ones per replan round)."""
    candidates: int = 4
    """Routes planned per sortie; the one with the least predicted energy is kept."""
    time_limit_s: float | None = 30.0
    """Planner wall-time limit per leg."""


def load_city_scenario(path: str, city_csv: str | None = None, city_mesh: str | None = None,
                       scale: float = 1.0, targets: int | None = None):
    """The scenario at ``path``, its buildings replaced by a city file, cut to ``targets`` balconies."""
    from protocol.scenario import ScenarioError, check_points, load_scenario

    try:
        scenario = load_scenario(path)
    except ScenarioError:
        if _looks_like_box_csv(Path(path)):
            raise DeliveryPlanError(
                f"{path}: a box CSV (min_x,min_y,min_z,len_x,len_y,len_z per line), not a "
                f"scenario TOML: give a scenario and the boxes as --city-csv, e.g. "
                f"gcs plan {_shown(MANHATTAN)} --city-csv {path} --scale 100 (the study's "
                f"1:100 model)") from None
        raise
    if city_csv and city_mesh:
        raise DeliveryPlanError("give --city-csv or --city-mesh, not both")
    if city_csv or city_mesh:
        src = Path(city_csv or city_mesh)
        if not src.is_file():
            raise DeliveryPlanError(f"{src}: no such file")
        from gcs.planning.world_source import load_world_source

        obstacles = tuple(load_world_source(src, scale))
        scenario = dataclasses.replace(scenario, obstacles=obstacles)
        try:
            check_points(scenario)  # truck/targets clear of the new city
        except ScenarioError as e:
            raise DeliveryPlanError(f"{src}: {e}") from None
    if targets is not None:
        if targets > len(scenario.targets):
            raise DeliveryPlanError(f"--targets {targets}: the scenario has only "
                                    f"{len(scenario.targets)} balconies")
        scenario = dataclasses.replace(scenario, targets=scenario.targets[:targets])
    return scenario


def load_city(city: CityOptions):
    """:func:`load_city_scenario` of typed options."""
    return load_city_scenario(city.scenario_path, city.city_csv, city.city_mesh, city.scale, city.targets)


def _shown(path: Path) -> str:
    """A path as a person types it here: relative to the working folder when inside it."""
    try:
        return str(path.resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _looks_like_box_csv(path: Path) -> bool:
    """An existing .csv file, or one whose first line is six comma-separated numbers."""
    if not path.is_file():
        return False
    if path.suffix.lower() == ".csv":
        return True
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            first = f.readline()
    except OSError:
        return False
    fields = first.strip().split(",")
    try:
        return len(fields) == 6 and all(math.isfinite(float(v)) for v in fields)
    except ValueError:
        return False


def apply_wind(scenario, wind: WindOptions):
    """The scenario with the forecast ``wind`` (each given field replaces one of ``[wind]``).

    A value the scenario's wind refuses is a :class:`DeliveryPlanError` naming the flag."""
    from protocol.wind_flags import apply_wind_changes

    changes = {k: v for k, v in dataclasses.asdict(wind).items() if v is not None}
    if not changes:
        return scenario
    try:
        new = apply_wind_changes(scenario.wind, changes)
    except ValueError as e:
        raise DeliveryPlanError(str(e)) from None
    return dataclasses.replace(scenario, wind=new)


def plan_mission(scenario, seed: int, candidates: int = 1, log: Log | None = None,
                 time_limit_s: float | None = 30.0, memo=None):
    """Plan every leg (funnel RRT*) and build the mission; (route, mission, predictions, seed).

    The planner minimises path length, but a shorter path that climbs over a
    building can cost more time and energy (the vehicle climbs at 2.5 m/s and
    descends at 1.5 m/s against 10 m/s cruise), so with ``candidates`` > 1 the
    route with the least predicted energy among that many seeds is kept. ``memo`` (a
    :class:`gcs.planning.leg_memo.LegMemo`) replays legs an earlier call planned with the same
    inputs (same result, see there).
    """
    from gcs.mission.builder import build_mission
    from gcs.planning.funnel_rrt_star import PlannerConfig
    from gcs.planning.route import plan_route

    best = None
    tried = []
    config = PlannerConfig(time_limit_s=time_limit_s)
    for k in range(candidates):
        route = plan_route(scenario, config, seed + k, memo=memo)
        mission, preds = build_mission(scenario, route, check_budget=False)
        energy = sum(p.energy_wh for p in preds)
        tried.append((seed + k, energy))
        if best is None or energy < best[0]:
            best = (energy, seed + k, route, mission, preds)
    assert best is not None
    if log is not None and candidates > 1:
        log(f"planned {candidates} candidate routes (seed: predicted Wh) "
            + ", ".join(f"{s}: {e:.1f}" for s, e in tried) + f"; keeping seed {best[1]}")
    return best[2], best[3], best[4], best[1]


def plan_delivery(scenario, options: PlanOptions | None = None, *, log: Log | None = None,
                  bus: EventBus | None = None) -> list:
    """The sorties that deliver the scenario's parcels (:mod:`gcs.mission.sorties`).

    Publishes :class:`~gcs.events.PlanReady` (vehicle_id 0) on ``bus`` when given."""
    from gcs.mission.sorties import plan_sorties
    from gcs.planning.leg_memo import LegMemo

    opt = options or PlanOptions()
    memo = LegMemo()  # the groupings share their first legs (truck -> B1 with the same seed ...)

    def plan(sub, round_index):
        # round r plans seeds seed + r * candidates ..: fresh ones in every round
        return plan_mission(sub, opt.seed + round_index * opt.candidates, opt.candidates,
                            time_limit_s=opt.time_limit_s, memo=memo)

    sorties = plan_sorties(scenario, plan, log=log)
    if bus is not None:
        bus.publish(PlanReady(0, scenario=scenario, sorties=tuple(sorties)))
    return sorties


def plan_table(route, preds, scenario) -> tuple[str, dict]:
    """One sortie's legs as a table and as data (length, planning time, predictions, clearance)."""
    from gcs.mission.builder import usable_energy_wh

    limits = scenario.limits

    rows = []
    for leg, pr in zip(route.legs, preds, strict=False):
        st = leg.stats
        rows.append({"leg": leg.name, "length_m": pr.length_m,
                     "straight_m": getattr(st, "straight_length_m", None),
                     "planning_time_s": getattr(st, "planning_time_s", None),
                     "iterations": getattr(st, "iterations", None),
                     "tree_nodes": getattr(st, "tree_nodes", None),
                     "predicted_time_s": pr.time_s, "predicted_energy_wh": pr.energy_wh,
                     "min_clearance_m": getattr(st, "min_clearance_m", None)})
    total_e = sum(p.energy_wh for p in preds)
    data = {"legs": rows, "total_length_m": sum(p.length_m for p in preds),
            "total_planning_time_s": sum(r["planning_time_s"] or 0.0 for r in rows),
            "total_time_s": sum(p.time_s for p in preds), "total_energy_wh": total_e,
            "usable_energy_wh": usable_energy_wh(scenario)}
    head = (f"{'leg':<12} {'length m':>9} {'straight m':>10} {'plan ms':>8} {'pred s':>7} "
            f"{'pred Wh':>8} {'clear m':>8}")
    lines = [head, "-" * len(head)]

    def f(v, fmt):
        return format(v, fmt) if v is not None else "-"

    for r in rows:
        pt = r["planning_time_s"] * 1000 if r["planning_time_s"] is not None else None
        lines.append(f"{r['leg']:<12} {r['length_m']:9.1f} {f(r['straight_m'], '10.1f'):>10} "
                     f"{f(pt, '8.1f'):>8} {r['predicted_time_s']:7.1f} "
                     f"{r['predicted_energy_wh']:8.2f} {f(r['min_clearance_m'], '8.1f'):>8}")
    lines.append("-" * len(head))
    lines.append(f"{'total':<12} {data['total_length_m']:9.1f} {'':>10} "
                 f"{data['total_planning_time_s'] * 1000:8.1f} {data['total_time_s']:7.1f} "
                 f"{total_e:8.2f}")
    lines.append(f"usable battery {data['usable_energy_wh']:.1f} Wh "
                 f"({scenario.battery.capacity_wh:.1f} Wh {scenario.battery.name} minus "
                 f"{limits.battery_reserve_pct:g} % reserve)")
    return "\n".join(lines), data


def sorties_table(sorties: Sequence, scenario) -> tuple[str, dict]:
    """The plan table: a block per sortie (its legs and totals), then the delivery's totals."""
    from gcs.mission.builder import usable_energy_wh

    blocks, data_sorties = [], []
    for s in sorties:
        table, data = plan_table(s.route, list(s.predictions), scenario)
        mass = scenario.empty_mass_kg + s.payload_kg
        head = (f"sortie {s.index} of {len(sorties)}: truck -> {' -> '.join(t.name for t in s.targets)}"
                f" -> truck; parcels {s.payload_kg:.2f} kg of {scenario.payload_limit_kg:.2f} kg, "
                f"take-off mass {mass:.2f} kg, {s.energy_wh:.2f} Wh of {usable_energy_wh(scenario):.1f} Wh "
                f"usable")
        blocks.append(head + "\n" + table)
        data.update(sortie=s.index, targets=[t.name for t in s.targets], payload_kg=s.payload_kg,
                    takeoff_mass_kg=mass, seed=s.seed, items=len(s.mission.items))
        data_sorties.append(data)
    if len(sorties) == 1:
        blocks.append("one sortie: every parcel in a single pass")
    else:
        blocks.append(f"{len(sorties)} sorties from the truck (payload and pack do not carry every "
                      f"parcel in one flight): land on the truck, swap the pack, load the next parcels")
    blocks.append(f"vehicle {scenario.empty_mass_kg:.2f} kg with {scenario.battery.name} "
                  f"({scenario.battery.mass_kg:.2f} kg, {scenario.battery.capacity_wh:.1f} Wh); "
                  f"forecast wind: {scenario.wind.describe()}")
    data = {"sorties": data_sorties, "scenario": scenario.name,
            "legs": [leg for d in data_sorties for leg in d["legs"]],
            "total_length_m": sum(d["total_length_m"] for d in data_sorties),
            "total_time_s": sum(d["total_time_s"] for d in data_sorties),
            "total_energy_wh": sum(d["total_energy_wh"] for d in data_sorties),
            "total_planning_time_s": sum(d["total_planning_time_s"] for d in data_sorties),
            "usable_energy_wh": usable_energy_wh(scenario), "payload_limit_kg": scenario.payload_limit_kg,
            "empty_mass_kg": scenario.empty_mass_kg, "battery": scenario.battery.name,
            "wind": dataclasses.asdict(scenario.wind)}
    return "\n\n".join(blocks), data


def write_sortie_missions(out: Path, sorties: Sequence) -> dict[str, str]:
    """``sortieN.waypoints`` per sortie, and ``mission.waypoints`` when there is only one."""
    from protocol.wpl import write_wpl

    files = {}
    for s in sorties:
        path = out / f"sortie{s.index}.waypoints"
        write_wpl(path, list(s.mission.items))
        files[f"sortie{s.index}"] = str(path)
    if len(sorties) == 1:
        write_wpl(out / "mission.waypoints", list(sorties[0].mission.items))
        files["mission"] = str(out / "mission.waypoints")
    return files


def start_plan_map(scenario):
    """The map picture's city, drawn from now on in a child process while the caller plans
    (:class:`gcs.logs.map_process.BackgroundMap`; pass it to :func:`write_plan_map`, close it)."""
    from gcs.logs.map_process import BackgroundMap

    return BackgroundMap(scenario.obstacles)


def write_plan_map(path: Path, sorties: Sequence, scenario, total_length_m: float, city_map=None) -> None:
    """The map picture of the planned sorties over the city (``city_map``: from :func:`start_plan_map`,
    whose ``submit`` then only hands the route over: its ``result()`` waits for the picture)."""
    import numpy as np

    if city_map is None:
        from gcs.logs.mapplot import CityMap

        city_map = CityMap(scenario.obstacles)
    planned = np.vstack([s.mission.polyline_m for s in sorties])
    draw = getattr(city_map, "submit", city_map.save)
    draw(path, truck_m=sorties[0].mission.truck_m,
         targets=[(t.name, t.position_m) for t in scenario.targets], planned_m=planned,
         title=f"{scenario.name}: {len(sorties)} sortie(s), {total_length_m:.0f} m",
         bounds=scenario.bounds)


def scenario_facts(paths: Sequence[str], targets: int | None, seed: int, candidates: int = 1) -> list:
    """What the campaign matrix needs of each scenario (bad files -> the loader's named errors)."""
    from gcs.campaign.matrix import ScenarioFacts
    from gcs.mission.sorties import plan_sorties

    facts = []
    for path in paths:
        sc = load_city_scenario(path, targets=targets)
        # The first sortie's prediction sizes the GPS-outage and low-battery faults (both strike
        # the first sortie: the outage is timed from the first arming, the swap refills the pack).
        first = plan_sorties(sc, lambda sub, r: plan_mission(sub, seed + r * candidates, candidates))[0]
        pct = 100.0 * first.energy_wh / sc.battery.capacity_wh
        facts.append(ScenarioFacts(str(Path(path).resolve()), len(sc.targets), sc.limits.battery_reserve_pct,
                                   pct, first.time_s))
    return facts
