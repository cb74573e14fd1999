"""The leg table's pruning (issue 22's 50-balcony solve time): a balcony pair is left out only
when it provably cannot share a sortie, or beyond the k nearest when asked; the solver never
flies a leg that was not planned. Real planner calls (funnel RRT* on python-fcl) on the first
balconies of missions/manhattan_fleet.toml, fixed seeds."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gcs.dispatch.legs import (
    LegSettings,
    build_leg_table,
    min_path_energy_per_m_wh,
    pair_energy_bound_wh,
    path_detour_ratio,
    stop_key,
    useful_pairs,
)
from gcs.dispatch.plan import dispatch, in_order, sortie_from_table
from gcs.dispatch.solver import FORBIDDEN_S, RoutingProblem, SolverSettings, solve
from gcs.mission.builder import usable_energy_wh
from protocol.flight_model import FlightModel
from protocol.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
FLEET = ROOT / "missions" / "manhattan_fleet.toml"
LEGS = LegSettings(candidates=1, seed=3)


@pytest.fixture(scope="module")
def eight():
    sc = load_scenario(FLEET)
    sc = dataclasses.replace(sc, targets=sc.targets[:8])
    return sc, build_leg_table(sc, [sc.truck.position_m], LEGS, None, workers=1)


def _pairs_fitting(sc):
    return {(a.name, b.name) for i, a in enumerate(sc.targets) for b in sc.targets[i + 1:]
            if a.parcel_kg + b.parcel_kg <= sc.payload_limit_kg + 1e-9}


def _bound_inputs(sc):
    """(truck stop, flight model, least energy per metre, targets by name) for the energy bound."""
    model = FlightModel.for_scenario(sc)
    per_m = min_path_energy_per_m_wh(model, sc.limits.cruise_speed_mps, sc.payload_limit_kg)
    return sc.truck.position_m, model, per_m, {t.name: t for t in sc.targets}


def test_energy_bound_is_below_every_planned_sortie(eight):
    """The straight-line bound is below the exact prediction of the real planned sortie, both
    orders, with the parcels on board."""
    sc, table = eight
    stop, model, per_m, by = _bound_inputs(sc)
    pairs = _pairs_fitting(sc)
    assert len(pairs) >= 10
    for a, b in pairs:
        for x, y in ((a, b), (b, a)):
            s = sortie_from_table(sc, table, stop, [by[x], by[y]], 1)
            bound = pair_energy_bound_wh(sc, model, stop, by[x].position_m, by[y].position_m, per_m)
            assert 0.0 < bound <= s.energy_wh, (x, y)


def test_pair_left_out_only_when_its_sortie_cannot_fit_the_pack(eight):
    """With a pack small enough that some pairs' bound exceeds it, exactly those are left out,
    and each one's real planned sortie is indeed over the usable pack."""
    sc, full = eight
    stop, model, per_m, by = _bound_inputs(sc)
    fits = _pairs_fitting(sc)
    bounds = {p: pair_energy_bound_wh(sc, model, stop, by[p[0]].position_m, by[p[1]].position_m, per_m)
              for p in fits}
    # a pack whose usable energy lies between the pairs' bounds (the same cells, fewer mAh:
    # the flight model and so every leg's cost unchanged)
    cut_wh = float(np.median(list(bounds.values())))
    reserve = 1.0 - sc.limits.battery_reserve_pct / 100.0
    mah = cut_wh / reserve / sc.battery.nominal_voltage_v * 1000.0
    small = dataclasses.replace(sc, battery=dataclasses.replace(sc.battery, capacity_mah=mah))
    assert FlightModel.for_scenario(small).power_w(1.0) == model.power_w(1.0)
    usable = usable_energy_wh(small)
    kept = useful_pairs(small, [stop])
    dropped = fits - kept
    assert dropped and kept
    assert all(bounds[p] > usable for p in dropped)
    assert all(bounds[p] <= usable for p in kept)
    for a, b in dropped:  # planned for real (the full table): over the pack either way round
        for x, y in ((a, b), (b, a)):
            assert sortie_from_table(sc, full, stop, [by[x], by[y]], 1).energy_wh > usable
    table = build_leg_table(small, [stop], LEGS, None, workers=1)
    for a, b in dropped:
        assert not table.has(a, b) and not table.has(b, a)
    for a, b in kept:
        assert table.has(a, b) and table.has(b, a)
    # the payload rule: pairs over the payload limit are never planned either
    heavy = [(a.name, b.name) for a in sc.targets for b in sc.targets
             if a.name != b.name and a.parcel_kg + b.parcel_kg > sc.payload_limit_kg + 1e-9]
    assert heavy and not any(table.has(a, b) for a, b in heavy)


def test_k_nearest_keeps_each_balconys_nearest_and_the_delivery_order(eight):
    sc, _ = eight
    stop = sc.truck.position_m
    names = [t.name for t in sc.targets]
    pos = {t.name: np.asarray(t.position_m, float) for t in sc.targets}
    fits = useful_pairs(sc, [stop])
    k2 = useful_pairs(sc, [stop], neighbours=2)
    assert k2 < fits
    for a in names:
        near = sorted((float(np.linalg.norm(pos[a] - pos[b])), b) for b in names
                      if b != a and ((a, b) in fits or (b, a) in fits))[:2]
        for _, b in near:
            assert (a, b) in k2 or (b, a) in k2
    for a, b in zip(names, names[1:], strict=False):
        if (a, b) in fits:
            assert (a, b) in k2
    assert useful_pairs(sc, [stop], neighbours=len(names)) == fits


