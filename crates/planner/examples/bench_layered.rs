//! Benchmark of the exact planner on 3-D-like synthetic instances: the paper's area (986 AUs)
//! on 4 flight layers with 3 speeds, vertical moves, `n_e = t_e / T` messages and an energy
//! budget at 1.2 times the least-energy route ([`trackplan_synth::LayeredConfig`]).
//!
//! `cargo run --release -p trackplan-planner --example bench_layered -- [seeds] [budget_ms] [gap_s] [battery]`
//! Defaults: 5 seeds, stations {5, 15, 25, 35} x delta {0.1, 0.3, 0.5, 0.7, 0.9}, no time limit;
//! a third argument adds a gap limit of that many seconds (outage threshold 0.5; 0 for none), a
//! fourth sets the battery as a factor of the least energy (default 1.2).

use std::time::Instant;
use trackplan_planner::{check_path, solve, Budget, Status};
use trackplan_synth::{synth_instance, LayeredConfig, SynthConfig};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(5);
    let budget_ms: Option<u64> = args.get(2).and_then(|s| s.parse().ok()).filter(|&t| t > 0);
    let gap_s: Option<f64> = args
        .get(3)
        .and_then(|s| s.parse().ok())
        .filter(|&g| g > 0.0);
    let battery: f64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1.2);
    let budget = Budget {
        time_ms: budget_ms,
        max_labels: None,
        ..Budget::default()
    };
    let mut times = Vec::new();
    let (mut optimal, mut infeasible, mut exhausted) = (0, 0, 0);
    let mut worst = (0.0f64, String::new());
    for ns in [5usize, 15, 25, 35] {
        for delta in [0.1, 0.3, 0.5, 0.7, 0.9] {
            for seed in 0..seeds {
                let cfg = SynthConfig {
                    n_stations: ns,
                    delta,
                    seed: seed * 1000 + ns as u64,
                    layered: Some(LayeredConfig {
                        energy_budget_factor: battery,
                        ..LayeredConfig::default()
                    }),
                    ..SynthConfig::default()
                };
                let inst = synth_instance(&cfg);
                let (g, _, _) = inst.graph().expect("valid");
                let mut problem = inst.problem(&g).expect("valid");
                if let Some(gs) = gap_s {
                    problem = problem.with_gap_limit(0.5, gs).expect("valid gap");
                }
                let t = Instant::now();
                let sol = solve(&problem, &budget);
                let ms = t.elapsed().as_secs_f64() * 1000.0;
                if let Some(p) = &sol.path {
                    check_path(&problem, p).expect("returned path passes the checker");
                }
                match sol.status {
                    Status::Optimal => optimal += 1,
                    Status::Infeasible(_) => infeasible += 1,
                    Status::BudgetExhausted => exhausted += 1,
                }
                let tag = format!(
                    "stations={ns} delta={delta} seed={} status={:?} labels={} time={:?} lb={:?} ratio={:?} energy_left={:?}",
                    cfg.seed,
                    sol.status,
                    sol.stats.labels,
                    sol.path.as_ref().map(|p| p.cost_s),
                    sol.lower_bound_cost_s,
                    sol.path.as_ref().map(|p| p.delivery_ratio()),
                    sol.energy_left_j
                );
                if sol.status == Status::BudgetExhausted {
                    println!("  unproven: {tag}");
                }
                if ms > worst.0 {
                    worst = (ms, tag);
                }
                times.push(ms);
            }
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "layered 986 AUs x 4 layers x 3 speeds, {} instances: optimal {optimal}, infeasible {infeasible}, budget exhausted {exhausted}; median {:.2} ms, worst {:.2} ms",
        times.len(),
        times[times.len() / 2],
        times[times.len() - 1]
    );
    println!("worst: {:.1} ms {}", worst.0, worst.1);
}
