"""The ``gcs`` command: plan, upload, fly, demo, replay and bench delivery missions.

This module only assembles the command modules of :mod:`gcs.commands` (each adds
its own parser and runs the library's use cases) and maps errors to exit codes.

Every failure a person can cause (missing or bad files, bad addresses, bad
numbers, a vehicle that does not answer or rejects the mission, a mission over
the energy budget) ends with one ``gcs CMD: error: ...`` line naming what is
wrong and a non-zero exit code, never a traceback. Exit codes: 0 success,
1 the job ran but failed (a delivery failed, energy refused), 2 bad input,
3 the vehicle did not answer / refused, 130 Ctrl-C.
"""

from __future__ import annotations

import argparse
import sys

from gcs.commands import bench, campaign, city, fly, plan, relay, replay, upload
from gcs.commands.common import EXIT_FAILED, EXIT_INPUT, EXIT_INTERRUPTED, EXIT_VEHICLE, CliError

__all__ = ["EXIT_FAILED", "EXIT_INPUT", "EXIT_INTERRUPTED", "EXIT_VEHICLE", "CliError", "build_parser",
           "entry", "main"]

COMMANDS = (plan, upload, fly, campaign, replay, bench, relay, city)
"""In the order ``gcs --help`` lists them (``fly`` adds ``fly`` and ``demo``)."""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gcs", description="Drone-delivery ground station.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMANDS:
        module.register(sub)
    return p


def _known_errors() -> tuple[tuple[type, int], ...]:
    """Exception types that are a person's input or the vehicle, with their exit codes."""
    from gcs.flight.fly import VehicleError
    from gcs.flight.sitl_launcher import SitlError
    from gcs.logs.replay import ReplayError
    from gcs.logs.tlog import TlogError
    from gcs.mission.builder import EnergyBudgetError, MissionBuildError
    from gcs.mission.delivery_plan import DeliveryPlanError
    from gcs.mission.sorties import SortieError
    from gcs.planning.funnel_rrt_star import PlanningError
    from protocol.scenario import ScenarioError
    from protocol.wpl import MissionFileError

    return (
        (EnergyBudgetError, EXIT_FAILED), (SortieError, EXIT_FAILED), (MissionBuildError, EXIT_INPUT),
        (ScenarioError, EXIT_INPUT), (DeliveryPlanError, EXIT_INPUT),
        (ReplayError, EXIT_INPUT), (TlogError, EXIT_INPUT), (MissionFileError, EXIT_INPUT),
        (VehicleError, EXIT_VEHICLE), (SitlError, EXIT_FAILED), (PlanningError, EXIT_FAILED),
        (OSError, EXIT_INPUT),
    )


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except CliError as e:
        print(f"gcs {args.command}: error: {e}", file=sys.stderr)
        return e.code
    except KeyboardInterrupt:
        print(f"\ngcs {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:
        for typ, code in _known_errors():
            if isinstance(e, typ):
                print(f"gcs {args.command}: error: {e}", file=sys.stderr)
                return code
        raise


def entry() -> None:
    """The process entry point (console script and ``python -m``): main(), then a fast exit."""
    from protocol.process_exit import run_and_exit

    run_and_exit(main)


if __name__ == "__main__":
    entry()
