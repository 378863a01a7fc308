//! The pictures' inputs: a loss map (SINR or `P_i`) with the paths of a plan, for `render`.

use trackplan_planner::Instance;
use trackplan_render::{ColourScale, HexCell, HexMap, PathKind, PathLayer};

use crate::scenario::{Scenario, StationSource};

use crate::pipeline::Prepared;
use crate::plan::{PathReport, Plan};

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
        // A 3-D path is coloured by altitude.
        altitudes_m: if kind == PathKind::Planned {
            p.path
                .iter()
                .filter_map(|pt| pt.flight.map(|f| f.z_m))
                .collect()
        } else {
            Vec::new()
        },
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
    let fl = sc.flight();
    // Which layer's map is drawn: the lowest (the only one of a flight at one altitude).
    let layer_title = if fl.is_3d() {
        format!(
            "{} (map at {} m, the lowest of {})",
            sc.name(),
            fl.altitudes_m[0],
            count(fl.altitudes_m.len(), "layer")
        )
    } else {
        format!("{} at {} m", sc.name(), sc.uav().altitude_m)
    };
    HexMap {
        title: title(&layer_title, plan),
        stations_source: Some(stations_source(sc)),
        // Robust limits: a few AUs next to a station or deep in a hole do not set the scale.
        scale: ColourScale::Percentile {
            lower: 2.0,
            upper: 98.0,
        },
        zones: zone_layers(sc),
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
        // One altitude scale for every map of the scenario: the ground to the top layer.
        altitude_range_m: fl
            .is_3d()
            .then(|| (0.0, fl.altitudes_m.iter().copied().fold(0.0, f64::max))),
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
        altitude_range_m: None,
        paths: path_layers(plan),
    }
}

/// Where a scenario's stations came from, for map titles: `25 stations drawn at random (seed 7)`,
/// or `19 stations listed in <name>` (a scenario file, or the station file it was made from), or
/// `38 stations of 2 networks (a 19, b 19) in <name>`.
pub fn stations_source(sc: &Scenario) -> String {
    let n = count(sc.stations().len(), "station");
    if !sc.networks().is_empty() {
        let parts: Vec<String> = sc
            .networks()
            .iter()
            .map(|net| format!("{} {}", net.name(), net.station_range().len()))
            .collect();
        return format!(
            "{n} of {} ({}) in {}",
            count(sc.networks().len(), "network"),
            parts.join(", "),
            sc.name()
        );
    }
    match sc.station_source() {
        StationSource::Random { seed, .. } => format!("{n} drawn at random (seed {seed})"),
        StationSource::List => format!("{n} listed in {}", sc.name()),
    }
}

/// The no-fly zones of a scenario as map layers, labelled with their altitude band.
fn zone_layers(sc: &Scenario) -> Vec<trackplan_render::ZoneLayer> {
    sc.flight()
        .zones
        .iter()
        .map(|z| trackplan_render::ZoneLayer {
            label: if z.ceiling_m().is_finite() {
                format!(
                    "no-fly: {} ({:.0}-{:.0} m)",
                    z.name(),
                    z.floor_m(),
                    z.ceiling_m()
                )
            } else {
                format!("no-fly: {}", z.name())
            },
            polygon_m: z.polygon().iter().map(|p| (p.x_m, p.y_m)).collect(),
        })
        .collect()
}

/// The profile along a planned path: altitude, loss of the AU under the drone, and (with a
/// battery) the energy left, against the distance flown.
pub fn profile(p: &Prepared, plan: &Plan) -> Option<trackplan_render::Profile> {
    let planned = plan.planned()?;
    let sc = p.scenario();
    let fl = sc.flight();
    let mut distance_m = Vec::with_capacity(planned.path.len());
    let mut d = 0.0;
    for (k, pt) in planned.path.iter().enumerate() {
        if k > 0 {
            let prev = &planned.path[k - 1];
            d += (pt.x_m - prev.x_m).hypot(pt.y_m - prev.y_m);
        }
        distance_m.push(d);
    }
    let z: Vec<Option<f64>> = planned
        .path
        .iter()
        .map(|pt| Some(pt.flight.map_or(sc.uav().altitude_m, |f| f.z_m)))
        .collect();
    let loss: Vec<Option<f64>> = planned.node_losses.iter().map(|&p| Some(p)).collect();
    let mut panels = vec![
        trackplan_render::ProfilePanel {
            y_label: "altitude (m)".into(),
            values: z,
            y_range: Some((0.0, fl.altitudes_m.last().copied().unwrap_or(1.0) * 1.1)),
        },
        trackplan_render::ProfilePanel {
            y_label: "loss P_i".into(),
            values: loss,
            y_range: Some((0.0, 1.0)),
        },
    ];
    if let Some(wh) = fl.battery_wh.filter(|_| planned.flight.is_some()) {
        // Energy left at each point: the battery less the energy of the moves flown so far.
        let mut spent_j = 0.0;
        let left: Vec<Option<f64>> = std::iter::once(0.0)
            .chain(planned.move_energies_j.iter().copied())
            .map(|e_j| {
                spent_j += e_j;
                Some(wh - spent_j / 3600.0)
            })
            .collect();
        panels.push(trackplan_render::ProfilePanel {
            y_label: "battery (Wh)".into(),
            values: left,
            y_range: Some((0.0, wh)),
        });
    }
    Some(trackplan_render::Profile {
        title: format!(
            "{}: profile of the planned path (delta = {})",
            sc.name(),
            plan.delta()
        ),
        distance_m,
        panels,
    })
}
