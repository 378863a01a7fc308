//! Altitudes over an elevation model, through the real binary: `agl` layers follow a ridge made
//! by GDAL's `gdal_translate` (every point's `alt_amsl_m` is the ground plus `z_m`, every move
//! pays for its climb), the missions fly the same altitudes above mean sea level, `amsl` layers
//! are level and unflyable below the ground, and bad references are refused.
//!
//! `gdal_translate` comes from `gdal-bin` (installed by `.ci/run`); without it a test says it is
//! skipped, except under `CI=true`, where it fails.

use crate::common;

use std::path::Path;
use std::process::Command;

use common::*;
use serde_json::Value;
use trackplan::geo::LocalTangentPlane;

const ORIGIN: (f64, f64) = (45.5, 7.25);
/// The model's cells, degrees, and its south-west corner.
const CELL_DEG: f64 = 0.00005;
const LON0: f64 = 7.2495;
const LAT0: f64 = 45.4995;
const COLS: usize = 80;
const ROWS: usize = 70;

/// The ground at a pixel centre: a 100 m plain with a 30 m ridge running north-south at
/// 7.2516 E (about 125 m east of the origin) and a rise of 18 m per km to the north.
fn pixel_ground(col: usize, row: usize) -> f64 {
    let lon = LON0 + (col as f64 + 0.5) * CELL_DEG;
    let lat = LAT0 + (ROWS as f64 - row as f64 - 0.5) * CELL_DEG;
    100.0 + 30.0 * (-((lon - 7.2516) / 0.0003).powi(2)).exp() + (lat - LAT0) * 2_000.0
}

/// An independent bilinear reading of the grid at a point of the area (pixel centres at the
/// cells' middles, as GDAL's).
fn ground_at(plane: &LocalTangentPlane, x_m: f64, y_m: f64) -> f64 {
    let (lat, lon) = plane.to_geodetic(x_m, y_m);
    let u = (lon - LON0) / CELL_DEG - 0.5;
    let v = (LAT0 + ROWS as f64 * CELL_DEG - lat) / CELL_DEG - 0.5;
    let (c, r) = (u.floor() as usize, v.floor() as usize);
    let (fu, fv) = (u - c as f64, v - r as f64);
    (1.0 - fu) * (1.0 - fv) * pixel_ground(c, r)
        + fu * (1.0 - fv) * pixel_ground(c + 1, r)
        + (1.0 - fu) * fv * pixel_ground(c, r + 1)
        + fu * fv * pixel_ground(c + 1, r + 1)
}

pub(crate) fn has_gdal() -> bool {
    let found = Command::new("gdal_translate")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            !under_ci(),
            "gdal_translate is not installed (apt-get install gdal-bin); CI must run this test"
        );
        eprintln!("skipped: gdal_translate not installed (apt-get install gdal-bin)");
    }
    found
}

