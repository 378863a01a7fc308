//! `trackplan bench`: the speed targets of the issues, measured on this machine.
//!
//! Timings are wall-clock medians over repetitions; nothing here runs in the tests.

use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};

use trackplan::coverage;
use trackplan::hex::HexGrid;
use trackplan::pipeline::{plan_instance as plan, PlanRequest, Prepared};
use trackplan::planner::Budget;
use trackplan::scenario::{Preset, RawScenario};

use super::files::bad;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Part {
    Coverage,
    Planner,
    Scale,
    Sweep,
    /// The city preset's loss maps at several altitudes (cellular, downlink interference).
    Cellular,
    /// 3-D flights: the paper's area with 4 layers and 3 speeds, with and without a battery.
    Flight,
    /// Time budgets: `trackplan plan` on large areas, its wall time against `--budget-ms`.
    Budget,
    /// Obstruction of every station-to-AU line over a 30 m elevation model (the city preset).
    Terrain,
    /// Calibration: a synthetic log of 3,000 positions x 4 cells over the city preset, parsed and
    /// fitted (with its 5-fold cross-validation).
    Calibrate,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Which measurements [default: coverage, planner, scale].
    #[arg(long, value_enum, value_delimiter = ',')]
    pub only: Vec<Part>,
    /// Fewer repetitions and seeds (a quick look, not the quoted figures).
    #[arg(long)]
    pub quick: bool,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

pub fn bench(a: &BenchArgs) -> Result<()> {
    let parts = if a.only.is_empty() {
        vec![Part::Coverage, Part::Planner, Part::Scale]
    } else {
        a.only.clone()
    };
    println!(
        "trackplan bench ({} cores available{})",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        if a.quick { ", quick" } else { "" }
    );
    for part in parts {
        match part {
            Part::Coverage => bench_coverage(a.quick)?,
            Part::Planner => bench_planner(a.quick)?,
            Part::Scale => bench_scale(a.quick)?,
            Part::Sweep => bench_sweep(a.quick)?,
            Part::Cellular => bench_cellular(a.quick)?,
            Part::Flight => {
                bench_flight(a.quick)?;
                bench_flight_layers(a.quick)?;
                bench_flight_city(a.quick)?;
                bench_flight_demo()?;
            }
            Part::Budget => bench_budget(a.quick)?,
            Part::Terrain => bench_terrain(a.quick)?,
            Part::Calibrate => bench_calibrate(a.quick)?,
        }
    }
    Ok(())
}

fn scenario(
    preset: Preset,
    count: usize,
    seed: u64,
    size_m: f64,
) -> Result<trackplan::scenario::Scenario> {
    let mut raw = RawScenario::preset(preset, count, seed);
    raw.area.width_m = size_m;
    raw.area.height_m = size_m;
    raw.validate().map_err(bad)
}

/// Median wall-clock time (ms) of `reps` coverage maps on a pool of `threads` threads (0: all cores).
fn coverage_median_ms(
    sc: &trackplan::scenario::Scenario,
    grid: &HexGrid,
    threads: usize,
    reps: usize,
) -> Result<f64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("thread pool")?;
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            pool.install(|| std::hint::black_box(coverage::compute(sc, grid)));
            ms(s)
        })
        .collect();
    Ok(median(&mut t))
}

fn bench_coverage(quick: bool) -> Result<()> {
    println!("\n## coverage map");
    let sc = scenario(Preset::Paper, 35, 1, 250.0)?;
    let grid = HexGrid::new(250.0, 250.0, 5.0);
    let reps = if quick { 5 } else { 30 };
    println!(
        "Table 1, 986 AUs, 35 stations, 1 core: median {:.2} ms over {reps} runs (target < 50 ms)",
        coverage_median_ms(&sc, &grid, 1, reps)?
    );
    let sc = scenario(Preset::Paper, 200, 1, 2000.0)?;
    let grid = HexGrid::new(2000.0, 2000.0, 5.0);
    let reps = if quick { 1 } else { 5 };
    for (name, threads) in [("1 core", 1usize), ("all cores", 0)] {
        println!(
            "2 km x 2 km, a = 5 m ({} AUs), 200 stations, {name}: median {:.0} ms over {reps} runs (target < 2000 ms)",
            grid.len(),
            coverage_median_ms(&sc, &grid, threads, reps)?
        );
    }
    Ok(())
}

fn bench_planner(quick: bool) -> Result<()> {
    println!("\n## planner on the paper's grid (986 AUs)");
    let seeds = if quick { 3 } else { 20 };
    for preset in [Preset::Paper, Preset::Demo] {
        let mut tally = Tally::default();
        for bs in [5usize, 15, 25, 35] {
            for seed in 0..seeds {
                let prepared = Prepared::new(scenario(preset, bs, seed, 250.0)?);
                let mut instance = prepared.instance(&PlanRequest::new()).map_err(bad)?;
                for delta in [0.1, 0.3, 0.5, 0.7, 0.9] {
                    instance.delta = delta;
                    let report = plan(&instance, &trackplan::budgets::default_sweep_budget())
                        .map_err(bad)?;
                    tally.add(&report, format!("bs {bs}, seed {seed}, delta {delta}"));
                }
            }
        }
        println!(
            "preset {}: {} ({} feasible) (targets: all proven, median < 20 ms, worst < 2000 ms)",
            preset.name(),
            tally.summary(),
            tally.feasible
        );
    }
    Ok(())
}

