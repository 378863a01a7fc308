//! The planning graph of a scenario: the paper's flat graph, or the layered graph of a 3-D flight.
//!
//! **Flat** (one altitude, one speed, no battery, no zones): one node per AU (id = AU id), one move
//! per neighbour pair and direction, time `sqrt(3) a / S`, loss `P_ij` by eq. 16 with the
//! messages of each half move over its AU.
//!
//! **Layered**: one node per AU and altitude layer, and O and D on the ground. Node ids: layer `l`
//! (0 = lowest), AU `k` has id `l n + k` for `n` AUs; the take-off point (O on the ground) is
//! `L n` and the landing point (D on the ground) `L n + 1`, for `L` layers. Moves:
//!
//! - **horizontal**, between neighbouring AUs of one layer, one per speed `v`: time `sqrt(3) a / v`,
//!   loss `(P_i + P_j) / 2` of that layer's loss map (eq. 16, half of the move over each AU),
//!   energy `P(v) t` of the rotary-wing model;
//! - **vertical**, inside an AU between neighbouring layers: time `dz / climb` or `dz / descent`,
//!   loss the mean of the two layers' `P_i`, energy of the climb or descent;
//! - **take-off** at O from the ground to the lowest layer, and **landing** at D from it, vertical
//!   moves whose loss is the lowest layer's at that AU (the ground is not mapped);
//!
//! each with `n_e = t_e / T` position messages and, on top of the propulsion energy, the radio
//! energy of those messages. Moves that enter a no-fly zone are left out.
//!
//! **Over an elevation model** (`[terrain]`, always a layered graph) the layers are placed on the
//! ground `g_i` at each AU's centre ([`crate::terrain::Terrain::ground_per_au`]):
//!
//! - `agl` layers follow the terrain: node `(k, i)` is `z_k` above the ground, `g_i + z_k` above
//!   the datum, and the level move `i -> j` climbs or descends `dz = g_j - g_i`: its time is
//!   `max(L / v, dz / climb, -dz / descent)` and its energy `P(L / t) t + W max(dz, 0)`
//!   ([`crate::energy::terrain_move_time_s`], [`crate::energy::RotorParams::terrain_move`]);
//! - `amsl` layers are level: node `(k, i)` is `z_k - g_i` above the ground, and is flyable only
//!   when that height lies in `[0.5 m, max_altitude_m]` ([`crate::scenario::MIN_HEIGHT_AGL_M`]);
//!   the take-off and the landing go to and from the lowest layer flyable over O and D;
//! - an AU where the model has no data is not flyable (its altitude is unknown).
//!
//! Vertical moves between layers at one AU are the same in both frames. The planner knows
//! nothing of this: only the moves' times and energies change.

use trackplan_hex::{AuId, HexGrid, PointM};
use trackplan_radio::{move_loss, n_max};

use crate::coverage::CoverageMap;
use crate::energy::message_energy_j;
use crate::graph::{GraphLimits, GraphMove, GraphNode, MoveKind, Place, PlanningGraph};
use crate::scenario::Scenario;
use crate::scenario::MIN_HEIGHT_AGL_M;
use crate::stop::Stop;

/// What a planning graph is built from: the scenario, its grid, the loss map of every layer
/// (lowest first, with its altitude), and the AUs of O and D.
#[derive(Clone, Copy, Debug)]
pub struct GraphInputs<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// Its grid.
    pub grid: &'a HexGrid,
    /// `(altitude_m, map)` per layer, lowest first.
    pub layers: &'a [(f64, &'a CoverageMap)],
    /// The AU of O.
    pub o: AuId,
    /// The AU of D.
    pub d: AuId,
}

fn limits(sc: &Scenario) -> GraphLimits {
    let fl = sc.flight();
    GraphLimits {
        energy_budget_j: fl.energy_budget_j(),
        gap: fl.gap,
        battery_wh: fl.battery_wh,
        seed: Some(sc.seed()),
        three_d: fl.is_3d(),
    }
}

