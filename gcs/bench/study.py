"""``gcs bench planner --study``: the study's experiment as it describes it, and its flight-time metric.

The product planner (``gcs bench planner`` without ``--study``) is tuned to
plan the reference route fast and short: reach fixed at L, the straight
segment first, up to three candidate trees (one mirrored to the other side),
shortcutting, and a complete search behind the funnel. Most of that helps the
funnel and uniform sampling alike, so the product benchmark cannot show what
the funnel itself is worth. This mode runs the study's experiment instead
(:data:`STUDY_CONFIG`, the same for both samplers but the sampler):

- eq. (8) as written: l, r and alpha drawn uniformly (``funnel_density =
  "study"``), the reach growing from l_min = 0.2 L to l_max = 1.2 L;
- eq. (9): the cube's half-edge bounded by the steer step (250 m), so on a
  long leg it stays a neighbourhood of the start, not the whole city;
- one tree per leg, no straight-segment shortcut, no path shortcutting (the
  study's paths were about 1.7 x the straight line), no visibility graph or
  other rescue: a run that fails is counted as failed;
- ``--runs`` (default 10, like the study's uniform runs) seeded runs per
  sampler per leg.

Flying is the slow part (a whole unshortened route is about 10 km, 15-20
simulated minutes); ``--fly-runs N`` flies only the first N runs of each
sampler.

The fourth metric is flight time: every run whose five legs were all planned
is flown in the simulator, a ``sitl`` process started here at
``--speedup max`` (lockstep) and driven over MAVLink like ``gcs demo``: the
mission takes off from the truck, flies the planned legs S->G1..G4->G5 with a
hover and release at each balcony and returns (the return leg is planned by
the product planner, the same for every run, and not compared). Flight time
per leg is the report's (takeoff included on S->G1). The scenario's own
battery flies: an unshortened study route is longer than its range, so the
legs are packed into as few sorties as the predicted energy allows, each
starting with a product-planned leg from the truck to the sortie's first
balcony (not compared).
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from gcs.bench.study_data import LEGS, load_study_results
from gcs.planning.collision_world import CollisionWorld
from gcs.planning.funnel_rrt_star import FunnelRRTStar, PlannerConfig, PlanningError

STUDY_CONFIG = PlannerConfig(
    funnel_density="study",
    reach_min_frac=0.2,
    reach_max_frac=1.2,
    cube_half_edge_max_m=250.0,
    candidates=1,
    other_side=False,
    try_straight_first=False,
    shortcut=False,
    complete=False,
    max_attempts=6,
    time_limit_s=120.0,
)
"""The study's planner as it describes it (the sampler is set per run)."""
SAMPLERS = ("funnel", "uniform")


@dataclasses.dataclass
class _Run:
    sampler: str
    run: int
    legs: list = dataclasses.field(default_factory=list)
    """Per leg: dict of planning figures, or None when the leg failed."""
    paths: list = dataclasses.field(default_factory=list)
    flight_times_s: list | None = None
    flight_note: str | None = None
    sorties: int = 0


def plan_study_runs(scenario, runs: int, seed: int, samplers=SAMPLERS, progress=None) -> list[_Run]:
    """Plan the five legs ``runs`` times per sampler with :data:`STUDY_CONFIG`."""
    world = CollisionWorld.from_scenario(scenario, include_truck_pad=False)
    points = [tuple(scenario.truck.position_m), *(tuple(t.position_m) for t in scenario.targets[:5])]
    out = []
    for sampler in samplers:
        planner = FunnelRRTStar(world, dataclasses.replace(STUDY_CONFIG, sampler=sampler))
        for k in range(runs):
            run = _Run(sampler, k)
            for j, leg in enumerate(LEGS):
                try:
                    plan = planner.plan(points[j], points[j + 1], seed=np.random.default_rng((seed + k, j)))
                except PlanningError as e:
                    run.legs.append({"leg": leg, "failed": str(e)})
                    run.paths.append(None)
                    continue
                st = plan.stats
                run.legs.append({
                    "leg": leg, "planning_time_s": st.planning_time_s, "tree_nodes": st.tree_nodes,
                    "iterations": st.iterations, "path_length_m": st.path_length_m,
                    "straight_length_m": st.straight_length_m, "attempts": st.attempts,
                })
                run.paths.append(plan.waypoints)
            out.append(run)
            if progress is not None:
                progress(f"planned {sampler} run {k + 1}/{runs}")
    return out


@dataclasses.dataclass(frozen=True)
class _Leg:
    name: str
    start_m: tuple
    goal_m: tuple
    waypoints_m: np.ndarray


@dataclasses.dataclass(frozen=True)
class _Route:
    legs: tuple


