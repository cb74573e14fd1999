"""gcs city import: every format from small real samples (tests/city/data/README.md)."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from gcs.city.importer import Cut, import_city
from gcs.city.sources import read_city_model, read_cityjson
from gcs.cli import main
from protocol.city_file import read_city, read_city_meta
from protocol.scenario import BuildingMesh, ScenarioError, load_scenario

DATA = Path(__file__).parent / "data"
BAG = DATA / "3dbag_tile_901_trimmed.city.jsonl"
HAMBURG_ID = "DEHHALKAJ0000ytX"


def _bag_as_document(version: str) -> str:
    """The 3D BAG sample's buildings as one CityJSON document of ``version`` (1.0 or 2.0)."""
    lines = [json.loads(x) for x in BAG.read_text().splitlines() if x.strip()]
    head = lines[0]
    scale, translate = np.array(head["transform"]["scale"]), np.array(head["transform"]["translate"])
    objects, verts = {}, []
    for feat in lines[1:]:
        base = len(verts)
        if version == "1.0":  # 1.0 allows real coordinates without a transform
            verts += (np.array(feat["vertices"]) * scale + translate).tolist()
        else:
            verts += feat["vertices"]

        def shift(b, base=base):
            return [shift(x) for x in b] if isinstance(b, list) else b + base

        for oid, obj in feat["CityObjects"].items():
            obj = dict(obj)
            geoms = []
            for g in obj.get("geometry", []):
                g = dict(g, boundaries=shift(g["boundaries"]))
                g.pop("semantics", None)
                if version == "1.0":
                    g["lod"] = float(g["lod"])
                geoms.append(g)
            obj["geometry"] = geoms
            objects[oid] = obj
    doc = {"type": "CityJSON", "version": version, "CityObjects": objects, "vertices": verts}
    if version == "1.0":
        doc["metadata"] = {"referenceSystem": "urn:ogc:def:crs:EPSG::7415"}
    else:
        doc["transform"] = head["transform"]
        doc["metadata"] = {"referenceSystem": "https://www.opengis.net/def/crs/EPSG/0/7415"}
    return json.dumps(doc)


def test_cityjsonseq_3dbag_tile_imports_every_building_with_its_id():
    src = read_city_model(BAG)
    assert src.crs == "EPSG:7415" and "1.1" in src.format
    city = import_city(src)
    assert len(city.buildings) == 52
    assert all(b.source_id.startswith("NL.IMBAG.Pand.") for b in city.buildings)
    assert city.open_meshes == 0  # 3D BAG solids are watertight
    # Delft area, not Rotterdam (about 52.01 N, 4.32 E)
    assert abs(city.origin.lat_deg - 52.006) < 0.01 and abs(city.origin.lon_deg - 4.322) < 0.01
    tops = [b.vertices_m[:, 2].max() for b in city.buildings]
    assert min(b.vertices_m[:, 2].min() for b in city.buildings) == 0.0  # standing on the ground
    assert 3.0 < np.median(tops) < 20.0  # houses and small blocks


@pytest.mark.parametrize("version", ["1.0", "2.0"])
def test_cityjson_1_0_and_2_0_documents_give_the_same_buildings(version):
    ref = import_city(read_city_model(BAG))
    city = import_city(read_cityjson(_bag_as_document(version), f"bag-{version}.city.json"))
    assert [b.source_id for b in city.buildings] == [b.source_id for b in ref.buildings]
    assert city.triangles == ref.triangles
    for a, b in zip(city.buildings, ref.buildings, strict=True):
        assert np.allclose(a.vertices_m.max(axis=0), b.vertices_m.max(axis=0), atol=0.01)


@pytest.mark.parametrize("name, lod_top", [("hamburg_DEHHALKAJ0000ytX_lod1.gml", 19.3),
                                           ("hamburg_DEHHALKAJ0000ytX_lod2.gml", 23.4),
                                           ("hamburg_DEHHALKAJ0000ytX.city.json", 23.4)])
def test_citygml_lod1_lod2_and_cityjson_of_one_hamburg_building(name, lod_top):
    src = read_city_model(DATA / name)
    assert src.crs == "EPSG:25832"
    city = import_city(src)
    (b,) = city.buildings
    assert b.source_id == HAMBURG_ID
    assert b.closed  # LoD2 polygons meet in T-junctions: closed, though not watertight
    assert abs(float(b.vertices_m[:, 2].max()) - lod_top) < 0.1
    assert abs(city.origin.lat_deg - 53.5515) < 0.001 and abs(city.origin.lon_deg - 9.9777) < 0.001
    footprint = b.vertices_m.max(axis=0)[:2] - b.vertices_m.min(axis=0)[:2]
    assert 10 < footprint.min() and footprint.max() < 20  # a 13 x 15 m building


def test_openstreetmap_pbf_and_xml_heights_from_tags():
    city = import_city(read_city_model(DATA / "helsinki.osm.pbf"))
    assert len(city.buildings) == 435
    assert city.heights_from == {"default": 285, "height": 12, "levels": 138}
    assert all(b.source_id.startswith(("way/", "relation/")) and b.closed for b in city.buildings)
    assert 20_000 < city.triangles < 30_000
    xml = import_city(read_city_model(DATA / "helsinki_centre.osm"))
    assert len(xml.buildings) == 77 and xml.skipped == {"building=roof": 1}  # 78 ways
    ids = {b.source_id for b in city.buildings}
    assert {b.source_id for b in xml.buildings} <= ids


