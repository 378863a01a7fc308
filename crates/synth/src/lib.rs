//! # trackplan-synth: synthetic planning instances for the planner's tests and benchmarks
//!
//! Dev-only (no library depends on it): the paper's hex grid (`docs/model.md`,
//! section 1: flat-topped hexagons of circumradius `a`, centres `x = 1.5 a q`,
//! `y = sqrt(3) a (r + q/2)`, every centre in the closed rectangle), with disc-shaped coverage
//! around random "stations": `P_i = 0` within radius `R` of a station, 1 beyond `R + ring`,
//! linear in between; `P_ij = (P_i + P_j) / 2`; every move costs `sqrt(3) a / S`.
//! O is the AU nearest (0, 0) and D the AU nearest (X, Y). Seeded with ChaCha8 (reproducible).
//!
//! With [`SynthConfig::layered`] set, the instance is *3-D-like*: the grid repeated on several
//! flight layers (coverage discs growing with the layer), horizontal moves at several speeds
//! (parallel moves), vertical moves between layers, `n_e = t_e / T` messages per move, energy
//! from the rotary-wing power model [`rotary_power_w`], and an energy budget at a factor of the
//! least-energy o-d route.
//!
//! This is not the radio model (that is trackplan-radio); it only yields realistic-looking maps.
//!
//! The planner's own unit tests compile this file into the planner (`#[path]`, so that its
//! [`Instance`] is the planner's own type); `trackplan_planner` then names the planner itself.

#![deny(missing_docs)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trackplan_planner::{Instance, InstanceMove, InstanceNode};

/// Parameters of a synthetic instance.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthConfig {
    /// Area width X in metres.
    pub width_m: f64,
    /// Area height Y in metres.
    pub height_m: f64,
    /// Hexagon circumradius a in metres.
    pub a_m: f64,
    /// UAV speed S in m/s.
    pub speed_m_s: f64,
    /// Number of stations.
    pub n_stations: usize,
    /// Smallest coverage radius in metres.
    pub radius_min_m: f64,
    /// Largest coverage radius in metres.
    pub radius_max_m: f64,
    /// Width of the ring of intermediate loss in metres.
    pub ring_m: f64,
    /// Threshold delta.
    pub delta: f64,
    /// Seed.
    pub seed: u64,
    /// Layers, speeds and a battery (`None`: the flat single-speed grid).
    pub layered: Option<LayeredConfig>,
}

/// The 3-D-like part of a synthetic instance.
#[derive(Clone, Debug, PartialEq)]
pub struct LayeredConfig {
    /// Number of flight layers (>= 1).
    pub layers: usize,
    /// Height between layers in metres.
    pub layer_height_m: f64,
    /// Horizontal speeds in m/s (one parallel move per speed).
    pub speeds_m_s: Vec<f64>,
    /// Vertical speed in m/s.
    pub climb_speed_m_s: f64,
    /// Message period T in seconds (`n_e = t_e / T`).
    pub message_period_s: f64,
    /// Energy budget as a factor of the least-energy o-d route.
    pub energy_budget_factor: f64,
    /// Growth of the coverage radius per layer (radius `R (1 + growth k)` on layer k).
    pub radius_growth_per_layer: f64,
}

impl Default for LayeredConfig {
    /// 4 layers 30 m apart, speeds 5, 10 and 15 m/s, climb at 3 m/s, a message every 0.5 s, a
    /// budget of 1.2 times the least energy, discs 25 % larger per layer.
    fn default() -> Self {
        LayeredConfig {
            layers: 4,
            layer_height_m: 30.0,
            speeds_m_s: vec![5.0, 10.0, 15.0],
            climb_speed_m_s: 3.0,
            message_period_s: 0.5,
            energy_budget_factor: 1.2,
            radius_growth_per_layer: 0.25,
        }
    }
}

