"""``gcs bench fleet``: deliveries per hour per truck with 1, 2, 4 drones, and what separation costs.

Simulated time on the fleet plan (``gcs.fleet.planner``): the scenario's
sorties (the product planner) flown from the truck's pads with the flight
model's timing, takeoffs and landings booked in the truck's column, every
sortie released only when its 4-D volume meets none filed (waiting, another
altitude or a replanned route), each landing followed by the pack swap.
Parcels per hour = parcels / (first release .. last landing's swap done).

Separation is audited on the plan's tracks twice: as planned, and over
``--trials`` Monte-Carlo draws in which every sortie is released up to the
timing uncertainty early or late and flown up to the timing growth slower or
faster (seeded): the least distance between two airborne drones outside the
column, losses of separation (< the minimum), collisions (< two vehicle
radii) and the least clearance of any path to the city.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
FLEET_SCENARIO = MISSIONS / "manhattan_fleet.toml"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", nargs="?", default=str(FLEET_SCENARIO),
                        help="scenario with a multi-pad [truck] (default missions/manhattan_fleet.toml)")
    parser.add_argument("--drones", default="1,2,4", metavar="N,N,...",
                        help="fleet sizes to compare (default 1,2,4; at most the truck's pads)")
    parser.add_argument("--seed", type=int, default=1, help="planner seed of the sorties (default 1)")
    parser.add_argument("--replans", type=int, default=3,
                        help="alternative routes offered per conflicting sortie (default 3)")
    parser.add_argument("--trials", type=int, default=20,
                        help="Monte-Carlo timing draws for the separation audit (default 20)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of the table")


def _sizes(text: str) -> list[int]:
    try:
        out = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--drones {text!r}: a comma-separated list of integers") from None
    if not out or min(out) < 1:
        raise ValueError(f"--drones {text!r}: every size must be at least 1")
    return out


def bench_fleet(scenario, sorties, n: int, replans: int, trials: int, seed: int) -> dict:
    """One fleet size: the plan's figures and its separation audits."""
    from gcs.fleet.planner import FleetPlanner, audit
    from gcs.fleet.routes import replanner

    t0 = time.perf_counter()
    planner = FleetPlanner(scenario, replan=replanner(scenario), replans=replans)
    plan = planner.plan(sorties, n)
    planning_s = time.perf_counter() - t0
    nominal = audit(plan, planner)
    rng = np.random.default_rng(seed)
    r = planner.rules
    worst_sep, mc_los, mc_hits = float("inf"), 0, 0
    for _ in range(trials):
        k = len(plan.flights)
        scale = 1.0 + rng.uniform(-r.timing_growth, r.timing_growth, k)
        shift = rng.uniform(-r.timing_uncertainty_s, r.timing_uncertainty_s, k)
        a = audit(plan, planner, timing_scale=scale, release_shift_s=shift)
        worst_sep = min(worst_sep, a.min_separation_m)
        mc_los += a.losses_of_separation
        mc_hits += a.collisions
    strategies: dict[str, int] = {}
    for f in plan.flights:
        res = f.resolution
        if not res.avoided:
            key = "column busy" if res.delay_s > 0 else "none needed"
        else:
            parts = (["waited"] if res.delay_s > 0 else []) + (
                [res.candidate.strategy.split(" (")[0]] if res.candidate.strategy != "planned" else [])
            key = " + ".join(parts)
        strategies[key] = strategies.get(key, 0) + 1
    waits = [f.release_s - f.ready_s for f in plan.flights]
    holds = [f.hold_s for f in plan.flights if f.hold_s > 0]

    def num(v: float) -> float | None:
        return None if not np.isfinite(v) else round(float(v), 2)

    return {
        "drones": n,
        "sorties": len(plan.flights),
        "parcels": plan.parcels,
        "makespan_s": round(plan.makespan_s, 1),
        "parcels_per_hour": round(plan.parcels_per_hour, 2),
        "flight_s": round(sum(f.landed_s - f.release_s for f in plan.flights), 1),
        "pack_swaps": len(plan.flights),
        "pack_swap_s": scenario.truck.pack_swap_s,
        "release_waits": sum(1 for w in waits if w > 0),
        "release_wait_s": round(sum(waits), 1),
        "holds_at_holding_point": len(holds),
        "hold_s": round(sum(holds), 1),
        "strategies": strategies,
        "extra_flight_s": round(sum(f.resolution.candidate.extra_time_s for f in plan.flights), 1),
        "extra_energy_wh": round(sum(f.resolution.candidate.extra_energy_wh for f in plan.flights), 2),
        "min_separation_m": num(nominal.min_separation_m),
        "losses_of_separation": nominal.losses_of_separation,
        "collisions": nominal.collisions,
        "min_building_clearance_m": num(nominal.min_building_clearance_m),
        "mc_trials": trials,
        "mc_min_separation_m": num(worst_sep),
        "mc_losses_of_separation": mc_los,
        "mc_collisions": mc_hits,
        "planning_s": round(planning_s, 2),
        "flights": [{"drone": f.vehicle + 1, "sortie": f.sortie.index,
                     "targets": [t.name for t in f.sortie.targets], "ready_s": round(f.ready_s, 1),
                     "release_s": round(f.release_s, 1), "resolution": f.resolution.strategy,
                     "hold_s": round(f.hold_s, 1), "landed_s": round(f.landed_s, 1)}
                    for f in plan.flights],
    }


