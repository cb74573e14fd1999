"""``gcs bench cities``: the planner on a zoo of seeded cities it was never tuned on.

For every city of :func:`gcs.bench.city_zoo.zoo` the whole delivery route
is planned as ``gcs plan`` plans it (:func:`gcs.planning.route.plan_route`:
takeoff point, balcony approach points, the truck pad as an obstacle). Then:

- every segment is re-checked on a fresh python-fcl world with the clearance
  it was planned for (full margin, the balcony margin on the final approach);
- every leg's planned middle part (approach point to approach point) is
  compared with an independent reference: the shortest path on the
  visibility graph over the grown boxes' edges
  (:mod:`gcs.planning.visibility_graph`) between the same two points;
- a city built with a shut-in balcony (family ``enclosed``) counts as solved
  when the planner refuses it naming that balcony as unreachable.

Printed: per family and in all, cities solved / solvable, time per leg
(median, max), length / reference (median, max), how the legs were found;
``--json`` gives every leg. Timings are wall time on one core; the machine
is shared, so compare medians of several invocations.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from typing import TYPE_CHECKING

import numpy as np

from gcs.bench.city_zoo import FAMILIES, ZooCity, zoo
from protocol.geometry import polyline_length_m

if TYPE_CHECKING:
    from gcs.planning.collision_world import CollisionWorld
    from gcs.planning.funnel_rrt_star import PlannerConfig

# The planner's modules (numba, FCL) are imported where a benchmark runs, not when the
# gcs command line is built: `gcs demo` starts its sitl that much sooner.


def _middle(leg) -> list[tuple[float, float, float]]:
    """The leg's planned part: approach point (or takeoff point) to approach point."""
    wp = [tuple(map(float, p)) for p in leg.waypoints_m]
    if leg.depart_approach_m is not None:
        wp = wp[1:]
    if leg.arrive_approach_m is not None:
        wp = wp[:-1]
    return wp


def _exact_check(world: CollisionWorld, leg, balcony_r: float) -> bool:
    wp = [tuple(map(float, p)) for p in leg.waypoints_m]
    for i, (a, b) in enumerate(zip(wp, wp[1:], strict=False)):
        balcony = (leg.depart_approach_m is not None and i == 0) or (
            leg.arrive_approach_m is not None and i == len(wp) - 2
        )
        if not world.segment_free(a, b, balcony_r if balcony else world.radius_m):
            return False
    return True


def bench_city(city: ZooCity, config: PlannerConfig, planner_seed: int) -> dict:
    """Plan one city's route and judge it; JSON-ready."""
    from gcs.planning.collision_world import CollisionWorld
    from gcs.planning.funnel_rrt_star import PlanningError, UnreachableError
    from gcs.planning.route import plan_route
    from gcs.planning.visibility_graph import graph_for_world

    sc = city.scenario
    out: dict = {
        "city": city.name,
        "family": city.family,
        "boxes": len(sc.obstacles),
        "targets": len(sc.targets),
        "enclosed": list(city.enclosed),
    }
    t0 = time.perf_counter()
    try:
        route = plan_route(sc, config, planner_seed)
    except UnreachableError as e:
        named = [n for n in city.enclosed if f"target {n} " in str(e)]
        out.update(outcome="refused", error=str(e), solved=bool(named), solvable=False)
        return out
    except PlanningError as e:
        out.update(outcome="failed", error=str(e), solved=False, solvable=not city.enclosed)
        return out
    finally:
        out["route_time_s"] = time.perf_counter() - t0
    world = CollisionWorld.from_scenario(sc)  # fresh FCL objects: shares nothing with the planner
    graph = graph_for_world(world)
    legs = []
    for leg in route.legs:
        mid = _middle(leg)
        ref = None
        if graph is not None:
            ref = graph.shortest_path(mid[0], mid[-1], exact=lambda a, b: world.segment_free(a, b))
        length = polyline_length_m(mid)
        legs.append(
            {
                "leg": leg.name,
                "planning_time_s": leg.stats.planning_time_s,
                "method": leg.stats.method,
                "length_m": length,
                "straight_m": leg.stats.straight_length_m,
                "reference_m": None if ref is None else ref.length_m,
                "over_reference": None if ref is None else length / max(ref.length_m, 1e-9),
                "reference_time_s": None if ref is None else ref.time_s,
                "collision_free": _exact_check(world, leg, route.balcony_radius_m),
            }
        )
    ok = all(leg["collision_free"] for leg in legs)
    out.update(
        outcome="planned" if ok else "collides",
        solved=ok and not city.enclosed,
        solvable=not city.enclosed,
        legs=legs,
    )
    return out


def _stats(xs: list[float]) -> dict:
    if not xs:
        return {"median": None, "max": None, "n": 0}
    return {"median": float(statistics.median(xs)), "max": float(max(xs)), "n": len(xs)}