@pytest.mark.slow
def test_solver_never_flies_an_unplanned_leg(eight):
    """k = 1: most pairs unplanned; every sortie of both dispatches flies planned legs only, and
    they still deliver every parcel within the pack."""
    sc, full = eight
    stop = sc.truck.position_m
    k = stop_key(stop)
    k1 = dataclasses.replace(LEGS, neighbours=1, neighbours_above=0)
    table = build_leg_table(sc, [stop], k1, None, workers=1)
    assert len(table.legs) < len(full.legs)
    for key, leg in table.legs.items():  # the same planner, the same seeds: the same legs
        same = dataclasses.replace(full.legs[key], planning_time_s=0.0)
        assert same == dataclasses.replace(leg, planning_time_s=0.0), key
    usable = usable_energy_wh(sc)
    for mode in ("optimised", "in-order"):
        for n in (1, 2):
            d = dispatch(sc, table, stop, n, mode, SolverSettings(time_limit_s=1.0))
            flown = sorted(t.name for f in d.flights for t in f.sortie.targets)
            assert flown == sorted(t.name for t in sc.targets)
            for f in d.flights:
                names = [k, *(t.name for t in f.sortie.targets), k]
                for a, b in zip(names[:-1], names[1:], strict=True):
                    assert table.has(a, b), (mode, n, a, b)
                assert f.sortie.energy_wh <= usable
    assert in_order(sc, table, stop, 2).makespan_s == in_order(sc, full, stop, 2).makespan_s


def test_routing_model_has_no_arc_for_a_forbidden_leg():
    """Balconies on a line; the short legs 1<->2 and 2<->3 marked unplanned: never flown, though
    they are the cheapest."""
    n = 4
    xs = [0.0] + [100.0 * i for i in range(1, n + 1)]
    t = [[abs(a - b) / 10.0 for b in xs] for a in xs]
    e0 = [[abs(a - b) / 100.0 for b in xs] for a in xs]
    e1 = [[1.5 * abs(a - b) / 100.0 for b in xs] for a in xs]
    for i, j in ((1, 2), (2, 1), (2, 3), (3, 2)):
        t[i][j] = e0[i][j] = e1[i][j] = 1e6
    assert 1e6 >= FORBIDDEN_S
    p = RoutingProblem(t, e0, e1, [0.04] * n, 0.2, 100.0, 30.0, 1, [])
    for objective in ("makespan", "sum"):
        routes = solve(p, SolverSettings(objective=objective, time_limit_s=1.0))
        assert sorted(j for d in routes for trip in d for j in trip) == list(range(1, n + 1))
        for d in routes:
            for trip in d:
                for a, b in zip(trip, trip[1:], strict=False):
                    assert t[a][b] < FORBIDDEN_S, (objective, trip)


def test_parallel_leg_table_equals_the_serial_one(eight):
    sc, serial = eight
    par = build_leg_table(sc, [sc.truck.position_m], LEGS, None, workers=2)
    assert par.planned == len(serial.legs)
    assert par.legs.keys() == serial.legs.keys()
    for key, leg in serial.legs.items():
        assert par.legs[key].waypoints_m == leg.waypoints_m, key
        assert par.legs[key].energy_full_wh == leg.energy_full_wh


def test_straight_ratio_stops_the_candidates_of_a_straight_leg():
    sc = load_scenario(FLEET)
    sc = dataclasses.replace(sc, targets=sc.targets[:4])
    stop = sc.truck.position_m
    one = build_leg_table(sc, [stop], LegSettings(candidates=1), None, workers=1)
    three = build_leg_table(sc, [stop], LegSettings(candidates=3), None, workers=1)
    for key, leg in one.legs.items():
        wp = np.asarray(leg.waypoints_m, float)
        # the planned part (without the straight balcony approaches) is what the ratio judges;
        # a leg whose whole path is straight kept its first (and only) candidate
        if path_detour_ratio(wp) <= 1.0 + 1e-9:
            assert three.legs[key].waypoints_m == leg.waypoints_m, key
        assert three.legs[key].energy_full_wh <= leg.energy_full_wh + 1e-9, key


def test_leg_settings_refuse_bad_values():
    with pytest.raises(ValueError, match="straight_ratio"):
        LegSettings(straight_ratio=0.9)
    with pytest.raises(ValueError, match="neighbours"):
        LegSettings(neighbours=0)
    assert LegSettings().neighbours_for(20) is None and LegSettings().neighbours_for(50) == 10
    with pytest.raises(ValueError, match="stall_s"):
        SolverSettings(stall_s=0.0)


@pytest.mark.parametrize("flag,value,message", [
    ("--leg-neighbours", "0", "--leg-neighbours 0: expected a positive whole number or 'all'"),
    ("--leg-neighbours", "many", "--leg-neighbours many: expected"),
    ("--solve-stall", "-1", "--solve-stall -1: expected a positive number of seconds or 'none'"),
    ("--solve-stall", "soon", "--solve-stall soon: expected"),
    ("--leg-straight", "0.5", "--leg-straight 0.5: must be at least 1"),
    ("--leg-workers", "0", "--leg-workers 0: need at least 1"),
])
def test_cli_refuses_bad_leg_and_search_settings(flag, value, message):
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "gcs.cli", "plan", str(FLEET), "--dispatch", "optimised",
           "--leg-cache", "none",
           flag, value]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 2
    assert message in r.stderr
