"""How much slower the study's machine was than this one: its own code timed here.

The study's planning times were measured on its machine with its pure-Python
code. To set them beside ours, the study's code (a fetched copy of
``sion559/PDM-python-RRT``, ``Code/``) is run here on seeded legs and its time
fitted as ``t = a I + b I N`` (CPU time) (I iterations, N tree nodes: each iteration
steers and checks the 68 boxes in Python, and scans every node for the
nearest, the near set and the goal). The study's published runs are then
fitted by ``k (a I + b I N)``; ``k`` (time over predicted, summed over all its
runs) is the machine factor: a study time divided by ``k`` is what its code
takes here.

CoppeliaSim's remote API, which the study's ``planning`` calls (a blocking
handle request per leg, a streaming position update per new node), is not
available here; a stand-in module whose calls do nothing is put first on the
path. Those calls are inside the study's timed section, so ``k`` also absorbs
their cost.
"""

from __future__ import annotations

import contextlib
import io
import random
import sys
import time
import types
from pathlib import Path

import numpy as np

MACHINE_FACTOR = 4.0
"""The study's machine over this one, measured with :func:`measure_machine_factor` on
2026-12-24 08:49 UTC (load average 7-10 on 2 shared cores): the study's code on funnel
seeds 0, 1 and uniform seed 0, five legs each (15 legs, 5-9310 iterations), CPU time
fitted a = 0.31 ms, b = 0.29 us; its 150 published legs over that fit: k = 3.98 (the
median leg 4.46). Wall-clock fits on this shared machine gave 3.1 (load 3) and 1.2
(load 10), which is why CPU time is used; on a quiet machine re-measure with
``gcs bench planner --study --study-code DIR``."""


def _sim_stand_in() -> types.ModuleType:
    sim = types.ModuleType("sim")
    sim.simx_opmode_blocking = 0
    sim.simx_opmode_streaming = 1
    sim.simxGetObjectHandle = lambda *a: (0, 0)
    sim.simxSetObjectPosition = lambda *a: 0
    return sim


def time_study_code(code_dir: str | Path, use_funnel: bool, seeds, legs=range(5)) -> list[tuple]:
    """Run the study's own ``RRTStar`` here: [(CPU seconds, nodes, iterations, path, seed, leg)].

    Only legs solved at the first attempt are kept.

    CPU time, not wall: the machine here is shared, the study's was not (its
    times are wall times of a single-threaded program).

    One planner object per seed, legs in order, the failure retry of
    ``quad_sim.plan`` (a leg that needed a retry is left out of the fit: the
    study timed only the successful attempt).
    """
    code_dir = Path(code_dir)
    for name in ("rrt.py", "rrt_star.py", "boxes.csv", "pose.csv", "targets.csv"):
        if not (code_dir / name).is_file():
            raise ValueError(f"{code_dir}: no {name} (expected the study's Code/ folder)")
    saved = {k: sys.modules.get(k) for k in ("sim", "rrt", "rrt_star")}
    sys.modules["sim"] = _sim_stand_in()
    sys.modules.pop("rrt", None)
    sys.modules.pop("rrt_star", None)
    sys.path.insert(0, str(code_dir))
    try:
        import matplotlib

        matplotlib.use("Agg")
        from rrt_star import RRTStar  # the study's code

        boxes = np.genfromtxt(code_dir / "boxes.csv", delimiter=",")
        points = [np.genfromtxt(code_dir / "pose.csv", delimiter=","),
                  *np.genfromtxt(code_dir / "targets.csv", delimiter=",")]
        rows = []
        for seed in seeds:
            random.seed(seed)
            planner = RRTStar(obstacle_list=boxes, use_funnel=use_funnel)
            for j in range(max(legs) + 1):
                path, attempts = None, 0
                while path is None and attempts < 6:
                    attempts += 1
                    t0 = time.process_time()
                    planner.prePlan(points[j], points[j + 1])
                    with contextlib.redirect_stdout(io.StringIO()):
                        path = planner.planning(0)
                    dt = time.process_time() - t0
                    if path is None:
                        planner.searchTheta += 0.3
                        planner.max_iter += 1000
                if j in legs and path is not None and attempts == 1:
                    rows.append((dt, planner.nodes, planner.nr_iterations, path, seed, j))
        return rows
    finally:
        sys.path.remove(str(code_dir))
        for k, v in saved.items():
            if v is None:
                sys.modules.pop(k, None)
            else:
                sys.modules[k] = v


def fit_work(rows) -> tuple[float, float]:
    """Least squares ``t = a I + b I N`` over [(t, N, I)]: (a, b) in seconds."""
    r = np.asarray([row[:3] for row in rows], dtype=float)
    t, n, it = r[:, 0], r[:, 1], r[:, 2]
    (a, b), *_ = np.linalg.lstsq(np.stack([it, it * n], axis=1), t, rcond=None)
    return float(a), float(b)


def machine_factor(here_rows, study_rows) -> dict:
    """k such that the study's times are k x what its code takes here (see the module doc)."""
    a, b = fit_work(here_rows)
    s = np.asarray(study_rows, dtype=float)
    pred = a * s[:, 2] + b * s[:, 2] * s[:, 1]
    return {"k": float(s[:, 0].sum() / pred.sum()), "k_median_run": float(np.median(s[:, 0] / pred)),
            "a_s": a, "b_s": b, "here_legs": len(here_rows), "study_legs": len(s)}


def same_as_port(code_dir: str | Path, use_funnel: bool, rows) -> int:
    """How many of the study code's legs (``rows`` of :func:`time_study_code`) the port repeats exactly.

    The port (:class:`gcs.bench.study_rrt.StudyRRTStar`) on the study's own
    CSV files with the same seed: same iteration, node count and path, float
    for float.
    """
    from gcs.bench.study_rrt import StudyRRTStar

    code_dir = Path(code_dir)
    boxes = np.genfromtxt(code_dir / "boxes.csv", delimiter=",")
    points = [tuple(float(v) for v in p) for p in [np.genfromtxt(code_dir / "pose.csv", delimiter=","),
                                                     *np.genfromtxt(code_dir / "targets.csv", delimiter=",")]]
    same = 0
    for seed in sorted({r[4] for r in rows}):
        port = StudyRRTStar(boxes, use_funnel, random.Random(seed))
        legs = {r[5]: r for r in rows if r[4] == seed}
        for j in range(max(legs) + 1):
            leg = port.plan_leg(points[j], points[j + 1])
            r = legs.get(j)
            if r is not None and leg.path_u is not None and (leg.tree_nodes, leg.iterations) == r[1:3]:
                same += int(np.array_equal(np.asarray(leg.path_u), np.asarray(r[3], dtype=float)))
    return same


def measure_machine_factor(code_dir: str | Path, study_results: dict) -> dict:
    """Time the study's code here (funnel seeds 0, 1; uniform seed 0; five legs), fit k, check the port."""
    funnel = time_study_code(code_dir, True, (0, 1))
    uniform = time_study_code(code_dir, False, (0,))
    study_rows = [(r["planning_time_s"], r["tree_nodes"], r["iterations"])
                  for legs in study_results.values() for runs in legs.values() for r in runs]
    out = machine_factor(funnel + uniform, study_rows)
    out["port_identical_legs"] = same_as_port(code_dir, True, funnel) + same_as_port(code_dir, False, uniform)
    return out
