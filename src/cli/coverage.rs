//! `trackplan coverage`: the loss map as a table (CSV, JSON), a GIS layer (GeoJSON, FlatGeobuf), a
//! GeoTIFF, and a picture.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use trackplan::formats;
use trackplan::maps::{self as map_input, count};
use trackplan::pipeline::Prepared;

use super::fgb;
use super::files::{bad, extension};
use super::input::{inputs_of, load_within_memory, plane_of, MapValue, ScenarioInput};
use super::limits::{self, Work};
use super::maps;
use super::output::{self, check_paths, Outputs};

#[derive(Args, Debug)]
pub struct CoverageArgs {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// Output file: .csv or .json, .geojson or .fgb (FlatGeobuf) hexagons in WGS84 (needs a
    /// geographic origin), or .tif (a GeoTIFF with a loss and a SINR band per altitude: EPSG:4326
    /// with a geographic origin, else the area's metres).
    #[arg(long)]
    pub out: PathBuf,
    /// Pixel size of a .tif output, m [default: half the AU radius].
    #[arg(long, value_name = "M")]
    pub pixel_m: Option<f64>,
    /// Also write the stations as a GeoJSON point layer (needs a geographic origin).
    #[arg(long, value_name = "FILE.geojson")]
    pub stations: Option<PathBuf>,
    /// Geographic origin (the area's south-west corner) for GeoJSON layers, if the scenario has none.
    #[arg(long, value_name = "LAT,LON", allow_hyphen_values = true)]
    pub origin: Option<String>,
    /// Also draw the map: .png or .svg.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// What the map shows.
    #[arg(long, value_enum, default_value = "sinr")]
    pub map_value: MapValue,
    /// Fly at this altitude instead of the scenario's, m.
    #[arg(long, value_name = "Z", allow_hyphen_values = true)]
    pub altitude: Option<f64>,
    /// Indent the GeoJSON layers (compact by default).
    #[arg(long)]
    pub pretty: bool,
}

pub fn run(a: &CoverageArgs, max_memory: Option<u64>) -> Result<()> {
    // A device or FIFO (`--out /dev/stdout`) has no extension: CSV.
    let ext = match extension(&a.out) {
        e if e.is_empty() && output::is_stream(&a.out) => "csv".to_string(),
        e => e,
    };
    let ext = if ext == "tiff" {
        "tif".to_string()
    } else {
        ext
    };
    if !["csv", "json", "geojson", "fgb", "tif"].contains(&ext.as_str()) {
        return Err(bad(format!(
            "--out {}: use a .csv, .json, .geojson, .fgb (FlatGeobuf) or .tif (GeoTIFF) file",
            a.out.display()
        )));
    }
    if a.pixel_m.is_some() && ext != "tif" {
        return Err(bad("--pixel-m: only for a .tif --out"));
    }
    if let Some(p) = a.pixel_m {
        if !(p > 0.0 && p.is_finite()) {
            return Err(bad(format!(
                "--pixel-m {p}: use a positive number of metres"
            )));
        }
    }
    if a.stations
        .as_deref()
        .is_some_and(|p| extension(p) != "geojson")
    {
        return Err(bad(
            "--stations: the stations layer is GeoJSON; use a .geojson file",
        ));
    }
    let map_format = a.map.as_deref().map(maps::format_of).transpose()?;
    let mut outputs = vec![("--out", a.out.as_path())];
    outputs.extend(a.map.iter().map(|p| ("--map", p.as_path())));
    outputs.extend(a.stations.iter().map(|p| ("--stations", p.as_path())));
    check_paths(&outputs, &inputs_of(&a.input, None))?;
    let svg = map_format == Some(maps::SVG);
    let work = Work {
        coverage: true,
        text_bytes_per_au: limits::coverage_text_per_au(&ext)
            + if svg { limits::SVG_TEXT_PER_AU } else { 0 },
        ..Work::default()
    };
    let mut scenario = load_within_memory(&a.input, "coverage", work, max_memory)?;
    if let Some(z) = a.altitude {
        scenario = scenario.with_altitude(z).map_err(bad)?;
    }
    let prepared = Prepared::new(scenario);
    let out_layer = ext == "geojson" || ext == "fgb";
    let needs_plane = out_layer || a.stations.is_some();
    let plane = if ext == "tif" && !needs_plane {
        // A GeoTIFF is in WGS84 when a frame is known, else in the area's metres.
        match a.origin.as_deref() {
            Some(_) => Some(plane_of(
                a.origin.as_deref(),
                prepared.scenario(),
                "--out .tif",
            )?),
            None => prepared.scenario().plane(),
        }
    } else if needs_plane {
        let what = match (out_layer, a.stations.is_some()) {
            (true, true) => format!("--out .{ext} and --stations"),
            (true, false) => format!("--out .{ext}"),
            _ => "--stations".to_string(),
        };
        Some(plane_of(a.origin.as_deref(), prepared.scenario(), &what)?)
    } else {
        None
    };
    let layers: Vec<(f64, &trackplan::coverage::CoverageMap)> = match a.altitude {
        Some(z) => vec![(z, prepared.coverage())],
        None => prepared.layers().collect(),
    };
    let bytes = match (ext.as_str(), &plane) {
        ("tif", plane) => {
            let pixel_m = a
                .pixel_m
                .unwrap_or(prepared.scenario().area().au_radius_m / 2.0);
            formats::coverage_geotiff(&layers, prepared.grid(), plane.as_ref(), pixel_m)
                .map_err(|e| bad(format!("--out {}: {e}", a.out.display())))?
        }
        ("fgb", Some(plane)) => {
            let layer =
                trackplan::missions::coverage_layer(&prepared, plane, false).map_err(bad)?;
            fgb::geojson_to_fgb(&layer)?
        }
        ("json", _) => formats::coverage_json(prepared.coverage()).into_bytes(),
        ("geojson", Some(plane)) => trackplan::missions::coverage_layer(&prepared, plane, a.pretty)
            .map_err(bad)?
            .into_bytes(),
        // A flight with several layers: every layer, with an altitude_m column (unless --altitude
        // picked one).
        _ if a.altitude.is_none() => formats::coverage_csv_layers(&layers).into_bytes(),
        _ => formats::coverage_csv(prepared.coverage()).into_bytes(),
    };
    let mut outputs = Outputs::default();
    outputs.add(&a.out, bytes);
    if let (Some(path), Some(plane)) = (&a.stations, &plane) {
        let layer = trackplan::missions::stations_layer(&prepared, plane, a.pretty).map_err(bad)?;
        outputs.add(path, layer.into_bytes());
    }
    if let (Some(path), Some(format)) = (&a.map, map_format) {
        let map = map_input::coverage_map(&prepared, a.map_value.into(), None);
        outputs.add(path, maps::render(&map, format)?);
    }
    outputs.write()?;
    let s = prepared.coverage().summary();
    eprintln!(
        "{} AUs, {:.1}% with a link, mean loss {:.4}, SINR {:.1} to {:.1} dB ({}, seed {})",
        s.aus,
        100.0 * s.linked_share,
        s.mean_p_loss,
        s.min_sinr_db,
        s.max_sinr_db,
        count(prepared.scenario().stations().len(), "station"),
        prepared.scenario().seed()
    );
    Ok(())
}
