"""The faults a sitl can inject, as a ground station asks for them: ``sitl --list-faults``.

A campaign (``gcs campaign``) flies faults through the simulator's flags and
must know which ones this installation's ``sitl`` has, without importing the
simulator (the ground station never does). It asks the program:
``sitl --list-faults`` prints :func:`fault_list_json` of the flags its parser
really accepts, and :func:`parse_fault_list` reads that answer back. The flag
names and what each injects are written once, in :data:`FAULT_FLAGS`.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass

LIST_FAULTS_FLAG = "--list-faults"


@dataclass(frozen=True)
class FaultFlag:
    flag: str
    """The sitl's command-line flag."""
    fault: str
    """What it injects (a campaign fault kind, or ``wind``)."""


FAULT_FLAGS: tuple[FaultFlag, ...] = (
    FaultFlag("--gps-outage", "gps_outage"),
    FaultFlag("--battery-pct", "low_battery"),
    FaultFlag("--wind-speed", "wind"),
    FaultFlag("--wind-from", "wind"),
    FaultFlag("--turbulence", "turbulence"),
    FaultFlag("--turbulence-length", "turbulence"),
    FaultFlag("--wind-seed", "turbulence"),
)


def fault_list_json(accepted_flags: Iterable[str]) -> str:
    """The answer to ``--list-faults``: every fault flag of :data:`FAULT_FLAGS` the parser accepts."""
    have = set(accepted_flags)
    return json.dumps({"faults": [{"flag": f.flag, "fault": f.fault} for f in FAULT_FLAGS if f.flag in have]})


def parse_fault_list(text: str) -> dict[str, str]:
    """``--list-faults`` output -> {flag: fault}; ValueError naming what is wrong with it."""
    try:
        data = json.loads(text)
        rows = data["faults"]
        return {str(r["flag"]): str(r["fault"]) for r in rows}
    except (ValueError, KeyError, TypeError) as e:
        raise ValueError(f"sitl {LIST_FAULTS_FLAG}: not a fault list ({type(e).__name__}: {e}): "
                         f"{text[:80]!r}") from None


__all__ = ["FAULT_FLAGS", "LIST_FAULTS_FLAG", "FaultFlag", "fault_list_json", "parse_fault_list"]