/// The planning graph of the scenario: layered for a 3-D flight, flat otherwise.
pub fn planning_graph(inputs: &GraphInputs) -> PlanningGraph {
    planning_graph_until(inputs, &Stop::NEVER).expect("a graph without a stop is built whole")
}

/// [`planning_graph`], given up (`None`) once `stop` has expired (read every [`STOP_EVERY_AUS`]
/// AUs of each layer).
pub fn planning_graph_until(inputs: &GraphInputs, stop: &Stop) -> Option<PlanningGraph> {
    if inputs.scenario.flight().is_3d() {
        layered(inputs, stop)
    } else {
        flat(inputs, stop)
    }
}

/// How many AUs the graph's loops take between two readings of the stop (with no-fly zones of
/// thousands of vertices, about 10 ms of work).
pub const STOP_EVERY_AUS: usize = 64;

fn stop_at(au: AuId, stop: &Stop) -> bool {
    au.index() % STOP_EVERY_AUS == 0 && stop.expired()
}

fn air_node(
    id: u64,
    au: AuId,
    layer: usize,
    (z_m, alt_amsl_m): (f64, Option<f64>),
    map: &CoverageMap,
) -> GraphNode {
    let c = map.cell(au);
    GraphNode {
        id,
        place: Place::Air { au, layer },
        q: c.q,
        r: c.r,
        x_m: c.x_m,
        y_m: c.y_m,
        z_m,
        alt_amsl_m,
        p_loss: c.p_loss,
    }
}

/// Where the layers are over the ground: the ground under every AU (an elevation model) and the
/// frame of the layers.
struct Frames {
    /// Ground at each AU's centre, m above the datum (`None`: no elevation model).
    ground_m: Option<Vec<Option<f64>>>,
    /// `amsl` layers over the model.
    amsl: bool,
    max_height_m: f64,
}

impl Frames {
    fn new(sc: &Scenario, grid: &HexGrid) -> Frames {
        let fl = sc.flight();
        Frames {
            ground_m: sc.terrain().map(|t| t.ground_per_au(grid)),
            amsl: fl.amsl_over_terrain,
            max_height_m: fl.max_altitude_m,
        }
    }

    /// The ground at `au`, m above the datum: `Some(None)` where the model has no data, `None`
    /// without a model.
    fn ground(&self, au: AuId) -> Option<Option<f64>> {
        self.ground_m.as_ref().map(|g| g[au.index()])
    }

    /// Layer altitude `z_m` at `au`: the height above ground and the altitude above the datum
    /// (`None` without a model); `None` where the layer is not flyable.
    fn place(&self, z_m: f64, au: AuId) -> Option<(f64, Option<f64>)> {
        match self.ground(au) {
            None => Some((z_m, None)),
            Some(None) => None,
            Some(Some(g)) if self.amsl => {
                let h = z_m - g;
                (MIN_HEIGHT_AGL_M..=self.max_height_m)
                    .contains(&h)
                    .then_some((h, Some(z_m)))
            }
            Some(Some(g)) => Some((z_m, Some(g + z_m))),
        }
    }
}

/// The paper's graph: one layer, one speed.
fn flat(inputs: &GraphInputs, stop: &Stop) -> Option<PlanningGraph> {
    let GraphInputs {
        scenario,
        grid,
        layers,
        o,
        d,
    } = *inputs;
    let uav = scenario.uav();
    let (z_m, map) = layers[0];
    let move_length_m = grid.layout().move_length_m();
    let time_s = move_length_m / uav.speed_m_per_s;
    // The UAV flies centre to centre: half of each move in each AU (eq. 15).
    let n_half = n_max(
        1.0 / uav.message_period_s,
        move_length_m / 2.0,
        uav.speed_m_per_s,
    );
    let nodes = grid
        .ids()
        .map(|au| air_node(au.index() as u64, au, 0, (z_m, None), map))
        .collect();
    let cells = map.cells();
    let mut moves = Vec::with_capacity(grid.len() * 6);
    for from in grid.ids() {
        if stop_at(from, stop) {
            return None;
        }
        let p_i = cells[from.index()].p_loss;
        for to in grid.neighbours(from) {
            let p_j = cells[to.index()].p_loss;
            moves.push(GraphMove {
                from: from.index(),
                to: to.index(),
                kind: MoveKind::Level {
                    speed_m_per_s: uav.speed_m_per_s,
                },
                time_s,
                p_loss: move_loss(n_half, p_i, n_half, p_j),
                messages: None,
                energy_j: None,
            });
        }
    }
    Some(PlanningGraph::new(
        nodes,
        moves,
        o.index(),
        d.index(),
        limits(scenario),
    ))
}