def _sorties(scenario, legs: list[_Leg], to_target: dict, back: dict, usable_wh: float) -> list[tuple]:
    """The study legs packed into sorties the battery can fly: [(first, last, mission legs)].

    A sortie flies study legs first..last; one that does not start at the truck
    first flies there from the takeoff point (a product-planned positioning
    leg), and each ends with a product-planned return. Legs are added while the
    mission's predicted energy stays within the usable battery.
    """
    from gcs.mission.builder import build_mission

    def mission_legs(i: int, j: int) -> list[_Leg]:
        out = [] if i == 0 else [to_target[i]]
        return out + legs[i : j + 1] + [back[j + 1]]

    def energy(i: int, j: int) -> float:
        mission, preds = build_mission(scenario, _Route(tuple(mission_legs(i, j))), check_budget=False)
        return sum(p.energy_wh for p in preds)

    out, i = [], 0
    while i < len(legs):
        j = i
        while j + 1 < len(legs) and energy(i, j + 1) <= usable_wh:
            j += 1
        out.append((i, j, mission_legs(i, j)))
        i = j + 1
    return out


def fly_planned(scenario_path: Path, runs: list[_Run], out_dir: Path, seed: int, progress=None) -> None:
    """Fly every fully planned run in fresh ``sitl`` processes (lockstep, max speed-up).

    The reference city's own battery: a run's legs are packed into as few
    sorties as its predicted energy allows (:func:`_sorties`); flight time per
    study leg comes from the sortie that flew it. Fills ``flight_times_s``.
    """
    from gcs.flight.fly import GroundStation, LinkConfig, VehicleError, fly_mission
    from gcs.flight.sitl_launcher import SitlError, SitlLauncher
    from gcs.logs.report import FlightRecorder, build_report
    from gcs.mission.builder import build_mission, usable_energy_wh
    from protocol.obstacles import ObstacleSet
    from protocol.scenario import load_scenario

    out_dir.mkdir(parents=True, exist_ok=True)
    scenario = load_scenario(scenario_path)
    world = CollisionWorld.from_scenario(scenario)
    lim = scenario.limits
    truck = tuple(float(v) for v in scenario.truck.position_m)
    takeoff = (truck[0], truck[1], truck[2] + lim.takeoff_altitude_m)
    targets = [tuple(float(v) for v in t.position_m) for t in scenario.targets[:5]]
    names = ["S", *(t.name for t in scenario.targets[:5])]
    product = FunnelRRTStar(world)  # positioning and return legs: the same for every run
    to_target = {i: _Leg(f"S->{names[i]}", takeoff, targets[i - 1],
                         product.plan(takeoff, targets[i - 1], seed=seed).waypoints) for i in range(1, 5)}
    back = {i: _Leg(f"{names[i]}->S", targets[i - 1], takeoff,
                    product.plan(targets[i - 1], takeoff, seed=seed).waypoints) for i in range(1, 6)}
    obstacles = ObstacleSet(scenario.obstacles)
    usable = usable_energy_wh(scenario)
    for run in runs:
        if any(p is None for p in run.paths):
            run.flight_note = "not flown: a leg failed to plan"
            continue
        legs = []
        for j, p in enumerate(run.paths):
            wp = np.array(p, dtype=float)
            start = tuple(wp[0])
            if j == 0:  # the study's leg starts on the pad; the mission climbs to the takeoff point first
                wp[0] = takeoff
                start = takeoff
            legs.append(_Leg(f"{names[j]}->{names[j + 1]}", start, tuple(wp[-1]), wp))
        times: list[float | None] = [None] * len(legs)
        notes = []
        sorties = _sorties(scenario, legs, to_target, back, usable)
        for k, (first, last, mission_legs) in enumerate(sorties):
            mission, preds = build_mission(scenario, _Route(tuple(mission_legs)), check_budget=False)
            need = sum(p.energy_wh for p in preds)
            if need > usable:  # one study leg alone is beyond the pack: the failsafe cuts it short
                span = f"{legs[first].name}..{legs[last].name}"
                notes.append(f"sortie {k + 1} ({span}) predicts {need:.1f} Wh, over the usable "
                             f"{usable:.1f} Wh: flown until the battery failsafe")
            log = out_dir / f"sitl_{run.sampler}_{run.run}_{k}.log"
            sitl = SitlLauncher(scenario_path, log, speedup="max", seed=seed + run.run, start_timeout_s=300.0)
            try:
                port = sitl.start()
            except SitlError as e:  # a busy machine: note it, keep the other runs
                notes.append(f"sortie {k + 1}: {e}")
                times[first : last + 1] = [None] * (last + 1 - first)
                continue
            try:
                rec = FlightRecorder(origin=scenario.home)
                with GroundStation(LinkConfig(f"udpout:127.0.0.1:{port}", heartbeat_timeout_s=30.0)) as gs:
                    gs.wait_vehicle()
                    ready = time.monotonic() + 180.0  # a cold sitl compiles its kernels before it streams
                    while rec.position_m is None and time.monotonic() < ready:
                        gs.pump(rec, 0.2)
                    try:
                        outcome = fly_mission(gs, mission, rec, flight_timeout_s=1800.0)
                        if outcome.message:
                            notes.append(outcome.message)
                    except VehicleError as e:
                        notes.append(f"flight failed: {e}")
                    finally:
                        gs.finish(rec)
                report = build_report(rec, mission, obstacles, lim)
                offset = 0 if first == 0 else 1
                for j in range(first, last + 1):
                    times[j] = report.legs[offset + j - first].flown_time_s
                if report.collisions:
                    notes.append(f"{report.collisions} collisions: {'; '.join(report.collision_notes)}")
                    times[first : last + 1] = [None] * (last + 1 - first)
            finally:
                sitl.stop()
        run.flight_times_s = times if all(t is not None for t in times) else None
        run.flight_note = "; ".join(notes) or None
        run.sorties = len(sorties)
        if progress is not None:
            note = run.flight_note or "ok"
            progress(f"flew {run.sampler} run {run.run + 1} in {len(sorties)} sorties: {note}")


