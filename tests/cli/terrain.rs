//! Rasters with real GIS tools: `coverage --out loss.tif` read back by GDAL's `gdalinfo` and
//! `gdallocationinfo`, and elevation models made by `gdal_translate` (EPSG:4326 and a UTM zone)
//! read by the library and checked against `gdallocationinfo`.
//!
//! The GDAL tools come from `gdal-bin` (installed by `.ci/run`). Without them a test says it is
//! skipped, except under `CI=true`, where it fails.

use crate::common;

use std::path::Path;
use std::process::Command;

use common::*;
use serde_json::Value;
use trackplan::geo::{ElevationModel, LocalTangentPlane, RasterCrs};

/// Whether `tool` runs; under `CI=true` a missing tool fails the test.
fn has_tool(tool: &str) -> bool {
    let found = Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "{tool} is not installed (apt-get install gdal-bin); CI must run this test"
        );
        eprintln!("skipped: {tool} not installed (apt-get install gdal-bin)");
    }
    found
}

/// Runs a GDAL tool in `dir` and returns its standard output, failing on a non-zero exit.
fn gdal(dir: &Path, tool: &str, args: &[&str]) -> String {
    let out = Command::new(tool)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {tool}: {e}"));
    assert!(
        out.status.success(),
        "{tool} {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The values `gdallocationinfo -valonly` reads from band `band` at points (`-wgs84` LON LAT or
/// `-geoloc` X Y in the raster's CRS), given on its standard input in one run.
fn location_values(
    dir: &Path,
    file: &str,
    band: usize,
    mode: &str,
    points: &[(f64, f64)],
) -> Vec<f64> {
    use std::io::Write;
    let band = band.to_string();
    let mut child = Command::new("gdallocationinfo")
        .args(["-valonly", "-b", &band, mode, file])
        .current_dir(dir)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("cannot run gdallocationinfo");
    let input: String = points.iter().map(|(x, y)| format!("{x} {y}\n")).collect();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "gdallocationinfo {file}");
    let text = String::from_utf8_lossy(&out.stdout);
    let values: Vec<f64> = text
        .lines()
        .map(|l| {
            l.trim()
                .parse()
                .unwrap_or_else(|_| panic!("gdallocationinfo {file}: {l:?}"))
        })
        .collect();
    assert_eq!(
        values.len(),
        points.len(),
        "gdallocationinfo {file}: {text}"
    );
    values
}

/// One value of [`location_values`].
fn location_value(dir: &Path, file: &str, band: usize, mode: &str, x: f64, y: f64) -> f64 {
    location_values(dir, file, band, mode, &[(x, y)])[0]
}

const LAYERS: &str = "altitudes_m = [10.0, 30.0]\nspeeds_m_per_s = [10.0]";

/// The demo at a = 10 m with two layers, with `geo` (a `[geo]` table or nothing) appended.
fn two_layer_scenario(dir: &Path, name: &str, geo: &str) {
    let (text, _) = ok_in(dir, &["scenario", "--preset", "demo"]);
    let text = text
        .replace("au_radius_m = 5.0", "au_radius_m = 10.0")
        .replacen(
            "message_bytes = 200\n",
            &format!("message_bytes = 200\n{LAYERS}\n"),
            1,
        );
    std::fs::write(dir.join(name), format!("{text}\n{geo}")).unwrap();
}

fn band_descriptions(info: &Value) -> Vec<String> {
    info["bands"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["description"].as_str().unwrap_or("").to_string())
        .collect()
}

#[test]
fn coverage_geotiff_is_read_by_gdal_in_wgs84_with_named_bands_and_nodata() {
    if !has_tool("gdalinfo") || !has_tool("gdallocationinfo") {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    let (lat0, lon0) = (45.5, 7.25);
    two_layer_scenario(
        d,
        "s.toml",
        &format!("[geo]\norigin_lat_deg = {lat0}\norigin_lon_deg = {lon0}\n"),
    );
    ok_in(d, &["coverage", "s.toml", "--out", "loss.tif"]);
    ok_in(d, &["coverage", "s.toml", "--out", "c.csv"]);
    let info: Value = serde_json::from_str(&gdal(d, "gdalinfo", &["-json", "loss.tif"])).unwrap();
    assert_eq!(info["driverShortName"], "GTiff");
    assert_eq!(info["stac"]["proj:epsg"], 4326, "{}", info["stac"]);
    assert_eq!(
        band_descriptions(&info),
        ["p_loss 10 m", "p_loss 30 m", "sinr_db 10 m", "sinr_db 30 m"]
    );
    for b in info["bands"].as_array().unwrap() {
        assert_eq!(b["type"], "Float32");
        assert_eq!(b["noDataValue"], -9999.0);
    }
    assert_eq!(info["bands"][1]["metadata"][""]["altitude_m"], "30");
    assert_eq!(info["bands"][3]["metadata"][""]["quantity"], "sinr_db");
    // The raster's extent holds the area: its corners, seen through the scenario's frame.
    let gt: Vec<f64> = info["geoTransform"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let size: Vec<f64> = info["size"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let plane = LocalTangentPlane::new(lat0, lon0, 0.0).unwrap();
    let (lat_ne, lon_ne) = plane.to_geodetic(250.0, 250.0);
    assert!(gt[0] <= lon0 && gt[3] >= lat_ne, "{gt:?}");
    assert!(gt[0] + gt[1] * size[0] >= lon_ne && gt[3] + gt[5] * size[1] <= lat0);
    // Pixels at AU centres hold that AU's values, per layer.
    let rows = parse_csv(&read_text(&d.join("c.csv")));
    let picked: Vec<&Row> = rows
        .iter()
        .filter(|r| r.id % 7 == 3 && (1.0..249.0).contains(&r.x_m) && (1.0..249.0).contains(&r.y_m))
        .collect();
    for layer in 0..2 {
        let z = [10.0, 30.0][layer];
        let these: Vec<&&Row> = picked.iter().filter(|r| r.altitude_m == z).collect();
        let points: Vec<(f64, f64)> = these
            .iter()
            .map(|r| {
                let (lat, lon) = plane.to_geodetic(r.x_m, r.y_m);
                (lon, lat)
            })
            .collect();
        let loss = location_values(d, "loss.tif", 1 + layer, "-wgs84", &points);
        let sinr = location_values(d, "loss.tif", 3 + layer, "-wgs84", &points);
        for (k, row) in these.iter().enumerate() {
            assert!(
                (loss[k] - row.p_loss).abs() <= 1e-6 * row.p_loss.max(1.0),
                "AU {}: {} vs {}",
                row.id,
                loss[k],
                row.p_loss
            );
            assert!(
                (sinr[k] - row.sinr_db).abs() <= 1e-4,
                "AU {}: {} vs {}",
                row.id,
                sinr[k],
                row.sinr_db
            );
        }
    }
    let checked = picked.len();
    assert!(checked > 20, "{checked}");
    // Inside the extent but outside the area (the bounding box's north-west corner pixel, the
    // area being slightly rotated from north on the plane): nodata.
    let (lat_in, lon_in) = (gt[3] + 0.5 * gt[5], gt[0] + 0.5 * gt[1]);
    let (x, y) = plane.to_local(lat_in, lon_in);
    assert!(
        x < 0.0 || y > 250.0 || x > 250.0 || y < 0.0 || x.abs() < 3.0,
        "{x} {y}"
    );
    let (lat_out, lon_out) = plane.to_geodetic(-30.0, 125.0);
    assert!(
        lon_out < gt[0],
        "a point 30 m west of the area is outside the extent"
    );
    let (lat_edge, lon_edge) = plane.to_geodetic(125.0, 251.5);
    if lat_edge < gt[3] {
        assert_eq!(
            location_value(d, "loss.tif", 1, "-wgs84", lon_edge, lat_edge),
            -9999.0
        );
    }
    let _ = lat_out;
}

#[test]
fn coverage_geotiff_without_a_frame_is_in_the_area_metres() {
    if !has_tool("gdalinfo") || !has_tool("gdallocationinfo") {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    ok_in(
        d,
        &[
            "coverage",
            "--preset",
            "demo",
            "--out",
            "l.tif",
            "--pixel-m",
            "2",
        ],
    );
    ok_in(d, &["coverage", "--preset", "demo", "--out", "c.csv"]);
    let text = gdal(d, "gdalinfo", &["l.tif"]);
    assert!(text.contains("trackplan local frame"), "{text}");
    assert!(
        text.contains("Pixel Size = (2.000000000000000,-2.000000000000000)"),
        "{text}"
    );
    assert!(text.contains("Size is 125, 125"), "{text}");
    let rows = parse_csv(&read_text(&d.join("c.csv")));
    let picked: Vec<&Row> = rows
        .iter()
        .filter(|r| r.id % 17 == 1 && r.x_m > 0.5 && r.y_m > 0.5 && r.x_m < 249.5 && r.y_m < 249.5)
        .collect();
    let points: Vec<(f64, f64)> = picked.iter().map(|r| (r.x_m + 0.3, r.y_m - 0.2)).collect();
    let values = location_values(d, "l.tif", 1, "-geoloc", &points);
    for (row, v) in picked.iter().zip(values) {
        assert!(
            (v - row.p_loss).abs() <= 1e-6,
            "AU {}: {v} vs {}",
            row.id,
            row.p_loss
        );
    }
    assert!(picked.len() > 30, "{}", picked.len());
    // The bytes do not depend on the thread count.
    let one = read(&d.join("l.tif"));
    let mut cmd = Command::new(BIN);
    cmd.args([
        "coverage",
        "--preset",
        "demo",
        "--out",
        "l1.tif",
        "--pixel-m",
        "2",
    ])
    .env("RAYON_NUM_THREADS", "1")
    .current_dir(d);
    assert!(cmd.status().unwrap().success());
    assert_eq!(one, read(&d.join("l1.tif")));
    bad_in(
        d,
        &[
            "coverage",
            "--preset",
            "demo",
            "--out",
            "x.tif",
            "--pixel-m",
            "0",
        ],
        &["--pixel-m"],
    );
    bad_in(
        d,
        &[
            "coverage",
            "--preset",
            "demo",
            "--out",
            "x.csv",
            "--pixel-m",
            "2",
        ],
        &["--pixel-m", ".tif"],
    );
    assert!(!d.join("x.tif").exists());
}

/// One row of a coverage CSV with or without the `altitude_m` column.
struct Row {
    id: usize,
    altitude_m: f64,
    x_m: f64,
    y_m: f64,
    sinr_db: f64,
    p_loss: f64,
}

fn parse_csv(text: &str) -> Vec<Row> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (id, x, y, s, p) = (
        col("id").unwrap(),
        col("x_m").unwrap(),
        col("y_m").unwrap(),
        col("sinr_db").unwrap(),
        col("p_loss").unwrap(),
    );
    let z = col("altitude_m");
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Row {
                id: f[id].parse().unwrap(),
                altitude_m: z.map_or(0.0, |z| f[z].parse().unwrap()),
                x_m: f[x].parse().unwrap(),
                y_m: f[y].parse().unwrap(),
                sinr_db: f[s].parse().unwrap(),
                p_loss: f[p].parse().unwrap(),
            }
        })
        .collect()
}

/// An ESRI ASCII grid of `cols x rows` cells of size `cell` with its lower-left corner at
/// `(xll, yll)`, values from `f(col, row)` (row 0 at the top), `nodata` where `f` gives none.
fn ascii_grid(
    cols: usize,
    rows: usize,
    xll: f64,
    yll: f64,
    cell: f64,
    f: impl Fn(usize, usize) -> Option<f64>,
) -> String {
    let mut text = format!(
        "ncols {cols}\nnrows {rows}\nxllcorner {xll}\nyllcorner {yll}\ncellsize {cell}\nNODATA_value -32768\n"
    );
    for r in 0..rows {
        let line: Vec<String> = (0..cols)
            .map(|c| f(c, r).map_or("-32768".to_string(), |v| format!("{v}")))
            .collect();
        text.push_str(&line.join(" "));
        text.push('\n');
    }
    text
}

/// A hilly test surface (m): a ridge and a slope, fractional values.
fn surface(c: usize, r: usize) -> Option<f64> {
    if (c, r) == (3, 4) {
        return None;
    }
    let (x, y) = (c as f64, r as f64);
    Some(200.0 + 3.25 * x - 1.5 * y + 40.0 * (-(x - 20.0).powi(2) / 30.0).exp())
}

/// Makes `name` with `gdal_translate` from an ASCII grid, in CRS `srs`, of sample type `ot`.
fn gdal_dem(dir: &Path, name: &str, srs: &str, ot: &str, grid: &str) {
    std::fs::write(dir.join("g.asc"), grid).unwrap();
    gdal(
        dir,
        "gdal_translate",
        &[
            "-q", "-of", "GTiff", "-a_srs", srs, "-ot", ot, "g.asc", name,
        ],
    );
}

/// Compares the library's reading of `name` with `gdallocationinfo` at many WGS84 points: the
/// pixel containing each point must hold GDAL's value, and at pixel centres the interpolated
/// elevation is that value; between four centres it is their bilinear mean.
fn check_dem_against_gdal(dir: &Path, name: &str, points: &[(f64, f64)]) -> usize {
    let dem = ElevationModel::from_geotiff(&read(&dir.join(name))).unwrap();
    let lon_lat: Vec<(f64, f64)> = points.iter().map(|&(lat, lon)| (lon, lat)).collect();
    let gdal_values = location_values(dir, name, 1, "-wgs84", &lon_lat);
    let mut compared = 0;
    for (&(lat, lon), gdal_value) in points.iter().zip(gdal_values) {
        let (x, y) = dem.model_of(lat, lon).unwrap();
        let t = dem.transform();
        let col = ((x - t.x0) / t.dx).floor() as usize;
        let row = ((t.y0 - y) / t.dy).floor() as usize;
        match dem.pixel(col, row) {
            // gdallocationinfo prints 15 significant digits.
            Some(v) => assert!(
                (v - gdal_value).abs() <= 1e-12 * v.abs(),
                "{name} at {lat},{lon}: pixel ({col},{row}) {v} vs {gdal_value}"
            ),
            None => assert_eq!(gdal_value, -32768.0, "{name} at {lat},{lon}"),
        }
        compared += 1;
    }
    // Bilinear interpolation between four centres read by GDAL.
    let t = dem.transform();
    let (cx, cy) = t.pixel_centre(10, 6);
    let corner = |c: usize, r: usize| {
        let (x, y) = t.pixel_centre(c, r);
        location_value(dir, name, 1, "-geoloc", x, y)
    };
    let (fu, fv) = (0.25, 0.6);
    let expected = (1.0 - fu) * (1.0 - fv) * corner(10, 6)
        + fu * (1.0 - fv) * corner(11, 6)
        + (1.0 - fu) * fv * corner(10, 7)
        + fu * fv * corner(11, 7);
    let got = dem.sample(cx + fu * t.dx, cy - fv * t.dy).unwrap();
    assert!(
        (got - expected).abs() < 1e-9 * expected.abs(),
        "{name}: {got} vs {expected}"
    );
    assert!((dem.sample(cx, cy).unwrap() - corner(10, 6)).abs() < 1e-9 * corner(10, 6).abs());
    // Next to the nodata pixel there is no elevation.
    let (nx, ny) = t.pixel_centre(3, 4);
    assert_eq!(dem.sample(nx + 0.3 * t.dx, ny), None);
    compared
}

#[test]
fn dems_made_by_gdal_read_as_gdal_reads_them_in_wgs84_and_utm() {
    if !has_tool("gdal_translate") || !has_tool("gdallocationinfo") {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    // EPSG:4326, 1 arc-second cells, south-west corner at 45.49 N, 7.24 E, 16-bit integers and
    // 32-bit floats.
    let cell = 1.0 / 3600.0;
    let grid = ascii_grid(40, 30, 7.24, 45.49, cell, surface);
    gdal_dem(d, "geo_i16.tif", "EPSG:4326", "Int16", &grid);
    gdal_dem(d, "geo_f32.tif", "EPSG:4326", "Float32", &grid);
    let mut points = Vec::new();
    for k in 0..60 {
        let f = (k as f64 * 0.618_033_988_75).fract();
        let g = (k as f64 * 0.414_213_562_37).fract();
        points.push((
            45.49 + (0.5 + 29.0 * g) * cell,
            7.24 + (0.5 + 39.0 * f) * cell,
        ));
    }
    for name in ["geo_i16.tif", "geo_f32.tif"] {
        let dem = ElevationModel::from_geotiff(&read(&d.join(name))).unwrap();
        assert_eq!(dem.crs(), RasterCrs::Wgs84);
        assert_eq!((dem.width(), dem.height()), (40, 30));
        assert!(check_dem_against_gdal(d, name, &points) == 60);
    }
    // UTM zone 32 north, 30 m cells around 45.49 N, 7.24 E (easting about 361 km).
    let (e0, n0) = trackplan::geo::utm_forward(45.49, 7.24, 32, true);
    let (e0, n0) = ((e0 / 30.0).floor() * 30.0, (n0 / 30.0).floor() * 30.0);
    let grid = ascii_grid(40, 30, e0, n0, 30.0, surface);
    gdal_dem(d, "utm.tif", "EPSG:32632", "Float32", &grid);
    let dem = ElevationModel::from_geotiff(&read(&d.join("utm.tif"))).unwrap();
    assert_eq!(
        dem.crs(),
        RasterCrs::Utm {
            zone: 32,
            north: true
        }
    );
    // Points inside the UTM raster, found by GDAL's own inverse projection of pixel centres.
    let mut utm_points = Vec::new();
    for k in 0..40 {
        let c = (k * 7) % 40;
        let r = (k * 11) % 30;
        let (x, y) = (
            e0 + (c as f64 + 0.37) * 30.0,
            n0 + 900.0 - (r as f64 + 0.61) * 30.0,
        );
        utm_points.push((x, y));
    }
    let lat_lons = gdal_inverse(d, &utm_points);
    assert_eq!(check_dem_against_gdal(d, "utm.tif", &lat_lons), 40);
    // A file with no coordinate system is refused, saying so.
    gdal(
        d,
        "gdal_translate",
        &["-q", "-of", "GTiff", "-ot", "Float32", "g.asc", "nocrs.tif"],
    );
    let e = ElevationModel::from_geotiff(&read(&d.join("nocrs.tif"))).unwrap_err();
    assert!(e.to_string().contains("coordinate reference system"), "{e}");
    // Another datum's projection is refused with its code.
    gdal_dem(d, "lambert.tif", "EPSG:2154", "Float32", &grid);
    let e = ElevationModel::from_geotiff(&read(&d.join("lambert.tif"))).unwrap_err();
    assert!(e.to_string().contains("EPSG:2154"), "{e}");
}

/// WGS84 latitude and longitude of UTM zone 32 north points, by GDAL's `gdaltransform` (PROJ).
fn gdal_inverse(dir: &Path, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    use std::io::Write;
    let mut child = Command::new("gdaltransform")
        .args(["-s_srs", "EPSG:32632", "-t_srs", "EPSG:4326", "-output_xy"])
        .current_dir(dir)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("gdaltransform");
    let mut input = String::new();
    for (x, y) in points {
        input.push_str(&format!("{x} {y}\n"));
    }
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            // gdaltransform writes geographic coordinates longitude first.
            let v: Vec<f64> = l.split_whitespace().map(|s| s.parse().unwrap()).collect();
            (v[1], v[0])
        })
        .collect()
}

/// The demo with 4 stations (all west of x = 180 m) at 45.5 N, 7.25 E over a DEM (EPSG:4326,
/// made by `gdal_translate`) with a 30 m ridge running north-south at x = 215 m, so that the AUs
/// east of it are served across it; `dem` names the file in `[terrain]`.
fn ridge_scenario(dir: &Path, dem: &str) {
    let cell = 0.00005;
    let grid = ascii_grid(80, 70, 7.2495, 45.4995, cell, |c, r| {
        let lon = 7.2495 + (c as f64 + 0.5) * cell;
        let _ = r;
        Some(100.0 + 30.0 * (-((lon - 7.252755) / 0.0002).powi(2)).exp())
    });
    gdal_dem(dir, "ridge.tif", "EPSG:4326", "Float32", &grid);
    let (text, _) = ok_in(dir, &["scenario", "--preset", "demo", "--bs", "4"]);
    std::fs::write(
        dir.join("s.toml"),
        format!("{text}\n[geo]\norigin_lat_deg = 45.5\norigin_lon_deg = 7.25\n\n[terrain]\ndem = \"{dem}\"\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join("flat.toml"),
        format!("{text}\n[geo]\norigin_lat_deg = 45.5\norigin_lon_deg = 7.25\n"),
    )
    .unwrap();
}

#[test]
fn a_ridge_obstructs_wifi_links_and_the_column_appears_only_with_terrain() {
    if !has_tool("gdal_translate") {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    ridge_scenario(d, "ridge.tif");
    ok_in(d, &["coverage", "s.toml", "--out", "t.csv"]);
    ok_in(d, &["coverage", "flat.toml", "--out", "f.csv"]);
    ok_in(
        d,
        &[
            "coverage", "--preset", "demo", "--bs", "4", "--out", "p.csv",
        ],
    );
    let with = read_text(&d.join("t.csv"));
    let flat = read_text(&d.join("f.csv"));
    // Without [terrain] the map is the preset's, byte for byte.
    assert_eq!(flat, read_text(&d.join("p.csv")));
    assert!(!flat.lines().next().unwrap().contains("obstruction_db"));
    let header: Vec<&str> = with.lines().next().unwrap().split(',').collect();
    assert_eq!(header.last(), Some(&"obstruction_db"));
    let rows = parse_csv(&with);
    let flat_rows = parse_csv(&flat);
    let obstruction: Vec<f64> = with
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(obstruction.iter().all(|&o| o >= 0.0));
    let obstructed = obstruction.iter().filter(|&&o| o > 0.0).count();
    assert!(obstructed > 0, "the ridge obstructs some serving links");
    // East of the ridge every AU is served across it, with a loss of more than 6 dB (the line is
    // below the ridge's top).
    for (r, o) in rows.iter().zip(&obstruction) {
        if r.x_m > 235.0 {
            assert!(*o > 6.0, "AU {} at x = {}: {o} dB", r.id, r.x_m);
        }
    }
    // A ridge never raises the received power: the SINR is at most the flat one.
    for (r, f) in rows.iter().zip(&flat_rows) {
        assert!(
            r.sinr_db <= f.sinr_db + 1e-9,
            "AU {}: {} > {}",
            r.id,
            r.sinr_db,
            f.sinr_db
        );
    }
    assert!(rows
        .iter()
        .zip(&flat_rows)
        .any(|(r, f)| r.sinr_db < f.sinr_db - 1.0));
    // The scenario writes its [terrain] back.
    let (text, _) = ok_in(d, &["scenario", "s.toml"]);
    assert!(text.contains("[terrain]\ndem = \"ridge.tif\""), "{text}");
}

#[test]
fn bad_elevation_models_are_refused_naming_the_file() {
    if !has_tool("gdal_translate") {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    ridge_scenario(d, "ridge.tif");
    // A model that does not cover the area: a small corner of it.
    let small = ascii_grid(10, 10, 7.2495, 45.4995, 0.00005, |_, _| Some(100.0));
    gdal_dem(d, "small.tif", "EPSG:4326", "Float32", &small);
    let text = read_text(&d.join("s.toml")).replace("ridge.tif", "small.tif");
    std::fs::write(d.join("small.toml"), text).unwrap();
    bad_in(
        d,
        &["coverage", "small.toml", "--out", "x.csv"],
        &["terrain.dem", "small.tif", "does not cover the area"],
    );
    // No coordinate system.
    gdal(
        d,
        "gdal_translate",
        &["-q", "-of", "GTiff", "-ot", "Float32", "g.asc", "nocrs.tif"],
    );
    let text = read_text(&d.join("s.toml")).replace("ridge.tif", "nocrs.tif");
    std::fs::write(d.join("nocrs.toml"), text).unwrap();
    bad_in(
        d,
        &["coverage", "nocrs.toml", "--out", "x.csv"],
        &["nocrs.tif", "coordinate reference system"],
    );
    // Missing file, and a model without [geo].
    let text = read_text(&d.join("s.toml")).replace("ridge.tif", "none.tif");
    std::fs::write(d.join("none.toml"), text).unwrap();
    bad_in(
        d,
        &["coverage", "none.toml", "--out", "x.csv"],
        &["none.tif"],
    );
    let (demo, _) = ok_in(d, &["scenario", "--preset", "demo"]);
    std::fs::write(
        d.join("nogeo.toml"),
        format!("{demo}\n[terrain]\ndem = \"ridge.tif\"\n"),
    )
    .unwrap();
    bad_in(
        d,
        &["coverage", "nogeo.toml", "--out", "x.csv"],
        &["terrain.dem", "[geo]"],
    );
    // Nodata under O (the demo's O is near the south-west corner).
    let holes = ascii_grid(80, 70, 7.2495, 45.4995, 0.00005, |c, r| {
        (!(8..=16).contains(&c) || !(56..=66).contains(&r)).then_some(100.0)
    });
    gdal_dem(d, "holes.tif", "EPSG:4326", "Float32", &holes);
    let text = read_text(&d.join("s.toml")).replace("ridge.tif", "holes.tif");
    std::fs::write(d.join("holes.toml"), text).unwrap();
    bad_in(
        d,
        &["coverage", "holes.toml", "--out", "x.csv"],
        &["holes.tif", "no data under O"],
    );
    assert!(!d.join("x.csv").exists());
}
