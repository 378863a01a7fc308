//! Missions an autopilot flies as planned, GIS layers, and the command line's handling of real
//! inputs (negative coordinates, compressed station files, option messages), through the real
//! binary. External readers (pymavlink, GDAL's ogrinfo) check the files when they are installed.

mod common;

use std::io::Write;
use std::process::Command;

use common::*;

/// `plan --preset demo --seed 11 --delta 0.9 --export FILE --origin -33.8688,151.2093` plus extra.
fn export_demo<'a>(file: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "plan",
        "--preset",
        "demo",
        "--seed",
        "11",
        "--delta",
        "0.9",
        "--export",
        file,
        "--origin",
        "-33.8688,151.2093",
    ];
    args.extend_from_slice(extra);
    args
}

fn has_python_module(module: &str) -> bool {
    Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .status()
        .is_ok_and(|s| s.success())
}

fn has_ogrinfo() -> bool {
    Command::new("ogrinfo")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn a_southern_origin_is_accepted_as_written_and_the_mission_flies_the_plan() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &export_demo("m.plan", &["--out", "p.json"]));
    let plan = read_json(&d.join("p.json"));
    let qgc = read_json(&d.join("m.plan"));
    let items = qgc["mission"]["items"].as_array().unwrap();
    let first = &items[0]["params"];
    assert!(
        (first[4].as_f64().unwrap() + 33.8688).abs() < 1e-3,
        "the take-off is south of the equator: {first}"
    );
    assert!((first[5].as_f64().unwrap() - 151.2093).abs() < 1e-3);
    // The merged legs fly no longer and deliver no less than the plan.
    let legs = &plan["legs"];
    let flown = &legs["flown"];
    let planned = &legs["planned"];
    assert!(
        flown["delivery_ratio"].as_f64().unwrap()
            >= planned["delivery_ratio"].as_f64().unwrap() - 1e-9,
        "{legs}"
    );
    assert!(flown["time_s"].as_f64().unwrap() <= planned["time_s"].as_f64().unwrap() + 1e-9);
    assert!(flown["delivery_ratio"].as_f64().unwrap() >= 0.9 - 1e-9);
    let hops = plan["hops"].as_u64().unwrap() as usize;
    let waypoints = flown["waypoints"].as_u64().unwrap() as usize;
    assert!(
        waypoints < hops / 4,
        "{waypoints} waypoints for {hops} moves"
    );
    assert_eq!(
        items.iter().filter(|it| it["command"] == 16).count(),
        waypoints,
        "one NAV_WAYPOINT per kept point"
    );
    // Acceptance radius from the AU size (a / 2).
    assert!(items
        .iter()
        .filter(|it| it["command"] == 16)
        .all(|it| it["params"][1].as_f64() == Some(2.5)));
    // The planned speed, not QGroundControl's defaults.
    assert_eq!(qgc["mission"]["cruiseSpeed"].as_f64(), Some(10.0));
    // The scenario's origin form works too.
    ok_in(
        d,
        &[
            "scenario",
            "--preset",
            "demo",
            "--origin",
            "-33.8688,151.2093",
            "--out",
            "s.toml",
        ],
    );
    assert!(read_text(&d.join("s.toml")).contains("origin_lat_deg = -33.8688"));
}

#[test]
fn firmware_vehicle_and_end_change_the_plan_file() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(
        d,
        &export_demo(
            "v.plan",
            &[
                "--firmware",
                "ardupilot",
                "--vehicle",
                "vtol",
                "--end",
                "rtl",
            ],
        ),
    );
    let qgc = read_json(&d.join("v.plan"));
    assert_eq!(qgc["mission"]["firmwareType"].as_u64(), Some(3));
    assert_eq!(qgc["mission"]["vehicleType"].as_u64(), Some(22));
    let commands: Vec<u64> = qgc["mission"]["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|it| it["command"].as_u64().unwrap())
        .collect();
    assert_eq!(commands[0], 84, "VTOL take-off: {commands:?}");
    assert_eq!(
        *commands.last().unwrap(),
        20,
        "return to launch: {commands:?}"
    );
    bad_in(
        d,
        &export_demo("w.plan", &["--vehicle", "blimp"]),
        &["--vehicle"],
    );
    assert!(!d.join("w.plan").exists());
}

#[test]
fn pymavlink_loads_the_waypoints_file() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &export_demo("m.waypoints", &[]));
    if !has_python_module("pymavlink") {
        eprintln!("skipped: pymavlink not installed (pip install pymavlink)");
        return;
    }
    let script = r#"
