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