/// The layered graph of a 3-D flight.
fn layered(inputs: &GraphInputs, stop: &Stop) -> Option<PlanningGraph> {
    let GraphInputs {
        scenario: sc,
        grid,
        layers,
        o,
        d,
    } = *inputs;
    let fl = sc.flight();
    let uav = sc.uav();
    let n = grid.len();
    let period_s = uav.message_period_s;
    // The radio energy of one message at the lowest rate of the table (conservative).
    let rate_bps = sc
        .radio()
        .amc
        .iter()
        .map(|m| m.rate_mbps)
        .fold(f64::INFINITY, f64::min)
        * 1e6;
    let msg_j = if rate_bps.is_finite() && rate_bps > 0.0 {
        message_energy_j(uav.tx_power.0, (uav.message_bytes * 8) as f64, rate_bps)
    } else {
        0.0
    };
    let id = |layer: usize, au: AuId| layer * n + au.index();
    let (ground_o, ground_d) = (layers.len() * n, layers.len() * n + 1);
    let frames = Frames::new(sc, grid);
    // (height above ground, altitude above the datum) of every node; `None`: not flyable.
    let places: Vec<Option<(f64, Option<f64>)>> = layers
        .iter()
        .flat_map(|&(z, _)| grid.ids().map(move |au| (z, au)))
        .map(|(z, au)| frames.place(z, au))
        .collect();
    let place = |layer: usize, au: AuId| places[id(layer, au)];
    let mut nodes = Vec::with_capacity(layers.len() * n + 2);
    for (layer, &(z, map)) in layers.iter().enumerate() {
        for au in grid.ids() {
            let at = place(layer, au).unwrap_or((z, None));
            nodes.push(air_node(nodes.len() as u64, au, layer, at, map));
        }
    }
    // The lowest layer flyable over O and over D: the take-off's and the landing's.
    let lowest = |au: AuId| (0..layers.len()).find(|&l| place(l, au).is_some());
    let (take_off, landing) = (lowest(o), lowest(d));
    for (node, au, layer) in [(ground_o, o, take_off), (ground_d, d, landing)] {
        let ground = frames.ground(au).flatten();
        nodes.push(GraphNode {
            id: node as u64,
            place: Place::Ground { au },
            z_m: 0.0,
            alt_amsl_m: ground,
            ..air_node(
                node as u64,
                au,
                0,
                (0.0, None),
                layers[layer.unwrap_or(0)].1,
            )
        });
    }
    let blocked = |a: PointM, b: PointM, z0: f64, z1: f64| {
        fl.zones
            .iter()
            .chain(&fl.buildings)
            .any(|zone| zone.blocks(a, b, z0, z1))
    };
    let mut moves = Vec::new();
    let mut push = |from: usize, to: usize, kind: MoveKind, time_s: f64, p_loss: f64, e_j: f64| {
        let messages = time_s / period_s;
        moves.push(GraphMove {
            from,
            to,
            kind,
            time_s,
            p_loss,
            messages: Some(messages),
            energy_j: Some(e_j + messages * msg_j),
        });
    };
    let length_m = grid.layout().move_length_m();
    let (climb, descent) = (fl.climb_rate_m_per_s, fl.descent_rate_m_per_s);
    for (l, &(_, map)) in layers.iter().enumerate() {
        for from in grid.ids() {
            if stop_at(from, stop) {
                return None;
            }
            let Some((h_from, alt_from)) = place(l, from) else {
                continue;
            };
            let a = grid.centre(from);
            let p_i = map.cell(from).p_loss;
            for to in grid.neighbours(from) {
                let Some((h_to, alt_to)) = place(l, to) else {
                    continue;
                };
                let b = grid.centre(to);
                if blocked(a, b, h_from, h_to) {
                    continue;
                }
                let p_ij = (p_i + map.cell(to).p_loss) / 2.0;
                // The climb or descent of the move, above the datum (0 for level layers).
                let dz = match (alt_from, alt_to) {
                    (Some(z0), Some(z1)) => z1 - z0,
                    _ => 0.0,
                };
                for &v in &fl.speeds_m_per_s {
                    let (time_s, energy_j) = if dz == 0.0 {
                        (length_m / v, fl.rotor.level_energy_j(length_m, v))
                    } else {
                        fl.rotor.terrain_move(length_m, v, dz, climb, descent)
                    };
                    push(
                        id(l, from),
                        id(l, to),
                        MoveKind::Level { speed_m_per_s: v },
                        time_s,
                        p_ij,
                        energy_j,
                    );
                }
            }
            // Up to the next layer and back down.
            if let Some(&(_, up)) = layers.get(l + 1) {
                let Some((h_up, _)) = place(l + 1, from) else {
                    continue;
                };
                if !blocked(a, a, h_from, h_up) {
                    let dz = h_up - h_from;
                    let p = (p_i + up.cell(from).p_loss) / 2.0;
                    push(
                        id(l, from),
                        id(l + 1, from),
                        MoveKind::Climb {
                            rate_m_per_s: climb,
                        },
                        dz / climb,
                        p,
                        fl.rotor.vertical_energy_j(dz, climb),
                    );
                    push(
                        id(l + 1, from),
                        id(l, from),
                        MoveKind::Descent {
                            rate_m_per_s: descent,
                        },
                        dz / descent,
                        p,
                        fl.rotor.vertical_energy_j(-dz, descent),
                    );
                }
            }
        }
    }
    let (co, cd) = (grid.centre(o), grid.centre(d));
    if let Some(l) = take_off {
        let (h, _) = place(l, o).unwrap_or_default();
        if !blocked(co, co, 0.0, h) {
            push(
                ground_o,
                id(l, o),
                MoveKind::TakeOff {
                    rate_m_per_s: climb,
                },
                h / climb,
                layers[l].1.cell(o).p_loss,
                fl.rotor.vertical_energy_j(h, climb),
            );
        }
    }
    if let Some(l) = landing {
        let (h, _) = place(l, d).unwrap_or_default();
        if !blocked(cd, cd, 0.0, h) {
            push(
                id(l, d),
                ground_d,
                MoveKind::Landing {
                    rate_m_per_s: descent,
                },
                h / descent,
                layers[l].1.cell(d).p_loss,
                fl.rotor.vertical_energy_j(-h, descent),
            );
        }
    }
    Some(PlanningGraph::new(
        nodes,
        moves,
        ground_o,
        ground_d,
        limits(sc),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::Prepared;
    use crate::scenario::{AltitudeReference, Preset, RawScenario};
    use crate::terrain::{Extent, Terrain};
    use trackplan_geo::{
        write_geotiff, GeoTransform, LocalTangentPlane, RasterBand, RasterCrs, RasterImage,
    };

    const ORIGIN: (f64, f64) = (45.5, 7.25);

    /// A 1 arc-second model over a 300 m x 300 m area at `ORIGIN`: `ground(x, y)` at each pixel
    /// centre.
    fn dem(ground: impl Fn(f64, f64) -> f64) -> Vec<u8> {
        let cell = 1.0 / 3600.0;
        let (w, h) = (20, 16);
        let (x0, y0) = (ORIGIN.1 - 2.0 * cell, ORIGIN.0 + 13.0 * cell);
        let plane = LocalTangentPlane::new(ORIGIN.0, ORIGIN.1, 0.0).unwrap();
        let mut values = Vec::new();
        for row in 0..h {
            for col in 0..w {
                let lon = x0 + (col as f64 + 0.5) * cell;
                let lat = y0 - (row as f64 + 0.5) * cell;
                let (x, y) = plane.to_local(lat, lon);
                values.push(ground(x, y) as f32);
            }
        }
        write_geotiff(&RasterImage {
            width: w,
            height: h,
            transform: GeoTransform {
                x0,
                y0,
                dx: cell,
                dy: cell,
            },
            crs: RasterCrs::Wgs84,
            nodata: -9999.0,
            bands: vec![RasterBand {
                description: "elevation".into(),
                metadata: vec![],
                values,
            }],
        })
        .unwrap()
    }

    /// The demo on 300 m x 300 m at a = 10 m over `dem`, layers `layers` in `reference`.
    fn prepared(dem: &[u8], layers: &[f64], reference: AltitudeReference) -> Prepared {
        let mut raw = RawScenario::preset(Preset::Demo, 5, 7);
        raw.area.width_m = 300.0;
        raw.area.height_m = 300.0;
        raw.area.au_radius_m = 10.0;
        raw.uav.altitudes_m = Some(layers.to_vec());
        raw.uav.altitude_reference = reference;
        raw.airspace.max_altitude_m = 120.0;
        raw.geo = Some(crate::scenario::RawGeo {
            origin_lat_deg: ORIGIN.0,
            origin_lon_deg: ORIGIN.1,
            ground_alt_m: 0.0,
        });
        raw.terrain = Some(crate::scenario::RawTerrain {
            dem: "t.tif".into(),
        });
        let sc = raw.validate().unwrap();
        let plane = sc.plane().unwrap();
        let t = Terrain::from_geotiff(
            "t.tif",
            dem,
            plane,
            300.0,
            300.0,
            Extent {
                x_min_m: 0.0,
                y_min_m: 0.0,
                x_max_m: 300.0,
                y_max_m: 300.0,
            },
        )
        .unwrap();
        Prepared::new(sc.with_terrain(t).unwrap())
    }

    fn graph(p: &Prepared) -> PlanningGraph {
        p.planning_graph(&crate::pipeline::PlanRequest::new())
            .unwrap()
    }

    #[test]
    fn agl_level_moves_follow_the_ground_and_pay_for_the_climb() {
        // A slope of 0.4 m per metre east: a move east of 15 m climbs 6 m, 2 s at 3 m/s, more
        // than the 1.73 s the 17.32 m move takes at 10 m/s.
        let p = prepared(
            &dem(|x, _| 100.0 + 0.4 * x),
            &[20.0, 40.0],
            AltitudeReference::Agl,
        );
        let g = graph(&p);
        let terrain = p.scenario().terrain().unwrap();
        let fl = p.scenario().flight();
        let sc = p.scenario();
        let rate_bps = sc
            .radio()
            .amc
            .iter()
            .map(|m| m.rate_mbps)
            .fold(f64::INFINITY, f64::min)
            * 1e6;
        let msg_j = crate::energy::message_energy_j(
            sc.uav().tx_power.0,
            (sc.uav().message_bytes * 8) as f64,
            rate_bps,
        );
        let length_m = 3f64.sqrt() * 10.0;
        let (mut climbs, mut descents, mut ruled_by_speed) = (0, 0, 0);
        for m in g.moves() {
            let (a, b) = (&g.nodes()[m.from], &g.nodes()[m.to]);
            let MoveKind::Level { speed_m_per_s: v } = m.kind else {
                continue;
            };
            let (ga, gb) = (
                terrain.ground_m(a.x_m, a.y_m).unwrap(),
                terrain.ground_m(b.x_m, b.y_m).unwrap(),
            );
            assert_eq!(a.alt_amsl_m, Some(ga + a.z_m));
            assert_eq!(b.alt_amsl_m, Some(gb + b.z_m));
            let dz = gb - ga;
            // By hand: the slower of the horizontal and the vertical motion.
            let t = (length_m / v).max(if dz > 0.0 { dz / 3.0 } else { -dz / 2.0 });
            assert!((m.time_s - t).abs() < 1e-9, "{m:?}: {t}");
            let e = fl.rotor.level_power_w(length_m / t) * t
                + fl.rotor.weight_n * dz.max(0.0)
                + t * msg_j;
            assert!((m.energy_j.unwrap() - e).abs() < 1e-6 * e, "{m:?}: {e}");
            match () {
                _ if dz > 0.5 && t > length_m / v => climbs += 1,
                _ if dz < -0.5 && t > length_m / v => descents += 1,
                _ => ruled_by_speed += 1,
            }
        }
        assert!(climbs > 100 && descents > 100 && ruled_by_speed > 100);
        // The take-off climbs 20 m above O's ground; the ground nodes carry it.
        assert_eq!(g.o().z_m, 0.0);
        let go = terrain.ground_m(g.o().x_m, g.o().y_m).unwrap();
        assert_eq!(g.o().alt_amsl_m, Some(go));
        let take_off = g
            .moves()
            .iter()
            .find(|m| m.from == 2 * p.grid().len())
            .unwrap();
        assert!((take_off.time_s - 20.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn an_amsl_layer_below_a_hill_is_not_flyable() {
        // A 90 m hill on a 100 m plain; layers at 150 and 230 m AMSL.
        let hill = |x: f64, y: f64| {
            100.0 + 90.0 * (-((x - 150.0).powi(2) + (y - 150.0).powi(2)) / 2500.0).exp()
        };
        let p = prepared(&dem(hill), &[150.0, 230.0], AltitudeReference::Amsl);
        let g = graph(&p);
        let terrain = p.scenario().terrain().unwrap();
        let n = p.grid().len();
        let mut touched = vec![false; 2 * n];
        for m in g.moves() {
            for k in [m.from, m.to] {
                if k < 2 * n {
                    touched[k] = true;
                }
            }
        }
        let (mut below, mut too_high, mut isolated) = (0, 0, 0);
        for au in p.grid().ids() {
            let c = p.grid().centre(au);
            let ground = terrain.ground_m(c.x_m, c.y_m).unwrap();
            for (layer, z) in [(0, 150.0), (1, 230.0)] {
                let h = z - ground;
                let flyable = (0.5..=120.0).contains(&h);
                // A node with a move is flyable; a flyable node has moves unless every
                // neighbour and the other layer are not flyable.
                let has_moves = touched[layer * n + au.index()];
                assert!(!has_moves || flyable, "AU {au:?} layer {layer}: {h}");
                isolated += usize::from(flyable && !has_moves);
                let node = &g.nodes()[layer * n + au.index()];
                if flyable {
                    assert_eq!(node.alt_amsl_m, Some(z));
                    assert!((node.z_m - h).abs() < 1e-12);
                }
                below += usize::from(h < 0.5);
                too_high += usize::from(h > 120.0);
            }
        }
        assert!(isolated < 5, "{isolated} flyable nodes without moves");
        assert!(below > 5, "the hill's top is above the lower layer");
        assert!(
            too_high > 100,
            "the upper layer is over 120 m above the plain"
        );
        // Level moves of amsl layers are level.
        assert!(g
            .moves()
            .iter()
            .filter(|m| matches!(m.kind, MoveKind::Level { .. }))
            .all(|m| (m.time_s - 3f64.sqrt() * 10.0 / 10.0).abs() < 1e-12));
        let plan = p.plan(&crate::pipeline::PlanRequest::new()).unwrap();
        let path = plan.planned().unwrap();
        for pt in &path.path {
            let f = pt.flight.unwrap();
            assert!(f.z_m == 0.0 || f.alt_amsl_m == Some(150.0) || f.alt_amsl_m == Some(230.0));
        }
    }
}
