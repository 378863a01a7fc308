//! The pictures' inputs: a loss map (SINR or `P_i`) with the paths of a plan, for `render`.

use trackplan_planner::Instance;
use trackplan_render::{ColourScale, HexCell, HexMap, PathKind, PathLayer};

use crate::scenario::{Scenario, StationSource};

use crate::pipeline::{PathReport, Plan, Prepared};

/// What a map colours its AUs by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapValue {
    /// SINR in dB (AUs without a link in grey).
    Sinr,
    /// Packet loss `P_i`.
    Loss,
}

/// `1 station`, `25 stations`.
pub fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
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

fn path_layers(plan: Option<&Plan>) -> Vec<PathLayer> {
    let mut layers = Vec::new();
    if let Some(r) = plan {
        if let Some(s) = r.shortest() {
            layers.push(layer(PathKind::Shortest, "shortest", s));
        }
        if let Some(p) = r.planned() {
            layers.push(layer(PathKind::Planned, "planned", p));
        }
    }
    layers
}

fn title(name: &str, plan: Option<&Plan>) -> String {
    match plan {
        Some(r) => format!("{name}: delta = {}, {}", r.delta(), r.status()),
        None => name.to_string(),
    }
}

/// The loss map (SINR or P_i) of a scenario with, optionally, the paths of a plan.
pub fn coverage_map(p: &Prepared, value: MapValue, plan: Option<&Plan>) -> HexMap {
    let sc = p.scenario();
    let cells = p
        .coverage()
        .cells()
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
        title: title(sc.name(), plan),
        stations_source: Some(stations_source(sc)),
        // Robust limits: a few AUs next to a station or deep in a hole do not set the scale.
        scale: ColourScale::Percentile {
            lower: 2.0,
            upper: 98.0,
        },
        zones: Vec::new(),
        width_m: sc.area().width_m,
        height_m: sc.area().height_m,
        au_radius_m: sc.area().au_radius_m,
        cells,
        value_label: match value {
            MapValue::Sinr => "SINR (dB)".into(),
            MapValue::Loss => "loss P_i".into(),
        },
        value_range: match value {
            MapValue::Sinr => None,
            MapValue::Loss => Some((0.0, 1.0)),
        },
        stations_m: sc.stations().iter().map(|s| (s.x_m, s.y_m)).collect(),
        origin_m: Some(p.grid().centre(p.o()).into()),
        destination_m: Some(p.grid().centre(p.d()).into()),
        paths: path_layers(plan),
    }
}

/// The loss map of a planning instance (no radio data: coloured by P_i).
///
/// An instance records no AU radius; the map takes it from the length of the first move
/// (`sqrt(3) a` between neighbouring centres), or 1 m for an instance without moves.
pub fn instance_map(instance: &Instance, plan: Option<&Plan>) -> HexMap {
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
            Some(((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt() / trackplan_hex::SQRT_3)
        })
        .filter(|r| *r > 0.0)
        .unwrap_or(1.0);
    let max_x = instance.nodes.iter().map(|n| n.x_m).fold(0.0, f64::max);
    let max_y = instance.nodes.iter().map(|n| n.y_m).fold(0.0, f64::max);
    HexMap {
        title: title("instance", plan),
        stations_source: None,
        scale: ColourScale::MinMax,
        zones: Vec::new(),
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
        paths: path_layers(plan),
    }
}

/// Where a scenario's stations came from, for map titles: `25 stations drawn at random (seed 7)`,
/// or `19 stations listed in <name>` (a scenario file, or the station file it was made from).
pub fn stations_source(sc: &Scenario) -> String {
    let n = count(sc.stations().len(), "station");
    match sc.station_source() {
        StationSource::Random { seed, .. } => format!("{n} drawn at random (seed {seed})"),
        StationSource::List => format!("{n} listed in {}", sc.name()),
    }
}
