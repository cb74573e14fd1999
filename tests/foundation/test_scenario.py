"""Scenario loader: the reference city loads; every kind of bad input names file, field, value."""

import copy
from pathlib import Path

import pytest
import tomli_w

from protocol.city_csv import load_boxes_csv, load_points_csv
from protocol.obstacles import ObstacleSet
from protocol.scenario import Box, ScenarioError, load_scenario

REPO = Path(__file__).resolve().parents[2]
MANHATTAN = REPO / "missions" / "manhattan.toml"


def _minimal() -> dict:
    return {
        "name": "tiny",
        "home": {"lat_deg": 40.0, "lon_deg": -74.0},
        "truck": {"position_m": [0.0, 0.0, 2.0]},
        "city": {
            "bounds_min_m": [-100.0, -100.0, 0.0],
            "bounds_max_m": [100.0, 100.0, 120.0],
            "boxes": [{"min_m": [20.0, -10.0, 0.0], "size_m": [10.0, 20.0, 50.0]}],
        },
        "targets": [{"name": "A", "position_m": [40.0, 0.0, 20.0]}],
    }


def _write(tmp_path, data, name="s.toml") -> Path:
    p = tmp_path / name
    p.write_text(tomli_w.dumps(data))
    return p


def test_reference_city_loads_with_the_study_data():
    s = load_scenario(MANHATTAN)
    assert s.name == "manhattan"
    assert len(s.obstacles) == 68
    assert s.truck.position_m == pytest.approx((277.5, -550.0, 52.5), abs=0.01)
    assert [t.name for t in s.targets] == ["G1", "G2", "G3", "G4", "G5"]
    assert s.targets[0].position_m == pytest.approx((275.0, -262.5, 362.5), abs=0.01)
    assert s.targets[4].position_m == pytest.approx((-752.5, 1075.0, 395.0), abs=0.01)
    assert (s.home.lat_deg, s.home.lon_deg) == (40.7580, -73.9855)
    # Buildings stand on the ground (extend_to_ground), the lowest top 80 m (a 75 m box
    # raised 5 m), the highest 940 m.
    assert all(b.min_m[2] <= 0.0 for b in s.obstacles)
    tops = sorted(b.max_m[2] for b in s.obstacles)
    assert tops[0] == pytest.approx(80, abs=0.5) and tops[-1] == pytest.approx(940, abs=0.5)
    world = ObstacleSet(s.obstacles)
    assert min(world.clearance_m(t.position_m) for t in s.targets) == pytest.approx(15.0, abs=0.01)


def test_boxes_as_given_option_keeps_floating_boxes(tmp_path):
    text = MANHATTAN.read_text().replace("extend_to_ground = true", "extend_to_ground = false")
    p = tmp_path / "m.toml"
    p.write_text(text)
    s = load_scenario(p)
    assert sum(1 for b in s.obstacles if b.min_m[2] > 1.0) == 44


def test_study_csv_importer_scales_to_metres():
    boxes = load_boxes_csv(REPO / "tests" / "foundation" / "data" / "two_boxes.csv", scale=100)
    assert boxes == [Box((-1202.499, -117.5, 5.0), (400.0, 220.0, 600.0)),
                     Box((100.0, 200.0, 0.0), (10.0, 20.0, 30.0))]


def test_study_points_csv_reads_column_and_rows(tmp_path):
    (tmp_path / "start.csv").write_text("2.775\n-5.5\n0.525\n")
    (tmp_path / "t.csv").write_text("1,2,3\n4,5,6\n")
    assert load_points_csv(tmp_path / "start.csv", 100) == [(277.5, -550.0, 52.5)]
    assert load_points_csv(tmp_path / "t.csv", 1) == [(1, 2, 3), (4, 5, 6)]