def test_cut_by_centre_and_radius_and_by_bbox():
    src = read_city_model(DATA / "helsinki.osm.pbf")
    near = import_city(src, Cut(centre_deg=(60.1685, 24.9450), radius_m=250.0))
    assert 0 < len(near.buildings) < 435
    for b in near.buildings:  # centres within the radius (origin at the centre)
        c = b.vertices_m.mean(axis=0)
        assert np.hypot(c[0], c[1]) < 250.0 + 60.0
    box = import_city(src, Cut(bbox_deg=(24.940, 60.166, 24.950, 60.171)))
    assert 77 <= len(box.buildings) <= 120  # centres in the box (77 lie wholly inside it)
    with pytest.raises(ScenarioError, match="no building in the cut area"):
        import_city(src, Cut(centre_deg=(48.85, 2.35), radius_m=100.0))
    with pytest.raises(ScenarioError, match="W < E"):
        Cut(bbox_deg=(25.0, 60.0, 24.0, 61.0))


def test_cli_import_writes_one_city_file_and_a_scenario_that_loads(tmp_path, capsys):
    out = tmp_path / "delft"
    assert main(["city", "import", str(BAG), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "truck at (" in err and "open-ground point" in err
    assert "B1 at (" in err and "building NL.IMBAG.Pand." in err and "storey" in err
    buildings = read_city(out / "city.npz")
    assert len(buildings) == 52 and all(isinstance(b, BuildingMesh) for b in buildings)
    assert read_city_meta(out / "city.npz")["crs"] == "EPSG:7415"
    sc = load_scenario(out / "scenario.toml")
    assert sc.gps.city_shading is True
    assert len(sc.targets) == 5
    assert {o.source_id for o in sc.obstacles} == {b.source_id for b in buildings}
    data = tomllib.loads((out / "scenario.toml").read_text())
    assert data["city"]["buildings"] == "city.npz"


def test_cli_bad_inputs_name_what_is_wrong(tmp_path, capsys):
    bad = tmp_path / "x.city.json"
    bad.write_text('{"type": "CityJSON", "version": "1.1", "CityObjects": {}, "vertices": []}')
    assert main(["city", "import", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "referenceSystem" in capsys.readouterr().err
    bad.write_text("{ not json")
    assert main(["city", "import", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    assert main(["city", "import", str(tmp_path / "none.gml"), "--out", str(tmp_path / "o")]) == 2
    assert "no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["city", "import", str(BAG), "--out", str(tmp_path / "o"), "--bbox", "1,2,3"])


def test_cli_balconies_proposes_again_and_writes_the_targets(tmp_path, capsys):
    out = tmp_path / "delft"
    assert main(["city", "import", str(BAG), "--out", str(out), "--balconies", "2"]) == 0
    capsys.readouterr()
    sc_path = out / "scenario.toml"
    assert main(["city", "balconies", str(sc_path), "--storeys", "1", "--count", "3", "--write"]) == 0
    text = capsys.readouterr().out
    assert text.count("storey 1 at 4.0 m") == 3 and "wrote 3 targets" in text
    sc = load_scenario(sc_path)
    assert [t.name for t in sc.targets] == ["B1", "B2", "B3"]
    assert all(abs(t.position_m[2] - 4.0) < 1e-9 for t in sc.targets)
    assert main(["city", "balconies", str(sc_path), "--storeys", "60"]) == 2  # no building that tall
    assert "no facade at storeys [60]" in capsys.readouterr().err


def test_gps_table_is_validated(tmp_path):
    out = tmp_path / "delft"
    assert main(["city", "import", str(BAG), "--out", str(out)]) == 0
    p = out / "scenario.toml"
    data = tomllib.loads(p.read_text())
    data["gps"] = {"city_shading": "yes"}
    p.write_text(tomli_w.dumps(data))
    with pytest.raises(ScenarioError, match=r"gps.city_shading = 'yes': must be true or false"):
        load_scenario(p)
    data["gps"] = {"shading": True}
    p.write_text(tomli_w.dumps(data))
    with pytest.raises(ScenarioError, match=r"gps.shading: unknown field"):
        load_scenario(p)
    data["gps"] = {"city_shading": False}
    p.write_text(tomli_w.dumps(data))
    assert load_scenario(p).gps.city_shading is False


def test_a_file_without_its_crs_needs_crs_and_then_lands_in_the_same_place():
    from gcs.city.sources import read_citygml

    text = (DATA / "hamburg_DEHHALKAJ0000ytX_lod2.gml").read_text()
    bare = text.replace('srsName="epsg:25832"', "")
    assert "srsName" not in bare
    with pytest.raises(ScenarioError, match="no srsName in the file: give the CRS with --crs EPSG:n"):
        read_citygml(bare, "bare.gml")
    a = import_city(read_citygml(bare, "bare.gml", crs="EPSG:25832"))
    b = import_city(read_city_model(DATA / "hamburg_DEHHALKAJ0000ytX_lod2.gml"))
    assert (a.origin.lat_deg, a.origin.lon_deg) == (b.origin.lat_deg, b.origin.lon_deg)
    with pytest.raises(ScenarioError, match="coordinate system 'EPSG:999999'"):
        import_city(read_citygml(bare, "bare.gml", crs="EPSG:999999"))
