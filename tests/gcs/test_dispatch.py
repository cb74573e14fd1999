"""Dispatch (issue 22): the routing solver on small instances, the leg table, the truck stop, parsing.

Small routing problems are built by hand (stops on a line, known times and energies) so
the constraints can be checked by arithmetic; the scenario tests plan the first balconies of
missions/manhattan_fleet.toml for real (funnel RRT* on python-fcl, the flight model).
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gcs.dispatch.legs import LegSettings, build_leg_table, stop_key
from gcs.dispatch.plan import dispatch, in_order, optimised, sortie_from_table
from gcs.dispatch.solver import RoutingProblem, SolverSettings, leg_energy_estimate_wh, solve
from gcs.dispatch.truck_stop import choose_stop
from gcs.mission.builder import build_mission, usable_energy_wh
from protocol.scenario import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[2]
FLEET = ROOT / "missions" / "manhattan_fleet.toml"
LEGS = LegSettings(candidates=1)


def line_problem(n=6, n_drones=2, windows=(), payload=0.2, usable=10.0, parcel=0.08):
    """Stop 0 at x = 0, balcony i at x = 100 i m; 10 s per 100 m, 1 Wh empty / 1.5 Wh full per 100 m."""
    xs = [0.0] + [100.0 * i for i in range(1, n + 1)]
    t = [[abs(a - b) / 10.0 for b in xs] for a in xs]
    e0 = [[abs(a - b) / 100.0 for b in xs] for a in xs]
    e1 = [[1.5 * abs(a - b) / 100.0 for b in xs] for a in xs]
    return RoutingProblem(t, e0, e1, [parcel] * n, payload, usable, 30.0, n_drones, list(windows))


def releases(p: RoutingProblem, routes):
    """Release time per balcony of the solver's routes, each drone's trips back to back (swap between)."""
    out = {}
    for drone in routes:
        t = 0.0
        for trip in drone:
            stops = [0, *trip, 0]
            start = t
            # the drone may wait on the truck for a window: the earliest start meeting every window
            offs, acc = [], 0.0
            for a, b in zip(stops[:-2], stops[1:-1], strict=True):
                acc += p.time_s[a][b]
                offs.append(acc)
            for j, off in zip(trip, offs, strict=True):
                w = p.windows_s[j - 1] if p.windows_s else None
                if w is not None:
                    start = max(start, w[0] - off)
            for j, off in zip(trip, offs, strict=True):
                out[j] = start + off
            t = start + acc + p.time_s[trip[-1]][0] + p.pack_swap_s
    return out


def test_solver_keeps_payload_and_energy_reserve():
    p = line_problem(n=7, n_drones=2, payload=0.2, usable=18.0, parcel=0.08)
    routes = solve(p, SolverSettings(time_limit_s=1.0))
    visited = sorted(j for d in routes for trip in d for j in trip)
    assert visited == list(range(1, 8))
    for d in routes:
        for trip in d:
            assert sum(p.parcel_kg[j - 1] for j in trip) <= p.payload_limit_kg + 1e-9  # 2 parcels at most
            stops = [0, *trip, 0]
            bound = sum(leg_energy_estimate_wh(p, a, b) for a, b in zip(stops[:-1], stops[1:], strict=True))
            assert bound <= p.usable_wh + 1e-6
    # 2 parcels per trip at most (0.16 of 0.2 kg): 7 balconies need 4 trips or more
    assert sum(len(d) for d in routes) >= 4


def test_solver_infeasible_energy_is_a_named_error():
    from gcs.dispatch.solver import DispatchSolveError

    p = line_problem(n=3, usable=2.0)  # balcony 3 needs more than 3 + 3 Wh alone
    with pytest.raises(DispatchSolveError, match="usable pack"):
        solve(p, SolverSettings(time_limit_s=0.5))


def test_solver_respects_time_windows():
    # balcony 1 (10 s out) may be released only after 200 s, balcony 6 before 90 s
    windows = [(200.0, 400.0), None, None, None, None, (0.0, 90.0)]
    p = line_problem(n=6, n_drones=2, windows=windows, usable=20.0)
    routes = solve(p, SolverSettings(time_limit_s=1.0))
    r = releases(p, routes)
    assert 200.0 - 0.1 <= r[1] <= 400.0 + 0.1
    assert r[6] <= 90.0 + 0.1


def test_sum_objective_delivers_near_ones_first():
    p = line_problem(n=4, n_drones=1, payload=1.0, usable=100.0)
    routes = solve(p, SolverSettings(objective="sum", time_limit_s=1.0))
    r = releases(p, routes)
    assert r[1] < r[4]


def test_solver_settings_refuse_bad_objective():
    with pytest.raises(ValueError, match="objective"):
        SolverSettings(objective="fastest")


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    sc = load_scenario(FLEET)
    sc = dataclasses.replace(sc, targets=sc.targets[:6])
    cache = tmp_path_factory.mktemp("legs")
    table = build_leg_table(sc, [sc.truck.position_m], LEGS, cache)
    return sc, table, cache


def test_leg_table_costs_match_the_built_mission_and_cache(small):
    sc, table, cache = small
    stop = sc.truck.position_m
    k = stop_key(stop)
    # every stop leg, and the balcony pairs whose parcels fit together (both directions)
    fit = sum(1 for a in sc.targets for b in sc.targets
              if a.name != b.name and a.parcel_kg + b.parcel_kg <= sc.payload_limit_kg + 1e-9)
    assert 0 < fit < 6 * 5
    assert len(table.legs) == fit + 2 * 6
    heavy = next((a, b) for a in sc.targets for b in sc.targets
                 if a.name != b.name and a.parcel_kg + b.parcel_kg > sc.payload_limit_kg)
    assert not table.has(heavy[0].name, heavy[1].name)
    pair = next([a, b] for a in sc.targets for b in sc.targets
                if a.name != b.name and a.parcel_kg + b.parcel_kg <= sc.payload_limit_kg)
    s = sortie_from_table(sc, table, stop, pair, 1)
    sub = dataclasses.replace(sc, targets=tuple(pair))
    mission, preds = build_mission(sub, s.route, check_budget=False)
    names = [k, pair[0].name, pair[1].name, k]
    t_table = sum(table.time_s(a, b) for a, b in zip(names[:-1], names[1:], strict=True))
    assert abs(t_table - sum(p.time_s for p in preds)) < 0.05 * len(preds)
    on_board = [pair[0].parcel_kg + pair[1].parcel_kg, pair[1].parcel_kg, 0.0]
    e_table = sum(table.energy_wh(a, b, m) for (a, b), m in zip(zip(names[:-1], names[1:], strict=True),
                                                                on_board, strict=True))
    e_exact = sum(p.energy_wh for p in preds)
    assert e_exact <= e_table + 1e-6 <= e_exact * 1.01 + 1e-6  # the chord is conservative, and close
    again = build_leg_table(sc, [stop], LEGS, cache)
    assert again.planned == 0 and again.cached == len(table.legs)
    assert again.legs == table.legs


@pytest.mark.slow
def test_optimised_never_worse_than_in_order_and_within_the_pack(small):
    sc, table, _ = small
    stop = sc.truck.position_m
    usable = usable_energy_wh(sc)
    for n in (1, 2):
        base = in_order(sc, table, stop, n)
        opt = optimised(sc, table, stop, n, SolverSettings(time_limit_s=1.0), base)
        assert opt.makespan_s <= base.makespan_s + 1e-6
        flown = sorted(t.name for f in opt.flights for t in f.sortie.targets)
        assert flown == sorted(t.name for t in sc.targets)
        for f in opt.flights:
            assert f.sortie.energy_wh <= usable
            assert f.sortie.payload_kg <= sc.payload_limit_kg + 1e-9
        for d in range(n):  # a drone's sorties never overlap and keep the pack swap between them
            mine = sorted((f for f in opt.flights if f.drone == d), key=lambda f: f.takeoff_s)
            for a, b in zip(mine, mine[1:], strict=False):
                assert b.takeoff_s >= a.landed_s + sc.truck.pack_swap_s - 1e-6


def test_dispatch_meets_a_time_window(small):
    sc, table, _ = small
    late = dataclasses.replace(sc.targets[0], window_s=(600.0, 2000.0))
    sc2 = dataclasses.replace(sc, targets=(late, *sc.targets[1:]))
    d = dispatch(sc2, table, sc.truck.position_m, 2, "optimised", SolverSettings(time_limit_s=1.0))
    assert d.window_misses(sc2) == []
    rel = {t.name: r for f in d.flights for t, r in zip(f.sortie.targets, f.releases_s, strict=True)}
    assert 600.0 <= rel[late.name] <= 2000.0


@pytest.mark.slow
def test_truck_stop_choice_is_the_least_makespan(small):
    sc, _, cache = small
    x, y, z = sc.truck.position_m
    stops = [((x, y, z), "scenario"), ((x - 50.0, y + 150.0, z), "candidate"),
             ((x - 500.0, y - 300.0, z), "candidate")]
    choices = choose_stop(sc, 2, "optimised", SolverSettings(time_limit_s=0.5), LEGS, cache, stops=stops)
    assert len(choices) == 3
    assert choices[0].makespan_s == min(c.makespan_s for c in choices)
    assert [c.makespan_s for c in choices] == sorted(c.makespan_s for c in choices)


SCENARIO_HEAD = """
name = "t"
[home]
lat_deg = 40.0
lon_deg = -73.0
[truck]
position_m = [0.0, 0.0, 0.5]
{truck_extra}
[city]
bounds_min_m = [-200.0, -200.0, 0.0]
bounds_max_m = [200.0, 200.0, 100.0]
[[city.boxes]]
min_m = [50.0, 50.0, 0.0]
size_m = [40.0, 40.0, 60.0]
[[targets]]
name = "G1"
position_m = [100.0, 70.0, 20.0]
{target_extra}
"""


@pytest.mark.parametrize("target_extra,truck_extra,message", [
    ("window_s = [5.0]", "", r"targets\[0\]\.window_s.*two numbers"),
    ("window_s = [50.0, 10.0]", "", r"targets\[0\]\.window_s.*latest must be after earliest"),
    ('window_s = ["a", 10.0]', "", r"targets\[0\]\.window_s"),
    ("window_s = [-5.0, 10.0]", "", r"targets\[0\]\.window_s.*earliest >= 0"),
    ("", "candidates = 3", r"truck\.candidates.*array of tables"),
    ("", "[[truck.candidates]]\nwhere = 1", r"truck\.candidates\[0\]\.where"),
    ("", "[[truck.candidates]]\nposition_m = [60.0, 60.0, 0.5]", r"candidates\[0\]\.position_m.*obstacle"),
    ("", "[[truck.candidates]]\nposition_m = [900.0, 0.0, 0.5]", r"candidates\[0\]\.position_m.*bounds"),
])
def test_scenario_parsing_errors(tmp_path, target_extra, truck_extra, message):
    # [[truck.candidates]] must follow [truck]'s keys, before the next table
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO_HEAD.format(truck_extra=truck_extra, target_extra=target_extra))
    with pytest.raises(ScenarioError, match=message):
        load_scenario(path)


def test_scenario_parses_windows_and_candidates(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO_HEAD.format(truck_extra="[[truck.candidates]]\nposition_m = [-50.0, 10.0, 0.5]",
                                         target_extra="window_s = [60, 600]"))
    sc = load_scenario(path)
    assert sc.targets[0].window_s == (60.0, 600.0)
    assert sc.truck.candidates_m == ((-50.0, 10.0, 0.5),)


@pytest.mark.timeout(300)
@pytest.mark.slow
def test_cli_plan_dispatch(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "gcs.cli", "plan", str(FLEET), "--targets", "6", "--dispatch", "optimised",
           "--drones", "2", "--json", "--leg-cache", str(tmp_path / "legs"), "--leg-candidates", "1",
           "--solve-time", "1", "--out", str(tmp_path / "out")]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=280)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["dispatch"] == "optimised" and data["other"]["dispatch"] == "in-order"
    assert data["makespan_s"] <= data["other"]["makespan_s"] + 1e-6
    assert {row["drone"] for row in data["sorties"]} <= {1, 2}
    assert all(Path(f).is_file() for f in data["files"].values())
    bad = subprocess.run([*cmd[:-2], "--out", str(tmp_path / "o2"), "--drones", "9"], capture_output=True,
                         text=True, env=env, timeout=120)
    assert bad.returncode != 0 and "--drones 9" in bad.stderr


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_fly_dispatch_with_two_sitl_vehicles(tmp_path):
    """gcs fly --dispatch optimised with two real sitl processes: every parcel delivered, reports written."""
    from gcs.flight.sitl_launcher import SitlLauncher

    sitls = [SitlLauncher(FLEET, tmp_path / f"sitl{i + 1}.log", speedup="10", seed=1 + i,
                          start_timeout_s=180.0,
                          extra_args=("--wait-gcs", "--telemetry-wall-hz", "25", "--sysid", str(i + 1),
                                      "--pad", str(i)))
             for i in range(2)]
    for p in sitls:
        p.launch()
    try:
        ports = [p.wait_port() for p in sitls]
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        cmd = [sys.executable, "-m", "gcs.cli", "fly", str(FLEET), "--targets", "4",
               "--dispatch", "optimised", "--leg-cache", str(tmp_path / "legs"), "--leg-candidates", "1",
               "--solve-time", "1",
               "--speedup", "10", "--timeout", "60", "--json", "--out", str(tmp_path / "out")]
        for port in ports:
            cmd += ["--connect", f"udpout:127.0.0.1:{port}"]
        r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=540)
    finally:
        for p in sitls:
            p.stop()
    assert r.returncode == 0, r.stderr[-3000:]
    summary = json.loads(r.stdout)
    assert summary["parcels_delivered"] == summary["parcels_planned"] == 4
    assert summary["losses_of_separation"] == 0
    assert "dispatch optimised" in r.stderr and "dispatch in-order" in r.stderr
    for row in summary["rows"]:
        if row["sorties_planned"]:
            assert (tmp_path / "out" / f"vehicle{row['vehicle']}" / "report.txt").is_file()