fn bench_scale(quick: bool) -> Result<()> {
    println!("\n## planner at scale (preset demo, a = 5 m)");
    // Station density of the 2 km coverage target: 200 per 4 km^2.
    let cases: [(f64, usize, u64, u64); 2] = [
        (1000.0, 50, if quick { 2 } else { 5 }, 10_000),
        (4000.0, 800, 1, 25_000),
    ];
    for (size, bs, seeds, budget_ms) in cases {
        let mut times = Vec::new();
        for seed in 0..seeds {
            let s = Instant::now();
            let prepared = Prepared::new(scenario(Preset::Demo, bs, seed, size)?);
            let cov_ms = ms(s);
            let mut instance = prepared.instance(&PlanRequest::new()).map_err(bad)?;
            for delta in [0.5, 0.9] {
                instance.delta = delta;
                let budget = Budget {
                    time_ms: Some(budget_ms),
                    max_labels: None,
                    ..Budget::default()
                };
                let report = plan(&instance, &budget).map_err(bad)?;
                times.push(report.stats().solve_ms);
                let show = |v: Option<usize>| v.map_or("-".to_string(), |h| h.to_string());
                println!(
                    "  {:.0} m, seed {seed}, delta {delta}: {}, {} hops (bound {}, shortest {}), solve {:.0} ms (budget {budget_ms} ms), coverage {:.0} ms",
                    size,
                    report.status(),
                    show(report.planned().map(|p| p.hops)),
                    show(report.lower_bound_hops()),
                    show(report.shortest().map(|p| p.hops)),
                    report.stats().solve_ms,
                    cov_ms
                );
            }
        }
        let n = HexGrid::new(size, size, 5.0).len();
        println!(
            "{:.0} km x {:.0} km ({n} AUs), {bs} stations: solve median {:.0} ms over {} instances",
            size / 1000.0,
            size / 1000.0,
            median(&mut times),
            times.len()
        );
    }
    Ok(())
}

