"""The PNG map draws a mesh building as its real footprint: a courtyard stays open (issue 21)."""

from __future__ import annotations

import numpy as np
import shapely
import trimesh

from gcs.logs.mapplot import footprints, plot_map
from protocol.scenario import MeshObstacle


def _courtyard_block(path):
    """A 40 m square block, 30 m high, around a 20 m square courtyard: one OBJ mesh of four wings."""
    wings = [((0, 0), (40, 10)), ((0, 30), (40, 10)), ((0, 10), (10, 20)), ((30, 10), (10, 20))]
    parts = []
    for (x, y), (sx, sy) in wings:
        b = trimesh.creation.box(extents=(sx, sy, 30.0))
        b.apply_translation((x + sx / 2, y + sy / 2, 15.0))
        parts.append(b)
    trimesh.util.concatenate(parts).export(path)
    return MeshObstacle(path=path)


def test_mesh_footprint_keeps_the_courtyard_open(tmp_path):
    block = _courtyard_block(tmp_path / "block.obj")
    polys = footprints([block])
    assert len(polys) == 1
    fp = polys[0]
    assert len(fp.interiors) == 1, "the courtyard is a hole in the footprint"
    assert not fp.contains(shapely.Point(20, 20)), "the courtyard's centre is open ground"
    assert fp.contains(shapely.Point(5, 20)), "a wing is built on"
    assert np.isclose(fp.area, 40 * 40 - 20 * 20)
    assert fp.convex_hull.contains(shapely.Point(20, 20))  # what the old hull drawing showed


def test_map_picture_of_a_mesh_city(tmp_path):
    block = _courtyard_block(tmp_path / "block.obj")
    out = plot_map(tmp_path / "map.png", [block], truck_m=np.array([60.0, 60.0, 1.0]),
                   planned_m=np.array([[60.0, 60.0, 10.0], [20.0, 20.0, 10.0]]))
    assert out.stat().st_size > 10_000
