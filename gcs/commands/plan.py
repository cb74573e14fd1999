"""``gcs plan``: plan every leg, write the QGC WPL mission and the map picture."""

from __future__ import annotations

import json
from pathlib import Path

from gcs.commands.args import add_city_args, add_wind_args, city_options, plan_options, wind_options
from gcs.commands.common import EXIT_FAILED, CliError, info, make_out_dir


def register(sub) -> None:
    sp = sub.add_parser("plan", help="plan every leg, write the QGC WPL mission and the map picture")
    sp.add_argument("scenario", help="scenario TOML file (e.g. missions/manhattan.toml)")
    sp.add_argument("--out", default="out/plan", help="output folder (default out/plan)")
    sp.add_argument("--json", action="store_true", help="machine-readable output")
    add_city_args(sp)
    add_wind_args(sp, "the forecast planned with")
    sp.set_defaults(func=run)


def load_scenario_of(args):
    """The scenario a plan/fly/demo command's arguments describe (city, targets, forecast wind)."""
    from gcs.mission.delivery_plan import apply_wind, load_city

    return apply_wind(load_city(city_options(args)), wind_options(args))


def run(args) -> int:
    from gcs.mission.delivery_plan import plan_delivery, sorties_table, write_plan_map, write_sortie_missions
    from gcs.mission.sorties import SortieError

    out = make_out_dir(Path(args.out))  # before planning: fail fast
    scenario = load_scenario_of(args)
    try:
        sorties = plan_delivery(scenario, plan_options(args), log=info)
    except SortieError as e:
        raise CliError(f"mission refused: {e}", EXIT_FAILED) from None
    table, data = sorties_table(sorties, scenario)
    files = write_sortie_missions(out, sorties)
    files["map"] = str(out / "map.png")
    write_plan_map(out / "map.png", sorties, scenario, data["total_length_m"])
    data.update(files=files, refused=None, items=sum(len(s.mission.items) for s in sorties),
                seed=sorties[0].seed)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(table)
        for k, v in files.items():
            print(f"{k}: {v}")
    return 0