fn bench_sweep(quick: bool) -> Result<()> {
    println!("\n## full sweep (7 station counts x 9 deltas x 20 runs = 1260 instances), all cores");
    let runs = if quick { 2 } else { 20 };
    for preset in [Preset::Paper, Preset::Demo] {
        let base = RawScenario::preset(preset, 1, 0);
        let spec = trackplan::sweep::SweepSpec {
            station_counts: vec![5, 10, 15, 20, 25, 30, 35],
            deltas: (1..=9).map(|k| k as f64 / 10.0).collect(),
            runs,
            seed: 1,
        };
        let s = Instant::now();
        use rayon::prelude::*;
        let rows: Vec<_> = spec
            .layouts()
            .par_iter()
            .map(|&l| {
                trackplan::sweep::run_layout(
                    &base,
                    &spec,
                    l,
                    &spec.deltas,
                    &trackplan::budgets::default_sweep_budget(),
                    true,
                )
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(bad)?
            .into_iter()
            .flatten()
            .collect();
        let proven = rows.iter().filter(|r| r.status != "budget").count();
        println!(
            "preset {}: {} instances in {:.1} s, {proven} proven (target < 60 s)",
            preset.name(),
            rows.len(),
            s.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// CPU time this process has used, s (user + system, from `/proc/self/stat` at 100 ticks per
/// second; `None` where that file is absent): on a shared machine it measures the work that wall
/// time cannot.
fn cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name, which is in parentheses and may hold spaces.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|v| v.parse::<f64>().ok());
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

fn bench_cellular(quick: bool) -> Result<()> {
    println!(
        "\n## cellular loss maps (preset city: 19 sites x 3 sectors, wrap-around, UMa-AV, uplink and downlink)"
    );
    let altitudes = [1.5, 30.0, 60.0, 120.0];
    // The last row: the city with a second operator (`[[networks]]`), about twice the first.
    for (a_m, operators) in [(10.0, 1), (5.0, 1), (10.0, 2)] {
        let mut raw = match operators {
            1 => RawScenario::preset(Preset::City, 0, 7),
            _ => trackplan::scenario::city_two_operators(7),
        };
        raw.area.au_radius_m = a_m;
        raw.uav.altitudes_m = Some(altitudes.to_vec());
        let sc = raw.validate().map_err(bad)?;
        let grid = HexGrid::new(2000.0, 2000.0, a_m);
        let reps = if quick { 1 } else { 3 };
        let mut losses = Vec::new();
        let cpu0 = cpu_s();
        let mut t: Vec<f64> = (0..reps)
            .map(|_| {
                let s = Instant::now();
                losses.clear();
                for &z in &altitudes {
                    let map = std::hint::black_box(coverage::compute_at(&sc, &grid, z));
                    losses.push(map.summary().mean_p_loss);
                }
                ms(s)
            })
            .collect();
        let cpu = match (cpu0, cpu_s()) {
            (Some(a), Some(b)) => format!(
                "; CPU {:.0} ms per run, {:.0} ms on 2 free cores",
                1e3 * (b - a) / reps as f64,
                1e3 * (b - a) / reps as f64 / 2.0
            ),
            _ => String::new(),
        };
        let draws = sc.radio().cellular.as_ref().map_or(0, |c| c.state_draws);
        println!(
            "{}2 km x 2 km at a = {a_m} m ({} AUs), altitudes 1.5/30/60/120 m, {draws} states per AU, all cores: median {:.0} ms over {reps} runs{cpu} (targets on 2 cores: a = 10 m < 2000 ms, a = 5 m < 8000 ms; two operators: about twice one); area mean loss {}",
            if operators == 2 {
                "two operators (2 x 19 sites): "
            } else {
                ""
            },
            grid.len(),
            median(&mut t),
            losses
                .iter()
                .map(|l| format!("{l:.4}"))
                .collect::<Vec<_>>()
                .join(" / ")
        );
    }
    Ok(())
}

fn bench_flight(quick: bool) -> Result<()> {
    println!("\n## 3-D flights on the paper's area (986 AUs x 4 layers x 3 speeds, preset demo)");
    let seeds = if quick { 2 } else { 5 };
    // the quick look keeps the middle deltas; the quoted figures cover 0.1..=0.9
    let deltas: &[f64] = if quick {
        &[0.3, 0.5, 0.7]
    } else {
        &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    };
    for battery in [None, Some(1.2)] {
        let mut tally = Tally::default();
        for bs in [15usize, 35] {
            for seed in 0..seeds {
                let mut raw = RawScenario::preset(Preset::Demo, bs, seed);
                raw.uav.altitudes_m = Some(vec![10.0, 30.0, 60.0, 90.0]);
                raw.uav.speeds_m_per_s = Some(vec![5.0, 10.0, 15.0]);
                let sc = raw.clone().validate().map_err(bad)?;
                let prepared = Prepared::new(sc);
                let mut instance = prepared.instance(&PlanRequest::new()).map_err(bad)?;
                for &delta in deltas {
                    let report = plan_with_battery(&mut instance, delta, battery, 5_000)?;
                    tally.add(&report, format!("bs {bs}, seed {seed}, delta {delta}"));
                }
            }
        }
        println!(
            "{}: {} (targets: all proven, median < 50 ms, worst < 5000 ms)",
            battery_label(battery),
            tally.summary()
        );
    }
    Ok(())
}

/// 3-D flights with several layers and speeds sharing a few time units: the paper's area
/// (preset demo) with 3 layers x 3 speeds over deltas 0.1 to 0.9, with and without a battery,
/// and a 1 km area with 4 layers x 3 speeds; 60 s per plan.
fn bench_flight_layers(quick: bool) -> Result<()> {
    /// Title, area side in metres, altitudes in metres, deltas, seeds.
    type Row<'a> = (&'a str, f64, Vec<f64>, &'a [f64], u64);
    let all: &[f64] = &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9];
    let rows: [Row; 2] = [
        (
            "paper's area, 3 layers (30, 60, 90 m) x 3 speeds (8, 10, 15 m/s)",
            250.0,
            vec![30.0, 60.0, 90.0],
            if quick { &[0.5, 0.9] } else { all },
            if quick { 1 } else { 5 },
        ),
        (
            "1 km area, 4 layers (30-120 m) x 3 speeds (5, 10, 15 m/s)",
            1000.0,
            vec![30.0, 60.0, 90.0, 120.0],
            if quick { &[0.9] } else { &[0.3, 0.6, 0.9] },
            if quick { 1 } else { 2 },
        ),
    ];
    for (title, size_m, altitudes, deltas, seeds) in rows {
        println!("\n## 3-D flights: {title}, 60 s per plan");
        let speeds = if size_m > 250.0 {
            vec![5.0, 10.0, 15.0]
        } else {
            vec![8.0, 10.0, 15.0]
        };
        for battery in [None, Some(1.2)] {
            let mut tally = Tally::default();
            for bs in [15usize, 35] {
                for seed in 0..seeds {
                    let mut raw = RawScenario::preset(Preset::Demo, bs, seed);
                    raw.area.width_m = size_m;
                    raw.area.height_m = size_m;
                    raw.uav.altitudes_m = Some(altitudes.clone());
                    raw.uav.speeds_m_per_s = Some(speeds.clone());
                    let prepared = Prepared::new(raw.validate().map_err(bad)?);
                    let mut instance = prepared.instance(&PlanRequest::new()).map_err(bad)?;
                    for &delta in deltas {
                        let report = plan_with_battery(&mut instance, delta, battery, 60_000)?;
                        tally.add(&report, format!("bs {bs}, seed {seed}, delta {delta}"));
                    }
                }
            }
            println!(
                "{}: {} (targets: all proven within 60 s, median < 50 ms on the paper's area)",
                battery_label(battery),
                tally.summary()
            );
        }
    }
    Ok(())
}

/// Plans `instance` at `delta` within `time_ms`; with `battery = Some(factor)`, on a battery of
/// `factor` x the least energy to D. (The least energy of a path that meets delta is not known in
/// advance: `factor` x the least-energy path to D is a tight battery.)
fn plan_with_battery(
    instance: &mut trackplan::planner::Instance,
    delta: f64,
    battery: Option<f64>,
    time_ms: u64,
) -> Result<trackplan::plan::Plan> {
    instance.delta = delta;
    instance.energy_budget_j = None;
    if let Some(factor) = battery {
        instance.energy_budget_j = least_energy_j(instance).map(|e| factor * e);
    }
    let budget = Budget {
        time_ms: Some(time_ms),
        ..Budget::default()
    };
    plan(instance, &budget).map_err(bad)
}

/// The battery of a bench row, as its line names it.
fn battery_label(battery: Option<f64>) -> &'static str {
    if battery.is_some() {
        "battery at 1.2 x the least energy to D"
    } else {
        "no battery"
    }
}

/// The least energy of any path from O to D of an instance, J: the planner's shortest path on a
/// copy whose move times are the moves' energies.
fn least_energy_j(instance: &trackplan::planner::Instance) -> Option<f64> {
    let mut by_energy = instance.clone();
    for m in &mut by_energy.moves {
        // A move time must be positive; every move of a flight spends energy.
        m.cost_s = m.energy_j.unwrap_or(0.0).max(1e-9);
    }
    by_energy.energy_budget_j = None;
    by_energy.gap = None;
    let (graph, _, _) = by_energy.graph().ok()?;
    let problem = by_energy.problem(&graph).ok()?;
    trackplan::planner::shortest_path(&problem).map(|p| p.cost_s)
}

/// What a bench part counts over its plans.
#[derive(Default)]
struct Tally {
    times: Vec<f64>,
    total: usize,
    proven: usize,
    feasible: usize,
    /// The slowest solve and what it was.
    worst: (f64, String),
}

impl Tally {
    fn add(&mut self, report: &trackplan::plan::Plan, what: String) {
        self.total += 1;
        if report.status().is_proven() {
            self.proven += 1;
        }
        if report.planned().is_some() {
            self.feasible += 1;
        }
        let t = report.stats().solve_ms;
        if t > self.worst.0 {
            self.worst = (t, format!("{what}: {}", report.status()));
        }
        self.times.push(t);
    }

    /// `P/N proven; solve median M ms, worst W ms (what)`.
    fn summary(&mut self) -> String {
        format!(
            "{}/{} proven; solve median {:.2} ms, worst {:.1} ms ({})",
            self.proven,
            self.total,
            median(&mut self.times),
            self.worst.0,
            self.worst.1
        )
    }
}

/// A scenario file of the budget rows, and the budgets it is planned at.
struct BudgetCase {
    what: String,
    toml: String,
    budgets: &'static [u64],
}

/// The demo preset over a square of `size_m` at a = 10 m, O and D at opposite corners, delta 0.9.
fn demo_area(size_m: f64, stations: usize, budgets: &'static [u64]) -> Result<BudgetCase> {
    let mut raw = RawScenario::preset(Preset::Demo, stations, 3);
    raw.area.width_m = size_m;
    raw.area.height_m = size_m;
    raw.area.au_radius_m = 10.0;
    raw.mission.destination_m = Some([size_m, size_m]);
    raw.mission.delta = 0.9;
    let sc = raw.validate().map_err(bad)?;
    Ok(BudgetCase {
        what: format!(
            "demo {:.0} km x {:.0} km at a = 10 m ({} AUs), {stations} stations",
            size_m / 1000.0,
            size_m / 1000.0,
            HexGrid::new(size_m, size_m, 10.0).len()
        ),
        toml: trackplan::scenario::to_toml(&sc),
        budgets,
    })
}

/// 2 km x 2 km at a = 5 m (61,677 AUs), 200 stations, O and D at opposite corners, and no-fly zones:
/// `zones` circles of `vertices` vertices each.
fn zones_area(zones: usize, vertices: usize, radius_m: f64, budgets: &'static [u64]) -> BudgetCase {
    let mut toml = String::from(
        "[area]\nwidth_m = 2000.0\nheight_m = 2000.0\nau_radius_m = 5.0\n[mission]\ndelta = 0.9\n\
         origin_m = [10.0, 10.0]\ndestination_m = [1990.0, 1990.0]\n[stations]\nrandom = { count = 200 }\n",
    );
    for z in 0..zones {
        let (cx, cy) = (
            300.0 + 350.0 * (z % 4) as f64,
            300.0 + 450.0 * (z / 4) as f64,
        );
        let ring: Vec<String> = (0..vertices)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / vertices as f64;
                format!(
                    "[{:.4}, {:.4}]",
                    cx + radius_m * t.cos(),
                    cy + radius_m * t.sin()
                )
            })
            .collect();
        toml.push_str(&format!(
            "[[airspace.no_fly]]\nname = \"z{z}\"\npolygon_m = [{}]\nfloor_m = 0.0\nceiling_m = 1000.0\n",
            ring.join(", ")
        ));
    }
    BudgetCase {
        what: format!(
            "2 km x 2 km at a = 5 m ({} AUs), 200 stations, {zones} no-fly zone(s) of {vertices} vertices",
            HexGrid::new(2000.0, 2000.0, 5.0).len()
        ),
        toml,
        budgets,
    }
}