import sys
from pymavlink import mavwp
w = mavwp.MAVWPLoader()
n = w.load(sys.argv[1])
cmds = [w.wp(i).command for i in range(w.count())]
assert cmds[1] == 22, cmds
assert cmds[-1] == 21, cmds
assert 178 in cmds, cmds
print(n)
"#;
    let out = Command::new("python3")
        .args(["-c", script, &d.join("m.waypoints").display().to_string()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "pymavlink refused the file: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn coverage_and_stations_as_gis_layers() {
    let dir = tempdir();
    let d = dir.path();
    let args = [
        "coverage",
        "--preset",
        "demo",
        "--bs",
        "5",
        "--origin",
        "45.0,-73.5",
        "--out",
        "cov.geojson",
        "--stations",
        "st.geojson",
    ];
    ok_in(d, &args);
    let cov = read_json(&d.join("cov.geojson"));
    assert_eq!(cov["type"], "FeatureCollection");
    let features = cov["features"].as_array().unwrap();
    assert_eq!(features.len(), 986);
    for f in features.iter().step_by(97) {
        assert_eq!(f["geometry"]["type"], "Polygon");
        let ring = f["geometry"]["coordinates"][0].as_array().unwrap();
        assert_eq!(ring.len(), 7, "a closed hexagon");
        assert_eq!(ring[0], ring[6]);
        // Longitude first, west of Greenwich.
        assert!(ring[0][0].as_f64().unwrap() < -73.0);
        let props = &f["properties"];
        for column in ["id", "sinr_db", "p_loss", "serving_bs"] {
            assert!(props.get(column).is_some(), "{column} in {props}");
        }
    }
    let st = read_json(&d.join("st.geojson"));
    assert_eq!(st["features"].as_array().map(Vec::len), Some(5));
    assert_eq!(st["features"][0]["geometry"]["type"], "Point");
    // Without an origin, GeoJSON layers are refused and nothing is written.
    bad_in(
        d,
        &["coverage", "--preset", "demo", "--out", "x.geojson"],
        &["geographic origin"],
    );
    assert!(!d.join("x.geojson").exists());
    if !has_ogrinfo() {
        eprintln!("skipped: ogrinfo not installed (apt-get install gdal-bin)");
        return;
    }
    for (file, count) in [("cov.geojson", 986), ("st.geojson", 5)] {
        let out = Command::new("ogrinfo")
            .args(["-ro", "-al", "-so", &d.join(file).display().to_string()])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "ogrinfo {file}: {text}");
        assert!(
            text.contains(&format!("Feature Count: {count}")),
            "ogrinfo {file}: {text}"
        );
    }
}

#[test]
fn a_compressed_station_file_is_read_and_option_errors_name_their_flag() {
    let dir = tempdir();
    let d = dir.path();
    let csv = "x_m,y_m,height_m\n10,20,12\n100,200,\n";
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(csv.as_bytes()).unwrap();
    std::fs::write(d.join("towers.csv.gz"), gz.finish().unwrap()).unwrap();
    let (_, err) = ok_in(
        d,
        &[
            "scenario",
            "--preset",
            "demo",
            "--bs-file",
            "towers.csv.gz",
            "--out",
            "t.toml",
        ],
    );
    assert!(err.contains("2 stations"), "{err}");
    let text = read_text(&d.join("t.toml"));
    assert!(
        text.contains("name = \"towers\""),
        "named after the file: {text}"
    );
    // A byte-order mark is no problem either.
    std::fs::write(d.join("bom.csv"), format!("\u{feff}{csv}")).unwrap();
    ok_in(
        d,
        &[
            "scenario",
            "--preset",
            "demo",
            "--bs-file",
            "bom.csv",
            "--out",
            "b.toml",
        ],
    );
    // An unknown radio type names --radio and does not suggest skipping rows.
    let fixture = repo_root()
        .join("crates/geo/tests/data/synthetic_opencellid.csv")
        .display()
        .to_string();
    let err = bad_in(
        d,
        &[
            "scenario",
            "--preset",
            "paper",
            "--bs-file",
            &fixture,
            "--origin",
            "45.0,10.0",
            "--size",
            "2000x2000",
            "--radio",
            "5G",
        ],
        &["--radio"],
    );
    assert!(!err.contains("--skip-bad-rows"), "{err}");
    let err = bad_in(
        d,
        &[
            "scenario",
            "--preset",
            "demo",
            "--bs-file",
            "bom.csv",
            "--merge-m",
            "-1",
        ],
        &["--merge-m"],
    );
    assert!(!err.contains("unexpected argument"), "{err}");
}

#[test]
fn negative_numbers_reach_the_range_checks() {
    let dir = tempdir();
    let d = dir.path();
    for (args, flag) in [
        (
            vec!["plan", "--preset", "demo", "--delta", "-0.5"],
            "--delta",
        ),
        (
            vec![
                "coverage",
                "--preset",
                "city",
                "--altitude",
                "-5",
                "--out",
                "c.csv",
            ],
            "--altitude",
        ),
    ] {
        let err = bad_in(d, &args, &[flag]);
        assert!(!err.contains("unexpected argument"), "{err}");
    }
}
