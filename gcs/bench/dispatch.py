"""``gcs bench dispatch``: makespan of the optimised dispatch against in-order, per number of drones.

On the 20-balcony scenario (missions/manhattan_fleet.toml) with N = 1, 2, 4:
both dispatches from the same leg table (``gcs.dispatch``), predicted (the
dispatch's schedule, and the fleet plan on top: column, holding points,
deconfliction, separation audited on its tracks, ``gcs.fleet.planner``);
every sortie's exact predicted energy against the usable pack. Then the
truck's stop chosen among the candidates (the scenario's or >= 10 proposed on
the street grid) against the scenario's own stop, and the solve time for 50
balconies and 4 drones with the leg table included: the 50 balconies are
generated (:func:`generated_scenario`, seeded: the 20-balcony scenario's rule,
on building faces near the truck), cold (an empty cache) and from the cache.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from gcs.dispatch.legs import LegSettings, build_leg_table, default_workers
from gcs.dispatch.plan import dispatch
from gcs.dispatch.solver import SolverSettings
from gcs.mission.builder import usable_energy_wh
from protocol.scenario import Box, Scenario, ScenarioError, Target, check_points

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
FLEET_SCENARIO = MISSIONS / "manhattan_fleet.toml"


def generated_scenario(scenario: Scenario, n: int, seed: int = 7, max_distance_m: float = 700.0,
                       off_face_m: float = 16.0, min_clearance_m: float = 15.0) -> Scenario:
    """The scenario with ``n`` generated balconies: ``off_face_m`` off a building's side face,
    at 10 .. 120 m, within ``max_distance_m`` of the truck, ``min_clearance_m`` from every box."""
    from protocol.obstacles import ObstacleSet

    rng = np.random.default_rng(seed)
    boxes = [o for o in scenario.obstacles if isinstance(o, Box)]
    world = ObstacleSet(scenario.obstacles)
    truck = np.asarray(scenario.truck.position_m, float)
    near = [b for b in boxes if np.linalg.norm(np.clip(truck[:2], b.min_m[:2], b.max_m[:2]) - truck[:2])
            < max_distance_m]
    targets: list[Target] = []
    for _ in range(200 * n):
        if len(targets) == n:
            break
        b = near[int(rng.integers(len(near)))]
        lo, hi = np.asarray(b.min_m, float), np.asarray(b.max_m, float)
        axis, side = int(rng.integers(2)), int(rng.integers(2))
        p = lo + rng.uniform(0, 1, 3) * (hi - lo)
        p[axis] = (hi[axis] + off_face_m) if side else (lo[axis] - off_face_m)
        p[2] = rng.uniform(10.0, min(120.0, max(10.5, hi[2] - 5.0)))
        if math.dist(p, truck) > max_distance_m or world.clearance_m(tuple(p)) < min_clearance_m:
            continue
        if any(math.dist(p, t.position_m) < 30.0 for t in targets):
            continue
        parcel = round(float(rng.uniform(0.05, 0.15)), 3)
        targets.append(Target(f"C{len(targets) + 1}", tuple(round(float(v), 2) for v in p), parcel))
    if len(targets) < n:
        raise ValueError(f"only {len(targets)} of {n} balconies could be generated")
    out = dataclasses.replace(scenario, name=f"{scenario.name}_{n}", targets=tuple(targets))
    try:
        check_points(out)
    except ScenarioError as e:
        raise ValueError(f"generated balconies: {e}") from None
    return out


def _fleet(scenario, d, n: int) -> dict:
    """The fleet plan on the dispatch's queues: makespan, separation audit."""
    from gcs.fleet.planner import FleetPlanner, audit

    queues = d.queues()
    planner = FleetPlanner(scenario, assign=lambda sorties, k, pads, swap: queues)
    plan = planner.plan(d.sorties, n)
    a = audit(plan, planner)
    return {"fleet_makespan_s": round(plan.makespan_s, 1), "collisions": a.collisions,
            "losses_of_separation": a.losses_of_separation,
            "min_separation_m": (None if not math.isfinite(a.min_separation_m)
                                 else round(a.min_separation_m, 2)),
            "min_building_clearance_m": round(a.min_building_clearance_m, 2)}


