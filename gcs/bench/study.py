"""``gcs bench planner --study``: the study's Fig. 4 experiment rerun as its code ran it, and flight time.

The planner here is the study's own (:mod:`gcs.bench.study_rrt`, a port of its
published code that grows the same tree as that code for the same seed), on
the boxes as its code used them (as given: 44 of the 68 float above the
ground; no clearance), in its 1:100 model units (x100 for metres), with both
of its samplers: its funnel and uniform sampling in the cube [-15, 15]^3.
``--runs`` seeded runs per sampler (run k: ``random.Random(seed + k)``, one
planner object for the five legs, as the study's one object per run).

Printed per leg beside the study's means (``gcs/bench/study_results.csv``):
planning time (ours, the study's, and the study's divided by the measured
machine factor, :mod:`gcs.bench.study_code_timing`), iterations, tree nodes,
path length, success rate, retries; where the study's code differs from its
text, the difference (:data:`gcs.bench.study_rrt.CODE_VS_TEXT`). The product
planner (``PlannerConfig()``, funnel; buildings solid to the ground and the
scenario's safety margin, so a harder problem) is run on the same legs for
comparison; it is not changed here.

The fourth metric is flight time: every run whose five legs were all planned
is flown in the simulator (a leg's flight time counts where its sortie
completed it without a collision), a ``sitl`` process started here at
``--speedup max`` (lockstep) and driven over MAVLink like ``gcs demo``: the
mission takes off from the truck, flies the planned legs S->G1..G4->G5 with a
hover and release at each balcony and returns (the return leg is planned by
the product planner, the same for every run, and not compared). Flight time
per leg is the report's (takeoff included on S->G1). The scenario's own
battery flies: an unshortened study route is longer than its range, so the
legs are packed into as few sorties as the predicted energy allows, each
starting with a product-planned leg from the truck to the sortie's first
balcony (not compared). The sitl's city has its buildings solid to the ground;
a study path that passes under a floating box or grazes a wall is reported
as a collision and its flight time is not counted. ``--fly-runs N`` flies
only the first N runs of each sampler; ``--no-fly`` none.
"""

from __future__ import annotations

import dataclasses
import math
import random
import statistics
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from gcs.bench.study_code_timing import MACHINE_FACTOR, measure_machine_factor
from gcs.bench.study_data import LEGS, load_study_results
from gcs.bench.study_rrt import (
    CODE_VS_TEXT,
    StudyRRTConfig,
    StudyRRTStar,
    funnel_axis_error_deg,
    path_length_u,
)
from gcs.planning.collision_world import CollisionWorld
from gcs.planning.funnel_rrt_star import FunnelRRTStar, PlanningError

SAMPLERS = ("funnel", "uniform")
TARGET_FACTOR = 3.0
"""Iterations and nodes per leg should be within this factor of the study's means."""


STUDY_POINTS_M = ((277.5, -550.0, 52.502), (275.0, -262.5, 362.5), (60.0, -257.5, 400.0),
                  (752.5, 927.5, 40.0), (-882.5, -900.0, 40.0), (-752.5, 1075.0, 395.0))
"""The study's start (the truck's pad top) and targets G1..G5 (its pose.csv, targets.csv x 100)."""


@dataclasses.dataclass(frozen=True)
class StudyCity:
    """The study's planning problem from a scenario: boxes as given, in model units."""

    boxes_u: np.ndarray
    """(n, 6): min_x, min_y, min_z, len_x, len_y, len_z."""
    points_u: tuple
    """The truck (pad top) and the five targets."""
    scale_m: float
    floating: int
    """Boxes whose bottom is above the ground (the study's code plans under them)."""
    is_study_city: bool
    """The study's 68 boxes, start and targets (its figures compare only here)."""


