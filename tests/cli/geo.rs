//! Integration tests of real inputs and outputs through the real binary: base stations
//! from an OpenCelliD file, missions out as QGroundControl `.plan`, Mission Planner `.waypoints`,
//! KML and GeoJSON.

use crate::common;

use std::path::Path;

use common::*;
use serde_json::Value;
use trackplan::geo::LocalTangentPlane;

/// The synthetic OpenCelliD fixture: 18 sites in a 2000 m x 2000 m area whose south-west corner is
/// 45.0 N, 10.0 E; 4 cells outside; one malformed row on line 22 (see its README).
fn fixture() -> String {
    repo_root()
        .join("crates/geo/tests/data/synthetic_opencellid.csv")
        .display()
        .to_string()
}

const ORIGIN: (f64, f64) = (45.0, 10.0);

/// `scenario --preset PRESET --bs-file FILE` followed by `extra`.
fn bs_file_args<'a>(preset: &'a str, file: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["scenario", "--preset", preset, "--bs-file", file];
    args.extend_from_slice(extra);
    args
}

/// The fixture on the paper preset, `--origin ORIGIN --size SIZE` followed by `extra`.
fn fixture_args<'a>(f: &'a str, origin: &'a str, size: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = bs_file_args("paper", f, &["--origin", origin, "--size", size]);
    args.extend_from_slice(extra);
    args
}

/// Writes `g.toml` from the fixture (skipping the bad row) and returns stderr.
fn geo_scenario(dir: &Path, extra: &[&str]) -> String {
    let f = fixture();
    let mut args = fixture_args(
        &f,
        "45.0,10.0",
        "2000x2000",
        &["--skip-bad-rows", "--out", "g.toml"],
    );
    args.extend_from_slice(extra);
    let (_, err) = ok_in(dir, &args);
    err
}

#[test]
fn opencellid_file_becomes_a_scenario_and_a_bad_row_is_reported() {
    let dir = tempdir();
    let d = dir.path();
    let f = fixture();
    let base = |extra| fixture_args(&f, "45.0,10.0", "2000x2000", extra);
    // Without --skip-bad-rows the whole file is refused, with the line of the bad row.
    bad_in(d, &base(&["--out", "g.toml"]), &["line 22", "lat"]);
    assert!(
        !d.join("g.toml").exists(),
        "a refused file left a scenario behind"
    );

    // With it, the row is skipped, and said so.
    let err = geo_scenario(d, &[]);
    assert!(err.contains("line 22"), "the skip is not reported: {err}");
    assert!(err.contains("18 stations"), "{err}");
    let text = read_text(&d.join("g.toml"));
    let v: toml::Value = toml::from_str(&text).unwrap();
    let stations = v["stations"]["list"].as_array().unwrap();
    assert_eq!(
        stations.len(),
        18,
        "the fixture has 18 sites inside the area"
    );
    assert_eq!(v["area"]["width_m"].as_float(), Some(2000.0));
    assert_eq!(v["area"]["height_m"].as_float(), Some(2000.0));
    assert_eq!(v["geo"]["origin_lat_deg"].as_float(), Some(ORIGIN.0));
    assert_eq!(v["geo"]["origin_lon_deg"].as_float(), Some(ORIGIN.1));
    for s in stations {
        let (x, y) = (s["x_m"].as_float().unwrap(), s["y_m"].as_float().unwrap());
        assert!(
            (0.0..=2000.0).contains(&x) && (0.0..=2000.0).contains(&y),
            "{s}"
        );
    }
    // Sites are at least 50 m apart (cells within 50 m are merged).
    for (i, a) in stations.iter().enumerate() {
        for b in &stations[i + 1..] {
            let dx = a["x_m"].as_float().unwrap() - b["x_m"].as_float().unwrap();
            let dy = a["y_m"].as_float().unwrap() - b["y_m"].as_float().unwrap();
            assert!(dx.hypot(dy) >= 50.0, "two sites closer than 50 m: {a} {b}");
        }
    }
    // The written scenario is complete: printing it again gives it back (comments aside: a reread
    // AMC table is no longer marked as the built-in one).
    let (again, _) = ok_in(d, &["scenario", "g.toml"]);
    let content = |t: &str| -> Vec<String> {
        t.lines()
            .filter(|l| !l.trim_start().starts_with('#'))
            .map(str::to_string)
            .collect()
    };
    assert_eq!(content(&again), content(&text));

    // A radio filter keeps fewer sites.
    ok_in(
        d,
        &base(&["--skip-bad-rows", "--radio", "LTE", "--out", "lte.toml"]),
    );
    let lte: toml::Value = toml::from_str(&read_text(&d.join("lte.toml"))).unwrap();
    let n_lte = lte["stations"]["list"].as_array().unwrap().len();
    assert!(n_lte > 0 && n_lte < 18, "{n_lte} LTE sites");

    // An area that holds no site is refused.
    let args = fixture_args(
        &f,
        "10.0,45.0",
        "2000x2000",
        &["--skip-bad-rows", "--out", "none.toml"],
    );
    bad_in(d, &args, &["no station"]);
    assert!(!d.join("none.toml").exists());
    // A bad origin or size is named.
    let out = ["--out", "x.toml"];
    bad_in(
        d,
        &fixture_args(&f, "95.0,10.0", "2000x2000", &out),
        &["--origin"],
    );
    bad_in(d, &fixture_args(&f, "45.0,10.0", "2000", &out), &["--size"]);
    bad_in(
        d,
        &bs_file_args("paper", "no-such.csv", &["--origin", "45,10"]),
        &["no-such.csv"],
    );
    assert!(!d.join("x.toml").exists());
}