def test_scenario_may_reference_a_study_csv(tmp_path):
    (tmp_path / "b.csv").write_text("0.2,-0.1,0,0.1,0.2,0.5\n")
    d = _minimal()
    del d["city"]["boxes"]
    d["city"]["boxes_csv"] = "b.csv"
    d["city"]["boxes_csv_scale"] = 100.0
    s = load_scenario(_write(tmp_path, d))
    assert s.obstacles == (Box((20.0, -10.0, 0.0), (10.0, 20.0, 50.0)),)


def _mutate(path_keys, value):
    d = _minimal()
    node = d
    for k in path_keys[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path_keys[-1]]
    else:
        node[path_keys[-1]] = value
    return d


BAD = [
    (("targets", 0, "position_m"), [25.0, 0.0, 20.0], "targets[0].position_m", "inside an obstacle"),
    (("targets", 0, "position_m"), [30.5, 0.0, 20.0], "targets[0].position_m", "from an obstacle"),
    (("targets", 0, "position_m"), [50.0, 0.0, -5.0], "targets[0].position_m", "below ground"),
    (("targets", 0, "position_m"), [500.0, 0.0, 5.0], "targets[0].position_m", "outside the city"),
    (("targets", 0, "position_m"), [50.0, float("nan"), 5.0], "targets[0].position_m[1]", "finite"),
    (("targets", 0, "position_m"), [50.0, float("inf"), 5.0], "targets[0].position_m[1]", "finite"),
    (("targets", 0, "position_m"), [50.0, 5.0], "targets[0].position_m", "list of 3"),
    (("targets", 0, "position_m"), "north", "targets[0].position_m", "list of 3"),
    (("targets", 0, "position_m"), [50.0, "x", 5.0], "targets[0].position_m[1]", "number"),
    (("targets", 0, "position_m"), KeyError, "targets[0].position_m", "missing"),
    (("targets", 0, "colour"), "red", "targets[0].colour", "unknown field"),
    (("home", "lat_deg"), 123.0, "home.lat_deg", "[-90, 90]"),
    (("home", "lat_deg"), True, "home.lat_deg", "must be a number"),
    (("home",), KeyError, "home", "missing"),
    (("truck", "position_m"), [0.0, 0.0, -1.0], "truck.position_m[2]", "below ground"),
    (("truck", "position_m"), [25.0, 0.0, 2.0], "truck.position_m", "obstacle"),
    (("city", "boxes", 0, "size_m"), [10.0, 0.0, 5.0], "city.boxes[0].size_m", "positive"),
    (("city", "bounds_max_m"), [100.0, -200.0, 120.0], "city.bounds_max_m[1]", "must exceed"),
    (("city", "meshes"), [{"file": "nope.obj"}], "city.meshes[0].file", "no such file"),
    (("limits",), {"battery_reserve_pct": 150.0}, "limits.battery_reserve_pct", "[0, 100)"),
    (("limits",), {"cruise_speed_mps": -1.0}, "limits.cruise_speed_mps", "positive"),
    (("limits",), {"speed": 3.0}, "limits.speed", "unknown field"),
    (("targets",), [], "targets", "non-empty"),
    (("weather",), 3, "weather", "unknown field"),
    (("wind",), 3, "wind", "must be a table"),
    (("wind",), {"speed_mps": -2.0}, "wind.speed_mps", "[0, 30]"),
    (("wind",), {"gusts": 2.0}, "wind.gusts", "unknown field"),
    (("wind",), {"seed": 1.5}, "wind.seed", "integer"),
    (("targets", 0, "parcel_kg"), 0.25, "targets[0].parcel_kg", "over the payload limit 0.200 kg"),
    (("targets", 0, "parcel_kg"), -0.1, "targets[0].parcel_kg", "positive"),
    (("parcels",), {"default_kg": 0.3}, "parcels.default_kg", "payload limit"),
    (("parcels",), {"default_kg": 0.0}, "parcels.default_kg", "positive"),
    (("battery",), {"mass_kg": 0.45, "capacity_mah": 5400.0}, "battery.mass_kg", "cannot lift off"),
    (("battery",), {"cells": 2.5}, "battery.cells", "integer"),
    (("battery",), {"capacity_mah": 0.0}, "battery.capacity_mah", "positive"),
    (("limits",), {"battery_capacity_wh": 60.0}, "limits.battery_capacity_wh", "cannot lift off"),
    (("truck", "pads_m"), [], "truck.pads_m", "at least one pad"),
    (("truck", "pads_m"), [[0.0, 0.0], [1.0, 0.0]], "truck.pads_m[1]", "overlaps pad 0"),
    (("truck", "pads_m"), [[0.0, 0.0], [0.0, "x"]], "truck.pads_m[1][1]", "number"),
    (("truck", "pads_m"), [[0.0, 0.0], 3.0], "truck.pads_m[1]", "list of 2"),
    (("truck", "pads_m"), [[0.0, 0.0], [0.0, 4.0]], "truck.holding_m", "missing"),
    (("truck",), {"position_m": [0.0, 0.0, 2.0], "pads_m": [[0.0, 0.0], [0.0, 4.0]],
                  "holding_m": [[-40.0, 0.0, 20.0]]}, "truck.holding_m", "one holding point per pad"),
    (("truck",), {"position_m": [0.0, 0.0, 2.0], "holding_m": [[5.0, 0.0, 20.0]]},
     "truck.holding_m[0]", "over the truck's column"),
    (("truck",), {"position_m": [0.0, 0.0, 2.0], "holding_m": [[-40.0, 0.0, 5.0]]},
     "truck.holding_m[0]", "takeoff altitude"),
    (("truck",), {"position_m": [0.0, 0.0, 2.0], "holding_m": [[-40.0, 0.0, 20.0], [-40.0, 8.0, 20.0]]},
     "truck.holding_m[1]", "holding point 0"),
    (("truck",), {"position_m": [0.0, 0.0, 2.0], "holding_m": [[24.0, 0.0, 20.0]]},
     "truck.holding_m[0]", "from an obstacle"),
    (("truck", "column_radius_m"), 0.0, "truck.column_radius_m", "positive"),
    (("truck", "pack_swap_s"), -1.0, "truck.pack_swap_s", "negative"),
    (("truck", "trailer"), 1, "truck.trailer", "unknown field"),
]