/// `ridge.tif` (EPSG:4326, Float32) by `gdal_translate` from an ESRI ASCII grid.
pub(crate) fn ridge_dem(dir: &Path) {
    let mut grid = format!(
        "ncols {COLS}\nnrows {ROWS}\nxllcorner {LON0}\nyllcorner {LAT0}\ncellsize {CELL_DEG}\nNODATA_value -32768\n"
    );
    for r in 0..ROWS {
        let row: Vec<String> = (0..COLS)
            .map(|c| format!("{}", pixel_ground(c, r)))
            .collect();
        grid.push_str(&row.join(" "));
        grid.push('\n');
    }
    std::fs::write(dir.join("g.asc"), grid).unwrap();
    let out = Command::new("gdal_translate")
        .args([
            "-q",
            "-of",
            "GTiff",
            "-a_srs",
            "EPSG:4326",
            "-ot",
            "Float64",
            "g.asc",
            "ridge.tif",
        ])
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The demo with 4 stations at a = 10 m, `uav` lines added to `[uav]`, at the origin, over
/// `terrain` (a `[terrain]` table or nothing), written to `name`.
pub(crate) fn scenario(dir: &Path, name: &str, uav: &str, geo: &str, terrain: &str) {
    let (text, _) = ok_in(dir, &["scenario", "--preset", "demo", "--bs", "4"]);
    let text = text
        .replace("au_radius_m = 5.0", "au_radius_m = 10.0")
        .replacen(
            "message_bytes = 200\n",
            &format!("message_bytes = 200\n{uav}\n"),
            1,
        );
    std::fs::write(dir.join(name), format!("{text}\n{geo}\n{terrain}\n")).unwrap();
}

pub(crate) const GEO: &str = "[geo]\norigin_lat_deg = 45.5\norigin_lon_deg = 7.25";
pub(crate) const TERRAIN: &str = "[terrain]\ndem = \"ridge.tif\"";

fn points(plan: &Value) -> &Vec<Value> {
    plan["path"].as_array().unwrap()
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

#[test]
fn agl_layers_follow_the_ridge_and_the_mission_flies_the_same_altitudes() {
    if !has_gdal() {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    ridge_dem(d);
    scenario(d, "s.toml", "", GEO, TERRAIN);
    let (_, err) = ok_in(
        d,
        &[
            "plan",
            "s.toml",
            "--delta",
            "0.5",
            "--out",
            "p.json",
            "--export",
            "m.plan",
            "--profile",
            "pr.svg",
        ],
    );
    assert!(
        err.contains("altitudes above mean sea level (MAV_FRAME_GLOBAL)"),
        "{err}"
    );
    let plan = read_json(&d.join("p.json"));
    let plane = LocalTangentPlane::new(ORIGIN.0, ORIGIN.1, 0.0).unwrap();
    let path = points(&plan);
    assert!(path.len() > 10, "{plan}");
    // Every point: the ground under its AU centre plus its height (10 m in the air, 0 at the
    // ends), the ground read here from the grid itself.
    let mut ridge_crossed = false;
    for p in path {
        let g = ground_at(&plane, f(p, "x_m"), f(p, "y_m"));
        let z = f(p, "z_m");
        assert!(z == 0.0 || z == 10.0, "{p}");
        assert!(
            (f(p, "alt_amsl_m") - (g + z)).abs() < 1e-4,
            "{p}: ground {g}"
        );
        ridge_crossed |= g > 120.0;
    }
    assert!(ridge_crossed, "the path crosses the ridge");
    // Each level move takes the slower of 17.32 m at 10 m/s and its climb at 3 m/s or descent at
    // 2 m/s.
    let mut climbs = 0;
    for w in path.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let dt = f(b, "t_s") - f(a, "t_s");
        if f(a, "z_m") == 0.0 || f(b, "z_m") == 0.0 {
            continue;
        }
        let dz = f(b, "alt_amsl_m") - f(a, "alt_amsl_m");
        let level_s = 3f64.sqrt() * 10.0 / 10.0;
        let t = level_s.max(if dz > 0.0 { dz / 3.0 } else { -dz / 2.0 });
        assert!((dt - t).abs() < 1e-9, "{a} -> {b}: {dt} s, {t} s by hand");
        climbs += usize::from(t > level_s);
    }
    assert!(climbs > 0, "the ridge slows some moves");
    // The mission: AMSL altitudes (frame 0, QGroundControl's absolute mode), home on the ground
    // at O, each waypoint at its point's alt_amsl_m.
    let qgc = read_json(&d.join("m.plan"));
    let mission = &qgc["mission"];
    assert_eq!(mission["globalPlanAltitudeMode"], 2);
    let home = mission["plannedHomePosition"].as_array().unwrap();
    let o = &path[0];
    assert!((home[2].as_f64().unwrap() - f(o, "alt_amsl_m")).abs() < 1e-9);
    let mut waypoints = 0;
    for it in mission["items"].as_array().unwrap() {
        let params = it["params"].as_array().unwrap();
        if it.get("Altitude").is_none() {
            continue;
        }
        assert_eq!(it["frame"], 0, "{it}");
        assert_eq!(it["AltitudeMode"], 2, "{it}");
        let (lat, lon) = (params[4].as_f64().unwrap(), params[5].as_f64().unwrap());
        let alt = params[6].as_f64().unwrap();
        let (x, y) = plane.to_local(lat, lon);
        let near = path
            .iter()
            .min_by(|a, b| {
                let da = (f(a, "x_m") - x).hypot(f(a, "y_m") - y);
                let db = (f(b, "x_m") - x).hypot(f(b, "y_m") - y);
                da.total_cmp(&db)
            })
            .unwrap();
        assert!((f(near, "x_m") - x).hypot(f(near, "y_m") - y) < 0.05);
        let expected = match it["command"].as_u64() {
            // The take-off climbs to the first waypoint's altitude over O; the landing is on
            // the ground at D.
            Some(22) => f(o, "alt_amsl_m") + 10.0,
            Some(21) => f(&path[path.len() - 1], "alt_amsl_m"),
            _ => {
                waypoints += 1;
                f(near, "alt_amsl_m")
            }
        };
        assert!((alt - expected).abs() < 1e-6, "{it}: {expected}");
    }
    assert!(waypoints > 3);
    // The profile draws the ground under the AMSL altitude.
    let svg = read_text(&d.join("pr.svg"));
    assert!(svg.contains("altitude AMSL (m)"));
    assert!(svg.contains("#CDBA96"), "the ground is filled");
    // Without [terrain]: no alt_amsl_m, and the plan file is the flat one.
    scenario(d, "flat.toml", "", GEO, "");
    ok_in(
        d,
        &["plan", "flat.toml", "--delta", "0.5", "--out", "f.json"],
    );
    assert!(!read_text(&d.join("f.json")).contains("alt_amsl_m"));
}

#[test]
fn amsl_layers_are_level_and_unflyable_below_the_ground() {
    if !has_gdal() {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    ridge_dem(d);
    // 128 m AMSL is below the ridge's top (130 m and more to the north), 150 m above it.
    scenario(
        d,
        "a.toml",
        "altitude_reference = \"amsl\"\naltitudes_m = [128.0, 150.0]",
        GEO,
        TERRAIN,
    );
    ok_in(d, &["plan", "a.toml", "--delta", "0.5", "--out", "p.json"]);
    let plan = read_json(&d.join("p.json"));
    let plane = LocalTangentPlane::new(ORIGIN.0, ORIGIN.1, 0.0).unwrap();
    let mut over_ridge = 0;
    for p in points(&plan) {
        let g = ground_at(&plane, f(p, "x_m"), f(p, "y_m"));
        let (z, alt) = (f(p, "z_m"), f(p, "alt_amsl_m"));
        if z == 0.0 {
            assert!((alt - g).abs() < 1e-4, "{p}");
            continue;
        }
        assert!(alt == 128.0 || alt == 150.0, "{p}");
        assert!((z - (alt - g)).abs() < 1e-4, "{p}: ground {g}");
        assert!(z >= 0.5, "{p}: below the ground");
        if g > 127.5 {
            assert_eq!(alt, 150.0, "{p}: the low layer is not flyable here");
            over_ridge += 1;
        }
    }
    assert!(over_ridge > 0, "{plan}");
    // The scenario writes its reference and AMSL layers back.
    let (text, _) = ok_in(d, &["scenario", "a.toml"]);
    assert!(text.contains("altitude_reference = \"amsl\""), "{text}");
    assert!(text.contains("altitudes_m = [128.0, 150.0]"), "{text}");
}

#[test]
fn amsl_without_terrain_is_flat_ground_at_the_geo_altitude_and_bad_references_are_refused() {
    let dir = tempdir();
    let d = dir.path();
    let geo = "[geo]\norigin_lat_deg = 45.5\norigin_lon_deg = 7.25\nground_alt_m = 35.0";
    scenario(d, "agl.toml", "", geo, "");
    // altitude_m = 10 above ground is 45 m AMSL over ground at 35 m.
    let amsl = read_text(&d.join("agl.toml")).replacen(
        "altitude_m = 10.0",
        "altitude_reference = \"amsl\"\naltitude_m = 45.0",
        1,
    );
    std::fs::write(d.join("amsl.toml"), amsl).unwrap();
    ok_in(d, &["plan", "agl.toml", "--out", "agl.json"]);
    ok_in(d, &["plan", "amsl.toml", "--out", "amsl.json"]);
    let (a, b) = (
        read_json(&d.join("agl.json")),
        read_json(&d.join("amsl.json")),
    );
    assert_eq!(a["path"], b["path"]);
    assert_eq!(a["delay_s"], b["delay_s"]);
    assert_eq!(a["delivery_ratio"], b["delivery_ratio"]);
    // Below the flat ground, or too high above it.
    let low = read_text(&d.join("amsl.toml")).replacen("altitude_m = 45.0", "altitude_m = 30.0", 1);
    std::fs::write(d.join("low.toml"), low).unwrap();
    bad_in(
        d,
        &["plan", "low.toml"],
        &["uav.altitude_m", "30 m AMSL", "ground_alt_m = 35"],
    );
    let high =
        read_text(&d.join("amsl.toml")).replacen("altitude_m = 45.0", "altitude_m = 200.0", 1);
    std::fs::write(d.join("high.toml"), high).unwrap();
    bad_in(
        d,
        &["plan", "high.toml"],
        &["uav.altitude_m", "airspace.max_altitude_m"],
    );
    let foo = read_text(&d.join("agl.toml")).replacen(
        "altitude_m = 10.0",
        "altitude_reference = \"foo\"\naltitude_m = 10.0",
        1,
    );
    std::fs::write(d.join("foo.toml"), foo).unwrap();
    bad_in(d, &["plan", "foo.toml"], &["altitude_reference", "foo"]);
    assert!(!d.join("out").exists());
}