/// The plan's AU centres, in metres, from `plan --out`.
fn path_m(plan: &Value) -> Vec<(f64, f64)> {
    plan["path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["x_m"].as_f64().unwrap(), p["y_m"].as_f64().unwrap()))
        .collect()
}

/// Checks mission waypoints (lat, lon) against the planned path: the first is O's AU centre and the
/// last D's within 1e-6 deg; each is one of the path's AU centres (within 0.1 m), in the path's
/// order; consecutive AUs are merged into legs (the library's tests check that each leg stays in
/// the path's AUs and delivers no less than the plan).
fn check_waypoints(what: &str, wps: &[(f64, f64)], path: &[(f64, f64)], plane: &LocalTangentPlane) {
    assert!(wps.len() >= 2, "{what}: {} waypoints", wps.len());
    let (lat0, lon0) = plane.to_geodetic(path[0].0, path[0].1);
    assert!(
        (wps[0].0 - lat0).abs() < 1e-6 && (wps[0].1 - lon0).abs() < 1e-6,
        "{what}: first waypoint {:?}, O's AU centre is ({lat0}, {lon0})",
        wps[0]
    );
    let last = path[path.len() - 1];
    let (lat1, lon1) = plane.to_geodetic(last.0, last.1);
    let w = wps[wps.len() - 1];
    assert!(
        (w.0 - lat1).abs() < 1e-6 && (w.1 - lon1).abs() < 1e-6,
        "{what}: last waypoint {w:?}, D's AU centre is ({lat1}, {lon1})"
    );
    // Back to metres: each waypoint is a path AU centre, in order.
    let local: Vec<(f64, f64)> = wps.iter().map(|&(la, lo)| plane.to_local(la, lo)).collect();
    let mut k = 0;
    for (i, p) in local.iter().enumerate() {
        let found = path[k..]
            .iter()
            .position(|c| (c.0 - p.0).hypot(c.1 - p.1) < 0.1)
            .unwrap_or_else(|| panic!("{what}: waypoint {i} {p:?} is no AU centre of the path"));
        k += found;
    }
    // Merged legs: fewer waypoints than AUs, never two in a row at the same place.
    for w in local.windows(2) {
        assert!(
            (w[0].0 - w[1].0).hypot(w[0].1 - w[1].1) > 0.1,
            "{what}: repeated waypoint"
        );
    }
    assert!(wps.len() < path.len(), "{what}: one waypoint per AU");
}

#[test]
fn missions_parse_back_to_the_planned_path() {
    let dir = tempdir();
    let d = dir.path();
    geo_scenario(d, &["--ground-alt-m", "120"]);
    // A scenario with a [geo] table needs no --origin.
    ok_in(
        d,
        &[
            "plan", "g.toml", "--out", "p.json", "--export", "m.plan", "--delta", "0.5",
        ],
    );
    for ext in ["waypoints", "kml", "geojson"] {
        ok_in(
            d,
            &[
                "plan",
                "g.toml",
                "--delta",
                "0.5",
                "--export",
                &format!("m.{ext}"),
            ],
        );
    }
    let plan = read_json(&d.join("p.json"));
    assert_eq!(plan["status"], "optimal");
    let path = path_m(&plan);
    let plane = LocalTangentPlane::new(ORIGIN.0, ORIGIN.1, 120.0).unwrap();
    let altitude_m = 10.0; // Table 1's flight altitude (the paper preset).

    // QGroundControl .plan: take-off at O, the speed, waypoints at the plan's altitude, landing at D.
    let qgc = read_json(&d.join("m.plan"));
    assert_eq!(qgc["fileType"], "Plan");
    assert_eq!(qgc["mission"]["version"].as_u64(), Some(2));
    assert_eq!(qgc["mission"]["cruiseSpeed"].as_f64(), Some(10.0));
    assert_eq!(qgc["mission"]["hoverSpeed"].as_f64(), Some(10.0));
    let items = qgc["mission"]["items"].as_array().unwrap();
    let commands: Vec<u64> = items
        .iter()
        .map(|it| it["command"].as_u64().unwrap())
        .collect();
    assert_eq!(commands[0], 22, "take-off first: {commands:?}");
    assert_eq!(*commands.last().unwrap(), 21, "landing last: {commands:?}");
    assert!(commands.contains(&178), "a speed change: {commands:?}");
    let mut wps = Vec::new();
    for it in items {
        assert_eq!(it["type"], "SimpleItem");
        let p = it["params"].as_array().unwrap();
        assert_eq!(p.len(), 7);
        match it["command"].as_u64() {
            Some(16) => {
                assert_eq!(p[6].as_f64(), Some(altitude_m));
                assert_eq!(it["Altitude"].as_f64(), Some(altitude_m));
                assert!(p[3].is_null(), "yaw unchanged (NaN)");
                wps.push((p[4].as_f64().unwrap(), p[5].as_f64().unwrap()));
            }
            Some(178) => assert_eq!(p[1].as_f64(), Some(10.0), "the plan's speed"),
            Some(22) => {
                assert_eq!(p[6].as_f64(), Some(altitude_m), "take off to the altitude");
                // The take-off flies to O's position; no waypoint repeats it.
                wps.push((p[4].as_f64().unwrap(), p[5].as_f64().unwrap()));
            }
            Some(21) => {}
            other => panic!("unexpected command {other:?}"),
        }
    }
    let take_off = &items[0]["params"];
    let land = &items[items.len() - 1]["params"];
    let at = |v: &Value| (v[4].as_f64().unwrap(), v[5].as_f64().unwrap());
    assert_eq!(at(take_off), wps[0], "take-off at O");
    assert_eq!(at(land), *wps.last().unwrap(), "landing at D");
    assert_eq!(
        qgc["geoFence"]["polygons"][0]["inclusion"], true,
        "the area as a geofence"
    );
    check_waypoints(".plan", &wps, &path, &plane);
    let home = qgc["mission"]["plannedHomePosition"].as_array().unwrap();
    let (hl, ho) = plane.to_geodetic(path[0].0, path[0].1);
    assert!((home[0].as_f64().unwrap() - hl).abs() < 1e-6);
    assert!((home[1].as_f64().unwrap() - ho).abs() < 1e-6);
    assert_eq!(home[2].as_f64(), Some(120.0), "home altitude AMSL");

    // Mission Planner .waypoints
    let text = read_text(&d.join("m.waypoints"));
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("QGC WPL 110"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
    assert!(
        rows.iter().all(|r| r.len() == 12),
        "12 tab-separated fields"
    );
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i.to_string(), "index");
    }
    // Line 0 is home; then the same items as the .plan, latitude before longitude.
    let home = &rows[0];
    assert!((home[8].parse::<f64>().unwrap() - hl).abs() < 1e-6);
    assert!((home[9].parse::<f64>().unwrap() - ho).abs() < 1e-6);
    let mp_commands: Vec<u64> = rows[1..].iter().map(|r| r[3].parse().unwrap()).collect();
    assert_eq!(
        mp_commands, commands,
        "the .waypoints items are the .plan's"
    );
    let wps_mp: Vec<(f64, f64)> = rows[1..]
        .iter()
        .filter(|r| r[3] == "16" || r[3] == "22")
        .map(|r| {
            assert_eq!(r[10].parse::<f64>().unwrap(), altitude_m);
            assert_eq!(r[7], "nan", "yaw unchanged, as in the .plan");
            (r[8].parse().unwrap(), r[9].parse().unwrap())
        })
        .collect();
    check_waypoints(".waypoints", &wps_mp, &path, &plane);

    // KML
    let kml = read_text(&d.join("m.kml"));
    assert!(kml.contains("<kml") && kml.contains("<LineString>"));
    assert!(kml.contains("<name>O</name>") && kml.contains("<name>D</name>"));
    assert!(kml.contains("<altitudeMode>relativeToGround</altitudeMode>"));
    let line = kml.split("<LineString>").nth(1).unwrap();
    let coords = line
        .split("<coordinates>")
        .nth(1)
        .unwrap()
        .split("</coordinates>")
        .next()
        .unwrap();
    let wps_kml: Vec<(f64, f64)> = coords
        .split_whitespace()
        .map(|t| {
            let v: Vec<f64> = t.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(v.len(), 3, "lon,lat,alt");
            assert_eq!(v[2], altitude_m);
            (v[1], v[0])
        })
        .collect();
    check_waypoints(".kml", &wps_kml, &path, &plane);

    // GeoJSON
    let gj = read_json(&d.join("m.geojson"));
    assert_eq!(gj["type"], "FeatureCollection");
    let names: Vec<&str> = gj["features"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f["properties"]["name"].as_str())
        .collect();
    assert!(
        names.contains(&"O") && names.contains(&"D"),
        "O and D as named points: {names:?}"
    );
    let geometry = gj["features"][0]["geometry"].clone();
    assert_eq!(geometry["type"], "LineString");
    let wps_gj: Vec<(f64, f64)> = geometry["coordinates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c[1].as_f64().unwrap(), c[0].as_f64().unwrap()))
        .collect();
    check_waypoints(".geojson", &wps_gj, &path, &plane);
    let props = &gj["features"][0]["properties"];
    assert!(
        props.to_string().contains(&format!("{altitude_m}")),
        "the altitude above ground is in properties: {props}"
    );

    // All four give the same waypoints.
    assert_eq!(wps.len(), wps_mp.len());
    assert_eq!(wps.len(), wps_kml.len());
    assert_eq!(wps.len(), wps_gj.len());
}

#[test]
fn export_needs_an_origin() {
    let dir = tempdir();
    let d = dir.path();
    let export_demo = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut args = vec!["plan", "--preset", "demo", "--export", "x.plan"];
        args.extend_from_slice(extra);
        args
    };
    bad_in(d, &export_demo(&["--out", "p.json"]), &["origin"]);
    assert!(!d.join("x.plan").exists());
    bad_in(d, &export_demo(&["--origin", "45.0"]), &["--origin"]);
    bad_in(d, &export_demo(&["--origin", "45.0,200.0"]), &["--origin"]);
    assert!(!d.join("x.plan").exists());
    ok_in(
        d,
        &export_demo(&["--origin", "45.0,10.0", "--out", "p.json"]),
    );
    let plan = read_json(&d.join("p.json"));
    let path = path_m(&plan);
    let qgc = read_json(&d.join("x.plan"));
    let wps: Vec<(f64, f64)> = qgc["mission"]["items"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|it| it["command"] == 16 || it["command"] == 22)
        .map(|it| {
            (
                it["params"][4].as_f64().unwrap(),
                it["params"][5].as_f64().unwrap(),
            )
        })
        .collect();
    let plane = LocalTangentPlane::new(45.0, 10.0, 0.0).unwrap();
    check_waypoints("demo .plan", &wps, &path, &plane);
    // --export on an instance has no altitude or origin to use.
    ok_in(d, &["export", "--preset", "demo", "--instance", "i.json"]);
    bad_in(
        d,
        &[
            "plan",
            "--instance",
            "i.json",
            "--export",
            "y.plan",
            "--origin",
            "45,10",
        ],
        &["--export"],
    );
    assert!(!d.join("y.plan").exists());
}