@pytest.mark.parametrize("keys,value,field,problem", BAD, ids=[f"{b[2]}-{b[3]}" for b in BAD])
def test_bad_input_names_file_field_and_problem(tmp_path, keys, value, field, problem):
    d = _mutate(keys, value)
    p = _write(tmp_path, d)
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    msg = str(e.value)
    assert msg.startswith(str(p)), msg
    assert field in msg and problem in msg, msg


def test_not_toml_and_missing_file(tmp_path):
    p = tmp_path / "x.toml"
    p.write_text("name = [unclosed")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(p)
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "absent.toml")


def test_minimal_scenario_loads_and_reference_is_not_mutated(tmp_path):
    d = _minimal()
    before = copy.deepcopy(d)
    s = load_scenario(_write(tmp_path, d))
    assert d == before
    assert s.limits.safety_margin_m == 5.0 and s.truck.pad.max_m[2] == pytest.approx(2.0)


def test_battery_parcels_and_wind_load_with_their_defaults_and_the_mass_adds_up(tmp_path):
    s = load_scenario(_write(tmp_path, _minimal()))
    assert s.battery.name.startswith("AscTec 3S 2100") and s.battery.capacity_wh == pytest.approx(23.31)
    assert s.empty_mass_kg == pytest.approx(0.5)  # the study's mass includes the stock pack
    assert s.payload_limit_kg == pytest.approx(0.2)
    assert all(t.parcel_kg == pytest.approx(0.05) for t in s.targets)
    assert s.wind.speed_mps == 0 and s.wind.describe() == "still air"
    d = _minimal()
    d["battery"] = {"name": "small", "capacity_mah": 1300.0, "mass_kg": 0.11}
    d["parcels"] = {"default_kg": 0.2}
    d["wind"] = {"speed_mps": 5.0, "from_deg": 90.0, "turbulence_mps": 0.7, "seed": 3}
    s = load_scenario(_write(tmp_path, d))
    assert s.empty_mass_kg == pytest.approx(0.44) and s.payload_limit_kg == pytest.approx(0.26)
    assert s.targets[0].parcel_kg == pytest.approx(0.2)
    # From the east: the air moves west.
    assert s.wind.velocity_mps == pytest.approx([-5.0, 0.0, 0.0], abs=1e-12)
    assert s.wind.turbulence_mps == 0.7 and s.wind.seed == 3
    d = _minimal()
    d["limits"] = {"battery_capacity_wh": 11.655}  # half the stock pack: half its mass
    s = load_scenario(_write(tmp_path, d))
    assert s.battery.mass_kg == pytest.approx(0.085) and s.battery.capacity_wh == pytest.approx(11.655)


