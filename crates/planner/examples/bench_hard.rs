//! Runs the planner on instance files and prints status, path and bound.
//!
//! `cargo run --release -p trackplan-planner --example bench_hard -- budget_ms file.json...`
//! An argument `synth:SIZE_M:STATIONS:DELTA:SEED[:RMIN_M:RMAX_M]` stands for a synthetic instance instead,
//! `layered:STATIONS:DELTA:SEED` for a layered one as in `bench_layered` (the seed as printed there), and
//! `--dump DIR` writes each instance's JSON there; `--labels N` adds a label budget.

// A test or example, not the library: it may read and write files.
#![allow(clippy::disallowed_methods, clippy::disallowed_types)]

use trackplan_planner::{check_path, solve, Budget, Instance};
use trackplan_synth::{synth_instance, LayeredConfig, SynthConfig};

fn load(arg: &str) -> Instance {
    if let Some(spec) = arg.strip_prefix("synth:") {
        let f: Vec<f64> = spec
            .split(':')
            .map(|x| x.parse().expect("number"))
            .collect();
        return synth_instance(&SynthConfig {
            width_m: f[0],
            height_m: f[0],
            n_stations: f[1] as usize,
            delta: f[2],
            seed: f[3] as u64,
            radius_min_m: f.get(4).copied().unwrap_or(20.0),
            radius_max_m: f.get(5).copied().unwrap_or(45.0),
            ..SynthConfig::default()
        });
    }
    if let Some(spec) = arg.strip_prefix("layered:") {
        let f: Vec<f64> = spec
            .split(':')
            .map(|x| x.parse().expect("number"))
            .collect();
        return synth_instance(&SynthConfig {
            n_stations: f[0] as usize,
            delta: f[1],
            seed: f[2] as u64,
            layered: Some(LayeredConfig::default()),
            ..SynthConfig::default()
        });
    }
    let text = std::fs::read_to_string(arg).expect("readable file");
    let inst: Instance = serde_json::from_str(&text).expect("an instance file");
    inst.validate().expect("a valid instance");
    inst
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let budget_ms: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3000);
    let mut dump: Option<String> = None;
    let mut max_labels: Option<u64> = None;
    let mut files = Vec::new();
    let mut it = args[2..].iter();
    while let Some(a) = it.next() {
        if a == "--dump" {
            dump = it.next().cloned();
        } else if a == "--labels" {
            max_labels = it.next().and_then(|x| x.parse().ok());
        } else {
            files.push(a.clone());
        }
    }
    for (i, file) in files.iter().enumerate() {
        let inst = load(file);
        if let Some(dir) = &dump {
            std::fs::write(
                format!("{dir}/instance{i}.json"),
                serde_json::to_string_pretty(&inst).expect("serializable"),
            )
            .expect("writable");
        }
        let (g, _, _) = inst.graph().expect("valid graph");
        let problem = inst.problem(&g).expect("valid problem");
        let budget = Budget {
            time_ms: Some(budget_ms),
            max_labels,
            ..Budget::default()
        };
        let sol = solve(&problem, &budget);
        if let Some(p) = &sol.path {
            check_path(&problem, p).expect("returned path passes the checker");
        }
        println!(
            "{file}: status={:?} hops={:?} cost_s={:?} ratio={:?} lb_cost_s={:?} lb_hops={:?} labels={} iters={} ms={:.0}",
            sol.status,
            sol.path.as_ref().map(|p| p.hops()),
            sol.path.as_ref().map(|p| p.cost_s),
            sol.path.as_ref().map(|p| p.delivery_ratio()),
            sol.lower_bound_cost_s,
            sol.lower_bound_hops,
            sol.stats.labels,
            sol.stats.iterations,
            sol.stats.solve_ms
        );
    }
}