def summarise(results: list[dict]) -> dict:
    def block(rs: list[dict]) -> dict:
        legs = [leg for r in rs for leg in r.get("legs", [])]
        methods: dict[str, int] = {}
        for leg in legs:
            methods[leg["method"]] = methods.get(leg["method"], 0) + 1
        return {
            "cities": len(rs),
            "solvable": sum(r["solvable"] for r in rs),
            "solved": sum(r["solved"] and r["solvable"] for r in rs),
            "enclosed": sum(bool(r["enclosed"]) for r in rs),
            "enclosed_refused": sum(r["solved"] and not r["solvable"] for r in rs),
            "collisions": sum(r.get("outcome") == "collides" for r in rs),
            "legs": len(legs),
            "leg_time_s": _stats([leg["planning_time_s"] for leg in legs]),
            "over_reference": _stats([leg["over_reference"] for leg in legs if leg["over_reference"]]),
            "no_reference": sum(leg["reference_m"] is None for leg in legs),
            "methods": methods,
        }

    fams = sorted({r["family"] for r in results}, key=list(FAMILIES).index)
    return {
        "all": block(results),
        "families": {f: block([r for r in results if r["family"] == f]) for f in fams},
    }


def run_benchmark(
    count: int, seed: int, planner_seed: int, families, time_limit_s: float, progress=None
) -> dict:
    from gcs.planning.funnel_rrt_star import PlannerConfig

    cities = zoo(count, seed, tuple(families) if families else None)
    config = PlannerConfig(time_limit_s=time_limit_s)
    results = []
    for k, city in enumerate(cities):
        results.append(bench_city(city, config, planner_seed))
        if progress is not None:
            progress(k + 1, len(cities), results[-1])
    return {
        "count": count,
        "seed": seed,
        "planner_seed": planner_seed,
        "time_limit_s": time_limit_s,
        "summary": summarise(results),
        "cities": results,
    }


def _f(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def format_table(res: dict) -> str:
    head = (
        f"{'family':<14} {'cities':>6} {'solved':>13} {'enclosed':>9} {'leg ms':>7} {'max ms':>8} "
        f"{'/ref':>6} {'max/ref':>7}  found by"
    )
    lines = [
        f"city zoo: {res['count']} cities (seed {res['seed']}), planner seed {res['planner_seed']}, "
        f"time limit {res['time_limit_s']:g} s per leg",
        "solved: solvable cities planned with every segment free on the exact check; enclosed: "
        "refused naming the shut-in balcony. /ref: planned length over the visibility-graph reference "
        "(median of legs).",
        "",
        head,
        "-" * len(head),
    ]
    rows = list(res["summary"]["families"].items()) + [("all", res["summary"]["all"])]
    for name, b in rows:
        if name == "all":
            lines.append("-" * len(head))
        t, o = b["leg_time_s"], b["over_reference"]
        t_med = None if t["median"] is None else t["median"] * 1e3
        t_max = None if t["max"] is None else t["max"] * 1e3
        methods = ", ".join(f"{k} {v}" for k, v in sorted(b["methods"].items(), key=lambda kv: -kv[1]))
        enclosed = f"{b['enclosed_refused']}/{b['enclosed']}" if b["enclosed"] else "-"
        lines.append(
            f"{name:<14} {b['cities']:>6} {b['solved']:>6}/{b['solvable']:<6} {enclosed:>9} "
            f"{_f(t_med, '7.1f'):>7} {_f(t_max, '8.0f'):>8} "
            f"{_f(o['median'], '6.3f'):>6} {_f(o['max'], '7.3f'):>7}  {methods}"
        )
    a = res["summary"]["all"]
    rate = 100.0 * a["solved"] / a["solvable"] if a["solvable"] else 100.0
    lines.append("")
    lines.append(
        f"solved {a['solved']} of {a['solvable']} solvable cities ({rate:.1f} %), "
        f"{a['enclosed_refused']} of {a['enclosed']} enclosed balconies refused as unreachable, "
        f"{a['collisions']} routes colliding on the exact check, {a['no_reference']} legs "
        f"without a reference"
    )
    bad = [r for r in res["cities"] if not r["solved"]]
    for r in bad[:10]:
        lines.append(f"  not solved: {r['city']}: {r['outcome']}: {r.get('error', '')[:300]}")
    return "\n".join(lines)


def run(args) -> int:
    """``gcs bench cities`` of its parsed arguments (gcs/commands/bench.py)."""
    if args.count < 1:
        print(f"gcs bench cities: --count {args.count}: must be at least 1", file=sys.stderr)
        return 2
    if not (np.isfinite(args.time_limit) and args.time_limit > 0):
        print(f"gcs bench cities: --time-limit {args.time_limit}: must be a positive number", file=sys.stderr)
        return 2

    def progress(k, n, r):
        print(f"\r{k}/{n} {r['city']}: {r['outcome']}   ", end="", file=sys.stderr, flush=True)

    res = run_benchmark(
        args.count,
        args.seed,
        args.planner_seed,
        args.family,
        args.time_limit,
        progress if sys.stderr.isatty() else None,
    )
    if sys.stderr.isatty():
        print(file=sys.stderr)
    print(json.dumps(res, indent=1) if args.json else format_table(res))
    return 0
