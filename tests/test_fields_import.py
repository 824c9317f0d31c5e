"""``sprayavoid fields import``: GeoJSON, KML and WKT fields, CRSs, the [geo] frame and bad input."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from pyproj import Transformer

from sprayavoid.cli.main import cli
from sprayavoid.mission.gis import LocalFrame, import_field, read_features, to_lonlat
from sprayavoid.mission.scenario import load_scenario, shipped_scenarios_dir

# a made-up concave field (local metres) with two keep-out zones, placed near 7.6° E, 47.5° N
OUTER = [(0, 0), (36, 0), (36, 28), (26, 28), (24, 12), (13, 12), (11, 28), (0, 28)]
HOLES = [[(3, 3), (8, 3), (8, 7), (3, 7)], [(27, 16), (31, 17), (30, 22)]]
POLE = (20.0, 5.0)
FRAME = LocalFrame("EPSG:4326", 7.6, 47.5)


def lonlat(pts) -> list[list[float]]:
    a = FRAME.to_lonlat(np.asarray(pts, dtype=float))
    ring = [[round(float(x), 9), round(float(y), 9)] for x, y in a]
    return ring + ring[:1]


def write_geojson(path: Path, outer, holes, pole=None, props=None) -> Path:
    feats = [{"type": "Feature", "properties": props or {"name": "test field"},
              "geometry": {"type": "Polygon", "coordinates": [outer, *holes]}}]
    if pole is not None:
        feats.append({"type": "Feature", "properties": {"role": "obstacle", "diameter_m": 0.3, "height_m": 8.0},
                      "geometry": {"type": "Point", "coordinates": pole}})
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return path


def write_kml(path: Path, outer, holes, pole) -> Path:
    def coords(ring):
        return " ".join(f"{x!r},{y!r},0" for x, y in ring)

    inner = "".join(f"<innerBoundaryIs><LinearRing><coordinates>{coords(h)}</coordinates></LinearRing></innerBoundaryIs>"
                    for h in holes)
    path.write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2"><Document>
 <Placemark><name>test field</name><Polygon>
  <outerBoundaryIs><LinearRing><coordinates>{coords(outer)}</coordinates></LinearRing></outerBoundaryIs>{inner}
 </Polygon></Placemark>
 <Placemark><name>pole</name><ExtendedData><Data name="role"><value>obstacle</value></Data>
  <Data name="diameter_m"><value>0.3</value></Data><Data name="height_m"><value>8</value></Data></ExtendedData>
  <Point><coordinates>{pole[0]!r},{pole[1]!r},0</coordinates></Point></Placemark>
</Document></kml>
""")
    return path


def write_wkt(path: Path, outer, holes) -> Path:
    def ring(r):
        return "(" + ", ".join(f"{x!r} {y!r}" for x, y in r) + ")"

    path.write_text(f"POLYGON ({', '.join(ring(r) for r in [outer, *holes])})\n")
    return path


def run_import(args: list[str]):
    return CliRunner().invoke(cli, ["fields", "import", *args], catch_exceptions=False)


def imported_table(tmp_path: Path, src: Path, *extra: str) -> dict:
    out = tmp_path / f"{src.stem}_{src.suffix[1:]}.toml"
    res = run_import([str(src), "--out", str(out), "--gap", "4", *extra])
    assert res.exit_code == 0, res.output
    return tomllib.loads(out.read_text())


def geometry_of(table: dict) -> tuple[np.ndarray, list[np.ndarray]]:
    b = table["mission"]["boustrophedon"]
    return np.asarray(b["polygon_m"]), [np.asarray(h) for h in b.get("holes_m", [])]


@pytest.fixture
def sources(tmp_path: Path) -> dict[str, Path]:
    outer, holes = lonlat(OUTER), [lonlat(h)[::-1] for h in HOLES]
    pole = lonlat([POLE])[0]
    return {
        "geojson": write_geojson(tmp_path / "field.geojson", outer, holes, pole),
        "kml": write_kml(tmp_path / "field.kml", outer, holes, pole),
        "wkt": write_wkt(tmp_path / "field.wkt", outer, holes),
        "pole_wkt": (tmp_path / "pole.wkt"),
        "pole": pole,
    }


