"""``gcs bench planner``: the study's Fig. 4 table for our planner, beside the study's numbers.

Runs the study's five legs (truck -> G1, G1 -> G2, ..., G4 -> G5, measured
from the truck position like the study) ``--runs`` times with the funnel and
with uniform sampling, each run seeded, and prints per leg the median
planning time, tree nodes and iterations, path length against the straight
line and against the best path known (:data:`BEST_KNOWN_M`, from the study data), next to
the study's own per-run results (``gcs/bench/study_results.csv``).

The legs use the scenario's safety margin (reported in the output). The truck
pad is left out of the obstacles here: the study's start is the pad top and
its legs begin there, with nothing under them. ``gcs plan`` flies the real
route (takeoff point, balcony approaches, the pad as an obstacle).

This runs the product planner (``PlannerConfig()``: reach fixed at L, the
straight segment first, candidate trees, shortcutting), which is what plans
best, and most of whose tuning helps both samplers alike, so funnel and
uniform come out close here. ``--study`` reruns the study's experiment with
the study's own planner as its published code runs it (a port,
:mod:`gcs.bench.study_rrt`), with flight time flown in a sitl as the fourth
metric (:mod:`gcs.bench.study`).

Timings are wall time on one core (the planner is single-threaded); the
machine is shared, so compare medians of several invocations.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from gcs.bench.study_data import BEST_KNOWN_M, LEGS, STUDY_RESULTS_CSV, load_study_results

__all__ = ["BEST_KNOWN_M", "LEGS", "STUDY_RESULTS_CSV", "load_study_results", "run_benchmark"]

DEFAULT_SCENARIO = Path(__file__).resolve().parents[2] / "missions" / "manhattan.toml"
SAMPLERS = ("funnel", "uniform")


def _median(xs) -> float:
    return float(statistics.median(xs))


def _mean(xs) -> float:
    return float(statistics.fmean(xs))


def run_benchmark(
    scenario_path: str, runs: int, seed: int, samplers: tuple[str, ...], time_limit_s: float | None = 30.0
) -> dict:
    """Plan the study's legs ``runs`` times per sampler; returns the JSON-ready results."""
    from gcs.planning.collision_world import CollisionWorld
    from gcs.planning.funnel_rrt_star import FunnelRRTStar, PlannerConfig, PlanningError
    from protocol.scenario import load_scenario

    scenario = load_scenario(scenario_path)
    if len(scenario.targets) < len(LEGS):
        raise PlanningError(f"{scenario_path}: needs {len(LEGS)} targets for the study's legs")
    world = CollisionWorld.from_scenario(scenario, include_truck_pad=False)
    points = [tuple(scenario.truck.position_m), *(tuple(t.position_m) for t in scenario.targets[:5])]
    study = load_study_results()
    result: dict = {
        "scenario": str(scenario_path),
        "safety_margin_m": scenario.limits.safety_margin_m,
        "vehicle_radius_m": scenario.limits.vehicle_radius_m,
        "clearance_radius_m": world.radius_m,
        "runs": runs,
        "seed": seed,
        "samplers": {},
    }
    for sampler in samplers:
        planner = FunnelRRTStar(world, PlannerConfig(sampler=sampler, time_limit_s=time_limit_s))
        per_leg: dict[str, list] = {leg: [] for leg in LEGS}
        totals = []
        for k in range(runs):
            total = 0.0
            for j, leg in enumerate(LEGS):
                plan = planner.plan(points[j], points[j + 1], seed=np.random.default_rng((seed + k, j)))
                per_leg[leg].append(plan.stats)
                total += plan.stats.planning_time_s
            totals.append(total)
        cpu_totals = [sum(per_leg[leg][k].planning_cpu_s for leg in LEGS) for k in range(runs)]
        legs_out = {}
        for leg in LEGS:
            st = per_leg[leg]
            ours = {
                "planning_time_s_median": _median(s.planning_time_s for s in st),
                "planning_time_s_mean": _mean(s.planning_time_s for s in st),
                "planning_cpu_s_median": _median(s.planning_cpu_s for s in st),
                "segment_queries_median": _median(s.segment_queries for s in st),
                "tree_nodes_median": _median(s.tree_nodes for s in st),
                "iterations_median": _median(s.iterations for s in st),
                "path_length_m_median": _median(s.path_length_m for s in st),
                "path_length_m_max": max(s.path_length_m for s in st),
                "straight_length_m": st[0].straight_length_m,
                "best_known_m": BEST_KNOWN_M[leg],
                "min_clearance_m": min(s.min_clearance_m for s in st),
                "attempts_max": max(s.attempts for s in st),
                "candidates_mean": _mean(s.candidates for s in st),
            }
            ours["length_over_straight"] = ours["path_length_m_median"] / ours["straight_length_m"]
            ours["length_over_best"] = ours["path_length_m_median"] / BEST_KNOWN_M[leg]
            sr = study[sampler][leg]
            ours["study"] = {
                "runs": len(sr),
                "planning_time_s_mean": _mean(r["planning_time_s"] for r in sr),
                "planning_time_s_median": _median(r["planning_time_s"] for r in sr),
                "tree_nodes_mean": _mean(r["tree_nodes"] for r in sr),
                "iterations_mean": _mean(r["iterations"] for r in sr),
            }
            ours["runs"] = [asdict(s) for s in st]
            legs_out[leg] = ours
        study_totals = [
            sum(study[sampler][leg][i]["planning_time_s"] for leg in LEGS)
            for i in range(len(study[sampler]["S->G1"]))
        ]
        result["samplers"][sampler] = {
            "legs": legs_out,
            "total_planning_time_s_median": _median(totals),
            "total_planning_time_s_mean": _mean(totals),
            "total_planning_cpu_s_median": _median(cpu_totals),
            "study_total_planning_time_s_median": _median(study_totals),
            "study_total_planning_time_s_mean": _mean(study_totals),
            "total_path_length_m_median": sum(legs_out[leg]["path_length_m_median"] for leg in LEGS),
        }
    if set(SAMPLERS) <= set(samplers):
        f, u = result["samplers"]["funnel"]["legs"], result["samplers"]["uniform"]["legs"]
        result["funnel_over_uniform"] = {
            leg: {
                "planning_time": f[leg]["planning_time_s_median"] / u[leg]["planning_time_s_median"],
                "path_length": f[leg]["path_length_m_median"] / u[leg]["path_length_m_median"],
            }
            for leg in LEGS
        }
    return result


