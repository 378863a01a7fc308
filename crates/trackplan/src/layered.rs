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

use trackplan_hex::{AuId, HexGrid, PointM};
use trackplan_radio::{move_loss, n_max};

use crate::coverage::CoverageMap;
use crate::energy::message_energy_j;
use crate::graph::{GraphLimits, GraphMove, GraphNode, MoveKind, Place, PlanningGraph};
use crate::scenario::Scenario;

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
    if inputs.scenario.flight().is_3d() {
        layered(inputs)
    } else {
        flat(inputs)
    }
}

fn air_node(id: u64, au: AuId, layer: usize, z_m: f64, map: &CoverageMap) -> GraphNode {
    let c = map.cell(au);
    GraphNode {
        id,
        place: Place::Air { au, layer },
        q: c.q,
        r: c.r,
        x_m: c.x_m,
        y_m: c.y_m,
        z_m,
        p_loss: c.p_loss,
    }
}

/// The paper's graph: one layer, one speed.
fn flat(inputs: &GraphInputs) -> PlanningGraph {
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
        .map(|au| air_node(au.index() as u64, au, 0, z_m, map))
        .collect();
    let cells = map.cells();
    let mut moves = Vec::with_capacity(grid.len() * 6);
    for from in grid.ids() {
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
    PlanningGraph::new(nodes, moves, o.index(), d.index(), limits(scenario))
}

/// The layered graph of a 3-D flight.
fn layered(inputs: &GraphInputs) -> PlanningGraph {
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
    let mut nodes = Vec::with_capacity(layers.len() * n + 2);
    for (layer, &(z, map)) in layers.iter().enumerate() {
        for au in grid.ids() {
            nodes.push(air_node(nodes.len() as u64, au, layer, z, map));
        }
    }
    for (node, au) in [(ground_o, o), (ground_d, d)] {
        nodes.push(GraphNode {
            id: node as u64,
            place: Place::Ground { au },
            z_m: 0.0,
            ..air_node(node as u64, au, 0, 0.0, layers[0].1)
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
    for (l, &(z, map)) in layers.iter().enumerate() {
        for from in grid.ids() {
            let a = grid.centre(from);
            let p_i = map.cell(from).p_loss;
            for to in grid.neighbours(from) {
                let b = grid.centre(to);
                if blocked(a, b, z, z) {
                    continue;
                }
                let p_ij = (p_i + map.cell(to).p_loss) / 2.0;
                for &v in &fl.speeds_m_per_s {
                    push(
                        id(l, from),
                        id(l, to),
                        MoveKind::Level { speed_m_per_s: v },
                        length_m / v,
                        p_ij,
                        fl.rotor.level_energy_j(length_m, v),
                    );
                }
            }
            // Up to the next layer and back down.
            if let Some(&(z_up, up)) = layers.get(l + 1) {
                if !blocked(a, a, z, z_up) {
                    let dz = z_up - z;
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
    let (z0, low) = layers[0];
    let (co, cd) = (grid.centre(o), grid.centre(d));
    if !blocked(co, co, 0.0, z0) {
        push(
            ground_o,
            id(0, o),
            MoveKind::TakeOff {
                rate_m_per_s: climb,
            },
            z0 / climb,
            low.cell(o).p_loss,
            fl.rotor.vertical_energy_j(z0, climb),
        );
    }
    if !blocked(cd, cd, 0.0, z0) {
        push(
            id(0, d),
            ground_d,
            MoveKind::Landing {
                rate_m_per_s: descent,
            },
            z0 / descent,
            low.cell(d).p_loss,
            fl.rotor.vertical_energy_j(-z0, descent),
        );
    }
    PlanningGraph::new(nodes, moves, ground_o, ground_d, limits(sc))
}