def load_study_city(scenario_path: str | Path, scale_m: float = 100.0) -> StudyCity:
    """The scenario's boxes as given (``extend_to_ground`` off), truck and targets, in model units."""
    from protocol.scenario import Box, ScenarioError, scenario_from_dict

    path = Path(scenario_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ScenarioError(f"{path}: cannot read: {e}") from None
    if isinstance(data.get("city"), dict):
        data["city"] = {**data["city"], "extend_to_ground": False}
    scenario = scenario_from_dict(data, src=str(path), base_dir=path.parent)
    if len(scenario.targets) < len(LEGS):
        raise PlanningError(f"{path}: needs {len(LEGS)} targets for the study's legs")
    other = [type(o).__name__ for o in scenario.obstacles if not isinstance(o, Box)]
    if other:
        raise PlanningError(f"{path}: the study's planner knows axis-aligned boxes only, not {other[0]}")
    boxes = np.array([[*o.min_m, *o.size_m] for o in scenario.obstacles], dtype=float).reshape(-1, 6)
    points = [tuple(scenario.truck.position_m), *(tuple(t.position_m) for t in scenario.targets[:5])]
    pts = np.asarray(points, dtype=float)
    is_study = len(boxes) == 68 and bool(np.allclose(pts, STUDY_POINTS_M, atol=0.05))
    return StudyCity(boxes / scale_m, tuple(tuple(float(v) / scale_m for v in p) for p in points), scale_m,
                     int((boxes[:, 2] > 1e-6).sum()), is_study)


@dataclasses.dataclass
class _Run:
    sampler: str
    run: int
    legs: list = dataclasses.field(default_factory=list)
    """Per leg: dict of planning figures, or with "failed" when the leg failed."""
    paths: list = dataclasses.field(default_factory=list)
    flight_times_s: list | None = None
    flight_note: str | None = None
    sorties: int = 0
    leg_flight_notes: list | None = None
    """Per leg: why it has no flight time (None: flown, or not flown at all)."""


def plan_study_runs(city: StudyCity, runs: int, seed: int, samplers=SAMPLERS,
                    config: StudyRRTConfig | None = None, progress=None) -> list[_Run]:
    """The five legs ``runs`` times per sampler with the study's planner (paths in metres)."""
    config = config or StudyRRTConfig()
    out = []
    pts = city.points_u
    for sampler in samplers:
        for k in range(runs):
            planner = StudyRRTStar(city.boxes_u, sampler == "funnel", random.Random(seed + k), config)
            run = _Run(sampler, k)
            for j, leg in enumerate(LEGS):
                res = planner.plan_leg(pts[j], pts[j + 1])
                straight = math.dist(pts[j], pts[j + 1]) * city.scale_m
                if res.path_u is None:
                    run.legs.append({"leg": leg, "failed": f"no path in {res.attempts} attempts "
                                     f"({res.total_iterations} iterations)", "attempts": res.attempts})
                    run.paths.append(None)
                    continue
                run.legs.append({
                    "leg": leg, "planning_time_s": res.planning_time_s, "planning_cpu_s": res.planning_cpu_s,
                    "tree_nodes": res.tree_nodes,
                    "iterations": res.iterations, "path_length_m": path_length_u(res.path_u) * city.scale_m,
                    "straight_length_m": straight, "attempts": res.attempts,
                    "total_iterations": res.total_iterations, "total_time_s": res.total_time_s,
                })
                run.paths.append(np.asarray(res.path_u) * city.scale_m)
            out.append(run)
            if progress is not None:
                progress(f"planned {sampler} run {k + 1}/{runs}")
    return out


def product_summary(bench: dict) -> dict:
    """The product planner's figures from ``gcs bench planner``'s results (funnel): per-leg medians."""
    keys = ("planning_time_s_median", "planning_cpu_s_median", "iterations_median", "tree_nodes_median",
            "path_length_m_median", "length_over_straight")
    legs = bench["samplers"]["funnel"]["legs"]
    return {"runs": bench["runs"], "safety_margin_m": bench["safety_margin_m"],
            "legs": {leg: {k: legs[leg][k] for k in keys} for leg in LEGS}}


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
        why: list[str | None] = [None] * len(legs)
        notes = []
        sorties = _sorties(scenario, legs, to_target, back, usable)
        for k, (first, last, mission_legs) in enumerate(sorties):
            mission, preds = build_mission(scenario, _Route(tuple(mission_legs)), check_budget=False)
            need = sum(p.energy_wh for p in preds)
            over = need > usable
            if over:  # one study leg alone is beyond the pack: the failsafe cuts it short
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
                why[first : last + 1] = ["sitl did not start"] * (last + 1 - first)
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
                        why[first : last + 1] = ["flight failed"] * (last + 1 - first)
                    finally:
                        gs.finish(rec)
                report = build_report(rec, mission, obstacles, lim)
                offset = 0 if first == 0 else 1
                for j in range(first, last + 1):
                    times[j] = report.legs[offset + j - first].flown_time_s
                    if times[j] is None and why[j] is None:
                        why[j] = "over the pack (not completed)" if over else "not completed"
                if report.collisions:
                    notes.append(f"{report.collisions} collisions: {'; '.join(report.collision_notes)}")
                    times[first : last + 1] = [None] * (last + 1 - first)
                    why[first : last + 1] = ["collision"] * (last + 1 - first)
            finally:
                sitl.stop()
        # Per leg: a leg counts where its sortie completed it without a collision.
        run.flight_times_s = times if any(t is not None for t in times) else None
        run.flight_note = "; ".join(notes) or None
        run.leg_flight_notes = [None if t is not None else w for t, w in zip(times, why, strict=True)]
        run.sorties = len(sorties)
        if progress is not None:
            note = run.flight_note or "ok"
            progress(f"flew {run.sampler} run {run.run + 1} in {len(sorties)} sorties: {note}")


def _mean(xs) -> float | None:
    xs = [x for x in xs if x is not None]
    return float(statistics.fmean(xs)) if xs else None


def _med(xs) -> float | None:
    xs = [x for x in xs if x is not None]
    return float(statistics.median(xs)) if xs else None


def _ratio(a, b) -> float | None:
    return None if a is None or not b else a / b


def summarise(runs: list[_Run], samplers=SAMPLERS, factor: float = MACHINE_FACTOR,
              study_city: bool = True) -> dict:
    """Per sampler and leg: our means and medians beside the study's means; targets; verdict."""
    study = load_study_results()
    out: dict = {"samplers": {}, "verdict": [], "targets": {}}
    for sampler in samplers:
        rs = [r for r in runs if r.sampler == sampler]
        legs = {}
        for j, leg in enumerate(LEGS):
            ok = [r.legs[j] for r in rs if "failed" not in r.legs[j]]
            flown = [r.flight_times_s[j] for r in rs
                     if r.flight_times_s is not None and r.flight_times_s[j] is not None]
            sr = study[sampler][leg]
            d = {"runs": len(rs), "planned": len(ok),
                 "retried": sum(1 for r in rs if r.legs[j].get("attempts", 1) > 1),
                 "attempts_max": max((r.legs[j].get("attempts", 1) for r in rs), default=0)}
            for key in ("planning_time_s", "planning_cpu_s", "tree_nodes", "iterations", "path_length_m",
                        "total_iterations"):
                d[f"{key}_mean"] = _mean(x[key] for x in ok)
                d[f"{key}_median"] = _med(x[key] for x in ok)
            d["straight_length_m"] = ok[0]["straight_length_m"] if ok else None
            d["length_over_straight"] = _mean(x["path_length_m"] / x["straight_length_m"] for x in ok)
            d["flight_time_s_mean"] = _mean(flown)
            d["flight_time_s_median"] = _med(flown)
            d["flown"] = len(flown)
            reasons: dict[str, int] = {}
            for r in rs:
                w = r.leg_flight_notes[j] if r.leg_flight_notes else None
                if w is not None:
                    reasons[w] = reasons.get(w, 0) + 1
            d["not_flown"] = reasons
            s = {"runs": len(sr),
                 "planning_time_s_mean": statistics.fmean(r["planning_time_s"] for r in sr),
                 "tree_nodes_mean": statistics.fmean(r["tree_nodes"] for r in sr),
                 "iterations_mean": statistics.fmean(r["iterations"] for r in sr)}
            s["planning_time_s_mean_here"] = s["planning_time_s_mean"] / factor
            d["study"] = s
            d["iterations_over_study"] = _ratio(d["iterations_mean"], s["iterations_mean"])
            d["tree_nodes_over_study"] = _ratio(d["tree_nodes_mean"], s["tree_nodes_mean"])
            d["within_target"] = all(
                x is not None and 1 / TARGET_FACTOR <= x <= TARGET_FACTOR
                for x in (d["iterations_over_study"], d["tree_nodes_over_study"]))
            legs[leg] = d
        runs_out = [{"run": r.run, "legs": r.legs, "flight_times_s": r.flight_times_s,
                     "flight_note": r.flight_note, "leg_flight_notes": r.leg_flight_notes,
                     "sorties": r.sorties} for r in rs]
        out["samplers"][sampler] = {"legs": legs, "runs": runs_out}
        out["targets"][sampler] = {
            "legs_within_factor": sum(1 for d in legs.values() if d["within_target"]),
            "all_solved": all(d["planned"] == d["runs"] for d in legs.values()),
            "outside": [_outside_reason(leg, d, study_city) for leg, d in legs.items()
                        if not d["within_target"]],
        }
    if set(SAMPLERS) <= set(samplers):
        out["verdict"] = verdict(out["samplers"]["funnel"]["legs"], out["samplers"]["uniform"]["legs"])
    return out


def _outside_reason(leg: str, d: dict, study_city: bool) -> str:
    if not study_city:
        return f"{leg}: not the study's city (its figures are for its Manhattan legs)"
    parts, medians_within = [], True
    for key, label in (("iterations", "iterations"), ("tree_nodes", "nodes")):
        r = d[f"{key}_over_study"]
        if r is None:
            parts.append(f"{label}: none solved")
        elif not 1 / TARGET_FACTOR <= r <= TARGET_FACTOR:
            ours, theirs, med = d[f"{key}_mean"], d["study"][f"{key}_mean"], d[f"{key}_median"]
            medians_within &= 1 / TARGET_FACTOR <= med / theirs <= TARGET_FACTOR
            parts.append(f"{label} mean {ours:.0f} vs the study's {theirs:.0f} ({r:.2f}x; median {med:.0f})")
    why = ("our median is within: a few long runs pull the mean" if medians_within else
           "the port grows the same tree as the study's published code for the same seed, so the study's "
           "runs came from code or settings other than those published, or from its runs' spread")
    return f"{leg}: " + "; ".join(parts) + f" ({why})"



METRICS = (
    ("planning_cpu_s_mean", "planning time"),
    ("iterations_mean", "iterations"),
    ("tree_nodes_mean", "tree nodes"),
    ("path_length_m_mean", "path length"),
    ("flight_time_s_mean", "flight time"),
)


def _compare(pairs) -> str:
    wins, losses, ties = [], [], []
    for leg, f, u in pairs:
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
    return "; ".join(parts) if parts else "not measured"


def verdict(funnel: dict, uniform: dict) -> list[str]:
    """Plain sentences: on which legs and metrics the funnel beats uniform sampling (means; lower wins)."""
    lines = [f"{label} (funnel / uniform): " + _compare((leg, funnel[leg][key], uniform[leg][key])
                                                         for leg in LEGS)
             for key, label in METRICS]
    for key, label in (("planning_time_s_mean", "planning time"), ("iterations_mean", "iterations")):
        lines.append(f"the study's own figures, {label}: " + _compare(
            (leg, funnel[leg]["study"][key], uniform[leg]["study"][key]) for leg in LEGS))
    return lines


def product_verdict(res: dict) -> list[str]:
    """How the product planner compares with the study's planner rerun and with the study's figures."""
    p = res["product"]["legs"]
    f, u = res["samplers"]["funnel"]["legs"], res["samplers"]["uniform"]["legs"]

    def row(key_p, other, key_o) -> str:
        return ", ".join(f"{leg} {_f(_ratio(p[leg][key_p], other[leg][key_o]), '.2g')}x" for leg in LEGS)

    margin = res["product"]["safety_margin_m"]
    lines = [
        f"product planner (funnel, solid buildings, {margin:g} m margin, straight segment first, shortcut; "
        "medians) over the study's planner rerun (medians):",
        "  planning time (cpu) vs its funnel: " + row("planning_cpu_s_median", f, "planning_cpu_s_median"),
        "  planning time (cpu) vs its uniform: " + row("planning_cpu_s_median", u, "planning_cpu_s_median"),
        "  path length vs its funnel: " + row("path_length_m_median", f, "path_length_m_median"),
        "  path length vs its uniform: " + row("path_length_m_median", u, "path_length_m_median"),
    ]
    study_here = {leg: {"t": f[leg]["study"]["planning_time_s_mean_here"]} for leg in LEGS}
    lines.append("  planning time (cpu) vs the study's funnel figures (its mean / machine factor): "
                 + row("planning_cpu_s_median", study_here, "t"))
    return lines


def _f(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def format_table(res: dict) -> str:
    mf = res["machine_factor"]
    city = res["city"]
    lines = [
        f"study mode: the study's planner as its code runs it (gcs/bench/study_rrt.py: steer 150 m in 5 m "
        f"steps, goal within 150 m, first solution, uniform cube +-1500 m, its funnel), {res['runs']} runs "
        f"per sampler from seed {res['seed']}; {city['boxes']} boxes as given ({city['floating']} float "
        f"above the ground, as in the study's code: its Code/boxes.csv, pose.csv, targets.csv are the city "
        f"data's paper_*.csv byte for byte; the scenario holds them x100 to 1 mm), model units "
        f"x{city['scale_m']:g} = metres.",
        "ours: means over solved runs (cpu time of the successful attempt, which the study timed by the "
        "wall clock; the machine here is shared); study: means of its runs on its machine; 'here' = study "
        f"/ {mf['k']:.2f}, what its code takes here ({mf['how']}).",
    ]
    for sampler, data in res["samplers"].items():
        head = (f"{'leg':<7} {'ok':>5} {'cpu ms':>7} {'study':>7} {'here':>7} {'iter':>6} {'study':>6} "
                f"{'x':>5} {'nodes':>6} {'study':>6} {'x':>5} {'len m':>7} {'/line':>5} {'retry':>5} "
                f"{'flight s':>8} {'flown':>5}")
        lines += ["", f"[{sampler}]", head, "-" * len(head)]
        for leg, d in data["legs"].items():
            s = d["study"]
            t = d["planning_cpu_s_mean"]
            lines.append(
                f"{leg:<7} {d['planned']:>2}/{d['runs']:<2} {_f(t and t * 1e3, '7.1f'):>7} "
                f"{s['planning_time_s_mean'] * 1e3:7.1f} {s['planning_time_s_mean_here'] * 1e3:7.1f} "
                f"{_f(d['iterations_mean'], '6.0f'):>6} {s['iterations_mean']:6.0f} "
                f"{_f(d['iterations_over_study'], '5.2f'):>5} {_f(d['tree_nodes_mean'], '6.0f'):>6} "
                f"{s['tree_nodes_mean']:6.0f} {_f(d['tree_nodes_over_study'], '5.2f'):>5} "
                f"{_f(d['path_length_m_mean'], '7.0f'):>7} {_f(d['length_over_straight'], '5.2f'):>5} "
                f"{d['retried']:>5} {_f(d['flight_time_s_mean'], '8.1f'):>8} {d['flown']:>5}"
            )
        route = [d["path_length_m_mean"] for d in data["legs"].values()]
        line = [d["straight_length_m"] for d in data["legs"].values()]
        if all(x is not None for x in route + line):
            line = sum(line)
            lines.append(f"route: {sum(route):.0f} m, {sum(route) / line:.2f} x the straight line (the study "
                         "data's README: about 1.7 for its planner)")
        missing = [f"{leg} " + ", ".join(f"{n} {w}" for w, n in d["not_flown"].items())
                   for leg, d in data["legs"].items() if d["not_flown"]]
        if missing:
            lines.append("no flight time: " + "; ".join(missing))
        tg = res["targets"][sampler]
        lines.append(f"target: {tg['legs_within_factor']}/5 legs with iterations and nodes within "
                     f"{TARGET_FACTOR:g}x of the study's means; "
                     + ("every leg solved in every run" if tg["all_solved"] else "NOT every leg solved"))
        lines += [f"  outside: {o}" for o in tg["outside"]]
    if res.get("product"):
        p = res["product"]
        head = f"{'leg':<7} {'cpu ms':>7} {'iter':>6} {'nodes':>6} {'len m':>7} {'/line':>5}"
        lines += ["", f"[product planner, funnel, {p['runs']} runs, medians]", head, "-" * len(head)]
        for leg, d in p["legs"].items():
            lines.append(f"{leg:<7} {d['planning_cpu_s_median'] * 1e3:7.1f} {d['iterations_median']:6.0f} "
                         f"{d['tree_nodes_median']:6.0f} {d['path_length_m_median']:7.0f} "
                         f"{d['length_over_straight']:5.2f}")
    if res.get("verdict"):
        lines += ["", "the study's planner rerun: where the funnel wins and where it does not (means, "
                  "< 0.95x a win, > 1.05x a loss):"]
        lines += [f"  {v}" for v in res["verdict"]]
    if res.get("product"):
        lines += [""] + product_verdict(res)
    lines += ["", "where the study's code differs from its text (the code is followed):"]
    lines += [f"  - {c}" for c in res["code_vs_text"]]
    lines.append("  - funnel axis off the start-goal line by: " + ", ".join(
        f"{leg} {a['axis_error_deg']:.0f} deg (tan(az/2) {a['tan_half_azimuth']:+.2f})"
        for leg, a in res["funnel_frame"].items()))
    if res.get("flight_skipped"):
        lines.append("flight time: not measured (--no-fly)")
    elif res.get("fly_runs", res["runs"]) < res["runs"]:
        lines.append(f"flight time: the first {res['fly_runs']} of {res['runs']} runs per sampler flown "
                     "(--fly-runs)")
    return "\n".join(lines)


def write_plot(res: dict, path: str) -> None:
    """Fig. 4 beside ours: planning time, iterations, nodes (study and ours, means), flight time (ours)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("planning_time_s", "planning time (s); study / machine factor"), ("iterations", "iterations"),
              ("tree_nodes", "tree nodes"), ("flight_time_s", "flight time (s), sitl"))
    fig, axes = plt.subplots(1, 4, figsize=(19, 4.6))
    x = np.arange(len(LEGS))
    for ax, (key, label) in zip(axes, panels, strict=True):
        series = []
        for sampler, data in res["samplers"].items():
            ours = "planning_cpu_s" if key == "planning_time_s" else key
            series.append((f"rerun {sampler}", [data["legs"][leg][f"{ours}_mean"] for leg in LEGS]))
            if key != "flight_time_s":
                skey = "planning_time_s_mean_here" if key == "planning_time_s" else f"{key}_mean"
                series.append((f"study {sampler}", [data["legs"][leg]["study"][skey] for leg in LEGS]))
        width = 0.8 / max(1, len(series))
        for n, (name, vals) in enumerate(series):
            vals = [np.nan if v is None else v for v in vals]
            ax.bar(x + (n - (len(series) - 1) / 2) * width, vals, width, label=name)
        if key != "flight_time_s":
            ax.set_yscale("log")
        ax.set_xticks(x, LEGS)
        ax.set_title(label)
        ax.legend(fontsize=7)
    fig.suptitle(f"study mode: the study's code rerun, {res['runs']} runs per sampler (means), "
                 "beside its Fig. 4")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_study(scenario_path: str, runs: int, seed: int, samplers, fly_runs: int, out_dir: Path,
              progress=None, study_code: str | None = None) -> dict:
    """Plan ``runs`` runs per sampler, fly the first ``fly_runs`` of each; JSON-ready results.

    ``study_code``: a fetched copy of the study's ``Code/`` folder; its code is
    timed here to measure the machine factor (otherwise :data:`MACHINE_FACTOR`).
    """
    t0 = time.perf_counter()
    config = StudyRRTConfig()
    city = load_study_city(scenario_path, config.model_scale_m)
    if study_code:
        if progress is not None:
            progress(f"timing the study's code in {study_code} (about a minute)")
        mf = measure_machine_factor(study_code, load_study_results())
        mf["how"] = (f"its code timed here on {mf['here_legs']} seeded legs, cpu time fitted t = a I + "
                     f"b I N (a {mf['a_s'] * 1e3:.2f} ms, b {mf['b_s'] * 1e6:.2f} us), its "
                     f"{mf['study_legs']} published legs / that fit; the port repeated "
                     f"{mf['port_identical_legs']} of those {mf['here_legs']} legs exactly")
    else:
        mf = {"k": MACHINE_FACTOR, "how": "its code's cpu time here fitted against its published runs, "
              "gcs/bench/study_code_timing.py; --study-code DIR re-measures"}
    planned = plan_study_runs(city, runs, seed, samplers, config, progress)
    if fly_runs > 0:
        fly_planned(Path(scenario_path), [r for r in planned if r.run < fly_runs], out_dir, seed, progress)
    res = summarise(planned, samplers, mf["k"], city.is_study_city)
    pts = city.points_u
    res.update(
        scenario=str(scenario_path), runs=runs, seed=seed, flight_skipped=fly_runs == 0,
        fly_runs=min(fly_runs, runs), machine_factor=mf, config=dataclasses.asdict(config),
        city={"boxes": len(city.boxes_u), "floating": city.floating, "scale_m": city.scale_m,
              "as_given": True, "study_city": city.is_study_city},
        code_vs_text=list(CODE_VS_TEXT),
        funnel_frame={leg: {"axis_error_deg": funnel_axis_error_deg(pts[j], pts[j + 1]),
                            "tan_half_azimuth": math.tan(0.5 * math.atan2(pts[j + 1][1] - pts[j][1],
                                                                           pts[j + 1][0] - pts[j][0]))}
                      for j, leg in enumerate(LEGS)},
    )
    res["wall_time_s"] = time.perf_counter() - t0
    return res


def progress_to_stderr(text: str) -> None:
    print(text, file=sys.stderr, flush=True)