def test_geojson_kml_wkt_give_the_same_scenario(tmp_path: Path, sources) -> None:
    sources["pole_wkt"].write_text(f"POINT ({sources['pole'][0]!r} {sources['pole'][1]!r})\n")
    tables = {
        "geojson": imported_table(tmp_path, sources["geojson"]),
        "kml": imported_table(tmp_path, sources["kml"]),
        "wkt": imported_table(tmp_path, sources["wkt"], "--obstacles", str(sources["pole_wkt"]),
                              "--obstacle-diameter", "0.3", "--obstacle-height", "8"),
    }
    ref_outer, ref_holes = geometry_of(tables["geojson"])
    assert len(ref_outer) == len(OUTER) and len(ref_holes) == 2
    for name, t in tables.items():
        outer, holes = geometry_of(t)
        assert outer.shape == ref_outer.shape and np.max(np.abs(outer - ref_outer)) <= 1e-3, name
        for h, rh in zip(holes, ref_holes, strict=True):
            assert h.shape == rh.shape and np.max(np.abs(h - rh)) <= 1e-3, name
        for key in ("origin_lon_deg", "origin_lat_deg"):
            assert abs(t["geo"][key] - tables["geojson"]["geo"][key]) < 1e-10
        (ob,) = t["obstacles"]
        assert ob["type"] == "cylinder" and ob["diameter_m"] == 0.3 and ob["height_m"] == 8.0
        assert np.max(np.abs(np.asarray(ob["center_m"]) - tables["geojson"]["obstacles"][0]["center_m"])) <= 1e-3
        assert {k: v for k, v in t["mission"]["boustrophedon"].items() if k not in ("polygon_m", "holes_m")} == \
            {k: v for k, v in tables["geojson"]["mission"]["boustrophedon"].items() if k not in ("polygon_m", "holes_m")}


def test_local_geometry_matches_the_metres_it_came_from(tmp_path: Path, sources) -> None:
    t = imported_table(tmp_path, sources["geojson"])
    outer, holes = geometry_of(t)
    # the same shape (to 2 mm), shifted so the origin is the centre of its lon/lat bounding box
    ref = np.asarray(OUTER, dtype=float)
    moved = outer - (outer.min(axis=0) - ref.min(axis=0))
    gap = np.min(np.hypot(*(moved[:, None, :] - ref[None, :, :]).transpose(2, 0, 1)), axis=1)
    assert len(outer) == len(ref) and np.max(gap) <= 2e-3
    assert np.all(np.abs(outer.max(axis=0) + outer.min(axis=0)) <= 2e-3)  # centred
    assert sorted(len(h) for h in holes) == [3, 4]


def test_projected_crs_twin_gives_the_same_local_geometry(tmp_path: Path) -> None:
    to_utm = Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True)

    def utm(ring):
        x, y = to_utm.transform([p[0] for p in ring], [p[1] for p in ring])
        return [[float(a), float(b)] for a, b in zip(x, y, strict=True)]

    outer, holes = lonlat(OUTER), [lonlat(h)[::-1] for h in HOLES]
    wgs = write_geojson(tmp_path / "wgs.geojson", outer, holes)
    proj = write_geojson(tmp_path / "utm.geojson", utm(outer), [utm(h) for h in holes])
    a = imported_table(tmp_path, wgs)
    b = imported_table(tmp_path, proj, "--crs", "EPSG:32632")
    (ao, ah), (bo, bh) = geometry_of(a), geometry_of(b)
    assert np.max(np.abs(ao - bo)) <= 0.1
    for x, y in zip(ah, bh, strict=True):
        assert np.max(np.abs(x - y)) <= 0.1
    assert b["geo"]["source_crs"] == "EPSG:32632"


def test_results_map_back_to_lonlat(tmp_path: Path, sources) -> None:
    t = imported_table(tmp_path, sources["geojson"])
    sc = load_scenario(tmp_path / "field_geojson.toml")
    outer, _ = geometry_of(t)
    back = to_lonlat(outer, sc.spec.geo)
    src = np.asarray(json.loads(sources["geojson"].read_text())["features"][0]["geometry"]["coordinates"][0][:-1])
    # the file's ring (any start vertex, any winding) comes back to ~1e-8° (≈ 1 mm)
    d = np.min(np.hypot(*(back[:, None, :] - src[None, :, :]).transpose(2, 0, 1)), axis=1)
    assert np.max(d) < 2e-8


