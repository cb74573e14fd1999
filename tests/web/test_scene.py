"""The page's scene keeps every obstacle's real shape (boxes, oriented boxes, meshes)."""

from __future__ import annotations

import json

import numpy as np
import trimesh

from gcs.web.scene import obstacles_dict, scene_dict
from missions import MISSIONS_DIR
from protocol.geometry import rpy_deg_to_matrix
from protocol.scenario import Box, MeshObstacle, OrientedBox, load_scenario


def test_each_obstacle_kind_keeps_its_shape(tmp_path):
    ring = trimesh.creation.annulus(r_min=5.0, r_max=10.0, height=20.0, sections=16)
    ring.export(tmp_path / "ring.obj")
    d = obstacles_dict([Box((1.0, 2.0, 0.0), (3.0, 4.0, 5.0)),
                        OrientedBox((10.0, 0.0, 5.0), (4.0, 2.0, 10.0), (0.0, 0.0, 30.0)),
                        MeshObstacle(tmp_path / "ring.obj", scale=2.0, offset_m=(100.0, 0.0, 0.0))])
    assert d["boxes"] == [[1.0, 2.0, 0.0, 4.0, 6.0, 5.0]]
    (ob,) = d["oriented_boxes"]
    assert np.allclose(np.reshape(ob["rotation"], (3, 3)), rpy_deg_to_matrix((0.0, 0.0, 30.0)), atol=1e-3)
    (mesh,) = d["meshes"]
    v = np.reshape(mesh["vertices"], (-1, 3))
    assert len(mesh["triangles"]) == 3 * len(ring.faces) and len(v) == len(ring.vertices)
    assert np.allclose(v, ring.vertices * 2.0 + (100.0, 0.0, 0.0), atol=1e-3)  # the hole stays a hole


def test_the_reference_scene_is_json():
    sc = load_scenario(MISSIONS_DIR / "manhattan.toml")
    d = json.loads(json.dumps(scene_dict(sc), allow_nan=False))
    assert len(d["obstacles"]["boxes"]) == len(sc.obstacles)
    assert [b["name"] for b in d["balconies"]] == [t.name for t in sc.targets]
    assert d["truck"]["position"] == list(sc.truck.position_m)