/// Propulsion power of a rotary-wing UAV in level flight at speed `v_m_s`, in watts (Zeng, Xu
/// and Zhang, "Energy minimization for wireless communication with rotary-wing UAV", IEEE
/// Trans. Wireless Commun. 18(4), 2019, eq. 12, with the parameters of its Table I):
///
/// `P(V) = P0 (1 + 3 V^2 / U_tip^2) + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^(1/2)
///        + d0 rho s A V^3 / 2`,
///
/// `P0 = 79.8563 W` (blade profile), `Pi = 88.6279 W` (induced), `U_tip = 120 m/s`,
/// `v0 = 4.03 m/s` (mean rotor induced velocity in hover), `d0 = 0.6`, `rho = 1.225 kg/m^3`,
/// `s = 0.05`, `A = 0.503 m^2`. Hovering: `P(0) = P0 + Pi = 168.48 W`.
pub fn rotary_power_w(v_m_s: f64) -> f64 {
    const P0_W: f64 = 79.8563;
    const PI_W: f64 = 88.6279;
    const U_TIP_M_S: f64 = 120.0;
    const V0_M_S: f64 = 4.03;
    const D0: f64 = 0.6;
    const RHO_KG_M3: f64 = 1.225;
    const SOLIDITY: f64 = 0.05;
    const AREA_M2: f64 = 0.503;
    let v2 = v_m_s * v_m_s;
    let v04 = V0_M_S.powi(4);
    P0_W * (1.0 + 3.0 * v2 / (U_TIP_M_S * U_TIP_M_S))
        + PI_W * ((1.0 + v2 * v2 / (4.0 * v04)).sqrt() - v2 / (2.0 * V0_M_S * V0_M_S)).sqrt()
        + 0.5 * D0 * RHO_KG_M3 * SOLIDITY * AREA_M2 * v2 * v_m_s
}

/// Power of a vertical move in watts: hovering power plus, when climbing, the work against
/// the weight, `P(0) + W v_z` with `W = 20 N` (the aircraft weight of the same Table I); a
/// descent is taken at hovering power (a simplification for synthetic instances).
pub fn vertical_power_w(climb_m_s: f64) -> f64 {
    const WEIGHT_N: f64 = 20.0;
    rotary_power_w(0.0) + WEIGHT_N * climb_m_s.max(0.0)
}

impl Default for SynthConfig {
    /// The paper's area (250 m x 250 m, a = 5 m), 15 stations of radius 20..45 m, a 6 m ring,
    /// S = 10 m/s, delta = 0.5.
    fn default() -> Self {
        SynthConfig {
            width_m: 250.0,
            height_m: 250.0,
            a_m: 5.0,
            speed_m_s: 10.0,
            n_stations: 15,
            radius_min_m: 20.0,
            radius_max_m: 45.0,
            ring_m: 6.0,
            delta: 0.5,
            seed: 1,
            layered: None,
        }
    }
}

/// Axial neighbour offsets of a flat-topped hex grid (the hex crate's).
pub const HEX_DIRECTIONS: [(i32, i32); 6] = trackplan_hex::NEIGHBOUR_OFFSETS;

/// Centre of AU `(q, r)` in metres: `x = 1.5 a q`, `y = sqrt(3) a (r + q/2)` (`docs/model.md`, section 1).
pub fn hex_centre_m(a_m: f64, q: i32, r: i32) -> (f64, f64) {
    trackplan_hex::HexLayout::new(a_m)
        .centre(trackplan_hex::Axial::new(q, r))
        .into()
}

/// All AUs `(q, r)` whose centre lies in `[0, X] x [0, Y]`, ordered by q then r.
pub fn hex_cells(width_m: f64, height_m: f64, a_m: f64) -> Vec<(i32, i32)> {
    let grid = trackplan_hex::HexGrid::new(width_m, height_m, a_m);
    grid.ids()
        .map(|id| {
            let a = grid.axial(id);
            (a.q, a.r)
        })
        .collect()
}

/// Loss of a point at distance `dist_m` from a station of radius `radius_m` with ring `ring_m`:
/// 0 inside the disc, 1 beyond the ring, linear across the ring.
pub fn disc_loss(dist_m: f64, radius_m: f64, ring_m: f64) -> f64 {
    if dist_m <= radius_m {
        0.0
    } else if ring_m <= 0.0 || dist_m >= radius_m + ring_m {
        1.0
    } else {
        (dist_m - radius_m) / ring_m
    }
}

/// Builds a synthetic instance (node ids are the positions in `nodes`: layer-major, then
/// cells ordered by q then r).
pub fn synth_instance(cfg: &SynthConfig) -> Instance {
    match &cfg.layered {
        None => flat_instance(cfg),
        Some(l) => layered_instance(cfg, l),
    }
}

/// Stations `(x_m, y_m, radius_m)` of a configuration (seeded).
fn stations(cfg: &SynthConfig) -> Vec<(f64, f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    (0..cfg.n_stations)
        .map(|_| {
            let x = rng.random::<f64>() * cfg.width_m;
            let y = rng.random::<f64>() * cfg.height_m;
            let r = cfg.radius_min_m
                + rng.random::<f64>() * (cfg.radius_max_m - cfg.radius_min_m).max(0.0);
            (x, y, r)
        })
        .collect()
}