def _med(xs) -> float | None:
    xs = [x for x in xs if x is not None]
    return float(statistics.median(xs)) if xs else None


def summarise(runs: list[_Run], samplers=SAMPLERS) -> dict:
    study = load_study_results()
    out: dict = {"config": {k: v for k, v in dataclasses.asdict(STUDY_CONFIG).items() if k != "sampler"},
                 "samplers": {}, "verdict": []}
    for sampler in samplers:
        rs = [r for r in runs if r.sampler == sampler]
        legs = {}
        for j, leg in enumerate(LEGS):
            ok = [r.legs[j] for r in rs if "failed" not in r.legs[j]]
            flown = [r.flight_times_s[j] for r in rs if r.flight_times_s is not None]
            sr = study[sampler][leg]
            legs[leg] = {
                "runs": len(rs),
                "planned": len(ok),
                "planning_time_s_median": _med(d["planning_time_s"] for d in ok),
                "tree_nodes_median": _med(d["tree_nodes"] for d in ok),
                "iterations_median": _med(d["iterations"] for d in ok),
                "path_length_m_median": _med(d["path_length_m"] for d in ok),
                "length_over_straight": _med(d["path_length_m"] / d["straight_length_m"] for d in ok),
                "flight_time_s_median": _med(flown),
                "flown": len(flown),
                "study": {
                    "runs": len(sr),
                    "planning_time_s_mean": statistics.fmean(r["planning_time_s"] for r in sr),
                    "planning_time_s_median": statistics.median(r["planning_time_s"] for r in sr),
                    "tree_nodes_mean": statistics.fmean(r["tree_nodes"] for r in sr),
                    "iterations_mean": statistics.fmean(r["iterations"] for r in sr),
                },
            }
        runs_out = [
            {"run": r.run, "legs": r.legs, "flight_times_s": r.flight_times_s, "flight_note": r.flight_note,
             "sorties": r.sorties}
            for r in rs
        ]
        out["samplers"][sampler] = {"legs": legs, "runs": runs_out}
    if set(SAMPLERS) <= set(samplers):
        out["verdict"] = verdict(out["samplers"]["funnel"]["legs"], out["samplers"]["uniform"]["legs"])
    return out


METRICS = (
    ("planning_time_s_median", "planning time"),
    ("iterations_median", "iterations"),
    ("tree_nodes_median", "tree nodes"),
    ("path_length_m_median", "path length"),
    ("flight_time_s_median", "flight time"),
)


def verdict(funnel: dict, uniform: dict) -> list[str]:
    """Plain sentences: on which legs and metrics the funnel beats uniform sampling (medians; lower wins)."""
    lines = []
    for key, label in METRICS:
        wins, losses, ties = [], [], []
        for leg in LEGS:
            f, u = funnel[leg][key], uniform[leg][key]
            if f is None or u is None:
                continue
            ratio = f / u if u else 1.0
            (wins if ratio < 0.95 else losses if ratio > 1.05 else ties).append(f"{leg} {ratio:.2f}x")
        parts = []
        if wins:
            parts.append("funnel wins on " + ", ".join(wins))
        if losses:
            parts.append("funnel loses on " + ", ".join(losses))
        if ties:
            parts.append("within 5 % on " + ", ".join(ties))
        lines.append(f"{label} (funnel / uniform): " + ("; ".join(parts) if parts else "not measured"))
    return lines


