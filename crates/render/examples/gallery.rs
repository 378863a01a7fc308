//! Draws a sample of every picture trackplan-render makes and times a 61,600-AU map.
//!
//! `cargo run -p trackplan-render --release --example gallery -- OUT_DIR`
//! writes `map-small.{png,svg}`, `map-large.{png,svg}`, `fig5.{png,svg}`, `fig6.{png,svg}`, `profile.{png,svg}` into
//! OUT_DIR and prints the rendering times. The data are synthetic (a toy path-loss field), not
//! trackplan's radio model.

// A test or example, not the library: it may read and write files.
#![allow(clippy::disallowed_methods, clippy::disallowed_types)]

use std::time::Instant;

use trackplan_render::{
    render_chart, render_map, render_profile, ColourScale, Format, HexCell, HexMap, LineChart,
    MapLayout, PathKind, PathLayer, Profile, ProfilePanel, Series, ZoneLayer,
};

/// Flat-topped hexagon centres over [0, w] x [0, h]: x = 1.5 a q, y = √3 a (r + q/2).
fn grid(w: f64, h: f64, a: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let dy = 3f64.sqrt() * a;
    let mut q = 0;
    loop {
        let x = 1.5 * a * f64::from(q);
        if x > w {
            break;
        }
        let off = if q % 2 == 0 { 0.0 } else { dy / 2.0 };
        let mut k = 0;
        loop {
            let y = off + dy * f64::from(k);
            if y > h {
                break;
            }
            out.push((x, y));
            k += 1;
        }
        q += 1;
    }
    out
}

fn sample_map(w: f64, a: f64, stations: &[(f64, f64)]) -> HexMap {
    let cells = grid(w, w, a)
        .into_iter()
        .map(|(x, y)| {
            let d = stations
                .iter()
                .map(|&(sx, sy)| ((x - sx).powi(2) + (y - sy).powi(2)).sqrt().max(1.0))
                .fold(f64::INFINITY, f64::min);
            let sinr = 60.0 - 25.0 * (d * 1000.0 / w).log10();
            HexCell {
                x_m: x,
                y_m: y,
                value: (sinr > 0.0).then_some(sinr),
            }
        })
        .collect();
    let o = (0.1 * w, 0.1 * w);
    let dd = (0.9 * w, 0.85 * w);
    HexMap {
        title: format!(
            "demo: {} stations, delta = 0.9, status optimal",
            stations.len()
        ),
        width_m: w,
        height_m: w,
        au_radius_m: a,
        cells,
        value_label: "SINR (dB)".into(),
        value_range: None,
        stations_m: stations.to_vec(),
        origin_m: Some(o),
        destination_m: Some(dd),
        altitude_range_m: None,
        paths: vec![
            PathLayer {
                kind: PathKind::Shortest,
                label: format!("shortest: {:.0} m, delivery 0.61", w * 1.06),
                points_m: vec![o, (0.5 * w, 0.47 * w), dd],
                altitudes_m: Vec::new(),
            },
            PathLayer {
                kind: PathKind::Planned,
                label: format!("planned: {:.0} m, delivery 0.93", w * 1.3),
                points_m: vec![
                    o,
                    (0.2 * w, 0.5 * w),
                    (0.45 * w, 0.7 * w),
                    (0.7 * w, 0.8 * w),
                    dd,
                ],
                altitudes_m: vec![30.0, 60.0, 120.0, 90.0, 30.0],
            },
        ],
        stations_source: Some("synthetic layout".into()),
        scale: ColourScale::Percentile {
            lower: 2.0,
            upper: 98.0,
        },
        zones: vec![ZoneLayer {
            label: "no-fly zone (0-90 m)".into(),
            polygon_m: vec![
                (0.55 * w, 0.3 * w),
                (0.75 * w, 0.3 * w),
                (0.75 * w, 0.5 * w),
                (0.55 * w, 0.5 * w),
            ],
        }],
    }
}

fn stations(n: usize, w: f64) -> Vec<(f64, f64)> {
    // A fixed low-discrepancy layout (golden-ratio sequence), no random numbers needed.
    (0..n)
        .map(|i| {
            let u = (i as f64 * 0.618_033_988_749_895 + 0.31).fract();
            let v = (i as f64 * 0.754_877_666_246_693 + 0.17).fract();
            (u * w, v * w)
        })
        .collect()
}

