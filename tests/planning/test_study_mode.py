"""``gcs bench planner --study``: the study's own planner rerun, flown in a real sitl for flight time."""

from __future__ import annotations

import json
import math
import random
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from gcs.bench import planner as bench_planner
from gcs.bench.study import load_study_city
from gcs.bench.study_rrt import StudyRRTConfig, StudyRRTStar
from gcs.cli import main as gcs_main

MANHATTAN = Path(__file__).resolve().parents[2] / "missions" / "manhattan.toml"
WALL = np.array([[2.0, -3.0, 0.0, 1.0, 6.0, 4.0]])
"""One box between (0, 0, 1) and (5, 0, 1), model units: 1 thick, 4 high."""


def _inside(p, boxes) -> bool:
    e = np.asarray(p) - boxes[:, :3]
    return bool(((e >= 0) & (e <= boxes[:, 3:])).all(axis=1).any())


@pytest.mark.parametrize("funnel", [True, False])
def test_study_planner_steps_at_most_expand_dis_and_misses_the_boxes(funnel):
    cfg = StudyRRTConfig()
    leg = StudyRRTStar(WALL, funnel, random.Random(3)).plan_leg((0.0, 0.0, 1.0), (5.0, 0.0, 1.0))
    path = np.asarray(leg.path_u)
    assert leg.attempts == 1 and leg.iterations >= 1 and leg.tree_nodes >= 3
    assert tuple(path[0]) == (0.0, 0.0, 1.0) and tuple(path[-1]) == (5.0, 0.0, 1.0)
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    assert steps.max() <= cfg.expand_dis_u + 1e-9
    assert path[:, 2].max() > 4.0  # over the wall: its top is at 4
    for a, b in zip(path[:-1], path[1:], strict=True):  # each edge at the collision resolution
        n = max(1, math.ceil(np.linalg.norm(b - a) / cfg.path_resolution_u))
        assert not any(_inside(a + (b - a) * k / n, WALL) for k in range(n + 1))


def test_study_planner_stops_at_the_first_solution_within_expand_dis():
    """A goal 1.0 from the start with nothing between: the first goal sample solves it."""
    leg = StudyRRTStar(WALL, True, random.Random(0)).plan_leg((0.0, 0.0, 1.0), (-1.0, 0.0, 1.0))
    assert leg.iterations == 0 and leg.tree_nodes == 2 and len(leg.path_u) == 2


def test_study_planner_widens_its_budget_by_1000_per_failed_attempt():
    """A goal shut in a closed shell of boxes: every attempt fails, each with 1000 more iterations."""
    shell = np.array([[-1, -1, -1, 2, 2, 0.2], [-1, -1, 0.8, 2, 2, 0.2], [-1, -1, -1, 0.2, 2, 2],
                      [0.8, -1, -1, 0.2, 2, 2], [-1, -1, -1, 2, 0.2, 2], [-1, 0.8, -1, 2, 0.2, 2]],
                     dtype=float) + np.array([10, 0, 5, 0, 0, 0])
    cfg = StudyRRTConfig(max_iter=50, max_attempts=3)
    leg = StudyRRTStar(shell, True, random.Random(1), cfg).plan_leg((0.0, 0.0, 1.0), (10.0, 0.0, 5.0))
    assert leg.path_u is None and leg.attempts == 3
    assert leg.total_iterations == 50 + 1050 + 2050 and leg.max_iter == 3050


