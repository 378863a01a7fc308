//! The layered graph of a 3-D flight: one node per AU and altitude layer, and O and D on the ground.
//!
//! Node ids: layer `l` (0 = lowest), AU `k` has id `l n + k` for `n` AUs; the take-off point (O on
//! the ground) is `L n` and the landing point (D on the ground) `L n + 1`, for `L` layers. Moves:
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

use trackplan_hex::{AuId, PointM};
use trackplan_planner::{Instance, InstanceMove, InstanceNode};

use crate::energy::message_energy_j;
use crate::pipeline::{PathReport, PointFlight, Prepared};

/// Where a node of the layered graph is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeAt {
    /// AU `au` at layer `layer`.
    Air {
        /// The AU.
        au: AuId,
        /// The layer, 0 = lowest.
        layer: usize,
    },
    /// On the ground at the AU (O before take-off, D after landing).
    Ground {
        /// The AU.
        au: AuId,
    },
}

/// The node with id `id` in the layered graph of `prepared`.
pub fn node_at(prepared: &Prepared, id: u64) -> Option<NodeAt> {
    let n = prepared.grid().len() as u64;
    let layers = prepared.scenario().flight().altitudes_m.len() as u64;
    match id {
        id if id < n * layers => Some(NodeAt::Air {
            au: AuId::new((id % n) as usize),
            layer: (id / n) as usize,
        }),
        id if id == n * layers => Some(NodeAt::Ground { au: prepared.o() }),
        id if id == n * layers + 1 => Some(NodeAt::Ground { au: prepared.d() }),
        _ => None,
    }
}

/// The layered planning instance of a 3-D flight.
pub fn instance(prepared: &Prepared) -> Instance {
    let sc = prepared.scenario();
    let fl = sc.flight();
    let uav = sc.uav();
    let grid = prepared.grid();
    let n = grid.len();
    let layers: Vec<(f64, &crate::coverage::CoverageMap)> = prepared.layers().collect();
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
    let id = |layer: usize, au: AuId| (layer * n + au.index()) as u64;
    let (ground_o, ground_d) = ((layers.len() * n) as u64, (layers.len() * n + 1) as u64);
    let mut nodes = Vec::with_capacity(layers.len() * n + 2);
    for (_, map) in &layers {
        for c in map.cells() {
            nodes.push(InstanceNode {
                id: nodes.len() as u64,
                q: c.q,
                r: c.r,
                x_m: c.x_m,
                y_m: c.y_m,
                p_loss: c.p_loss,
            });
        }
    }
    for (node_id, au) in [(ground_o, prepared.o()), (ground_d, prepared.d())] {
        let c = layers[0].1.cell(au);
        nodes.push(InstanceNode {
            id: node_id,
            q: c.q,
            r: c.r,
            x_m: c.x_m,
            y_m: c.y_m,
            p_loss: c.p_loss,
        });
    }
    let blocked = |a: PointM, b: PointM, z0: f64, z1: f64| {
        fl.zones.iter().any(|zone| zone.blocks(a, b, z0, z1))
    };
    let mut moves = Vec::new();
    let mut push = |from: u64, to: u64, cost_s: f64, p_ij: f64, energy_j: f64| {
        let messages = cost_s / period_s;
        moves.push(InstanceMove {
            from,
            to,
            cost_s,
            p_ij,
            messages: Some(messages),
            energy_j: Some(energy_j + messages * msg_j),
        });
    };
    let length_m = grid.layout().move_length_m();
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
                    let t = length_m / v;
                    push(
                        id(l, from),
                        id(l, to),
                        t,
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
                    let climb = fl.climb_rate_m_per_s;
                    let descent = fl.descent_rate_m_per_s;
                    push(
                        id(l, from),
                        id(l + 1, from),
                        dz / climb,
                        p,
                        fl.rotor.vertical_energy_j(dz, climb),
                    );
                    push(
                        id(l + 1, from),
                        id(l, from),
                        dz / descent,
                        p,
                        fl.rotor.vertical_energy_j(-dz, descent),
                    );
                }
            }
        }
    }
    let z0 = layers[0].0;
    let (o, d) = (prepared.o(), prepared.d());
    let (co, cd) = (grid.centre(o), grid.centre(d));
    if !blocked(co, co, 0.0, z0) {
        let t = z0 / fl.climb_rate_m_per_s;
        let e = fl.rotor.vertical_energy_j(z0, fl.climb_rate_m_per_s);
        push(ground_o, id(0, o), t, layers[0].1.cell(o).p_loss, e);
    }
    if !blocked(cd, cd, 0.0, z0) {
        let t = z0 / fl.descent_rate_m_per_s;
        let e = fl.rotor.vertical_energy_j(-z0, fl.descent_rate_m_per_s);
        push(id(0, d), ground_d, t, layers[0].1.cell(d).p_loss, e);
    }
    Instance {
        nodes,
        moves,
        o: ground_o,
        d: ground_d,
        delta: sc.mission().delta,
        seed: Some(sc.seed()),
        energy_budget_j: fl.energy_budget_j(),
        gap: prepared.gap(),
    }
}

/// Adds altitude, speed and time since take-off to every point of a path of the layered graph.
pub fn decorate(prepared: &Prepared, report: &mut PathReport) {
    let fl = prepared.scenario().flight();
    let mut t_s = 0.0;
    let mut prev: Option<(PointM, f64)> = None;
    for (k, p) in report.path.iter_mut().enumerate() {
        let z_m = match node_at(prepared, p.id) {
            Some(NodeAt::Air { layer, .. }) => fl.altitudes_m[layer],
            _ => 0.0,
        };
        let here = PointM::new(p.x_m, p.y_m);
        let speed_m_per_s = match prev {
            None => 0.0,
            Some((at, z)) => {
                let dt = report.move_times_s.get(k - 1).copied().unwrap_or(0.0);
                t_s += dt;
                let horizontal = at.distance_m(here);
                if horizontal > 1e-9 {
                    // One of the scenario's speeds (the time was computed from it).
                    let v = horizontal / dt;
                    fl.speeds_m_per_s
                        .iter()
                        .copied()
                        .find(|s| (s - v).abs() <= 1e-9 * s)
                        .unwrap_or(v)
                } else if z_m > z {
                    fl.climb_rate_m_per_s
                } else {
                    fl.descent_rate_m_per_s
                }
            }
        };
        p.flight = Some(PointFlight {
            z_m,
            speed_m_per_s,
            t_s,
        });
        prev = Some((here, z_m));
    }
}
