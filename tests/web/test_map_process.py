"""The map drawn in a child process while the route is planned: the same picture, or a named error."""

from __future__ import annotations

import numpy as np
import pytest

from gcs.logs.map_process import BackgroundMap, MapError
from gcs.logs.mapplot import CityMap
from protocol.scenario import Box


def _city():
    return [Box((0.0, 0.0, 0.0), (20.0, 30.0, 40.0)), Box((40.0, 10.0, 0.0), (60.0, 20.0, 15.0))]


ROUTE = dict(truck_m=np.array([30.0, -10.0, 1.0]), targets=[("B1", (20.5, 15.0, 10.0))],
             planned_m=np.array([[30.0, -10.0, 10.0], [25.0, 15.0, 10.0], [20.5, 15.0, 10.0]]),
             title="two blocks")


def test_background_map_is_the_picture_drawn_in_line(tmp_path):
    with BackgroundMap(_city()) as m:
        out = m.save(tmp_path / "bg.png", **ROUTE)
    CityMap(_city()).save(tmp_path / "inline.png", **ROUTE)
    assert out.read_bytes() == (tmp_path / "inline.png").read_bytes()


def test_nothing_planned_writes_no_picture(tmp_path):
    with BackgroundMap(_city()):
        pass  # the planning failed: the child is stopped, nothing is written
    assert not any(tmp_path.iterdir())


def test_a_picture_that_cannot_be_written_is_a_named_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with BackgroundMap(_city()) as m, pytest.raises(MapError, match="map picture .*file/map.png"):
        m.save(blocker / "map.png", **ROUTE)


def _drawn_corners(path) -> int:
    """Corners a matplotlib path draws (its CLOSEPOLY vertex is not one)."""
    from matplotlib.path import Path as MplPath

    return sum(1 for _, code in path.iter_segments() if code != MplPath.CLOSEPOLY)


def test_every_corner_of_a_hull_outline_is_drawn():
    from protocol.obstacle_types import BuildingMesh, OrientedBox

    square = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0],
                       [0, 0, 20], [10, 0, 20], [10, 10, 20], [0, 10, 20]], dtype=float)
    tris = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                     [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]], dtype=np.int32)
    city = CityMap([OrientedBox((50.0, 50.0, 10.0), (20.0, 10.0, 20.0), (0.0, 0.0, 30.0)),
                    BuildingMesh("b1", square, tris, True)])
    top, side = (ax.collections[0].get_paths() for ax in city.axes)
    # a box's footprint and side view, and the mesh's, are quadrilaterals: four corners each
    assert [_drawn_corners(p) for p in top] == [4, 4]
    assert [_drawn_corners(p) for p in side] == [4, 4]