def format_table(runs: list[dict], base: float) -> str:
    head = (f"{'drones':>6} {'sorties':>7} {'parcels':>7} {'span s':>7} {'parcels/h':>9} {'x N=1':>6} "
            f"{'waits':>5} {'wait s':>6} {'holds':>5} {'hold s':>6} {'min sep m':>9} {'MC sep m':>8} "
            f"{'LoS':>3} {'MC LoS':>6} {'coll':>4} {'clear m':>7}")
    lines = [head, "-" * len(head)]
    for r in runs:
        sep = "-" if r["min_separation_m"] is None else f"{r['min_separation_m']:.1f}"
        mc = "-" if r["mc_min_separation_m"] is None else f"{r['mc_min_separation_m']:.1f}"
        lines.append(
            f"{r['drones']:>6} {r['sorties']:>7} {r['parcels']:>7} {r['makespan_s']:>7.0f} "
            f"{r['parcels_per_hour']:>9.1f} {r['parcels_per_hour'] / base:>6.2f} {r['release_waits']:>5} "
            f"{r['release_wait_s']:>6.0f} {r['holds_at_holding_point']:>5} {r['hold_s']:>6.0f} {sep:>9} "
            f"{mc:>8} {r['losses_of_separation']:>3} {r['mc_losses_of_separation']:>6} "
            f"{r['collisions'] + r['mc_collisions']:>4} {r['min_building_clearance_m']:>7.2f}")
    for r in runs:
        lines.append(f"N={r['drones']}: resolutions {r['strategies']}; extra flight "
                     f"{r['extra_flight_s']:.0f} s, {r['extra_energy_wh']:.2f} Wh; "
                     f"plan {r['planning_s']:.1f} s wall")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from gcs.fleet.routes import fleet_sorties
    from gcs.fleet.rules import SeparationRules
    from protocol.scenario import ScenarioError, load_scenario

    try:
        sizes = _sizes(args.drones)
        scenario = load_scenario(args.scenario)
    except (ValueError, ScenarioError) as e:
        print(f"gcs bench fleet: {e}", file=sys.stderr)
        return 2
    pads = len(scenario.truck.pads_m)
    if max(sizes) > pads:
        print(f"gcs bench fleet: --drones {args.drones}: {args.scenario} has {pads} pad(s) "
              "([truck] pads_m): one drone per pad", file=sys.stderr)
        return 2
    if args.replans < 0 or args.trials < 0:
        print("gcs bench fleet: --replans and --trials must not be negative", file=sys.stderr)
        return 2
    sorties = fleet_sorties(scenario, seed=args.seed)
    runs = [bench_fleet(scenario, sorties, n, args.replans, args.trials, args.seed) for n in sizes]
    base = runs[0]["parcels_per_hour"] if sizes[0] == 1 else bench_fleet(
        scenario, sorties, 1, args.replans, 0, args.seed)["parcels_per_hour"]
    rules = SeparationRules()
    out = {
        "scenario": str(args.scenario),
        "parcels_per_hour": {str(r["drones"]): r["parcels_per_hour"] for r in runs},
        "speedup_vs_1": {str(r["drones"]): round(r["parcels_per_hour"] / base, 3) for r in runs},
        "rules": {"min_separation_m": rules.min_separation_m,
                  "position_uncertainty_m": rules.position_uncertainty_m,
                  "timing_uncertainty_s": rules.timing_uncertainty_s, "timing_growth": rules.timing_growth,
                  "strategic_distance_m": rules.strategic_distance_m,
                  "pack_swap_s": scenario.truck.pack_swap_s,
                  "column_radius_m": scenario.truck.column_radius_m},
        "runs": {str(r["drones"]): r for r in runs},
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"{scenario.name}: {len(sorties)} sorties, {sum(len(s.targets) for s in sorties)} parcels; "
          f"simulated time on the flight model, pack swap {scenario.truck.pack_swap_s:g} s per landing; "
          f"min separation {rules.min_separation_m:g} m, volumes {rules.strategic_distance_m:g} m apart, "
          f"timing +-{rules.timing_uncertainty_s:g} s + {100 * rules.timing_growth:g} % of time flown")
    print(format_table(runs, base))
    return 0


__all__ = ["add_arguments", "bench_fleet", "format_table", "run"]