/// The layered instance (see the module docs).
fn layered_instance(cfg: &SynthConfig, l: &LayeredConfig) -> Instance {
    let st = stations(cfg);
    let cells = hex_cells(cfg.width_m, cfg.height_m, cfg.a_m);
    let nc = cells.len();
    let mut nodes = Vec::with_capacity(nc * l.layers);
    for k in 0..l.layers {
        let grow = 1.0 + l.radius_growth_per_layer * k as f64;
        for (i, &(q, r)) in cells.iter().enumerate() {
            let (x, y) = hex_centre_m(cfg.a_m, q, r);
            let p = st
                .iter()
                .map(|&(sx, sy, sr)| {
                    let dist = ((x - sx).powi(2) + (y - sy).powi(2)).sqrt();
                    disc_loss(dist, sr * grow, cfg.ring_m * grow)
                })
                .fold(1.0, f64::min);
            nodes.push(InstanceNode {
                id: (k * nc + i) as u64,
                q,
                r,
                x_m: x,
                y_m: y,
                p_loss: p,
            });
        }
    }
    let find = cell_finder(&cells);
    let length_m = 3f64.sqrt() * cfg.a_m;
    let mut moves = Vec::new();
    let mut push = |from: usize, to: usize, t_s: f64, power_w: f64| {
        moves.push(InstanceMove {
            from: from as u64,
            to: to as u64,
            cost_s: t_s,
            p_ij: (nodes[from].p_loss + nodes[to].p_loss) / 2.0,
            messages: Some(t_s / l.message_period_s),
            energy_j: Some(power_w * t_s),
        });
    };
    let climb_s = l.layer_height_m / l.climb_speed_m_s;
    for k in 0..l.layers {
        for (i, &(q, r)) in cells.iter().enumerate() {
            let a = k * nc + i;
            for (dq, dr) in HEX_DIRECTIONS {
                if let Some(j) = find((q + dq, r + dr)) {
                    for &v in &l.speeds_m_s {
                        push(a, k * nc + j, length_m / v, rotary_power_w(v));
                    }
                }
            }
            if k + 1 < l.layers {
                push(a, a + nc, climb_s, vertical_power_w(l.climb_speed_m_s));
            }
            if k > 0 {
                push(a, a - nc, climb_s, vertical_power_w(-l.climb_speed_m_s));
            }
        }
    }
    let o = nearest(&nodes[..nc], 0.0, 0.0);
    let d = nearest(&nodes[..nc], cfg.width_m, cfg.height_m);
    let mut inst = Instance {
        nodes,
        moves,
        o,
        d,
        delta: cfg.delta,
        seed: Some(cfg.seed),
        energy_budget_j: None,
        gap: None,
    };
    let least_j = inst.least_energy_j().expect("a valid synthetic instance");
    inst.energy_budget_j = Some(l.energy_budget_factor * least_j);
    inst
}

/// Index of a cell `(q, r)` in `cells`, by binary search.
fn cell_finder(cells: &[(i32, i32)]) -> impl Fn((i32, i32)) -> Option<usize> {
    let mut sorted: Vec<((i32, i32), usize)> =
        cells.iter().enumerate().map(|(i, &c)| (c, i)).collect();
    sorted.sort_unstable();
    move |c: (i32, i32)| {
        sorted
            .binary_search_by_key(&c, |x| x.0)
            .ok()
            .map(|k| sorted[k].1)
    }
}

/// Id of the node of `nodes` nearest `(px, py)` (the first on ties).
fn nearest(nodes: &[InstanceNode], px: f64, py: f64) -> u64 {
    let mut best = (f64::INFINITY, 0u64);
    for n in nodes {
        let dd = (n.x_m - px).powi(2) + (n.y_m - py).powi(2);
        if dd < best.0 {
            best = (dd, n.id);
        }
    }
    best.1
}