def test_imported_scenario_flies_a_cell_route(tmp_path: Path, sources) -> None:
    imported_table(tmp_path, sources["geojson"])
    sc = load_scenario(tmp_path / "field_geojson.toml")
    plan = sc.coverage_plan()
    assert plan is not None and len(plan.cells) >= 2
    assert len(sc.keep_out_polygons()) == 2
    assert sc.obstacles[0].diameter_m == 0.3


@pytest.mark.parametrize(
    ("name", "content", "extra", "words"),
    [
        ("bowtie.geojson", {"type": "Polygon", "coordinates": [[[7.6, 47.5], [7.6004, 47.5003], [7.6004, 47.5],
                                                                [7.6, 47.5003], [7.6, 47.5]]]}, [],
         ["not a valid polygon", "Self-intersection"]),
        ("empty.geojson", {"type": "FeatureCollection", "features": []}, [], ["no field polygon"]),
        ("utm_as_wgs.geojson", {"type": "Polygon", "coordinates": [[[500000, 5260000], [500040, 5260000],
                                                                    [500040, 5260030], [500000, 5260000]]]}, [],
         ["not a longitude/latitude", "--crs"]),
        ("huge.geojson", {"type": "Polygon", "coordinates": [[[7.0, 47.0], [7.6, 47.0], [7.6, 47.3], [7.0, 47.0]]]}, [],
         ["km across", "allowed up to 5 km"]),
        ("field.geojson", {"type": "Polygon", "coordinates": [[[7.6, 47.5], [7.6004, 47.5], [7.6004, 47.5003],
                                                               [7.6, 47.5]]]}, ["--crs", "EPSG:99999999"], ["unknown CRS"]),
        ("field.geojson", {"type": "Polygon", "coordinates": [[[7.6, 47.5], [7.6004, 47.5], [7.6004, 47.5003],
                                                               [7.6, 47.5]]]}, ["--gap", "-1"], ["--gap"]),
        ("field.shp", {}, [], ["unknown file type"]),
        ("broken.geojson", None, [], ["not valid JSON"]),
    ],
)
def test_bad_input_is_one_clear_line(tmp_path: Path, name: str, content, extra: list[str], words: list[str]) -> None:
    src = tmp_path / name
    src.write_text("{ nope" if content is None else json.dumps(content))
    out = tmp_path / "out.toml"
    res = CliRunner().invoke(cli, ["fields", "import", str(src), "--out", str(out), *extra])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    assert "Traceback" not in res.output
    for w in words:
        assert w in lines[0], lines[0]
    if "--gap" not in extra and "--crs" not in extra:
        assert name in lines[0]
    assert not out.exists()


def test_multipolygon_needs_a_part(tmp_path: Path) -> None:
    a, b = lonlat([(0, 0), (20, 0), (20, 20)]), lonlat([(40, 0), (60, 0), (60, 20)])
    src = tmp_path / "two.geojson"
    src.write_text(json.dumps({"type": "MultiPolygon", "coordinates": [[a], [b]]}))
    res = CliRunner().invoke(cli, ["fields", "import", str(src), "--out", str(tmp_path / "o.toml")])
    assert res.exit_code == 2 and "--part" in res.output
    imp = import_field(src, part=1)
    assert len(imp.outer_m) == 3


def test_shipped_example_fields_are_their_gis_files_imported() -> None:
    """scenarios/fields/*.toml are exactly what `sprayavoid fields import` writes from gis/ (commands in docs/fields.md)."""
    root = shipped_scenarios_dir() / "fields"
    gis = root / "gis"
    for name in ("l_paddock", "u_meadow", "wedge_orchard"):
        shipped = tomllib.loads((root / f"{name}.toml").read_text())
        extra: list[str] = []
        if name == "wedge_orchard":
            extra = ["--keep-out", str(gis / "wedge_orchard_keep_out.kml"), "--obstacles", str(gis / "wedge_orchard_pylon.wkt"),
                     "--obstacle-diameter", "0.6", "--obstacle-height", "12"]
        imp = import_field(gis / f"{name}.geojson", keep_out_files=extra[1:2], obstacle_files=extra[3:4],
                           obstacle_diameter_m=0.6, obstacle_height_m=12.0)
        b = shipped["mission"]["boustrophedon"]
        assert [list(p) for p in imp.outer_m] == b["polygon_m"]
        assert [[list(p) for p in h] for h in imp.holes_m] == b.get("holes_m", [])
        assert "made up" in shipped["description"]