def _f(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def format_table(res: dict) -> str:
    lines = [
        f"study mode: {res['runs']} runs per sampler from seed {res['seed']}, the study's planner as it "
        "describes it (eq. (8) l, r, alpha uniform, reach from 0.2 L; eq. (9) cube half-edge <= 250 m; one "
        "tree; no straight segment, shortcutting or rescue); flight time from the sitl (lockstep, max).",
        "ours: medians over successful runs; study: means of its runs (its machine, Python).",
    ]
    for sampler, data in res["samplers"].items():
        head = (f"{'leg':<7} {'ok':>5} {'time ms':>8} {'study ms':>9} {'iter':>6} {'study':>7} {'nodes':>6} "
                f"{'study':>6} {'len m':>7} {'/line':>6} {'flight s':>8} {'flown':>5}")
        lines += ["", f"[{sampler}]", head, "-" * len(head)]
        for leg, d in data["legs"].items():
            s = d["study"]
            t = d["planning_time_s_median"]
            lines.append(
                f"{leg:<7} {d['planned']:>2}/{d['runs']:<2} {_f(t and t * 1e3, '8.1f'):>8} "
                f"{s['planning_time_s_mean'] * 1e3:9.1f} {_f(d['iterations_median'], '6.0f'):>6} "
                f"{s['iterations_mean']:7.1f} {_f(d['tree_nodes_median'], '6.0f'):>6} "
                f"{s['tree_nodes_mean']:6.1f} "
                f"{_f(d['path_length_m_median'], '7.1f'):>7} {_f(d['length_over_straight'], '6.2f'):>6} "
                f"{_f(d['flight_time_s_median'], '8.1f'):>8} {d['flown']:>5}"
            )
    if res.get("verdict"):
        lines += ["", "where the funnel wins and where it does not (medians, < 0.95x a win, > 1.05x a loss):"]
        lines += [f"  {v}" for v in res["verdict"]]
    if res.get("flight_skipped"):
        lines.append("flight time: not measured (--no-fly)")
    elif res.get("fly_runs", res["runs"]) < res["runs"]:
        lines.append(f"flight time: the first {res['fly_runs']} of {res['runs']} runs per sampler flown "
                     "(--fly-runs)")
    return "\n".join(lines)


def write_plot(res: dict, path: str) -> None:
    """Fig. 4 beside ours: planning time, iterations, nodes (study and ours), flight time (ours)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("planning_time_s", "planning time (s)"), ("iterations", "iterations"),
              ("tree_nodes", "tree nodes"), ("flight_time_s", "flight time (s), sitl"))
    fig, axes = plt.subplots(1, 4, figsize=(19, 4.6))
    x = np.arange(len(LEGS))
    for ax, (key, label) in zip(axes, panels, strict=True):
        series = []
        for sampler, data in res["samplers"].items():
            series.append((f"ours {sampler} (median)", [data["legs"][leg][f"{key}_median"] for leg in LEGS]))
            if key != "flight_time_s":
                series.append((f"study {sampler} (mean)",
                               [data["legs"][leg]["study"][f"{key}_mean"] for leg in LEGS]))
        width = 0.8 / max(1, len(series))
        for n, (name, vals) in enumerate(series):
            vals = [np.nan if v is None else v for v in vals]
            ax.bar(x + (n - (len(series) - 1) / 2) * width, vals, width, label=name)
        if key != "flight_time_s":
            ax.set_yscale("log")
        ax.set_xticks(x, LEGS)
        ax.set_title(label)
        ax.legend(fontsize=7)
    fig.suptitle(f"study mode: the study's planner, {res['runs']} runs per sampler, beside its Fig. 4")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_study(scenario_path: str, runs: int, seed: int, samplers, fly_runs: int, out_dir: Path,
              progress=None) -> dict:
    """Plan ``runs`` runs per sampler and fly the first ``fly_runs`` of each; JSON-ready results."""
    from protocol.scenario import load_scenario

    scenario = load_scenario(scenario_path)
    if len(scenario.targets) < len(LEGS):
        raise PlanningError(f"{scenario_path}: needs {len(LEGS)} targets for the study's legs")
    t0 = time.perf_counter()
    planned = plan_study_runs(scenario, runs, seed, samplers, progress)
    if fly_runs > 0:
        fly_planned(Path(scenario_path), [r for r in planned if r.run < fly_runs], out_dir, seed, progress)
    res = summarise(planned, samplers)
    res.update(scenario=str(scenario_path), runs=runs, seed=seed, flight_skipped=fly_runs == 0,
               fly_runs=min(fly_runs, runs), wall_time_s=time.perf_counter() - t0)
    return res


def progress_to_stderr(text: str) -> None:
    print(text, file=sys.stderr, flush=True)
