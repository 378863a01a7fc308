//! Buildings from GeoJSON written by GDAL's `ogr2ogr` (reprojected from a UTM zone to WGS84):
//! obstruction of the WiFi map, no-fly volumes in the plan, the probe's columns, LoS from the
//! map for the 3GPP models, and bad files refused naming the file and the feature.
//!
//! `ogr2ogr` comes from `gdal-bin` (installed by `.ci/run`). Without it the GDAL test says it is
//! skipped, except under `CI=true`, where it fails.

use crate::common;

use std::path::Path;
use std::process::Command;

use common::*;
use trackplan::geo::{utm_forward, LocalTangentPlane};

const ORIGIN: (f64, f64) = (45.5, 7.25);

/// The demo (4 stations, 250 m square, drone at 10 m) at 45.5 N, 7.25 E, with `extra` appended.
fn demo_scenario(dir: &Path, name: &str, extra: &str) {
    let (text, _) = ok_in(dir, &["scenario", "--preset", "demo", "--bs", "4"]);
    std::fs::write(
        dir.join(name),
        format!(
            "{text}\n[geo]\norigin_lat_deg = {}\norigin_lon_deg = {}\n{extra}",
            ORIGIN.0, ORIGIN.1
        ),
    )
    .unwrap();
}

/// A rectangle of the area's metres as a WKT polygon in UTM zone 32 N.
fn utm_wkt(x0: f64, y0: f64, x1: f64, y1: f64) -> String {
    let plane = LocalTangentPlane::new(ORIGIN.0, ORIGIN.1, 0.0).unwrap();
    let pts: Vec<String> = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
        .iter()
        .map(|&(x, y)| {
            let (lat, lon) = plane.to_geodetic(x, y);
            let (e, n) = utm_forward(lat, lon, 32, true);
            format!("{e:.3} {n:.3}")
        })
        .collect();
    format!("POLYGON (({}))", pts.join(", "))
}