/// The flat single-speed instance.
fn flat_instance(cfg: &SynthConfig) -> Instance {
    let stations = stations(cfg);
    let cells = hex_cells(cfg.width_m, cfg.height_m, cfg.a_m);
    let nodes: Vec<InstanceNode> = cells
        .iter()
        .enumerate()
        .map(|(i, &(q, r))| {
            let (x, y) = hex_centre_m(cfg.a_m, q, r);
            let p = stations
                .iter()
                .map(|&(sx, sy, sr)| {
                    disc_loss(((x - sx).powi(2) + (y - sy).powi(2)).sqrt(), sr, cfg.ring_m)
                })
                .fold(1.0, f64::min);
            InstanceNode {
                id: i as u64,
                q,
                r,
                x_m: x,
                y_m: y,
                p_loss: p,
            }
        })
        .collect();
    let find = cell_finder(&cells);
    let cost_s = 3f64.sqrt() * cfg.a_m / cfg.speed_m_s;
    let mut moves = Vec::new();
    for (i, &(q, r)) in cells.iter().enumerate() {
        for (dq, dr) in HEX_DIRECTIONS {
            if let Some(j) = find((q + dq, r + dr)) {
                let p_ij = (nodes[i].p_loss + nodes[j].p_loss) / 2.0;
                moves.push(InstanceMove {
                    from: i as u64,
                    to: j as u64,
                    cost_s,
                    p_ij,
                    messages: None,
                    energy_j: None,
                });
            }
        }
    }
    let o = nearest(&nodes, 0.0, 0.0);
    let d = nearest(&nodes, cfg.width_m, cfg.height_m);
    Instance {
        nodes,
        moves,
        o,
        d,
        delta: cfg.delta,
        seed: Some(cfg.seed),
        energy_budget_j: None,
        gap: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trackplan_planner::{shortest_path, Graph, Move, Problem};

    #[test]
    fn paper_grid_has_986_cells() {
        let cells = hex_cells(250.0, 250.0, 5.0);
        assert_eq!(cells.len(), 986);
    }

    #[test]
    fn instance_is_valid_and_reproducible() {
        let cfg = SynthConfig {
            width_m: 60.0,
            height_m: 60.0,
            n_stations: 3,
            ..SynthConfig::default()
        };
        let a = synth_instance(&cfg);
        a.validate().unwrap();
        assert_eq!(a, synth_instance(&cfg));
        assert_eq!(a.nodes[a.index_of(a.o).unwrap()].x_m, 0.0);
        assert!(a
            .moves
            .iter()
            .all(|m| (m.cost_s - 3f64.sqrt() * 0.5).abs() < 1e-12));
        assert_eq!(disc_loss(5.0, 10.0, 4.0), 0.0);
        assert_eq!(disc_loss(12.0, 10.0, 4.0), 0.5);
        assert_eq!(disc_loss(20.0, 10.0, 4.0), 1.0);
    }

    #[test]
    fn rotary_power_matches_the_published_model() {
        // hovering: P0 + Pi (Zeng, Xu and Zhang 2019, Table I)
        assert!((rotary_power_w(0.0) - 168.4842).abs() < 1e-3);
        // V = 10 m/s, computed by hand from eq. 12: 79.8563 (1 + 300 / 14400)
        // + 88.6279 sqrt(sqrt(1 + 10^4 / (4 4.03^4)) - 100 / (2 4.03^2)) + 0.5 0.6 1.225 0.05
        // 0.503 1000 = 81.5200 + 35.2665 + 9.2426
        assert!(
            (rotary_power_w(10.0) - 126.029).abs() < 0.01,
            "{}",
            rotary_power_w(10.0)
        );
        assert!(vertical_power_w(3.0) > vertical_power_w(-3.0));
    }

    #[test]
    fn layered_instance_has_layers_speeds_and_a_budget() {
        let cfg = SynthConfig {
            width_m: 40.0,
            height_m: 40.0,
            n_stations: 2,
            layered: Some(LayeredConfig::default()),
            ..SynthConfig::default()
        };
        let inst = synth_instance(&cfg);
        inst.validate().unwrap();
        let nc = hex_cells(40.0, 40.0, 5.0).len();
        assert_eq!(inst.nodes.len(), 4 * nc);
        // three parallel moves per horizontal neighbour pair, one per vertical step
        let first = inst.moves.iter().filter(|m| m.from == 0).count();
        assert_eq!(
            first,
            3 * 2 + 1,
            "corner cell: 2 neighbours x 3 speeds + 1 climb"
        );
        let least = inst.least_energy_j().unwrap();
        assert_eq!(inst.energy_budget_j, Some(1.2 * least));
        // the least energy is the planner's shortest path on a graph timed by energy
        let (g, o, d) = inst.graph().unwrap();
        let by_energy: Vec<Move> = g
            .moves()
            .iter()
            .map(|m| Move {
                cost_s: m.energy_j,
                ..*m
            })
            .collect();
        let g = Graph::from_moves(g.n_nodes(), &by_energy).unwrap();
        let problem = Problem::new(&g, o, d, 0.5).unwrap();
        let path = shortest_path(&problem).unwrap();
        assert!(
            (path.cost_s - least).abs() < 1e-9 * least,
            "{} {least}",
            path.cost_s
        );
        assert_eq!(inst, synth_instance(&cfg));
    }
}
