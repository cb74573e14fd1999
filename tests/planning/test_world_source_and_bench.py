"""Other cities (box CSV, meshes) and the planner benchmark command."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gcs.bench import planner as bench_planner
from gcs.cli import main as gcs_main
from gcs.planning.collision_world import CollisionWorld
from gcs.planning.funnel_rrt_star import FunnelRRTStar
from gcs.planning.world_source import bounds_around, load_world_source
from protocol.scenario import Box, MeshObstacle, ScenarioError

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.timeout(10)
def test_study_csv_loads_scaled_and_solid_to_the_ground(tmp_path):
    csv = tmp_path / "city.csv"
    csv.write_text("0.0,0.0,0.5,1.0,1.0,2.0\n3.0,0.0,0.0,1.0,1.0,1.0\n")  # 1:100 like the study
    boxes = load_world_source(csv, scale=100.0)
    assert boxes == (
        Box((0.0, 0.0, 0.0), (100.0, 100.0, 250.0)),
        Box((300.0, 0.0, 0.0), (100.0, 100.0, 100.0)),
    )
    as_given = load_world_source(csv, scale=100.0, solid_to_ground=False)
    assert as_given[0] == Box((0.0, 0.0, 50.0), (100.0, 100.0, 200.0))
    b = bounds_around(boxes, margin_m=50.0)
    assert b.min_m == (-50.0, -50.0, 0.0) and b.max_m[2] == pytest.approx(310.0)


@pytest.mark.timeout(20)
def test_mesh_city_plans_around_the_mesh(tmp_path):
    import trimesh

    stl = tmp_path / "tower.stl"
    trimesh.creation.box(extents=(40.0, 40.0, 120.0)).apply_translation((0.0, 0.0, 60.0)).export(stl)
    obstacles = load_world_source(stl)
    assert isinstance(obstacles[0], MeshObstacle)
    world = CollisionWorld(obstacles, bounds_around(obstacles, margin_m=100.0), 2.0)
    start, goal = (-80.0, 0.0, 30.0), (80.0, 0.0, 30.0)
    assert not world.segment_free(start, goal)
    plan = FunnelRRTStar(world).plan(start, goal, seed=0)
    assert world.path_free(plan.waypoints)


@pytest.mark.timeout(10)
@pytest.mark.parametrize(
    ("name", "text", "match"),
    [
        ("bad.csv", "1,2,3\n", "expected 6 comma-separated numbers"),
        ("bad.obj", "this is not a mesh\n", "cannot read mesh|no triangles"),
        ("city.dxf", "0\n", "unknown city format"),
    ],
)
def test_bad_city_files_are_named(tmp_path, name, text, match):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        load_world_source(path)


@pytest.mark.timeout(10)
def test_missing_city_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_world_source(tmp_path / "nowhere.csv")


@pytest.mark.timeout(10)
def test_study_results_are_in_the_repository():
    res = bench_planner.load_study_results()
    assert [len(res["funnel"][leg]) for leg in bench_planner.LEGS] == [20] * 5
    assert [len(res["uniform"][leg]) for leg in bench_planner.LEGS] == [10] * 5
    # The study's README means: funnel G2->G3 2.01 s, 385 nodes; uniform G3->G4 6610 iterations.
    g23 = res["funnel"]["G2->G3"]
    assert sum(r["planning_time_s"] for r in g23) / 20 == pytest.approx(2.01, abs=0.005)
    assert sum(r["tree_nodes"] for r in g23) / 20 == pytest.approx(385, abs=0.5)
    assert sum(r["iterations"] for r in res["uniform"]["G3->G4"]) / 10 == pytest.approx(6610, abs=0.5)


@pytest.mark.timeout(60)
def test_bench_planner_json_and_plot(tmp_path, capsys):
    png = tmp_path / "fig4.png"
    assert gcs_main(["bench", "planner", "--runs", "1", "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["safety_margin_m"] == 5.0 and out["runs"] == 1
    legs = out["samplers"]["funnel"]["legs"]
    assert list(legs) == list(bench_planner.LEGS)
    assert legs["S->G1"]["length_over_best"] == pytest.approx(1.0, abs=1e-3)  # straight-line leg
    for leg in legs.values():
        assert leg["min_clearance_m"] >= 5.3 - 1e-6
        assert leg["study"]["runs"] == 20
    assert set(out["funnel_over_uniform"]) == set(bench_planner.LEGS)
    assert png.stat().st_size > 10_000


@pytest.mark.timeout(10)
def test_bench_planner_refuses_zero_runs(capsys):
    assert gcs_main(["bench", "planner", "--runs", "0"]) == 2
    assert "--runs 0" in capsys.readouterr().err