def test_read_features_roles_from_kml(tmp_path: Path, sources) -> None:
    feats = read_features(sources["kml"])
    assert [f.geometry.geom_type for f in feats] == ["Polygon", "Point"]
    assert feats[1].role == "obstacle" and feats[1].properties["diameter_m"] == 0.3
    assert len(feats[0].geometry.interiors) == 2


def test_docs_worked_example_is_the_shipped_scenario() -> None:
    doc = (Path(__file__).resolve().parents[1] / "docs" / "fields.md").read_text()
    block = doc.split("byte for byte):\n\n```toml\n")[1].split("```")[0]
    assert block == (shipped_scenarios_dir() / "fields" / "u_meadow.toml").read_text()


def _utm_ring(ring):
    to_utm = Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True)
    x, y = to_utm.transform([p[0] for p in ring], [p[1] for p in ring])
    return [[float(a), float(b)] for a, b in zip(x, y, strict=True)]


def test_geojson_crs_member_and_mixed_crs_files(tmp_path: Path) -> None:
    outer, holes = lonlat(OUTER), [lonlat(h)[::-1] for h in HOLES]
    wgs = import_field(write_geojson(tmp_path / "wgs.geojson", outer, holes))
    # a projected file that names its CRS (the 2008 GeoJSON `crs` member) needs no --crs
    named = tmp_path / "named.geojson"
    obj = {"type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32632"}},
           "features": [{"type": "Feature", "properties": {},
                         "geometry": {"type": "Polygon", "coordinates": [_utm_ring(outer), *[_utm_ring(h) for h in holes]]}}]}
    named.write_text(json.dumps(obj))
    got = import_field(named)
    assert np.max(np.abs(np.asarray(got.outer_m) - np.asarray(wgs.outer_m))) <= 0.1
    res = CliRunner().invoke(cli, ["fields", "import", str(named), "--out", str(tmp_path / "o.toml"), "--crs", "EPSG:4326"])
    assert res.exit_code == 2 and "disagrees with the file's own CRS" in res.output
    # a WGS84 field with its keep-out zones in a projected file of their own
    bare = import_field(write_geojson(tmp_path / "bare.geojson", outer, []))
    assert bare.holes_m == []
    zones = tmp_path / "zones.geojson"
    zones.write_text(json.dumps({"type": "FeatureCollection",
                                 "crs": {"type": "name", "properties": {"name": "EPSG:32632"}},
                                 "features": [{"type": "Feature", "properties": {},
                                               "geometry": {"type": "Polygon", "coordinates": [_utm_ring(h)]}}
                                              for h in holes]}))
    mixed = import_field(tmp_path / "bare.geojson", keep_out_files=[zones])
    assert len(mixed.holes_m) == 2
    for a, b in zip(mixed.holes_m, wgs.holes_m, strict=True):
        assert np.max(np.abs(np.asarray(a) - np.asarray(b))) <= 0.1


def test_docs_worked_example_import_output(tmp_path: Path) -> None:
    doc = (Path(__file__).resolve().parents[1] / "docs" / "fields.md").read_text()
    command = "$ sprayavoid fields import scenarios/fields/gis/u_meadow.geojson --out u_meadow.toml --gap 4 --speed 4\n"
    block = doc.split(command)[1]
    shown = [ln for ln in block.split("```")[0].splitlines() if not ln.strip().startswith("written")]
    src = shipped_scenarios_dir() / "fields" / "gis" / "u_meadow.geojson"
    res = run_import([str(src), "--out", str(tmp_path / "u_meadow.toml"), "--gap", "4", "--speed", "4"])
    printed = [ln for ln in res.output.splitlines() if not ln.strip().startswith("written")]
    assert printed == shown
