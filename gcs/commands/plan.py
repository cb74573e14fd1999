"""``gcs plan``: plan every leg, write the QGC WPL mission and the map picture."""

from __future__ import annotations

import json
from pathlib import Path

from gcs.commands.args import (
    add_city_args,
    add_dispatch_args,
    add_wind_args,
    city_options,
    plan_options,
    wind_options,
)
from gcs.commands.common import EXIT_FAILED, CliError, info, make_out_dir


def register(sub) -> None:
    sp = sub.add_parser("plan", help="plan every leg, write the QGC WPL mission and the map picture")
    sp.add_argument("scenario", help="scenario TOML file (e.g. missions/manhattan.toml)")
    sp.add_argument("--out", default="out/plan", help="output folder (default out/plan)")
    sp.add_argument("--json", action="store_true", help="machine-readable output")
    add_city_args(sp)
    add_wind_args(sp, "the forecast planned with")
    add_dispatch_args(sp)
    sp.set_defaults(func=run)


def load_scenario_of(args):
    """The scenario a plan/fly/demo command's arguments describe (city, targets, forecast wind)."""
    from gcs.mission.delivery_plan import apply_wind, load_city

    return apply_wind(load_city(city_options(args)), wind_options(args))


def run(args) -> int:
    from gcs.logs.map_process import MapError
    from gcs.mission.delivery_plan import (
        plan_delivery,
        sorties_table,
        start_plan_map,
        write_plan_map,
        write_sortie_missions,
    )
    from gcs.mission.sorties import SortieError

    out = make_out_dir(Path(args.out))  # before planning: fail fast
    scenario = load_scenario_of(args)
    if args.dispatch is not None:
        return run_dispatch(args, scenario, out)
    with start_plan_map(scenario) as city_map:  # the city drawn meanwhile, on the other core
        try:
            sorties = plan_delivery(scenario, plan_options(args), log=info)
        except SortieError as e:
            raise CliError(f"mission refused: {e}", EXIT_FAILED) from None
        table, data = sorties_table(sorties, scenario)
        write_plan_map(out / "map.png", sorties, scenario, data["total_length_m"], city_map)
        files = write_sortie_missions(out, sorties)  # while the child finishes the picture
        files["map"] = str(out / "map.png")
        try:
            city_map.result()
        except MapError as e:
            raise CliError(str(e), EXIT_FAILED) from None
    data.update(files=files, refused=None, items=sum(len(s.mission.items) for s in sorties),
                seed=sorties[0].seed)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(table)
        for k, v in files.items():
            print(f"{k}: {v}")
    return 0


def plan_dispatch(args, scenario, n_drones: int):
    """Both dispatches (the asked one first) at the chosen truck stop; (asked, other, stop choices)."""
    from gcs.commands.args import dispatch_settings, leg_cache_dir, leg_settings, leg_workers
    from gcs.dispatch.plan import DISPATCHES
    from gcs.dispatch.truck_stop import candidate_stops, choose_stop

    if n_drones < 1:
        raise CliError(f"--drones {n_drones}: need at least 1")
    if n_drones > len(scenario.truck.pads_m):
        raise CliError(f"--drones {n_drones}: the truck has {len(scenario.truck.pads_m)} pad(s), "
                       "one drone per pad")
    best_stop = getattr(args, "truck_stop", "scenario") == "best"
    stops = candidate_stops(scenario) if best_stop else [(tuple(scenario.truck.position_m), "scenario")]
    try:
        memory: dict = {}  # the leg table planned once for both dispatches, with or without a disk cache
        choices = choose_stop(scenario, n_drones, args.dispatch, dispatch_settings(args), leg_settings(args),
                              leg_cache_dir(args), memory, stops=stops, log=info, workers=leg_workers(args))
        if not choices:
            raise CliError("no truck stop can serve every balcony with the reserve", EXIT_FAILED)
        best = choices[0]
        from gcs.dispatch.legs import build_leg_table
        from gcs.dispatch.plan import dispatch

        table = build_leg_table(scenario, [best.stop_m], leg_settings(args), leg_cache_dir(args), memory,
                                workers=leg_workers(args))
        other_mode = next(m for m in DISPATCHES if m != args.dispatch)
        other = dispatch(scenario, table, best.stop_m, n_drones, other_mode, dispatch_settings(args))
    except (ValueError, RuntimeError) as e:
        raise CliError(f"dispatch refused: {e}", EXIT_FAILED) from None
    return best.dispatch, other, choices


def run_dispatch(args, scenario, out: Path) -> int:
    from gcs.dispatch.plan import dispatch_table
    from protocol.wpl import write_wpl

    d, other, choices = plan_dispatch(args, scenario, args.drones or 1)
    text, data = dispatch_table(scenario, d)
    other_text, other_data = dispatch_table(scenario, other)
    files = {}
    for f in d.flights:
        path = out / f"drone{f.drone + 1}_sortie{f.sortie.index}.waypoints"
        write_wpl(path, list(f.sortie.mission.items))
        files[f"drone{f.drone + 1}_sortie{f.sortie.index}"] = str(path)
    stops = [{"stop_m": list(c.stop_m), "source": c.source, "makespan_s": c.makespan_s} for c in choices]
    data.update(files=files, other=other_data, truck_stops=stops,
                truck_route=[{"stop_m": list(d.stop_m), "arrive_s": 0.0, "leave_s": d.makespan_s}])
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    print(text)
    print()
    print(other_text)
    gain = 100.0 * (1.0 - d.makespan_s / other.makespan_s) if other.makespan_s > 0 else 0.0
    print(f"\n{d.mode} against {other.mode}: makespan {d.makespan_s:.0f} s vs {other.makespan_s:.0f} s "
          f"({-gain if d.mode == 'optimised' else gain:+.1f} %)")
    if len(choices) > 1:
        print("truck stops (makespan): " + "; ".join(
            f"{c.source} ({c.stop_m[0]:.0f}, {c.stop_m[1]:.0f}) {c.makespan_s:.0f} s" for c in choices))
    print(f"truck route: drive to ({d.stop_m[0]:.1f}, {d.stop_m[1]:.1f}, {d.stop_m[2]:.1f}) and stay "
          f"{d.makespan_s:.0f} s; every sortie flies from drone N's pad N")
    for k, v in files.items():
        print(f"{k}: {v}")
    return 0