def fly_dispatch(scenario_path: str, scenario, d, n: int, out: Path, speedup: float = 10.0,
                 timeout_s: float = 3600.0) -> dict:
    """Fly the dispatch in the sitl: N vehicles (system ids 1..N on pads 0..N-1), the fleet flier
    (``gcs.flight.fleet.fly_fleet``) on the fleet plan that keeps the dispatch's queues.

    The flown makespan is each drone's last release on the plan's clock plus its flown flight
    time, the latest of those plus the pack swap (the flier releases on the plan's clock)."""
    from gcs.events import EventBus
    from gcs.fleet.planner import FleetPlanner
    from gcs.fleet.routes import replanner
    from gcs.flight.delivery import scenario_ref
    from gcs.flight.fleet import FleetOptions, fly_fleet
    from gcs.flight.fly import LinkConfig
    from gcs.flight.sitl_launcher import SitlLauncher

    out.mkdir(parents=True, exist_ok=True)
    sitls = [SitlLauncher(scenario_path, out / f"sitl{i + 1}.log", speedup=f"{speedup:g}", seed=1 + i,
                          start_timeout_s=180.0,
                          extra_args=("--wait-gcs", "--telemetry-wall-hz", "25", "--sysid", str(i + 1),
                                      "--pad", str(i)))
             for i in range(n)]
    for p in sitls:
        p.launch()
    try:
        ports = [p.wait_port() for p in sitls]
        links = [LinkConfig(f"udpout:127.0.0.1:{port}", heartbeat_timeout_s=60.0) for port in ports]
        options = FleetOptions(out, scenario_ref(scenario_path), speedup=speedup, flight_timeout_s=timeout_s)
        queues = d.queues()
        planner = FleetPlanner(scenario, replan=replanner(scenario), replans=options.replans,
                               assign=lambda sorties, k, pads, swap: queues)
        plan = planner.plan(d.sorties, n)
        result = fly_fleet(scenario, d.sorties, links, EventBus(), options, plan=plan)
    finally:
        for p in sitls:
            p.stop()
    sorties, ends = [], []
    for f in plan.flights:
        flown = [r for r in result.sorties.get(f.vehicle, []) if r.sortie == f.sortie.index]
        rep = flown[0].report if flown else None
        t = rep.flight_time_s if rep is not None else None
        if t is not None:
            ends.append(f.release_s + t)
        sorties.append({"drone": f.vehicle + 1, "sortie": f.sortie.index,
                        "predicted_time_s": round(f.landed_s - f.release_s, 1),
                        "flown_time_s": None if t is None else round(t, 1),
                        "predicted_energy_wh": round(f.energy_wh, 2),
                        "used_energy_wh": None if rep is None or rep.energy_used_wh is None
                        else round(rep.energy_used_wh, 2),
                        "collisions": None if rep is None else rep.collisions})
    s = result.summary
    return {"success": result.success, "parcels_delivered": s["parcels_delivered"],
            "parcels_planned": s["parcels_planned"],
            "flown_makespan_s": round(max(ends) + scenario.truck.pack_swap_s, 1) if ends else None,
            "planned_makespan_s": s["planned_makespan_s"], "least_separation_m": s["least_separation_m"],
            "losses_of_separation": s["losses_of_separation"],
            "collisions": sum(x["collisions"] or 0 for x in sorties), "wall_s": s["wall_time_s"],
            "sorties": sorties}


def _row(scenario, d, n: int, fleet: bool) -> dict:
    usable = usable_energy_wh(scenario)
    worst = max(f.sortie.energy_wh for f in d.flights)
    row = {"drones": n, "dispatch": d.mode.replace("-", "_"), "sorties": len(d.flights),
           "makespan_s": round(d.makespan_s, 1), "sum_delivery_s": round(d.sum_delivery_s, 1),
           "max_sortie_energy_wh": round(worst, 2), "usable_energy_wh": round(usable, 2),
           "within_pack": worst <= usable + 1e-9, "solve_s": round(d.solve_s, 2), "note": d.note}
    if fleet:
        row.update(_fleet(scenario, d, n))
    return row