#[test]
fn plain_csv_and_geojson_station_files() {
    let dir = tempdir();
    let d = dir.path();
    // Plain CSV in metres: line 3 is malformed.
    std::fs::write(
        d.join("p.csv"),
        "x_m,y_m,height_m\n10,20,12\n30,abc,8\n100,200,\n",
    )
    .unwrap();
    bad_in(
        d,
        &bs_file_args("demo", "p.csv", &["--out", "a.toml"]),
        &["line 3"],
    );
    assert!(!d.join("a.toml").exists());
    let (_, err) = ok_in(
        d,
        &bs_file_args("demo", "p.csv", &["--skip-bad-rows", "--out", "a.toml"]),
    );
    assert!(err.contains("line 3"), "{err}");
    let v: toml::Value = toml::from_str(&read_text(&d.join("a.toml"))).unwrap();
    let st = v["stations"]["list"].as_array().unwrap();
    assert_eq!(st.len(), 2);
    assert_eq!(st[0]["x_m"].as_float(), Some(10.0));
    assert_eq!(st[0]["y_m"].as_float(), Some(20.0));
    assert_eq!(st[0]["height_m"].as_float(), Some(12.0));
    assert_eq!(st[1]["x_m"].as_float(), Some(100.0));
    // The stations' default height where the column is empty.
    let h = st[1]
        .get("height_m")
        .and_then(|h| h.as_float())
        .unwrap_or(v["stations"]["height_m"].as_float().unwrap());
    assert_eq!(h, 8.0);

    // GeoJSON points, longitude first, converted with the origin's tangent plane.
    std::fs::write(
        d.join("s.geojson"),
        r#"{"type":"FeatureCollection","features":[
{"type":"Feature","geometry":{"type":"Point","coordinates":[10.001,45.001]},"properties":{"height_m":15}},
{"type":"Feature","geometry":{"type":"Point","coordinates":[10.002,45.0005]},"properties":{}}
]}"#,
    )
    .unwrap();
    bad_in(
        d,
        &bs_file_args("demo", "s.geojson", &["--out", "b.toml"]),
        &["--origin"],
    );
    ok_in(
        d,
        &bs_file_args(
            "demo",
            "s.geojson",
            &["--origin", "45.0,10.0", "--out", "b.toml"],
        ),
    );
    let v: toml::Value = toml::from_str(&read_text(&d.join("b.toml"))).unwrap();
    let st = v["stations"]["list"].as_array().unwrap();
    assert_eq!(st.len(), 2);
    let plane = LocalTangentPlane::new(45.0, 10.0, 0.0).unwrap();
    for (s, (lat, lon)) in st.iter().zip([(45.001, 10.001), (45.0005, 10.002)]) {
        let (x, y) = plane.to_local(lat, lon);
        let (sx, sy) = (s["x_m"].as_float().unwrap(), s["y_m"].as_float().unwrap());
        assert!((sx - x).hypot(sy - y) < 0.1, "station {s} vs ({x}, {y})");
    }
    assert_eq!(st[0]["height_m"].as_float(), Some(15.0));
    // The scenario plans.
    ok_in(d, &["plan", "b.toml", "--export", "b.geojson"]);
    assert_eq!(read_json(&d.join("b.geojson"))["type"], "FeatureCollection");
}
