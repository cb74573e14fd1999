"""Shared fixtures: the reference scenario, a RoutePlan-shaped straight-line route, real sitl vehicles."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from gcs.flight.sitl_launcher import SitlLauncher
from protocol.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
MANHATTAN = ROOT / "missions" / "manhattan.toml"
FIVE_BALCONIES = Path(__file__).resolve().parent / "data" / "five_balconies.toml"
"""A small test city: five balconies within ~60 m of the truck (a five-parcel demo in seconds)."""
FIVE_BALCONIES_REL = FIVE_BALCONIES.relative_to(ROOT)


@dataclass
class FakeLeg:
    name: str
    start_m: np.ndarray
    goal_m: np.ndarray
    waypoints_m: np.ndarray
    stats: object = None


@dataclass
class FakeRoute:
    legs: list = field(default_factory=list)


def straight_route(scenario, n_mid: int = 1) -> FakeRoute:
    """Truck -> targets -> truck with ``n_mid`` evenly spaced midpoints per leg (not collision-checked)."""
    lim = scenario.limits
    above = np.array(scenario.truck.position_m) + [0, 0, lim.takeoff_altitude_m]
    stops = [above] + [np.array(t.position_m) for t in scenario.targets] + [above]
    names = ["truck"] + [t.name for t in scenario.targets] + ["truck"]
    legs = []
    for i in range(len(stops) - 1):
        a, b = stops[i], stops[i + 1]
        s = np.linspace(0, 1, n_mid + 2)[:, None]
        legs.append(FakeLeg(f"{names[i]}->{names[i + 1]}", a, b, a + (b - a) * s))
    return FakeRoute(legs)


@pytest.fixture(scope="session")
def manhattan():
    return load_scenario(MANHATTAN)


@contextlib.contextmanager
def running_sitl(log_path: Path, *extra_args: str, scenario: Path = FIVE_BALCONIES,
                 speedup: str = "1") -> Iterator[SitlLauncher]:
    """A real ``sitl`` process on 127.0.0.1 (OS-chosen port), stopped on exit.

    Real time (speed-up 1) unless asked: the upload tests fly nothing, and a
    real-time vehicle leaves the two cores to the tests.
    """
    with SitlLauncher(scenario, log_path, speedup=speedup, seed=1, extra_args=extra_args) as sitl:
        yield sitl


@pytest.fixture(scope="session")
def sitl_port(tmp_path_factory) -> Iterator[int]:
    """One shared real vehicle for upload tests (none of them arms it)."""
    with running_sitl(tmp_path_factory.mktemp("sitl") / "sitl.log") as sitl:
        yield sitl.port


@pytest.fixture(scope="session")
def five_plan(tmp_path_factory) -> Path:
    """``gcs plan`` of the five-balcony test city: the folder with mission.waypoints and map.png."""
    from gcs.cli import main

    out = tmp_path_factory.mktemp("plan5")
    assert main(["plan", str(FIVE_BALCONIES), "--out", str(out), "--json"]) == 0
    return out