/// The `city` preset (19 LTE sites, cellular loss maps) at a = 5 m.
fn city_fine(budgets: &'static [u64]) -> Result<BudgetCase> {
    let mut raw = RawScenario::preset(Preset::City, 0, 7);
    raw.area.au_radius_m = 5.0;
    let sc = raw.validate().map_err(bad)?;
    let area = sc.area();
    Ok(BudgetCase {
        what: format!(
            "city at a = 5 m ({} AUs, cellular)",
            HexGrid::new(area.width_m, area.height_m, 5.0).len()
        ),
        toml: trackplan::scenario::to_toml(&sc),
        budgets,
    })
}

/// How a `trackplan plan` run ended, from its standard error: the plan's status, or the exit
/// code and the phase the budget ran out in (or the refusal).
fn plan_outcome(out: &std::process::Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr);
    if let Some(status) = stderr.lines().find_map(|l| l.strip_prefix("status: ")) {
        return status.split(':').next().unwrap_or(status).to_string();
    }
    let code = out.status.code().unwrap_or(-1);
    let why = stderr
        .lines()
        .find_map(|l| l.strip_prefix("trackplan: error: "))
        .unwrap_or("");
    match why.split_once("ran out while ") {
        Some((_, rest)) => format!(
            "exit {code}, budget ran out while {}",
            rest.split(" (after").next().unwrap_or(rest)
        ),
        None => format!("exit {code}: {}", why.chars().take(90).collect::<String>()),
    }
}

