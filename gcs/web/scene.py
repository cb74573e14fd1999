"""What the page draws that does not move: the city as planned against, truck, balconies, routes.

Pure: a scenario (and the planned sorties, when there are some) in, a JSON-able dict
out. Obstacles keep their real shapes: an axis-aligned box as its two corners, an
oriented box as its centre, size and rotation matrix, a mesh as its vertices and
triangles (the page draws them all as one merged geometry). ENU metres throughout;
the page turns them into its own frame.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from protocol.geometry import rpy_deg_to_matrix
from protocol.obstacles import load_mesh_triangles
from protocol.scenario import Box, MeshObstacle, OrientedBox, Scenario

ROUND_M = 3
"""Decimals kept on the wire (millimetres): a city of 500 meshes stays a few hundred kB."""


def _r(a) -> list:
    return np.round(np.asarray(a, dtype=float), ROUND_M).tolist()


def obstacles_dict(obstacles: Sequence[object]) -> dict:
    """Boxes, oriented boxes and meshes as the page wants them (each kind in one list)."""
    boxes, oboxes, meshes = [], [], []
    for o in obstacles:
        if isinstance(o, Box):
            boxes.append(_r(list(o.min_m) + list(o.max_m)))
        elif isinstance(o, OrientedBox):
            oboxes.append({"center": _r(o.center_m), "size": _r(o.size_m),
                           "rotation": _r(rpy_deg_to_matrix(o.rpy_deg).reshape(-1))})
        elif isinstance(o, MeshObstacle):
            verts, tris = load_mesh_triangles(o)
            meshes.append({"vertices": _r(verts.reshape(-1)), "triangles": tris.reshape(-1).tolist()})
        else:
            raise TypeError(f"unknown obstacle type {type(o).__name__}")
    return {"boxes": boxes, "oriented_boxes": oboxes, "meshes": meshes}


def scene_dict(scenario: Scenario, sorties: Sequence[object] = ()) -> dict:
    """The page's static scene: city, truck and pad, balconies, every sortie's planned route."""
    truck = scenario.truck
    routes = []
    for s in sorties:
        m = s.mission
        routes.append({"sortie": s.index, "targets": [t.name for t in s.targets],
                       "points": _r(m.polyline_m),
                       "legs": [{"index": lg.index, "name": lg.name} for lg in m.legs]})
    lo, hi = scenario.bounds.min_m, scenario.bounds.max_m
    return {
        "name": scenario.name,
        "bounds": {"min": _r(lo), "max": _r(hi)},
        "obstacles": obstacles_dict(scenario.obstacles),
        "truck": {"position": _r(truck.position_m), "pad_size": _r(truck.pad_size_m)},
        "balconies": [{"name": t.name, "position": _r(t.position_m), "parcel_kg": t.parcel_kg}
                      for t in scenario.targets],
        "routes": routes,
    }


def routes_from_missions(missions: Sequence[tuple[int, object]]) -> list[dict]:
    """Routes of missions read back from logs (no planner's sortie object): (sortie, Mission) pairs."""
    out = []
    for index, m in missions:
        out.append({"sortie": index, "targets": [lg.name.split("->")[-1] for lg in m.delivery_legs],
                    "points": _r(m.polyline_m),
                    "legs": [{"index": lg.index, "name": lg.name} for lg in m.legs]})
    return out
