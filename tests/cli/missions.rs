//! Missions an autopilot flies as planned, GIS layers, and the command line's handling of real
//! inputs (negative coordinates, compressed station files, option messages), through the real
//! binary. External readers (pymavlink, GDAL's ogrinfo) check the files when they are installed.

use crate::common;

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

/// Under `CI=true` a missing external tool fails the test; elsewhere it is skipped with a note.
fn tool_missing(what: &str) {
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "{what} is not installed (CI=true needs it)"
    );
    eprintln!("skipped: {what} not installed");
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
        waypoints - 1,
        "one NAV_WAYPOINT per kept point after O (the take-off flies to O's)"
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
        tool_missing("pymavlink (pip install pymavlink)");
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
    // Compact, integers as integers, no third-coordinate note on 2-D polygons.
    let text = read_text(&d.join("cov.geojson"));
    assert_eq!(text.lines().count(), 1, "compact unless --pretty");
    assert!(cov.get("altitude_reference").is_none());
    let props = &features[0]["properties"];
    for column in ["id", "q", "r", "serving_bs"] {
        assert!(props[column].is_i64(), "{column} in {props}");
    }
    let mut pretty = args.to_vec();
    pretty[8] = "pretty.geojson";
    pretty.extend(["--pretty"]);
    ok_in(d, &pretty);
    assert_eq!(read_json(&d.join("pretty.geojson")), cov);
    if !has_ogrinfo() {
        tool_missing("ogrinfo (apt-get install gdal-bin)");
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
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("Warning"), "ogrinfo {file} warns: {err}");
    }
    let out = Command::new("ogrinfo")
        .args([
            "-ro",
            "-al",
            "-so",
            &d.join("cov.geojson").display().to_string(),
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for column in [
        "id: Integer",
        "q: Integer",
        "mcs: Integer",
        "serving_bs: Integer",
    ] {
        assert!(text.contains(column), "{column}: {text}");
    }
    // The same layer as FlatGeobuf, as GDAL reads it: every AU, the same columns and values.
    let mut fgb_args = args.to_vec();
    fgb_args[8] = "cov.fgb";
    ok_in(d, &fgb_args);
    let ogr = |file: &str, extra: &[&str]| {
        let path = d.join(file).display().to_string();
        let out = Command::new("ogrinfo")
            .args([&["-ro", "-al"][..], extra, &[path.as_str()]].concat())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let summary = ogr("cov.fgb", &["-so"]);
    assert!(summary.contains("Feature Count: 986"), "{summary}");
    assert!(summary.contains("Polygon"), "{summary}");
    assert!(summary.contains("4326"), "{summary}");
    for column in [
        "q: Integer64",
        "serving_bs: Integer64",
        "sinr_db: Real",
        "p_loss: Real",
    ] {
        assert!(summary.contains(column), "{column}: {summary}");
    }
    // Feature by feature the values are the GeoJSON's (the FlatGeobuf is sorted along its index).
    let one = ogr("cov.fgb", &["-where", "q = 3 AND r = 2"]);
    let want = features
        .iter()
        .find(|f| f["properties"]["q"] == 3 && f["properties"]["r"] == 2)
        .unwrap();
    let id = want["properties"]["id"].as_i64().unwrap();
    assert!(
        one.contains(&format!("id (Integer64) = {id}")),
        "{id}: {one}"
    );
    assert_eq!(one.matches("OGRFeature").count(), 1, "{one}");
}

/// A 3-D variant of the demo (two layers, two speeds, a zone with a ceiling) with a `[geo]`, on
/// AUs that cover the area (edge AUs with their centre outside it).
fn scenario_3d(dir: &std::path::Path) {
    let (text, _) = ok_in(
        dir,
        &["scenario", "--preset", "demo", "--bs", "25", "--seed", "11"],
    );
    assert!(text.contains("au_set = \"centres\"\n"), "{text}");
    let text = text
        .replace("au_radius_m = 5.0", "au_radius_m = 10.0")
        .replace("au_set = \"centres\"", "au_set = \"cover\"")
        .replacen(
            "message_bytes = 200\n",
            "message_bytes = 200\naltitudes_m = [30.0, 60.0]\nspeeds_m_per_s = [10.0, 15.0]\n",
            1,
        )
        .replacen(
            "[stations]\n",
            "[airspace]\n[[airspace.no_fly]]\nname = \"school\"\npolygon_m = [[100.0, 100.0], [150.0, 100.0], [150.0, 150.0], [100.0, 150.0]]\nceiling_m = 40.0\n\n[geo]\norigin_lat_deg = 48.849999999999994\norigin_lon_deg = 2.35\nground_alt_m = 35.0\n\n[stations]\n",
            1,
        );
    std::fs::write(dir.join("s3.toml"), text).unwrap();
}

/// The flight time a mission's items give, s: each horizontal leg at the speed set before it,
/// each climb and descent at the rate set (by an item, or else by the firmware parameter the
/// plan reports), the take-off from the ground and the landing to it included when a rate is
/// known. `None` when a vertical leg has no rate.
fn mission_time_s(plan: &serde_json::Value, params: &[(String, f64)]) -> Option<f64> {
    let param = |n: &str| params.iter().find(|p| p.0 == n).map(|p| p.1);
    let mut climb = param("MPC_Z_V_AUTO_UP").or(param("WPNAV_SPEED_UP").map(|v| v / 100.0));
    let mut descent = param("MPC_LAND_SPEED").or(param("LAND_SPEED_HIGH").map(|v| v / 100.0));
    let mut speed = None;
    let (mut at, mut t) = (None::<(f64, f64, f64)>, 0.0);
    let lat0 = plan["mission"]["plannedHomePosition"][0].as_f64().unwrap();
    let m_per_deg =
        |lat: f64, lon: f64| (lat * 111_132.0, lon * 111_320.0 * lat0.to_radians().cos());
    for it in plan["mission"]["items"].as_array().unwrap() {
        let p: Vec<f64> = it["params"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap_or(f64::NAN))
            .collect();
        match it["command"].as_u64().unwrap() {
            178 => match p[0] as u8 {
                2 => climb = Some(p[1]),
                3 => descent = Some(p[1]),
                _ => speed = Some(p[1]),
            },
            22 | 84 => {
                let (x, y) = m_per_deg(p[4], p[5]);
                t += p[6] / climb?;
                at = Some((x, y, p[6]));
            }
            16 | 21 | 85 => {
                let (x, y) = m_per_deg(p[4], p[5]);
                let (x0, y0, z0) = at?;
                let h = (x - x0).hypot(y - y0);
                if h > 0.01 {
                    t += h / speed?;
                }
                let dz = p[6] - z0;
                if dz.abs() > 1e-6 {
                    t += dz.abs() / if dz > 0.0 { climb? } else { descent? };
                }
                at = Some((x, y, p[6]));
            }
            _ => {}
        }
    }
    Some(t)
}

/// The `set NAME = VALUE` notes of a `plan --export` run.
fn parameters_of(stderr: &str) -> Vec<(String, f64)> {
    stderr
        .lines()
        .filter_map(|l| l.trim().strip_prefix("mission: set "))
        .filter_map(|l| {
            let (name, rest) = l.split_once(" = ")?;
            let value = rest.split(':').next()?.trim().parse().ok()?;
            Some((name.to_string(), value))
        })
        .collect()
}

#[test]
fn every_mission_passes_mavsdk_mavproxy_and_the_feasibility_rules() {
    let dir = tempdir();
    let d = dir.path();
    scenario_3d(d);
    let mut manifest = Vec::new();
    let mut refused = Vec::new();
    for (tag, base) in [
        (
            "2d",
            vec![
                "plan",
                "--preset",
                "demo",
                "--seed",
                "11",
                "--delta",
                "0.9",
                "--origin",
                "-33.8688,151.2093",
            ],
        ),
        ("3d", vec!["plan", "s3.toml", "--delta", "0.5"]),
    ] {
        for firmware in ["px4", "ardupilot"] {
            for vehicle in ["multirotor", "fixed-wing", "vtol"] {
                for end in ["land", "rtl"] {
                    let name = format!("{tag}-{firmware}-{vehicle}-{end}");
                    let mut entry = serde_json::json!({ "firmware": firmware, "vehicle": vehicle });
                    for ext in ["plan", "waypoints"] {
                        let file = format!("{name}.{ext}");
                        let json = format!("{name}.json");
                        let mut args = base.clone();
                        args.extend(["--firmware", firmware, "--vehicle", vehicle, "--end", end]);
                        args.extend(["--export", &file, "--out", &json]);
                        let (code, _, err) = run_in(d, &args);
                        if code == 2 && vehicle == "fixed-wing" && end == "land" {
                            assert!(err.contains("approach of"), "{err}");
                            assert!(!d.join(&file).exists(), "nothing written");
                            refused.push(name.clone());
                            break;
                        }
                        assert_eq!(code, 0, "{args:?}: {err}");
                        if tag == "3d" && ext == "plan" {
                            // The zone is an exclusion fence, or the plan says why it is not.
                            let plan = read_json(&d.join(&file));
                            let fences = plan["geoFence"]["polygons"].as_array().unwrap().len();
                            if fences == 1 {
                                assert!(err.contains("not fenced: school, overflown at"), "{err}");
                            } else {
                                assert_eq!(fences, 2);
                                assert!(!err.contains("not fenced"), "{err}");
                            }
                        }
                        let params = parameters_of(&err);
                        entry[ext] = d.join(&file).display().to_string().into();
                        entry["parameters"] = params
                            .iter()
                            .map(|(n, v)| (n.clone(), serde_json::json!(v)))
                            .collect::<serde_json::Map<_, _>>()
                            .into();
                        if ext == "plan" && vehicle == "multirotor" && end == "land" {
                            // The mission flies the planned time.
                            let plan = read_json(&d.join(&file));
                            let legs = &read_json(&d.join(&json))["legs"];
                            let flown = legs["flown"]["time_s"].as_f64().unwrap();
                            let planned = legs["planned"]["time_s"].as_f64().unwrap();
                            assert!((flown - planned).abs() <= 0.02 * planned, "{legs}");
                            if tag == "3d" {
                                let t = mission_time_s(&plan, &params).expect("every rate set");
                                assert!(
                                    (t - planned).abs() <= 0.02 * planned,
                                    "{name}: mission {t} s, planned {planned} s"
                                );
                            }
                            let home = &plan["mission"]["plannedHomePosition"];
                            if tag == "3d" {
                                assert_eq!(home[2].as_f64(), Some(35.0), "home on the ground");
                            }
                            // Coordinates on the 1e-7 grid, written with at most 8 decimals.
                            let text = read_text(&d.join(&file));
                            assert!(!text.contains("99999999"), "{name}");
                        }
                    }
                    if entry.get("plan").is_some() {
                        manifest.push(entry);
                    }
                }
            }
        }
    }
    assert!(manifest.len() >= 20, "{refused:?}");
    let path = d.join("manifest.json");
    std::fs::write(&path, serde_json::to_string(&manifest).unwrap()).unwrap();
    if !has_python_module("mavsdk") {
        tool_missing("mavsdk (pip install mavsdk)");
        return;
    }
    let script = repo_root().join("tests/clients/mission_clients.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(&path)
        .current_dir(d)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("failed: 0"), "{text}");
}

#[test]
fn bad_landing_slopes_poles_and_no_room_are_refused_with_nothing_written() {
    let dir = tempdir();
    let d = dir.path();
    for slope in ["0", "-5", "45.5", "nan"] {
        bad_in(
            d,
            &export_demo(
                "s.plan",
                &["--vehicle", "fixed-wing", "--landing-slope", slope],
            ),
            &["landing_slope_deg"],
        );
        assert!(!d.join("s.plan").exists());
    }
    let mut args = export_demo("p.plan", &[]);
    let origin = args.iter().position(|a| *a == "-33.8688,151.2093").unwrap();
    args[origin] = "89.9,10";
    bad_in(d, &args, &["poles"]);
    assert!(!d.join("p.plan").exists());
    // 1 degree from 10 m needs 573 m of approach; the demo's path to D is not that long.
    bad_in(
        d,
        &export_demo(
            "f.plan",
            &["--vehicle", "fixed-wing", "--landing-slope", "1"],
        ),
        &["approach of 573 m", "--landing-slope"],
    );
    assert!(!d.join("f.plan").exists());
}

#[test]
fn the_scenario_landing_slope_sets_the_approach_and_the_flag_overrides_it() {
    let dir = tempdir();
    let d = dir.path();
    let (text, _) = ok_in(
        d,
        &["scenario", "--preset", "demo", "--bs", "25", "--seed", "11"],
    );
    assert!(text.contains("landing_slope_deg = 5.0\n"), "{text}");
    let with_slope = |name: &str, slope: &str| {
        let t = text.replace(
            "landing_slope_deg = 5.0\n",
            &format!("landing_slope_deg = {slope}\n"),
        );
        std::fs::write(d.join(name), t).unwrap();
    };
    let export = |scenario: &'static str, out: &'static str, extra: &[&'static str]| {
        let mut args = vec![
            "plan",
            scenario,
            "--delta",
            "0.9",
            "--export",
            out,
            "--origin",
            "-33.8688,151.2093",
            "--vehicle",
            "fixed-wing",
        ];
        args.extend_from_slice(extra);
        args
    };
    // 1 degree from 10 m needs 573 m of approach: the field alone refuses the mission.
    with_slope("steep1.toml", "1.0");
    bad_in(
        d,
        &export("steep1.toml", "a.plan", &[]),
        &["approach of 573 m", "uav.landing_slope_deg"],
    );
    assert!(!d.join("a.plan").exists());
    // The flag overrides the field: the same file as the default scenario's.
    ok_in(
        d,
        &export("steep1.toml", "b.plan", &["--landing-slope", "5"]),
    );
    std::fs::write(d.join("s.toml"), &text).unwrap();
    ok_in(d, &export("s.toml", "c.plan", &[]));
    assert_eq!(read_text(&d.join("b.plan")), read_text(&d.join("c.plan")));
    // A steeper field gives a shorter approach, as the flag does.
    with_slope("steep10.toml", "10.0");
    ok_in(d, &export("steep10.toml", "e.plan", &[]));
    ok_in(d, &export("s.toml", "f.plan", &["--landing-slope", "10"]));
    assert_eq!(read_text(&d.join("e.plan")), read_text(&d.join("f.plan")));
    assert_ne!(read_text(&d.join("e.plan")), read_text(&d.join("c.plan")));
    // Out of (0, 45] or not a number: refused naming the field, nothing written.
    for bad in ["0.0", "-5.0", "45.5", "nan"] {
        with_slope("bad.toml", bad);
        bad_in(
            d,
            &export("bad.toml", "g.plan", &[]),
            &["uav.landing_slope_deg", "(0, 45]"],
        );
        assert!(!d.join("g.plan").exists());
    }
    // The scenario written back keeps the field.
    let (back, _) = ok_in(d, &["scenario", "steep10.toml"]);
    assert!(back.contains("landing_slope_deg = 10.0\n"), "{back}");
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
