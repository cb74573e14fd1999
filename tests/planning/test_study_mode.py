"""``gcs bench planner --study``: the study's planner as described, flown in a real sitl for flight time."""

from __future__ import annotations

import json

import pytest
import tomli_w

from gcs.bench import planner as bench_planner
from gcs.bench.study import STUDY_CONFIG
from gcs.cli import main as gcs_main


def _study_city(path):
    """A small city with five balconies in the open (the study's legs end at the balcony itself).

    A 4 Wh pack: a route the battery cannot fly at once is flown in sorties.
    """
    data = {
        "name": "study-test",
        "home": {"lat_deg": 40.758, "lon_deg": -73.9855, "alt_amsl_m": 0.0},
        "truck": {"position_m": [0.0, 0.0, 3.0], "pad_size_m": [3.0, 3.0]},
        "targets": [
            {"name": f"G{i + 1}", "position_m": p}
            for i, p in enumerate([[45.0, 0.0, 15.0], [45.0, 40.0, 20.0], [-30.0, 40.0, 15.0],
                                   [-30.0, -30.0, 20.0], [20.0, -40.0, 15.0]])
        ],
        "city": {
            "bounds_min_m": [-80.0, -80.0, 0.0],
            "bounds_max_m": [80.0, 80.0, 60.0],
            "boxes": [
                {"min_m": [15.0, -15.0, 0.0], "size_m": [15.0, 30.0, 40.0]},
                {"min_m": [-10.0, 15.0, 0.0], "size_m": [20.0, 10.0, 30.0]},
            ],
        },
        "limits": {"safety_margin_m": 2.0, "takeoff_altitude_m": 5.0, "battery_capacity_wh": 4.0},
    }
    path.write_bytes(tomli_w.dumps(data).encode())
    return path


def test_study_config_is_the_study_planner():
    c = STUDY_CONFIG
    assert c.funnel_density == "study" and c.reach_min_frac < 1.0 and c.cube_half_edge_max_m is not None
    assert c.candidates == 1 and not c.try_straight_first and not c.shortcut and not c.complete


@pytest.mark.timeout(240)
def test_study_mode_plans_flies_and_says_where_the_funnel_wins(tmp_path, capsys):
    city = _study_city(tmp_path / "city.toml")
    png = tmp_path / "study.png"
    args = ["--study", "--runs", "1", "--scenario", str(city), "--json", "--plot", str(png)]
    code = gcs_main(["bench", "planner", *args, "--out", str(tmp_path / "flights")])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["samplers"]) == {"funnel", "uniform"} and out["runs"] == 1
    for sampler in ("funnel", "uniform"):
        legs = out["samplers"][sampler]["legs"]
        assert list(legs) == list(bench_planner.LEGS)
        for leg in legs.values():
            assert leg["planned"] == 1 and leg["flown"] == 1
            assert leg["flight_time_s_median"] > 0 and leg["study"]["runs"] in (10, 20)
            # No straight-segment shortcut: even a free straight leg grows a tree.
            assert leg["iterations_median"] >= 1
    # The 4 Wh pack cannot fly the uniform sampler's longer route at once: it goes in sorties.
    sorties = [r["sorties"] for sm in out["samplers"].values() for r in sm["runs"]]
    assert min(sorties) >= 1 and max(sorties) >= 2
    assert len(out["verdict"]) == 5 and any("flight time" in v for v in out["verdict"])
    assert "not measured" not in out["verdict"][-1]
    assert png.stat().st_size > 10_000
