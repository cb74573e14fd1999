"""Building meshes as first-class obstacles: inside refused by id, one BVH, pockets proven, cached."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import fcl
import numpy as np
import pytest
import tomli_w
import trimesh

from gcs.cli import main
from gcs.planning.collision_world import CollisionWorld
from gcs.planning.funnel_rrt_star import PlannerConfig, PlanningError, UnreachableError, plan_leg
from protocol.mesh_solid import is_closed_surface, points_inside, voxel_centres_inside
from protocol.obstacles import ObstacleSet, to_fcl
from protocol.scenario import Bounds, BuildingMesh, ScenarioError, load_scenario

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def delft(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("delft")
    assert main(["city", "import", str(DATA / "3dbag_tile_901_trimmed.city.jsonl"), "--out", str(out)]) == 0
    return out / "scenario.toml"


def _with(path: Path, tmp: Path, **changes) -> Path:
    data = tomllib.loads(path.read_text())
    for k, v in changes.items():
        data[k] = v
    p = tmp / "s.toml"
    p.write_text(tomli_w.dumps(data))
    (tmp / "city.npz").write_bytes((path.parent / "city.npz").read_bytes())
    return p


def test_a_target_or_truck_inside_a_building_is_refused_naming_its_source_id(delft, tmp_path):
    sc = load_scenario(delft)
    b = max((o for o in sc.obstacles if isinstance(o, BuildingMesh)), key=lambda o: o.vertices_m[:, 2].max())
    lo, hi = b.vertices_m.min(axis=0), b.vertices_m.max(axis=0)
    centre = [float(v) for v in (lo + hi) / 2]
    assert points_inside(b.vertices_m, b.triangles, [centre])[0]
    # deep inside: the surface is metres away, so a surface distance alone would accept it
    assert ObstacleSet([b]).nearest(centre)[1] > 1.0
    p = _with(delft, tmp_path, targets=[{"name": "X", "position_m": centre}])
    named = rf"inside an obstacle \(building {b.source_id}\)"
    with pytest.raises(ScenarioError, match=rf"targets\[0\].position_m = .*{named}"):
        load_scenario(p)
    p = _with(delft, tmp_path, truck={"position_m": [centre[0], centre[1], 1.0]})
    with pytest.raises(ScenarioError, match=rf"truck.position_m = .*{named}"):
        load_scenario(p)


def test_planner_endpoint_inside_a_building_names_it(delft):
    sc = load_scenario(delft)
    world = CollisionWorld.from_scenario(sc)
    b = next(o for o in sc.obstacles if isinstance(o, BuildingMesh) and o.vertices_m[:, 2].max() > 8)
    c = (b.vertices_m.min(axis=0) + b.vertices_m.max(axis=0)) / 2
    with pytest.raises(PlanningError, match=rf"goal .*inside an obstacle \(building {b.source_id}\)"):
        plan_leg(world, (c[0], c[1], 40.0), tuple(c), PlannerConfig(time_limit_s=5))


def test_nearest_building_from_the_merged_bvh_matches_each_building(delft):
    sc = load_scenario(delft)
    oset = sc.obstacle_set(include_truck_pad=False)
    rng = np.random.default_rng(3)
    lo, hi = np.array(sc.bounds.min_m), np.array(sc.bounds.max_m)
    singles = [to_fcl(o) for o in oset.obstacles]
    for p in rng.uniform(lo, [hi[0], hi[1], 25.0], size=(20, 3)):
        k, d = oset.nearest(p)
        probe = fcl.CollisionObject(fcl.Sphere(1e-6), fcl.Transform(p))
        dist = [fcl.distance(probe, o, fcl.DistanceRequest(), fcl.DistanceResult()) for o in singles]
        assert abs(d - max(0.0, min(dist))) < 1e-3
        assert dist[k] == pytest.approx(min(dist), abs=1e-3)


def test_obstacle_set_is_built_once_per_scenario_and_rebuilt_for_other_obstacles(delft):
    sc = load_scenario(delft)
    first = sc.obstacle_set()
    assert dataclasses.replace(sc, targets=sc.targets[:1]).obstacle_set() is first
    assert CollisionWorld.from_scenario(sc).obstacle_set is first
    other = dataclasses.replace(sc, obstacles=sc.obstacles[:3])
    assert other.obstacle_set() is not first and len(other.obstacle_set().obstacles) == 4  # + pad


def _hall(name: str) -> BuildingMesh:
    """A closed 40 x 40 x 20 m hall with a 30 x 30 x 12 m hollow inside (two shells)."""
    outer = trimesh.creation.box((40, 40, 20))
    outer.apply_translation((0, 0, 10))
    inner = trimesh.creation.box((30, 30, 12))
    inner.apply_translation((0, 0, 8))
    inner.invert()
    m = trimesh.util.concatenate([outer, inner])
    return BuildingMesh(name, np.asarray(m.vertices), np.asarray(m.faces, np.int32), bool(m.is_watertight))


def test_voxel_raster_agrees_with_the_point_test():
    b = _hall("hall")
    assert b.closed
    lo, v, shape = np.array([-25.0, -25.0, 0.0]), np.array([1.3, 1.1, 0.9]), (40, 46, 26)
    grid = voxel_centres_inside(b.vertices_m, b.triangles, lo, v, shape)
    idx = np.argwhere(np.ones(shape, bool))
    pts = lo + (idx + 0.5) * v
    assert (grid.ravel() == points_inside(b.vertices_m, b.triangles, pts)).all()
    assert grid.any() and not grid.all()
    assert not points_inside(b.vertices_m, b.triangles, [(0, 0, 8)])[0]  # the hollow is outside
    assert points_inside(b.vertices_m, b.triangles, [(0, 0, 17)])[0]  # the roof slab is solid


def test_a_goal_shut_in_a_mesh_building_is_proven_unreachable_naming_it():
    hall = _hall("NL.IMBAG.Pand.hall")
    world = CollisionWorld([hall], Bounds((-100, -100, 0), (100, 100, 60)), radius_m=1.0)
    with pytest.raises(UnreachableError, match=r"shut in .*building NL\.IMBAG\.Pand\.hall"):
        plan_leg(world, (60.0, 0.0, 10.0), (0.0, 0.0, 8.0), PlannerConfig(time_limit_s=20))


def test_a_crash_into_a_building_names_it_by_source_id():
    from sitl.world import CrashEvent

    hall = _hall("NL.IMBAG.Pand.hall")
    e = CrashEvent(1.0, (20.0, 0.0, 5.0), 3.0, "building", 0, hall)
    assert "CRASH into building NL.IMBAG.Pand.hall at (20.0, 0.0, 5.0) m" in e.describe()


def test_closed_surface_with_t_junctions_is_closed_and_a_missing_roof_is_not():
    box = trimesh.creation.box((10.0, 10.0, 10.0))
    roof = [i for i, n in enumerate(box.face_normals) if n[2] > 0.9]
    assert is_closed_surface(box.vertices, box.faces)
    assert not is_closed_surface(box.vertices, np.delete(box.faces, roof, axis=0))
    # the roof split into four triangles around a new centre vertex: a T-junction-free fan, but the
    # walls' top edges are now shared with the fan only through the corners -> not watertight
    v = np.vstack([box.vertices, [[0.0, 0.0, 5.0], [5.0, 0.0, 5.0]]])  # centre and a mid-edge vertex
    top = [i for i in range(len(box.vertices)) if box.vertices[i][2] > 0]
    corners = sorted(top, key=lambda i: np.arctan2(box.vertices[i][1], box.vertices[i][0]))
    ring = []
    for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
        ring.append(a)
        if box.vertices[a][0] > 0 and box.vertices[b][0] > 0:
            ring.append(len(box.vertices) + 1)  # the mid-edge vertex: a T-junction with the wall
    fan = [[len(box.vertices), ring[k], ring[(k + 1) % len(ring)]] for k in range(len(ring))]
    faces = np.vstack([np.delete(box.faces, roof, axis=0), fan])
    m = trimesh.Trimesh(v, faces, process=False)
    assert not m.is_watertight
    assert is_closed_surface(v, faces)
    assert points_inside(v, faces, [(1.0, 1.0, 1.0)])[0] and not points_inside(v, faces, [(1, 1, 6)])[0]
