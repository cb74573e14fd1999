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

import time
from pathlib import Path

import numpy as np

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
FLEET_SCENARIO = MISSIONS / "manhattan_fleet.toml"


def parse_sizes(text: str) -> list[int]:
    """``--drones 1,2,4``."""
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


class FleetBenchError(ValueError):
    """The benchmark cannot run as asked; the message names the argument."""


def run(scenario_path: str, sizes: list[int], seed: int = 1, replans: int = 3, trials: int = 20) -> dict:
    """Every fleet size's figures, the parcels per hour keyed by the number of drones."""
    from gcs.fleet.routes import fleet_sorties
    from gcs.fleet.rules import SeparationRules
    from protocol.scenario import load_scenario

    scenario = load_scenario(scenario_path)
    pads = len(scenario.truck.pads_m)
    if max(sizes) > pads:
        raise FleetBenchError(f"--drones {','.join(map(str, sizes))}: {scenario_path} has {pads} pad(s) "
                              "([truck] pads_m): one drone per pad")
    if replans < 0 or trials < 0:
        raise FleetBenchError("--replans and --trials must not be negative")
    sorties = fleet_sorties(scenario, seed=seed)
    runs = [bench_fleet(scenario, sorties, n, replans, trials, seed) for n in sizes]
    base = runs[sizes.index(1)]["parcels_per_hour"] if 1 in sizes else bench_fleet(
        scenario, sorties, 1, replans, 0, seed)["parcels_per_hour"]
    rules = SeparationRules()
    return {
        "scenario": str(scenario_path),
        "name": scenario.name,
        "parcels": sum(len(s.targets) for s in sorties),
        "sorties": len(sorties),
        "parcels_per_hour": {str(r["drones"]): r["parcels_per_hour"] for r in runs},
        "speedup_vs_1": {str(r["drones"]): round(r["parcels_per_hour"] / base, 3) for r in runs},
        "rules": {"min_separation_m": rules.min_separation_m,
                  "position_uncertainty_m": rules.position_uncertainty_m,
                  "timing_uncertainty_s": rules.timing_uncertainty_s, "timing_growth": rules.timing_growth,
                  "strategic_distance_m": rules.strategic_distance_m,
                  "pack_swap_s": scenario.truck.pack_swap_s,
                  "column_radius_m": scenario.truck.column_radius_m},
        "runs": {str(r["drones"]): r for r in runs},
        "_base": base,
    }


def format_output(out: dict) -> str:
    """The table ``gcs bench fleet`` prints."""
    r = out["rules"]
    head = (f"{out['name']}: {out['sorties']} sorties, {out['parcels']} parcels; simulated time on the "
            f"flight model, pack swap {r['pack_swap_s']:g} s per landing; "
            f"min separation {r['min_separation_m']:g} m, "
            f"volumes {r['strategic_distance_m']:g} m apart, timing +-{r['timing_uncertainty_s']:g} s + "
            f"{100 * r['timing_growth']:g} % of time flown")
    return head + "\n" + format_table(list(out["runs"].values()), out["_base"])


__all__ = ["FleetBenchError", "bench_fleet", "format_output", "format_table", "parse_sizes", "run"]