def run(scenario_path: str = str(FLEET_SCENARIO), sizes=(1, 2, 4), time_limit_s: float = 5.0,
        legs: LegSettings | None = None, cache_dir: Path | None = None, stops: int = 12,
        big: int = 50, fleet: bool = True, fly_dir: Path | None = None, speedup: float = 10.0,
        log=None, stall_s: float | None = SolverSettings.stall_s, workers: int | None = None) -> dict:
    from gcs.dispatch.truck_stop import choose_stop
    from protocol.scenario import load_scenario

    legs = legs or LegSettings()
    settings = SolverSettings(time_limit_s=time_limit_s, stall_s=stall_s)
    sc = load_scenario(scenario_path)
    own = sc.truck.position_m
    memory: dict = {}
    t0 = time.perf_counter()
    table = build_leg_table(sc, [own], legs, cache_dir, memory, log, workers)
    table_s = time.perf_counter() - t0
    rows = []
    for n in sizes:
        if n > len(sc.truck.pads_m):
            raise ValueError(f"--drones {n}: the truck has {len(sc.truck.pads_m)} pads")
        base = dispatch(sc, table, own, n, "in-order")
        t1 = time.perf_counter()
        opt = dispatch(sc, table, own, n, "optimised", settings)
        wall_opt = time.perf_counter() - t1
        rows += [_row(sc, opt, n, fleet), _row(sc, base, n, fleet)]
        rows[-2]["dispatch_wall_s"] = round(wall_opt, 2)
        if fly_dir is not None:
            for row, d in ((rows[-2], opt), (rows[-1], base)):
                row["flown"] = fly_dispatch(scenario_path, sc, d, n, Path(fly_dir) / f"{row['dispatch']}_{n}",
                                            speedup)
                if log is not None:
                    log(f"N={n} {row['dispatch']} flown: makespan {row['flown']['flown_makespan_s']} s, "
                        f"{row['flown']['parcels_delivered']}/{row['flown']['parcels_planned']} parcels")
        if log is not None:
            log(f"N={n}: optimised {opt.makespan_s:.0f} s, in-order {base.makespan_s:.0f} s")
    out: dict = {"scenario": sc.name, "balconies": len(sc.targets), "solver": "ortools routing",
                 "time_limit_s": time_limit_s, "stall_s": stall_s,
                 "leg_workers": workers or default_workers(),
                 "leg_settings": dataclasses.asdict(legs),
                 "leg_table": {"legs": len(table.legs), "planned": table.planned, "cached": table.cached,
                               "fill_s": round(table.fill_s, 2), "wall_s": round(table_s, 2)},
                 "rows": rows}
    nmax = max(sizes)
    last = next(r for r in rows if r["drones"] == nmax and r["dispatch"] == "optimised")
    solve_s = last["dispatch_wall_s"]
    out["timing"] = {"drones": nmax, "leg_table_s": round(table_s, 2), "legs_planned": table.planned,
                     "solve_s": solve_s, "total_s": round(table_s + solve_s, 2)}
    out["makespan_s"] = {r["dispatch"]: {} for r in rows}
    for r in rows:
        out["makespan_s"][r["dispatch"]][str(r["drones"])] = r["makespan_s"]
    if stops:
        t0 = time.perf_counter()
        quick = dataclasses.replace(settings, time_limit_s=min(2.0, time_limit_s))
        choices = choose_stop(sc, nmax, "optimised", quick, legs, cache_dir, memory, count=stops, log=log,
                              workers=workers)
        mine = next(c for c in choices if c.source == "scenario")
        out["truck_stop"] = {"drones": nmax, "candidates": len(choices) - 1,
                             "chosen_m": list(choices[0].stop_m), "chosen_source": choices[0].source,
                             "chosen_makespan_s": round(choices[0].makespan_s, 1),
                             "scenario_stop_makespan_s": round(mine.makespan_s, 1),
                             "wall_s": round(time.perf_counter() - t0, 1),
                             "all": [{"stop_m": list(c.stop_m), "source": c.source,
                                      "makespan_s": round(c.makespan_s, 1)} for c in choices]}
    if big:
        gen = generated_scenario(sc, big)
        timing = {}
        with tempfile.TemporaryDirectory() as tmp:  # cold: an empty disk cache; then read back from it
            for label in ("cold", "cached"):
                t0 = time.perf_counter()
                tb = build_leg_table(gen, [own], legs, Path(tmp), None, log, workers)
                t1 = time.perf_counter()
                d = dispatch(gen, tb, own, 4, "optimised", settings)
                t2 = time.perf_counter()
                timing[label] = {"leg_table_s": round(t1 - t0, 2), "legs_planned": tb.planned,
                                 "solve_s": round(t2 - t1, 2), "total_s": round(t2 - t0, 2),
                                 "makespan_s": round(d.makespan_s, 1), "sorties": len(d.flights)}
        out["big"] = {"balconies": big, "generated": True, "drones": 4, **timing}
    return out