def test_study_city_keeps_the_boxes_as_given_in_model_units():
    city = load_study_city(MANHATTAN)
    assert city.boxes_u.shape == (68, 6) and city.floating == 44 and city.scale_m == 100.0
    assert city.is_study_city
    assert city.points_u[0] == pytest.approx((2.775, -5.5, 0.525), abs=1e-4)
    assert city.boxes_u[:, 2].max() > 0.2  # a box floating 25 m above the ground stays there


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_study_mode_reruns_the_study_planner_on_manhattan(capsys):
    code = gcs_main(["bench", "planner", "--study", "--runs", "2", "--no-fly", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["city"] == {"boxes": 68, "floating": 44, "scale_m": 100.0, "as_given": True,
                           "study_city": True}
    assert out["machine_factor"]["k"] > 0 and len(out["code_vs_text"]) >= 5
    for sampler in ("funnel", "uniform"):
        legs = out["samplers"][sampler]["legs"]
        assert list(legs) == list(bench_planner.LEGS)
        for j, (name, leg) in enumerate(legs.items()):
            assert leg["planned"] == 2 and leg["study"]["runs"] in (10, 20)
            straight = out["samplers"][sampler]["runs"][0]["legs"][j]["straight_length_m"]
            assert leg["path_length_m_median"] >= straight - 1e-6, name
            # Steps of at most 150 m and a last hop of at most 150 m: enough nodes for the path.
            assert leg["tree_nodes_median"] >= leg["path_length_m_median"] / 150.0 - 1, name
        assert out["targets"][sampler]["all_solved"]
    # Uniform sampling in the +-1500 m cube needs far more iterations than the funnel on every leg.
    f, u = out["samplers"]["funnel"]["legs"], out["samplers"]["uniform"]["legs"]
    assert all(u[leg]["iterations_mean"] > f[leg]["iterations_mean"] for leg in ("S->G1", "G1->G2"))
    assert set(out["product"]["legs"]) == set(bench_planner.LEGS)
    assert len(out["verdict"]) == 7 and "not measured" in out["verdict"][4]


def _study_city(path):
    """A small city with five balconies in the open (the study's legs end at the balcony itself).

    Every leg is shorter than the study's 150 m steer and its straight line is
    free, so the study's planner answers each with the straight segment (its
    paths elsewhere roam up to 150 m from the tree and down to the ground,
    which a small city's bounds cannot hold). A 4 Wh pack: a route the battery
    cannot fly at once is flown in sorties.
    """
    data = {
        "name": "study-test",
        "home": {"lat_deg": 40.758, "lon_deg": -73.9855, "alt_amsl_m": 0.0},
        "truck": {"position_m": [0.0, 0.0, 3.0], "pad_size_m": [3.0, 3.0]},
        "targets": [
            {"name": f"G{i + 1}", "position_m": p}
            for i, p in enumerate([[45.0, 0.0, 15.0], [45.0, 40.0, 20.0], [-30.0, 40.0, 15.0],
                                   [-30.0, -30.0, 20.0], [20.0, -40.0, 15.0]])
        ],
        "city": {
            "bounds_min_m": [-80.0, -80.0, 0.0],
            "bounds_max_m": [80.0, 80.0, 60.0],
            "boxes": [
                {"min_m": [15.0, 10.0, 0.0], "size_m": [15.0, 20.0, 40.0]},
                {"min_m": [-10.0, 15.0, 0.0], "size_m": [20.0, 10.0, 30.0]},
            ],
        },
        "limits": {"safety_margin_m": 2.0, "takeoff_altitude_m": 5.0, "battery_capacity_wh": 4.0},
    }
    path.write_bytes(tomli_w.dumps(data).encode())
    return path


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_study_mode_plans_flies_and_says_where_the_funnel_wins(tmp_path, capsys):
    city = _study_city(tmp_path / "city.toml")
    png = tmp_path / "study.png"
    args = ["--study", "--runs", "1", "--scenario", str(city), "--json", "--plot", str(png), "--no-product"]
    code = gcs_main(["bench", "planner", *args, "--out", str(tmp_path / "flights")])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["samplers"]) == {"funnel", "uniform"} and out["runs"] == 1
    for sampler in ("funnel", "uniform"):
        legs = out["samplers"][sampler]["legs"]
        assert list(legs) == list(bench_planner.LEGS)
        for leg in legs.values():
            assert leg["planned"] == 1
    notes = [r["flight_note"] for sm in out["samplers"].values() for r in sm["runs"]]
    for sm in out["samplers"].values():
        for leg in sm["legs"].values():
            assert leg["flown"] == 1 and leg["flight_time_s_mean"] > 0, notes
            assert not leg["within_target"]  # straight segments: nothing like the study's trees
    assert all("not the study's city" in o for o in out["targets"]["funnel"]["outside"])
    sorties = [r["sorties"] for sm in out["samplers"].values() for r in sm["runs"]]
    assert min(sorties) >= 1
    assert len(out["verdict"]) == 7 and any("flight time" in v for v in out["verdict"])
    assert png.stat().st_size > 10_000
