//! Benchmark of the exact planner on synthetic coverage maps.
//!
//! `cargo run --release -p trackplan-planner --example bench_synth -- [size_m] [seeds] [budget_ms]`
//! Defaults: 250 m, 20 seeds, stations {5, 15, 25, 35} x delta {0.1, 0.3, 0.5, 0.7, 0.9};
//! for larger areas the station count is scaled with the area.

use std::time::Instant;
use trackplan_planner::{check_path, solve, Budget, Status};
use trackplan_synth::{synth_instance, SynthConfig};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let size: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(250.0);
    let seeds: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let budget_ms: Option<u64> = args.get(3).and_then(|s| s.parse().ok());
    let stations_list: Vec<usize> = match args.get(4) {
        Some(s) => s.split(',').filter_map(|x| x.parse().ok()).collect(),
        None => vec![5, 15, 25, 35],
    };
    let deltas = [0.1, 0.3, 0.5, 0.7, 0.9];
    let scale = (size / 250.0).powi(2);
    let budget = Budget {
        time_ms: budget_ms,
        max_labels: None,
        ..Budget::default()
    };
    let mut times = Vec::new();
    let (mut optimal, mut infeasible, mut exhausted, mut with_path) = (0, 0, 0, 0);
    let mut worst = (0.0f64, String::new());
    let mut worst_proven = 0.0f64;
    for &ns in &stations_list {
        for &delta in &deltas {
            let mut cell_times = Vec::new();
            for seed in 0..seeds {
                let cfg = SynthConfig {
                    width_m: size,
                    height_m: size,
                    n_stations: ((ns as f64) * scale).round() as usize,
                    delta,
                    seed: seed * 1000 + ns as u64,
                    ..SynthConfig::default()
                };
                let inst = synth_instance(&cfg);
                let (g, _, _) = inst.graph().expect("valid");
                let problem = inst.problem(&g).expect("valid");
                let t = Instant::now();
                let sol = solve(&problem, &budget);
                let ms = t.elapsed().as_secs_f64() * 1000.0;
                if let Some(p) = &sol.path {
                    check_path(&problem, p).expect("returned path passes the checker");
                }
                if matches!(sol.status, Status::Optimal | Status::Infeasible(_)) {
                    worst_proven = worst_proven.max(ms);
                }
                match sol.status {
                    Status::Optimal => optimal += 1,
                    Status::Infeasible(_) => infeasible += 1,
                    _ => {
                        exhausted += 1;
                        with_path += usize::from(sol.path.is_some());
                    }
                }
                let tag = format!(
                    "stations={ns} delta={delta} seed={} status={:?} labels={} hops={:?} lb={:?}",
                    cfg.seed,
                    sol.status,
                    sol.stats.labels,
                    sol.path.as_ref().map(|p| p.hops()),
                    sol.lower_bound_hops
                );
                if !matches!(sol.status, Status::Optimal | Status::Infeasible(_)) {
                    println!("  unproven: {tag}");
                }
                if ms > worst.0 {
                    worst = (ms, tag);
                }
                times.push(ms);
                cell_times.push(ms);
            }
            cell_times.sort_by(f64::total_cmp);
            println!(
                "stations {ns:3} delta {delta:.1}: median {:8.2} ms, worst {:8.2} ms",
                cell_times[cell_times.len() / 2],
                cell_times[cell_times.len() - 1]
            );
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "size {size} m, {} instances: optimal {optimal}, infeasible {infeasible}, budget exhausted {exhausted} ({with_path} with a path); median {:.2} ms, worst {:.2} ms",
        times.len(),
        times[times.len() / 2],
        times[times.len() - 1]
    );
    println!("worst proven instance: {worst_proven:.2} ms");
    println!("worst: {}", worst.1);
}