def format_table(res: dict) -> str:
    lines = [
        f"planner benchmark: {res['scenario']}, {res['runs']} runs per sampler from seed {res['seed']}, "
        f"safety margin {res['safety_margin_m']:g} m (clearance radius {res['clearance_radius_m']:g} m)",
        "ours: medians (time = wall, cpu = this process's CPU time); study: means of its runs (its "
        "machine). /best: median path vs the best known path (no margin).",
    ]
    for sampler, data in res["samplers"].items():
        head = (
            f"{'leg':<7} {'time ms':>8} {'cpu ms':>7} {'study ms':>9} {'nodes':>6} {'study':>6} {'iter':>6} "
            f"{'study':>6} {'queries':>7} {'len m':>7} {'/line':>6} {'/best':>6} {'max/best':>8}"
        )
        lines += ["", f"[{sampler}]", head, "-" * len(head)]
        for leg, d in data["legs"].items():
            s = d["study"]
            lines.append(
                f"{leg:<7} {d['planning_time_s_median'] * 1e3:8.1f} {d['planning_cpu_s_median'] * 1e3:7.1f} "
                f"{s['planning_time_s_mean'] * 1e3:9.1f} "
                f"{d['tree_nodes_median']:6.0f} {s['tree_nodes_mean']:6.1f} {d['iterations_median']:6.0f} "
                f"{s['iterations_mean']:6.1f} {d['segment_queries_median']:7.0f} "
                f"{d['path_length_m_median']:7.1f} "
                f"{d['length_over_straight']:6.3f} {d['length_over_best']:6.3f} "
                f"{d['path_length_m_max'] / d['best_known_m']:8.3f}"
            )
        lines.append("-" * len(head))
        lines.append(
            f"route: median {data['total_planning_time_s_median'] * 1e3:.1f} ms wall "
            f"(mean {data['total_planning_time_s_mean'] * 1e3:.1f}, cpu median "
            f"{data['total_planning_cpu_s_median'] * 1e3:.1f}); study median "
            f"{data['study_total_planning_time_s_median'] * 1e3:.0f} ms "
            f"(mean {data['study_total_planning_time_s_mean'] * 1e3:.0f}); path "
            f"{data['total_path_length_m_median']:.0f} m vs best known {sum(BEST_KNOWN_M.values()):.0f} m"
        )
    if "funnel_over_uniform" in res:
        lines += [
            "",
            "funnel / uniform (medians): "
            + ", ".join(
                f"{leg} time {r['planning_time']:.2f} length {r['path_length']:.2f}"
                for leg, r in res["funnel_over_uniform"].items()
            ),
        ]
    return "\n".join(lines)