def test_fleet_truck_has_its_pads_bed_and_holding_points_and_a_pad_view():
    s = load_scenario(REPO / "missions" / "manhattan_fleet.toml")
    t = s.truck
    assert len(t.pads_m) == 4 and len(t.holding_m) == 4 and t.pack_swap_s == 60.0
    bed = t.pad  # solid under every pad
    for i in range(4):
        x, y, z = t.pad_position_m(i)
        assert bed.min_m[1] <= y - 1.5 and y + 1.5 <= bed.min_m[1] + bed.size_m[1] + 1e-9
        assert z == pytest.approx(bed.size_m[2])
    seen = t.for_pad(2)  # the truck as the vehicle on pad 2 sees it: same bed, home on pad 2
    assert seen.position_m == t.pad_position_m(2) and seen.pads_m[0] == (0.0, 0.0)
    assert seen.pad == bed and seen.holding_points_m == t.holding_points_m
    world = ObstacleSet(s.obstacles)
    assert len(s.targets) == 20 and len({tg.name for tg in s.targets}) == 20
    assert min(world.clearance_m(tg.position_m) for tg in s.targets) >= 15.0
    assert min(world.clearance_m(h) for h in t.holding_points_m) >= 5.3
    ref = load_scenario(MANHATTAN)  # the reference keeps its single pad and five balconies
    assert ref.truck.pads_m == ((0.0, 0.0),) and len(ref.targets) == 5


def test_a_target_inside_a_closed_mesh_file_is_refused_naming_the_file(tmp_path):
    """``[[city.meshes]]`` OBJ buildings get the inside test of imported cities: FCL's distance is
    to a mesh's surface, so a balcony 8 m deep inside a 20 m block looked 8 m clear of it."""
    import trimesh

    block = trimesh.creation.box(extents=(20.0, 20.0, 40.0))
    block.apply_translation((60.0, 0.0, 20.0))
    block.export(tmp_path / "block.obj")
    facade = trimesh.Trimesh([[50, -30, 0], [50, 30, 0], [50, 30, 40], [50, -30, 40]], [[0, 1, 2], [0, 2, 3]])
    facade.export(tmp_path / "facade.obj")
    data = _minimal()
    data["city"]["boxes"] = []
    data["city"]["meshes"] = [{"file": "block.obj"}]
    data["targets"] = [{"name": "A", "position_m": [58.0, 0.0, 20.0]}]  # 8 m inside the block
    with pytest.raises(ScenarioError, match=r"targets\[0\]\.position_m.*inside an obstacle.*block\.obj"):
        load_scenario(_write(tmp_path, data))
    # an open surface (a facade alone) has no inside: a point behind it is judged by its distance
    data["city"]["meshes"] = [{"file": "facade.obj"}]
    data["targets"] = [{"name": "A", "position_m": [58.0, 0.0, 20.0]}]
    s = load_scenario(_write(tmp_path, data, "open.toml"))
    assert s.obstacle_set(include_truck_pad=False).building_containing((58.0, 0.0, 20.0)) == -1