/// `trackplan plan` run as a user runs it (this binary, a scenario file, `--budget-ms`) on inputs
/// whose loss map, graph and bounds take seconds: the wall time of the whole command against its
/// budget (the target: within 10% or 0.5 s, whichever is larger), and how it ended (a plan's
/// status, or exit 3 naming the pass the budget ran out in). Then the stop of a superseded plan.
fn bench_budget(quick: bool) -> Result<()> {
    println!("\n## time budgets (`trackplan plan --budget-ms`: wall time of the whole command)");
    let exe = std::env::current_exe().context("finding this program to run it")?;
    let dir = tempfile::tempdir().context("creating a temporary folder")?;
    let cases = if quick {
        vec![
            demo_area(10_000.0, 2_500, &[5_000])?,
            zones_area(10, 5_000, 150.0, &[2_000]),
        ]
    } else {
        vec![
            demo_area(10_000.0, 2_500, &[2_000, 5_000, 10_000])?,
            demo_area(20_000.0, 10_000, &[20_000, 30_000])?,
            demo_area(25_000.0, 20, &[10_000])?,
            demo_area(50_000.0, 2_500, &[10_000])?,
            zones_area(10, 5_000, 150.0, &[2_000]),
            zones_area(1, 40_000, 600.0, &[2_000]),
            city_fine(&[2_000, 5_000])?,
        ]
    };
    for (k, case) in cases.iter().enumerate() {
        let path = dir.path().join(format!("case-{k}.toml"));
        std::fs::write(&path, &case.toml).with_context(|| format!("writing {}", path.display()))?;
        for &budget_ms in case.budgets {
            let s = Instant::now();
            let out = std::process::Command::new(&exe)
                .arg("plan")
                .arg(&path)
                .args(["--budget-ms", &budget_ms.to_string()])
                .output()
                .context("running trackplan plan")?;
            let wall_ms = ms(s);
            let allowed_ms = (budget_ms as f64 * 1.1).max(budget_ms as f64 + 500.0);
            println!(
                "  {}, budget {budget_ms} ms: wall {wall_ms:.0} ms ({:+.1}%, {}), {}",
                case.what,
                100.0 * (wall_ms / budget_ms as f64 - 1.0),
                if wall_ms <= allowed_ms {
                    "within"
                } else {
                    "OVER"
                },
                plan_outcome(&out)
            );
        }
    }
    bench_stop(quick)
}

