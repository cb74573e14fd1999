"""Narrow streets, honestly: a balcony in a street narrower than the clearance rule is refused by width."""

from __future__ import annotations

import re

import numpy as np
import pytest
import trimesh

from gcs.planning.collision_world import CollisionWorld
from gcs.planning.funnel_rrt_star import PlanningError
from gcs.planning.route import find_approach_point
from protocol.scenario import Bounds, BuildingMesh, FlightLimits


def _wall(name, x0, x1, height_m=25.0) -> BuildingMesh:
    m = trimesh.creation.box((x1 - x0, 200.0, height_m))
    m.apply_translation(((x0 + x1) / 2, 0.0, height_m / 2))
    return BuildingMesh(name, np.asarray(m.vertices), np.asarray(m.faces, np.int32), True)


def _street(width_m: float) -> CollisionWorld:
    lim = FlightLimits()
    w = width_m / 2
    buildings = [_wall("way/1", -w - 15, -w), _wall("way/2", w, w + 15)]
    return CollisionWorld(buildings, Bounds((-100, -150, 0), (100, 150, 80)),
                          lim.vehicle_radius_m + lim.safety_margin_m)


def test_a_balcony_in_a_street_narrower_than_the_rule_is_refused_naming_width_and_rule():
    lim = FlightLimits()
    world = _street(8.0)
    balcony = (-4.0 + 1.2, 0.0, 7.0)  # 1.2 m out from the west facade, second storey
    with pytest.raises(PlanningError) as e:
        find_approach_point(world, balcony, lim.approach_distance_m,
                            lim.vehicle_radius_m + lim.balcony_margin_m)
    text = str(e.value)
    width = float(re.search(r"the street here is about ([0-9.]+) m wide at 7\.0 m", text).group(1))
    assert 7.5 <= width <= 8.0  # the walls are 8 m apart (the search grid is 0.25 m)
    assert "narrower than the 10.6 m the clearance rule needs" in text
    assert "building way/1" in text  # named by source id, not by index


def test_a_street_as_wide_as_the_rule_is_served():
    lim = FlightLimits()
    world = _street(12.0)
    balcony = (-6.0 + 1.2, 0.0, 7.0)
    p = find_approach_point(world, balcony, lim.approach_distance_m,
                            lim.vehicle_radius_m + lim.balcony_margin_m)
    assert world.point_free(p)