def format_output(r: dict) -> str:
    head = (f"{'N':>2} {'dispatch':<10} {'sorties':>7} {'makespan s':>10} {'vs in-order':>11} "
            f"{'max Wh':>7} {'usable':>6} {'fleet span s':>12} {'coll':>4} {'LoS':>3} {'min sep m':>9} "
            f"{'solve s':>7}")
    stall = "" if r.get("stall_s") is None else f", stopped after {r['stall_s']:g} s without improvement"
    lines = [f"{r['scenario']}: {r['balconies']} balconies, solver {r['solver']} "
             f"(at most {r['time_limit_s']:g} s{stall}), leg workers {r.get('leg_workers', 1)}, "
             f"leg table {r['leg_table']['legs']} legs ({r['leg_table']['planned']} planned in "
             f"{r['leg_table']['fill_s']:.1f} s, {r['leg_table']['cached']} cached)", head, "-" * len(head)]
    base = {row["drones"]: row["makespan_s"] for row in r["rows"] if row["dispatch"] == "in_order"}
    for row in r["rows"]:
        gain = 100.0 * (1.0 - row["makespan_s"] / base[row["drones"]]) if base.get(row["drones"]) else 0.0
        sep = "-" if row.get("min_separation_m") is None else f"{row['min_separation_m']:.1f}"
        lines.append(f"{row['drones']:>2} {row['dispatch']:<10} {row['sorties']:>7} "
                     f"{row['makespan_s']:>10.0f} "
                     f"{(f'{-gain:.1f}%' if row['dispatch'] == 'optimised' else '-'):>11} "
                     f"{row['max_sortie_energy_wh']:>7.2f} {row['usable_energy_wh']:>6.1f} "
                     f"{row.get('fleet_makespan_s', float('nan')):>12.0f} {row.get('collisions', '-'):>4} "
                     f"{row.get('losses_of_separation', '-'):>3} {sep:>9} {row['solve_s']:>7.2f}")
    flown = [row for row in r["rows"] if "flown" in row]
    if flown:
        lines.append(f"{'N':>2} {'dispatch':<10} {'pred span s':>11} {'flown span s':>12} {'parcels':>7} "
                     f"{'coll':>4} {'LoS':>3} {'least sep m':>11} {'success':>7}")
        for row in flown:
            f = row["flown"]
            lines.append(f"{row['drones']:>2} {row['dispatch']:<10} {f['planned_makespan_s']:>11.0f} "
                         f"{(f['flown_makespan_s'] or float('nan')):>12.0f} "
                         f"{f['parcels_delivered']:>3}/{f['parcels_planned']:<3} {f['collisions']:>4} "
                         f"{f['losses_of_separation']:>3} {(f['least_separation_m'] or float('nan')):>11.1f} "
                         f"{str(f['success']):>7}")
    for row in r["rows"]:
        if row["note"]:
            lines.append(f"N={row['drones']} {row['dispatch']}: {row['note']}")
    tm = r.get("timing")
    if tm:
        label = "cold" if tm["legs_planned"] else "cached"
        lines.append(f"{r['balconies']} balconies, N={tm['drones']}, {label} leg table: {tm['legs_planned']} "
                     f"legs planned in {tm['leg_table_s']:.1f} s, solve {tm['solve_s']:.1f} s, "
                     f"total {tm['total_s']:.1f} s")
    ts = r.get("truck_stop")
    if ts:
        lines.append(f"truck stop (N={ts['drones']}, optimised): chosen {ts['chosen_source']} "
                     f"({', '.join(f'{v:.1f}' for v in ts['chosen_m'])}) "
                     f"makespan {ts['chosen_makespan_s']:.0f} s "
                     f"against the scenario's own stop {ts['scenario_stop_makespan_s']:.0f} s, among "
                     f"{ts['candidates']} candidates ({ts['wall_s']:.0f} s)")
    big = r.get("big")
    if big:
        for label in ("cold", "cached"):
            if label in big:
                b = big[label]
                lines.append(f"{big['balconies']} generated balconies, N={big['drones']}, {label} leg table: "
                             f"{b['legs_planned']} legs planned in {b['leg_table_s']:.1f} s, solve "
                             f"{b['solve_s']:.1f} s, total {b['total_s']:.1f} s; "
                             f"makespan {b['makespan_s']:.0f} s, "
                             f"{b['sorties']} sorties")
    return "\n".join(lines)


__all__ = ["FLEET_SCENARIO", "format_output", "generated_scenario", "run"]