/// How soon a plan stops once its cancel flag is raised (what the server does to a superseded
/// plan): the flood scenario of the server's tests, 1 km x 1 km at a = 2.5 m (61,677 AUs), 200
/// stations, delta 0.95. A plan runs on a thread with a 10-minute budget; the flag is raised
/// after a delay that falls in each pass in turn (graph, dominance, the solver's graph, the
/// search); the time from the flag to the plan's return is the stop latency (target < 100 ms).
fn bench_stop(quick: bool) -> Result<()> {
    use trackplan::plan::PlanningError;
    use trackplan::planner::CancelFlag;
    let text = "[area]\nwidth_m = 1000.0\nheight_m = 1000.0\nau_radius_m = 2.5\n\
                [mission]\ndelta = 0.95\n[stations]\nrandom = { count = 200 }\n";
    let sc = trackplan::scenario::Scenario::from_toml(text).map_err(bad)?;
    let prepared = Prepared::new(sc);
    println!(
        "\n## stopping a superseded plan (cancel flag; 1 km x 1 km at a = 2.5 m, {} AUs, 200 stations, delta 0.95)",
        prepared.grid().len()
    );
    let long = || Budget {
        time_ms: Some(600_000),
        ..Budget::default()
    };
    let s = Instant::now();
    let whole = prepared
        .plan(&PlanRequest::new().with_budget(long()))
        .map_err(bad)?;
    println!(
        "  the plan uncancelled: {:.0} ms, {}",
        ms(s),
        whole.status().as_str()
    );
    let reps = if quick { 2 } else { 5 };
    let mut worst = 0.0f64;
    for delay_ms in [0u64, 10, 25, 50, 75, 100, 150] {
        let mut stops = Vec::new();
        let mut outcomes = std::collections::BTreeSet::new();
        for _ in 0..reps {
            let flag = CancelFlag::new();
            let request = PlanRequest::new().with_budget(long().with_cancel(flag.clone()));
            let (result, raised, ended) = std::thread::scope(|scope| {
                let running = scope.spawn(|| {
                    let r = prepared.plan(&request);
                    (r, Instant::now())
                });
                std::thread::sleep(std::time::Duration::from_millis(delay_ms));
                let raised = Instant::now();
                flag.cancel();
                let (r, ended) = running.join().expect("the plan's thread");
                (r, raised, ended)
            });
            let outcome = match &result {
                Err(PlanningError::Stopped { phase, .. }) => format!("stopped while {phase}"),
                Ok(p) if ended <= raised => {
                    format!("ended before the flag ({})", p.status().as_str())
                }
                Ok(p) => format!("{} (cut in the search)", p.status().as_str()),
                Err(e) => return Err(bad(e)),
            };
            outcomes.insert(outcome);
            if ended > raised {
                stops.push(ended.duration_since(raised).as_secs_f64() * 1e3);
            }
        }
        let longest = stops.iter().copied().fold(0.0, f64::max);
        worst = worst.max(longest);
        println!(
            "  flag after {delay_ms:>3} ms: stopped {} ms later (longest {longest:.1} ms), {}",
            if stops.is_empty() {
                "-".to_string()
            } else {
                format!("{:.1}", median(&mut stops))
            },
            outcomes.into_iter().collect::<Vec<_>>().join("; ")
        );
    }
    println!("  longest stop: {worst:.1} ms (target < 100 ms)");
    Ok(())
}

/// 3-D plans over the `city` preset's cellular network at the size of its coverage target:
/// 2 km x 2 km at a = 10 m, 4 layers (about 62,000 nodes), 2 speeds, 30 s per plan; the gap of
/// each answer to its proven bound (target: proven or within 1%).
fn bench_flight_city(quick: bool) -> Result<()> {
    println!(
        "\n## 3-D flights over `city` (2 km x 2 km, a = 10 m, layers 30-120 m, speeds 10 and 15 m/s, 30 s per plan)"
    );
    let mut raw = RawScenario::preset(Preset::City, 0, 7);
    raw.uav.altitudes_m = Some(vec![30.0, 60.0, 90.0, 120.0]);
    raw.uav.speeds_m_per_s = Some(vec![10.0, 15.0]);
    let s = Instant::now();
    let prepared = Prepared::new(raw.validate().map_err(bad)?);
    let cov_ms = ms(s);
    let mut instance = prepared.instance(&PlanRequest::new()).map_err(bad)?;
    println!(
        "  {} nodes, {} moves; loss maps of the 4 layers {cov_ms:.0} ms",
        instance.nodes.len(),
        instance.moves.len()
    );
    let deltas: &[f64] = if quick {
        &[0.5, 0.9]
    } else {
        &[0.3, 0.5, 0.7, 0.8, 0.9]
    };
    let mut tally = Tally::default();
    let mut worst_gap = 0.0f64;
    for battery in [None, Some(1.2)] {
        for &delta in deltas {
            let report = plan_with_battery(&mut instance, delta, battery, 30_000)?;
            let gap = match (report.planned(), report.lower_bound_s()) {
                (Some(p), Some(lb)) if lb > 0.0 => 100.0 * (p.delay_s / lb - 1.0),
                _ => 0.0,
            };
            worst_gap = worst_gap.max(gap);
            println!(
                "  delta {delta}{}: {}, {:.1} s against a bound of {:.1} s ({gap:.2}%), delivery {:.4}, solve {:.0} ms",
                if battery.is_some() { ", battery 1.2 x least energy" } else { "" },
                report.status(),
                report.planned().map_or(f64::NAN, |p| p.delay_s),
                report.lower_bound_s().unwrap_or(f64::NAN),
                report.planned().map_or(f64::NAN, |p| p.delivery_ratio),
                report.stats().solve_ms
            );
            tally.add(&report, format!("delta {delta}"));
        }
    }
    println!(
        "{}; worst gap to the bound {worst_gap:.2}% (target: proven or within 1% in 30 s)",
        tally.summary()
    );
    Ok(())
}

