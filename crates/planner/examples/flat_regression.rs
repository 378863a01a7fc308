//! Prints the planner's answers on a fixed set of flat single-speed instances (synthetic paper
//! grids and seeded random small hex graphs), one line each, so that two versions of the planner
//! can be compared with `diff`.
//!
//! `cargo run --release -p trackplan-planner --example flat_regression > answers.txt`

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trackplan_planner::{solve, Budget, Graph, Move, NodeId, Problem, Solution};
use trackplan_synth::{synth_instance, SynthConfig, HEX_DIRECTIONS};

fn line(tag: &str, sol: &Solution) -> String {
    format!(
        "{tag}: {:?} path={:?} cost={:?} lb_hops={:?} lb_cost={:?}",
        sol.status,
        sol.path
            .as_ref()
            .map(|p| p.nodes.iter().map(|v| v.index()).collect::<Vec<_>>()),
        sol.path.as_ref().map(|p| p.cost_s),
        sol.lower_bound_hops,
        sol.lower_bound_cost_s
    )
}

fn random_hex(rng: &mut ChaCha8Rng) -> (Graph, usize, usize, f64) {
    let w = rng.random_range(2..=5i32);
    let h = rng.random_range(2..=(20 / w).min(5));
    let n = (w * h) as usize;
    let pick = |rng: &mut ChaCha8Rng| match rng.random_range(0..5) {
        0 => 0.0,
        1 => 1.0,
        2 => 0.5,
        _ => rng.random::<f64>(),
    };
    let node_p: Vec<f64> = (0..n).map(|_| pick(rng)).collect();
    let node_based = rng.random::<bool>();
    let unit_cost = rng.random::<bool>();
    let id = |q: i32, r: i32| (q * h + r) as usize;
    let mut moves = Vec::new();
    for q in 0..w {
        for r in 0..h {
            for (dq, dr) in HEX_DIRECTIONS {
                let (q2, r2) = (q + dq, r + dr);
                if q2 < 0 || q2 >= w || r2 < 0 || r2 >= h || rng.random_range(0..7) == 0 {
                    continue;
                }
                let (a, b) = (id(q, r), id(q2, r2));
                let score = if node_based {
                    1.0 - (node_p[a] + node_p[b]) / 2.0
                } else {
                    1.0 - pick(rng)
                };
                let cost_s = if unit_cost {
                    0.866
                } else {
                    0.2 + 2.8 * rng.random::<f64>()
                };
                moves.push(Move::flat(a, b, cost_s, score));
            }
        }
    }
    let g = Graph::from_moves(n, &moves).expect("valid");
    let o = rng.random_range(0..n);
    let d = rng.random_range(0..n);
    let delta = match rng.random_range(0..4) {
        0 => 0.5,
        1 => 0.9,
        2 => 1.0,
        _ => 0.01 + 0.99 * rng.random::<f64>(),
    };
    (g, o, d, delta)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(5);
    let cases: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3000);
    for ns in [5usize, 15, 25, 35] {
        for delta in [0.1, 0.3, 0.5, 0.7, 0.9] {
            for seed in 0..seeds {
                let inst = synth_instance(&SynthConfig {
                    n_stations: ns,
                    delta,
                    seed: seed * 1000 + ns as u64,
                    ..SynthConfig::default()
                });
                let (g, _, _) = inst.graph().expect("valid");
                let problem = inst.problem(&g).expect("valid");
                let budget = Budget {
                    time_ms: None,
                    max_labels: Some(200_000),
                    ..Budget::default()
                };
                let sol = solve(&problem, &budget);
                println!("{}", line(&format!("synth {ns} {delta} {seed}"), &sol));
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..cases {
        let (g, o, d, delta) = random_hex(&mut rng);
        let problem = Problem::new(&g, NodeId(o), NodeId(d), delta).expect("valid");
        let labels = rng.random_range(0..60u64);
        let sol = solve(&problem, &Budget::default());
        println!("{}", line(&format!("hex {case}"), &sol));
        let cut = solve(
            &problem,
            &Budget {
                time_ms: None,
                max_labels: Some(labels),
                ..Budget::default()
            },
        );
        println!("{}", line(&format!("hex {case} labels {labels}"), &cut));
    }
}