def write_plot(res: dict, path: str) -> None:
    """Fig. 4 style bars: planning time, tree nodes, iterations per leg; ours and the study's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = (
        ("planning_time_s", "planning time (s)"),
        ("tree_nodes", "tree nodes"),
        ("iterations", "iterations"),
    )
    fig, axes = plt.subplots(1, 4, figsize=(18, 4.5))
    x = np.arange(len(LEGS))
    series = []
    for sampler, data in res["samplers"].items():
        series.append((f"ours {sampler} (median)", data["legs"], "median"))
        series.append((f"study {sampler} (mean)", data["legs"], "study"))
    width = 0.8 / max(1, len(series))
    for ax, (key, label) in zip(axes, metrics, strict=False):
        for n, (name, legs, kind) in enumerate(series):
            if kind == "median":
                vals = [legs[leg][f"{key}_median"] for leg in LEGS]
            else:
                vals = [legs[leg]["study"][f"{key}_mean"] for leg in LEGS]
            ax.bar(x + (n - (len(series) - 1) / 2) * width, vals, width, label=name)
        ax.set_yscale("log")
        ax.set_xticks(x, LEGS)
        ax.set_title(label)
    ax = axes[3]
    for n, (sampler, data) in enumerate(res["samplers"].items()):
        vals = [data["legs"][leg]["length_over_best"] for leg in LEGS]
        ax.bar(x + (n - 0.5) * 0.4, vals, 0.4, label=f"ours {sampler}")
    ax.axhline(1.1, color="k", linestyle="--", linewidth=1, label="best known + 10 %")
    ax.set_ylim(0.9, max(1.5, ax.get_ylim()[1]))
    ax.set_xticks(x, LEGS)
    ax.set_title("path length / best known (median)")
    axes[0].legend(fontsize=7)
    ax.legend(fontsize=7)
    fig.suptitle(f"planner benchmark, safety margin {res['safety_margin_m']:g} m, {res['runs']} runs")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(args) -> int:
    """``gcs bench planner`` of its parsed arguments (gcs/commands/bench.py)."""
    if args.runs is None:
        args.runs = 10 if args.study else 20
    if args.runs < 1:
        print(f"gcs bench planner: --runs {args.runs}: must be at least 1", file=sys.stderr)
        return 2
    if not (math.isfinite(args.time_limit) and args.time_limit > 0):
        print(f"gcs bench planner: --time-limit {args.time_limit}: must be a positive number",
              file=sys.stderr)
        return 2
    # The planner (numba, FCL) is imported when a benchmark runs, not when the gcs command
    # line is built: `gcs demo` starts its sitl that much sooner.
    from gcs.planning.funnel_rrt_star import PlanningError

    samplers = SAMPLERS if args.sampler == "both" else (args.sampler,)
    if args.fly_runs is not None and args.fly_runs < 0:
        print(f"gcs bench planner: --fly-runs {args.fly_runs}: must be 0 or more", file=sys.stderr)
        return 2
    if args.study:
        return _run_study(args, samplers)
    try:
        res = run_benchmark(args.scenario, args.runs, args.seed, samplers, args.time_limit)
    except (PlanningError, ValueError, OSError) as e:
        print(f"gcs bench planner: {e}", file=sys.stderr)
        return 1
    if args.plot:
        write_plot(res, args.plot)
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        print(format_table(res))
        if args.plot:
            print(f"plot: {args.plot}")
    return 0


def _run_study(args, samplers: tuple[str, ...]) -> int:
    from gcs.bench import study as bench_study
    from gcs.planning.funnel_rrt_star import PlanningError

    try:
        fly_runs = 0 if args.no_fly else (args.runs if args.fly_runs is None else args.fly_runs)
        res = bench_study.run_study(args.scenario, args.runs, args.seed, samplers, fly_runs,
                                    Path(args.out), bench_study.progress_to_stderr,
                                    study_code=args.study_code)
        if not args.no_product:  # the product planner on the same legs, for the comparison
            bench_study.progress_to_stderr("planning the legs with the product planner")
            product = run_benchmark(args.scenario, args.runs, args.seed, ("funnel",), args.time_limit)
            res["product"] = bench_study.product_summary(product)
    except (PlanningError, ValueError, OSError, RuntimeError) as e:
        print(f"gcs bench planner --study: {e}", file=sys.stderr)
        return 1
    if args.plot:
        bench_study.write_plot(res, args.plot)
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        print(bench_study.format_table(res))
        if args.plot:
            print(f"plot: {args.plot}")
    return 0
