//! Builds the pictures' inputs from plans and loss maps.

use std::path::Path;

use anyhow::Result;
use trackplan::pipeline::{PathReport, PlanReport, Prepared};
use trackplan::planner::Instance;
use trackplan::render::{render_map, Format, HexCell, HexMap, MapLayout, PathKind, PathLayer};

use super::files::{bad, count};
use super::MapValue;

pub const PNG: Format = Format::Png;
pub const SVG: Format = Format::Svg;

/// The picture format named by a path's extension.
pub fn format_of(path: &Path) -> Result<Format> {
    Format::from_path(path).map_err(bad)
}

/// Renders a map at the default size.
pub fn render(map: &HexMap, format: Format) -> Result<Vec<u8>> {
    Ok(render_map(map, format, &MapLayout::default())?)
}

fn layer(kind: PathKind, name: &str, p: &PathReport) -> PathLayer {
    PathLayer {
        kind,
        label: format!(
            "{name}: {:.0} m, delivery {:.3}",
            p.length_m, p.delivery_ratio
        ),
        points_m: p.path.iter().map(|pt| (pt.x_m, pt.y_m)).collect(),
        altitudes_m: Vec::new(),
    }
}

fn path_layers(report: Option<&PlanReport>) -> Vec<PathLayer> {
    let mut layers = Vec::new();
    if let Some(r) = report {
        if let Some(s) = &r.shortest {
            layers.push(layer(PathKind::Shortest, "shortest", s));
        }
        if let Some(p) = r.planned() {
            layers.push(layer(PathKind::Planned, "planned", &p));
        }
    }
    layers
}

fn title(name: &str, report: Option<&PlanReport>) -> String {
    match report {
        Some(r) => format!("{name}: delta = {}, {}", r.delta, r.status),
        None => name.to_string(),
    }
}

/// The loss map (SINR or P_i) of a scenario with, optionally, the paths of a plan.
pub fn coverage_map(p: &Prepared, value: MapValue, report: Option<&PlanReport>) -> HexMap {
    let sc = &p.scenario;
    let cells = p
        .coverage
        .cells
        .iter()
        .map(|c| HexCell {
            x_m: c.x_m,
            y_m: c.y_m,
            value: match value {
                MapValue::Sinr => c.mcs.map(|_| c.sinr_db),
                MapValue::Loss => Some(c.p_loss),
            },
        })
        .collect();
    HexMap {
        title: title(
            &format!(
                "{} ({}, seed {})",
                sc.name,
                count(sc.stations.len(), "station"),
                sc.seed
            ),
            report,
        ),
        width_m: sc.area.width_m,
        height_m: sc.area.height_m,
        au_radius_m: sc.area.au_radius_m,
        cells,
        value_label: match value {
            MapValue::Sinr => "SINR (dB)".into(),
            MapValue::Loss => "loss P_i".into(),
        },
        value_range: match value {
            MapValue::Sinr => None,
            MapValue::Loss => Some((0.0, 1.0)),
        },
        stations_m: sc.stations.iter().map(|s| (s.x_m, s.y_m)).collect(),
        origin_m: Some(p.grid.centre(p.o)),
        destination_m: Some(p.grid.centre(p.d)),
        paths: path_layers(report),
        ..Default::default()
    }
}

/// The loss map of a planning instance (no radio data: coloured by P_i).
pub fn instance_map(instance: &Instance, report: Option<&PlanReport>) -> HexMap {
    let node = |id: u64| {
        instance
            .index_of(id)
            .map(|k| (instance.nodes[k].x_m, instance.nodes[k].y_m))
    };
    // The AU radius from the length of a move: sqrt(3) a.
    let au_radius_m = instance
        .moves
        .first()
        .and_then(|m| {
            let (a, b) = (node(m.from)?, node(m.to)?);
            Some(((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt() / 3f64.sqrt())
        })
        .filter(|r| *r > 0.0)
        .unwrap_or(1.0);
    let max_x = instance.nodes.iter().map(|n| n.x_m).fold(0.0, f64::max);
    let max_y = instance.nodes.iter().map(|n| n.y_m).fold(0.0, f64::max);
    HexMap {
        title: title("instance", report),
        width_m: max_x.max(au_radius_m),
        height_m: max_y.max(au_radius_m),
        au_radius_m,
        cells: instance
            .nodes
            .iter()
            .map(|n| HexCell {
                x_m: n.x_m,
                y_m: n.y_m,
                value: Some(n.p_loss),
            })
            .collect(),
        value_label: "loss P_i".into(),
        value_range: Some((0.0, 1.0)),
        stations_m: Vec::new(),
        origin_m: node(instance.o),
        destination_m: node(instance.d),
        paths: path_layers(report),
        ..Default::default()
    }
}