/// The points (n, y(n, delta)) of one sample curve, at n = 5, 10, ..., 35 base stations.
fn curve(delta: f64, y: impl Fn(f64, f64) -> f64) -> Vec<(f64, f64)> {
    (1..=7)
        .map(|k| {
            let n = f64::from(5 * k);
            (n, y(n, delta))
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&dir)?;
    let layout = MapLayout::default();
    let small = sample_map(500.0, 10.0, &stations(25, 500.0));
    let large = sample_map(2000.0, 5.0, &stations(200, 2000.0));
    println!(
        "small map: {} AUs, large map: {} AUs",
        small.cells.len(),
        large.cells.len()
    );
    for (name, map) in [("map-small", &small), ("map-large", &large)] {
        for (ext, fmt) in [("png", Format::Png), ("svg", Format::Svg)] {
            let t = Instant::now();
            let bytes = render_map(map, fmt, &layout)?;
            let ms = t.elapsed().as_secs_f64() * 1e3;
            println!(
                "{name}.{ext}: {} AUs, {:.1} ms, {} bytes",
                map.cells.len(),
                ms,
                bytes.len()
            );
            std::fs::write(dir.join(format!("{name}.{ext}")), bytes)?;
        }
    }
    let deltas = [0.2, 0.4, 0.6, 0.8];
    let fig5 = LineChart {
        title: "Fig. 5: path length vs. base stations".into(),
        x_label: "base stations".into(),
        y_label: "path length (m)".into(),
        series: deltas
            .iter()
            .map(|&d| {
                let pts = curve(d, |n, d| 1000.0 + 2000.0 * d / n.sqrt());
                let iv = pts
                    .iter()
                    .map(|&(_, y)| Some((y - 60.0, y + 80.0)))
                    .collect();
                Series {
                    label: format!("delta = {d}"),
                    points: pts,
                    intervals: iv,
                }
            })
            .collect(),
        y_range: None,
        x_integer: false,
    };
    let fig6 = LineChart {
        title: "Fig. 6: feasible share vs. base stations".into(),
        x_label: "base stations".into(),
        y_label: "feasible share".into(),
        series: deltas
            .iter()
            .map(|&d| {
                let pts = curve(d, |n, d| (1.0 - d * (-(n / 10.0)).exp()).clamp(0.0, 1.0));
                Series {
                    label: format!("delta = {d}"),
                    intervals: vec![None; pts.len()],
                    points: pts,
                }
            })
            .collect(),
        y_range: Some((0.0, 1.05)),
        x_integer: false,
    };
    for (name, chart) in [("fig5", &fig5), ("fig6", &fig6)] {
        for (ext, fmt) in [("png", Format::Png), ("svg", Format::Svg)] {
            std::fs::write(
                dir.join(format!("{name}.{ext}")),
                render_chart(chart, fmt, 800, 560)?,
            )?;
        }
    }
    // A profile along a synthetic 3-D flight.
    let d: Vec<f64> = (0..=60).map(|i| 15.0 * f64::from(i)).collect();
    let profile = Profile {
        title: "profile along the planned path (synthetic)".into(),
        panels: vec![
            ProfilePanel {
                y_label: "altitude (m)".into(),
                values: d
                    .iter()
                    .map(|x| Some((30.0 + x / 5.0).min(120.0).min(30.0 + (900.0 - x) / 2.0)))
                    .collect(),
                y_range: None,
            },
            ProfilePanel {
                y_label: "SINR (dB)".into(),
                values: d
                    .iter()
                    .map(|x| Some(12.0 + 8.0 * (x / 120.0).sin()))
                    .collect(),
                y_range: None,
            },
            ProfilePanel {
                y_label: "energy left (Wh)".into(),
                values: d.iter().map(|x| Some(90.0 - x / 25.0)).collect(),
                y_range: Some((0.0, 100.0)),
            },
        ],
        distance_m: d,
        ground: None,
    };
    for (ext, fmt) in [("png", Format::Png), ("svg", Format::Svg)] {
        std::fs::write(
            dir.join(format!("profile.{ext}")),
            render_profile(&profile, fmt, 800, 600)?,
        )?;
    }
    Ok(())
}