/// The 3-D demo's scenario (`city` at a = 25 m with its no-fly zone, seed of `trackplan demo`)
/// with 3 layers (30, 60, 90 m) x 3 speeds (8, 10, 15 m/s) at delta 0.9, with the demo's 60 Wh
/// battery and without one; 60 s per plan.
fn bench_flight_demo() -> Result<()> {
    println!(
        "\n## 3-D demo (city, a = 25 m, no-fly zone), 3 layers (30, 60, 90 m) x 3 speeds (8, 10, 15 m/s), delta 0.9, 60 s per plan"
    );
    let mut raw = trackplan::scenario::city_3d_demo(super::demo::DEMO_SEED);
    raw.uav.altitudes_m = Some(vec![30.0, 60.0, 90.0]);
    raw.uav.speeds_m_per_s = Some(vec![8.0, 10.0, 15.0]);
    for battery in [true, false] {
        let mut raw = raw.clone();
        if !battery {
            raw.uav.battery_wh = None;
        }
        let prepared = Prepared::new(raw.validate().map_err(bad)?);
        let mut instance = prepared.instance(&PlanRequest::new()).map_err(bad)?;
        instance.delta = 0.9;
        let budget = Budget {
            time_ms: Some(60_000),
            ..Budget::default()
        };
        let report = plan(&instance, &budget).map_err(bad)?;
        println!(
            "  {}: {}, {:.2} s against a bound of {:.2} s, solve {:.0} ms ({} nodes)",
            if battery {
                "battery 60 Wh"
            } else {
                "no battery"
            },
            report.status(),
            report.planned().map_or(f64::NAN, |p| p.delay_s),
            report.lower_bound_s().unwrap_or(f64::NAN),
            report.stats().solve_ms,
            instance.nodes.len()
        );
    }
    Ok(())
}

/// A synthetic 30 m elevation model in UTM zone 32 north around 45.5 N, 7.25 E: rolling hills of
/// 40 m and 80 m over 300 m, 4 km x 4 km.
fn synthetic_dem() -> Result<Vec<u8>> {
    use trackplan::geo::{
        utm_forward, write_geotiff, GeoTransform, RasterBand, RasterCrs, RasterImage,
    };
    let (e0, n0) = utm_forward(45.5, 7.25, 32, true);
    let (w, h) = (140, 140);
    let (x0, y0) = (
        (e0 / 30.0).floor() * 30.0 - 1000.0,
        (n0 / 30.0).floor() * 30.0 + 3000.0,
    );
    let mut values = Vec::with_capacity(w * h);
    for r in 0..h {
        for c in 0..w {
            let (x, y) = (c as f64 * 30.0, r as f64 * 30.0);
            values.push(
                (300.0
                    + 40.0 * (x / 400.0).sin() * (y / 530.0).cos()
                    + 80.0 * (-((x - 2000.0) / 300.0).powi(2)).exp()) as f32,
            );
        }
    }
    write_geotiff(&RasterImage {
        width: w,
        height: h,
        transform: GeoTransform {
            x0,
            y0,
            dx: 30.0,
            dy: 30.0,
        },
        crs: RasterCrs::Utm {
            zone: 32,
            north: true,
        },
        nodata: -9999.0,
        bands: vec![RasterBand {
            description: "elevation".into(),
            metadata: vec![],
            values,
        }],
    })
    .map_err(bad)
}

/// `n` seeded rectangular footprints (10-40 m sides, 6-45 m high) over a `w` x `h` m area, as a
/// GeoJSON text in the area's metres.
fn synthetic_buildings(n: usize, w: f64, h: f64, seed: u64) -> String {
    let mut rng = trackplan::radio::SplitMix64::new(seed);
    let features: Vec<String> = (0..n)
        .map(|k| {
            let (x, y) = (w * rng.uniform(), h * rng.uniform());
            let (a, b) = (10.0 + 30.0 * rng.uniform(), 10.0 + 30.0 * rng.uniform());
            let height = 6.0 + 39.0 * rng.uniform();
            format!(
                r#"{{"type":"Feature","id":{k},"properties":{{"height_m":{height:.1}}},"geometry":{{"type":"Polygon","coordinates":[[[{x:.2},{y:.2}],[{:.2},{y:.2}],[{:.2},{:.2}],[{x:.2},{:.2}],[{x:.2},{y:.2}]]]}}}}"#,
                x + a,
                x + a,
                y + b,
                y + b
            )
        })
        .collect();
    format!(
        r#"{{"type":"FeatureCollection","features":[{}]}}"#,
        features.join(",")
    )
}

