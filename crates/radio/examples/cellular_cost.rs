//! Measures the cost of the cellular building blocks (prints timings; not a test).
//! `cargo run --release -p trackplan-radio --example cellular_cost`

use std::hint::black_box;
use std::time::Instant;
use trackplan_radio::*;

fn main() {
    let ch = AerialChannel::new(AerialScenario::UmaAv, 2e9, RangePolicy::Clamp).unwrap();
    let n = 2_000_000;
    let t = Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        let d = 10.0 + (i % 3990) as f64;
        let h = [1.5, 30.0, 60.0, 120.0][i % 4];
        acc += ch.large_scale(d, 25.0, h).unwrap().mean_gain_linear();
    }
    let ls = t.elapsed().as_secs_f64() / n as f64;
    black_box(acc);

    let s = Sector::new(30.0, 10.0, 0.0, 1, 0.5).unwrap();
    let t = Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        let x = (i % 2000) as f64 - 1000.0;
        acc += s.gain_dbi_towards([x, 300.0, 75.0]).0;
    }
    let gain = t.elapsed().as_secs_f64() / n as f64;
    black_box(acc);

    let table = cqi_amc_table(10e6).unwrap();
    let breaks = lte_breakpoints_db(&table);
    let m = 20_000;
    let t = Instant::now();
    let mut acc = 0.0;
    for i in 0..m {
        let mu = -10.0 + (i % 40) as f64;
        acc += expect_normal_piecewise(mu, 4.0, &breaks, |x| {
            evaluate_lte_link(Db(x), &table).p_loss
        });
    }
    let el = t.elapsed().as_secs_f64() / m as f64;
    black_box(acc);

    println!("large_scale + mean_gain: {:.0} ns/call", ls * 1e9);
    println!("sector gain:             {:.0} ns/call", gain * 1e9);
    println!(
        "LTE expected loss (one state, piecewise, 30 breaks): {:.1} us/call",
        el * 1e6
    );
}
