"""Legs replayed from the memo: the same routes bit for bit as planned afresh, and fewer plans."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gcs.planning.leg_memo import LegMemo
from gcs.planning.route import plan_route
from protocol.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]


def _groupings(scenario):
    """What ``gcs plan`` cuts sorties from: truck -> G1 -> truck, truck -> G1 -> G2 -> truck, ..."""
    return [dataclasses.replace(scenario, targets=scenario.targets[:k]) for k in (1, 2, 3)]


@pytest.mark.timeout(60)
def test_memo_routes_are_the_routes_planned_afresh():
    scenario = load_scenario(ROOT / "missions" / "manhattan.toml")
    memo = LegMemo()
    for seed in (1, 2):
        for sub in _groupings(scenario):
            fresh = plan_route(sub, seed=seed)
            replayed = plan_route(sub, seed=seed, memo=memo)
            assert [leg.name for leg in replayed.legs] == [leg.name for leg in fresh.legs]
            for a, b in zip(fresh.legs, replayed.legs, strict=True):
                assert np.array_equal(a.waypoints_m, b.waypoints_m), f"{a.name} (seed {seed})"
    # Per seed the three groupings plan 2 + 3 + 4 legs; truck -> G1 (x2) and G1 -> G2 repeat.
    assert memo.hits == 2 * 3


@pytest.mark.timeout(60)
def test_a_leg_after_a_replayed_one_sees_the_generator_as_planned():
    scenario = load_scenario(ROOT / "missions" / "manhattan.toml")
    two = dataclasses.replace(scenario, targets=scenario.targets[1:3])  # G2, G3
    memo = LegMemo()
    one = plan_route(dataclasses.replace(scenario, targets=scenario.targets[1:2]), seed=3, memo=memo)
    assert one.legs[0].stats.method != "straight"  # S->G2 draws samples: the generator moves on
    # S->G2 is replayed, so G2->G3 starts from the generator state S->G2 left, as it would afresh.
    replayed = plan_route(two, seed=3, memo=memo)
    fresh = plan_route(two, seed=3)
    assert memo.hits == 1
    assert np.array_equal(replayed.legs[1].waypoints_m, fresh.legs[1].waypoints_m)
    assert np.array_equal(replayed.legs[2].waypoints_m, fresh.legs[2].waypoints_m)