fn bench_terrain(quick: bool) -> Result<()> {
    use rayon::prelude::*;
    use trackplan::obstruction::{LinkScratch, Obstacles};
    println!("\n## obstruction over terrain and buildings (preset city at a = 10 m, 4 altitudes, 19 sites, a 30 m model, 500 seeded footprints)");
    let mut raw = RawScenario::preset(Preset::City, 0, 7);
    raw.area.au_radius_m = 10.0;
    let sc = raw.validate().map_err(bad)?;
    let plane = trackplan::geo::LocalTangentPlane::new(45.5, 7.25, 0.0).map_err(bad)?;
    let dem = synthetic_dem()?;
    let (w, h) = (sc.area().width_m, sc.area().height_m);
    let footprints = synthetic_buildings(500, w, h, 7);
    let grid = sc.area().grid();
    let altitudes = [30.0, 60.0, 90.0, 120.0];
    let reps = if quick { 1 } else { 3 };
    let terrain = trackplan::terrain::Terrain::from_geotiff(
        "synthetic.tif",
        &dem,
        plane,
        w,
        h,
        sc.terrain_extent(200.0),
    )
    .map_err(bad)?;
    let buildings = trackplan::buildings::Buildings::from_geojson(
        "synthetic.geojson",
        footprints.as_bytes(),
        trackplan::geo::BuildingCrs::Local,
        None,
    )
    .map_err(bad)?;
    let total = grid.len() * altitudes.len() * sc.stations().len();
    let ids: Vec<_> = grid.ids().collect();
    for (name, map) in [
        (
            "terrain",
            Obstacles {
                terrain: Some(&terrain),
                buildings: None,
            },
        ),
        (
            "terrain + 500 buildings",
            Obstacles {
                terrain: Some(&terrain),
                buildings: Some(&buildings),
            },
        ),
    ] {
        let (mut wall, mut cpu) = (Vec::new(), Vec::new());
        let mut blocked = 0;
        for _ in 0..reps {
            let (s, c) = (Instant::now(), cpu_s().unwrap_or(f64::NAN));
            let stations: Vec<[f64; 3]> = sc
                .stations()
                .iter()
                .map(|st| {
                    map.above_ground(st.x_m, st.y_m, st.height_m)
                        .unwrap_or([st.x_m, st.y_m, 0.0])
                })
                .collect();
            blocked = ids
                .par_iter()
                .map_init(LinkScratch::default, |scratch, &id| {
                    let c = grid.centre(id);
                    let g = map.ground_m(c.x_m, c.y_m).unwrap_or(0.0);
                    let mut n = 0usize;
                    for z in altitudes {
                        for st in &stations {
                            let link = map.link(*st, [c.x_m, c.y_m, g + z], 0.125, scratch);
                            n += usize::from(link.blocked);
                            std::hint::black_box(link.obstruction_db);
                        }
                    }
                    n
                })
                .sum::<usize>();
            wall.push(ms(s));
            cpu.push((cpu_s().unwrap_or(f64::NAN) - c) * 1e3);
        }
        println!(
            "{name}: {} AUs x 4 altitudes x {} sites = {total} links ({blocked} blocked): profiles and Deygout loss in {:.0} ms wall, {:.0} ms CPU on {} threads (medians of {reps}; target: < 5 s on 2 cores with 500 buildings)",
            grid.len(),
            sc.stations().len(),
            median(&mut wall),
            median(&mut cpu),
            rayon::current_num_threads()
        );
    }
    Ok(())
}

fn bench_calibrate(quick: bool) -> Result<()> {
    use trackplan::calibrate::{
        calibrate, parse_log, synthesize, CalibrateOptions, LogFormat, SynthSpec,
    };
    println!("\n## calibration (preset city, synthetic log: 3,000 positions x serving + 3 neighbours, offset 6 dB, scale 1)");
    let sc = trackplan::scenario::Scenario::preset(Preset::City, 0, 7).map_err(bad)?;
    let reps = if quick { 1 } else { 3 };
    let (mut parse_ms, mut fit_ms, mut cv_ms) = (Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    for seed in 0..reps {
        let spec = SynthSpec {
            positions: 3000,
            neighbours: 3,
            offset_db: 6.0,
            shadowing_scale: 1.0,
            altitude_m: (30.0, 120.0),
            seed: seed as u64 + 1,
        };
        let text = synthesize(&sc, &spec, None).map_err(bad)?;
        let s = Instant::now();
        let log = parse_log(&sc, &text, LogFormat::Csv, None, None).map_err(bad)?;
        parse_ms.push(ms(s));
        let bare = CalibrateOptions {
            folds: 0,
            ..CalibrateOptions::default()
        };
        let s = Instant::now();
        std::hint::black_box(calibrate(&sc, &log, &bare).map_err(bad)?);
        fit_ms.push(ms(s));
        let s = Instant::now();
        let cal = calibrate(&sc, &log, &CalibrateOptions::default()).map_err(bad)?;
        cv_ms.push(ms(s));
        last = Some(cal.report);
    }
    let r = last.expect("at least one run");
    println!(
        "parse median {:.0} ms; fit median {:.0} ms (target < 2000 ms), with the 5-fold cross-validation {:.0} ms; \
         {reps} logs, all cores; last fit: offset {:.2} ± {:.2} dB, sigma {:.2} ± {:.2} dB, {} Newton iterations",
        median(&mut parse_ms),
        median(&mut fit_ms),
        median(&mut cv_ms),
        r.offset_db,
        r.offset_se_db,
        r.sigma_db,
        r.sigma_se_db,
        r.iterations
    );
    Ok(())
}