/// `b.geojson` made by `ogr2ogr` from a CSV of UTM polygons: a 30 m block at the centre of the
/// area, and a low shed.
fn ogr_buildings(dir: &Path) {
    let csv = format!(
        "id,height_m,WKT\nblock,30,\"{}\"\nshed,3,\"{}\"\n",
        utm_wkt(95.0, 95.0, 155.0, 155.0),
        utm_wkt(200.0, 20.0, 210.0, 30.0)
    );
    std::fs::write(dir.join("b.csv"), csv).unwrap();
    let out = Command::new("ogr2ogr")
        .args([
            "-f",
            "GeoJSON",
            "-s_srs",
            "EPSG:32632",
            "-t_srs",
            "EPSG:4326",
            "-oo",
            "GEOM_POSSIBLE_NAMES=WKT",
            "-oo",
            "KEEP_GEOM_COLUMNS=NO",
            "-oo",
            "AUTODETECT_TYPE=YES",
            "-lco",
            "COORDINATE_PRECISION=9",
            "b.geojson",
            "b.csv",
        ])
        .current_dir(dir)
        .output()
        .expect("cannot run ogr2ogr");
    assert!(
        out.status.success(),
        "ogr2ogr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn buildings_written_by_ogr2ogr_obstruct_the_map_and_are_flown_around() {
    if !require_tool("ogr2ogr") {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    ogr_buildings(d);
    let geojson = read_text(&d.join("b.geojson"));
    assert!(geojson.contains("\"height_m\": 30"), "{geojson}");
    demo_scenario(d, "s.toml", "\n[buildings]\nfile = \"b.geojson\"\n");
    demo_scenario(d, "flat.toml", "");
    ok_in(d, &["coverage", "s.toml", "--out", "with.csv"]);
    ok_in(d, &["coverage", "flat.toml", "--out", "f.csv"]);
    let with = read_text(&d.join("with.csv"));
    let flat = read_text(&d.join("f.csv"));
    assert!(!flat.lines().next().unwrap().contains("obstruction_db"));
    assert!(with.lines().next().unwrap().ends_with(",obstruction_db"));
    let without_column: String = with
        .lines()
        .map(|l| format!("{}\n", l.rsplit_once(',').unwrap().0))
        .collect();
    let rows = parse_coverage_csv(&without_column);
    let flat_rows = parse_coverage_csv(&flat);
    let obstruction: Vec<f64> = with
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(obstruction.iter().all(|&o| o >= 0.0));
    assert!(obstruction.iter().filter(|&&o| o > 6.0).count() > 5);
    // A building never raises the power; somewhere it lowers it.
    for (r, f) in rows.iter().zip(&flat_rows) {
        assert!(r.sinr_db <= f.sinr_db + 1e-9, "AU {}", r.id);
    }
    assert!(rows
        .iter()
        .zip(&flat_rows)
        .any(|(r, f)| r.sinr_db < f.sinr_db - 3.0));
    // The plan flies around the block (the drone at 10 m is below its 30 m roof): no path point
    // inside it, and the flat plan does cross it.
    for (file, inside_expected) in [("s.toml", false), ("flat.toml", true)] {
        ok_in(d, &["plan", file, "--delta", "0.5", "--out", "p.json"]);
        let plan = read_json(&d.join("p.json"));
        let points = plan["path"]["points"]
            .as_array()
            .or_else(|| plan["path"].as_array())
            .cloned()
            .unwrap_or_default();
        assert!(!points.is_empty(), "{plan}");
        let inside = points.iter().any(|p| {
            let (x, y) = (p["x_m"].as_f64().unwrap(), p["y_m"].as_f64().unwrap());
            (95.0..=155.0).contains(&x) && (95.0..=155.0).contains(&y)
        });
        assert_eq!(inside, inside_expected, "{file}");
    }
    // The probe names what decided each link, and its loss.
    let (text, _) = ok_in(d, &["probe", "s.toml", "--at", "200,200", "--json"]);
    let probe: serde_json::Value = serde_json::from_str(&text).unwrap();
    let sectors = probe["sectors"].as_array().unwrap();
    assert!(sectors.iter().all(|s| s["los_source"] == "map"));
    assert!(sectors
        .iter()
        .all(|s| s["obstruction_db"].as_f64().unwrap() >= 0.0));
    let (text, _) = ok_in(d, &["probe", "flat.toml", "--at", "200,200", "--json"]);
    assert!(!text.contains("los_source") && !text.contains("obstruction_db"));
    // The scenario writes its [buildings] back.
    let (text, _) = ok_in(d, &["scenario", "s.toml"]);
    assert!(text.contains("[buildings]\nfile = \"b.geojson\""), "{text}");
}

/// Four thin 60 m walls around `(cx, cy)` in the area's metres, 20 to 25 m from it.
fn courtyard(cx: f64, cy: f64) -> String {
    let wall = |x0: f64, y0: f64, x1: f64, y1: f64, k: usize| {
        format!(
            r#"{{"type":"Feature","id":"w{k}","properties":{{"height":"60 m"}},"geometry":{{"type":"Polygon","coordinates":[[[{x0},{y0}],[{x1},{y0}],[{x1},{y1}],[{x0},{y1}],[{x0},{y0}]]]}}}}"#
        )
    };
    let (a, b) = (20.0, 25.0);
    let f = [
        wall(cx - b, cy - b, cx + b, cy - a, 0),
        wall(cx - b, cy + a, cx + b, cy + b, 1),
        wall(cx - b, cy - a, cx - a, cy + a, 2),
        wall(cx + a, cy - a, cx + b, cy + a, 3),
    ];
    format!(
        r#"{{"type":"FeatureCollection","features":[{}]}}"#,
        f.join(",")
    )
}

#[test]
fn the_3gpp_models_take_los_from_the_map_where_it_covers() {
    let dir = tempdir();
    let d = dir.path();
    std::fs::write(d.join("walls.geojson"), courtyard(1100.0, 1050.0)).unwrap();
    let (text, _) = ok_in(d, &["scenario", "--preset", "city"]);
    let extra = "\n[buildings]\nfile = \"walls.geojson\"\ncrs = \"local\"\n";
    std::fs::write(d.join("map.toml"), format!("{text}{extra}")).unwrap();
    let stat =
        format!("{text}{extra}").replace("[radio]\n", "[radio]\nlos_source = \"statistical\"\n");
    std::fs::write(d.join("stat.toml"), stat).unwrap();
    let probe = |file: &str| -> serde_json::Value {
        let (text, _) = ok_in(d, &["probe", file, "--at", "1100,1050,30", "--json"]);
        serde_json::from_str(&text).unwrap()
    };
    // Inside the courtyard at 30 m every station is behind a 60 m wall: NLoS from the map.
    let map = probe("map.toml");
    let sectors = map["sectors"].as_array().unwrap();
    assert!(!sectors.is_empty());
    for s in sectors {
        assert_eq!(s["los_source"], "map", "{s}");
        assert_eq!(s["p_los"], 0.0, "{s}");
        assert!(s["obstruction_db"].as_f64().unwrap() > 6.0, "{s}");
    }
    // Statistical: the model's probability, strictly between 0 and 1 for some sector.
    let stat = probe("stat.toml");
    assert!(!serde_json::to_string(&stat).unwrap().contains("los_source"));
    assert!(stat["sectors"]
        .as_array()
        .unwrap()
        .iter()
        .any(|s| s["p_los"].as_f64().unwrap() > 0.0 && s["p_los"].as_f64().unwrap() < 1.0));
    assert!(map["p_loss"].as_f64().unwrap() >= stat["p_loss"].as_f64().unwrap() - 1e-9);
    // Above the walls (95 m, still in UMa-AV's band with an NLoS state) the map says LoS.
    let (text, _) = ok_in(d, &["probe", "map.toml", "--at", "1100,1050,95", "--json"]);
    let high: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(high["sectors"]
        .as_array()
        .unwrap()
        .iter()
        .all(|s| s["p_los"] == 1.0 && s["los_source"] == "map"));
    // The text probe shows the columns.
    let (text, _) = ok_in(d, &["probe", "map.toml", "--at", "1100,1050,30"]);
    assert!(
        text.contains("los_source") && text.contains("obstruction_db"),
        "{text}"
    );
}

#[test]
fn bad_buildings_are_refused_naming_the_file_and_the_feature() {
    let dir = tempdir();
    let d = dir.path();
    let feature = |props: &str, ring: &str| {
        format!(
            r#"{{"type":"FeatureCollection","features":[{{"type":"Feature","id":"ok","properties":{{"height_m":5}},"geometry":{{"type":"Polygon","coordinates":[[[10,10],[20,10],[20,20],[10,10]]]}}}},{{"type":"Feature","id":"x9","properties":{props},"geometry":{{"type":"Polygon","coordinates":[{ring}]}}}}]}}"#
        )
    };
    let square = "[[30,30],[40,30],[40,40],[30,40],[30,30]]";
    let bow = "[[30,30],[40,40],[40,30],[30,40],[30,30]]";
    let cases = [
        (
            feature(r#"{"height_m":-4}"#, square),
            vec![
                "buildings.file",
                "neg.geojson",
                "feature 1 (id \"x9\")",
                "height_m",
            ],
        ),
        (
            feature("{}", square),
            vec!["neg.geojson", "feature 1 (id \"x9\")", "no height"],
        ),
        (
            feature(r#"{"height_m":4}"#, bow),
            vec!["neg.geojson", "feature 1 (id \"x9\")", "cross"],
        ),
    ];
    let (text, _) = ok_in(d, &["scenario", "--preset", "demo", "--bs", "4"]);
    std::fs::write(
        d.join("s.toml"),
        format!("{text}\n[buildings]\nfile = \"neg.geojson\"\ncrs = \"local\"\n"),
    )
    .unwrap();
    for (geojson, needles) in cases {
        std::fs::write(d.join("neg.geojson"), geojson).unwrap();
        bad_in(d, &["coverage", "s.toml", "--out", "x.csv"], &needles);
        assert!(!d.join("x.csv").exists());
    }
    // An unknown CRS in the scenario, and in the file.
    std::fs::write(
        d.join("crs.toml"),
        format!("{text}\n[buildings]\nfile = \"neg.geojson\"\ncrs = \"EPSG:3857\"\n"),
    )
    .unwrap();
    bad_in(
        d,
        &["coverage", "crs.toml", "--out", "x.csv"],
        &["buildings.crs", "unknown CRS"],
    );
    std::fs::write(
        d.join("m.geojson"),
        r#"{"type":"FeatureCollection","crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::3857"}},"features":[]}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("m.toml"),
        format!("{text}\n[geo]\norigin_lat_deg = 45.5\norigin_lon_deg = 7.25\n\n[buildings]\nfile = \"m.geojson\"\n"),
    )
    .unwrap();
    bad_in(
        d,
        &["coverage", "m.toml", "--out", "x.csv"],
        &["m.geojson", "EPSG::3857"],
    );
    // WGS84 footprints without an origin; "map" without a map.
    std::fs::write(
        d.join("nogeo.toml"),
        format!("{text}\n[buildings]\nfile = \"m.geojson\"\n"),
    )
    .unwrap();
    bad_in(
        d,
        &["coverage", "nogeo.toml", "--out", "x.csv"],
        &["buildings.crs", "[geo]"],
    );
    std::fs::write(
        d.join("los.toml"),
        text.replace("[radio]\n", "[radio]\nlos_source = \"map\"\n"),
    )
    .unwrap();
    bad_in(
        d,
        &["coverage", "los.toml", "--out", "x.csv"],
        &["radio.los_source"],
    );
    // O inside a building.
    std::fs::write(
        d.join("o.geojson"),
        r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"building:levels":3},"geometry":{"type":"Polygon","coordinates":[[[-5,-5],[5,-5],[5,5],[-5,5],[-5,-5]]]}}]}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("o.toml"),
        format!("{text}\n[buildings]\nfile = \"o.geojson\"\ncrs = \"local\"\n"),
    )
    .unwrap();
    bad_in(
        d,
        &["plan", "o.toml", "--out", "p.json"],
        &["o.geojson", "O (0.0, 0.0) m is inside building feature 0"],
    );
    // Sweeps refuse maps rather than compute flat ones.
    bad_in(
        d,
        &[
            "sweep", "o.toml", "--bs", "4", "--runs", "1", "--delta", "0.5", "--out", "sw",
        ],
        &["buildings", "sweeps do not apply"],
    );
}
