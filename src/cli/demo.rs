//! `trackplan demo`: the paper's illustration (Fig. 3-4) and a 3-D flight over the city, into a
//! folder, all files or none.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;

use trackplan::budgets::default_sweep_budget;
use trackplan::formats;
use trackplan::maps as map_input;
use trackplan::pipeline::{PlanRequest, Prepared};
use trackplan::planner::Budget;
use trackplan::scenario::{self, Preset, Scenario};

use super::files::{bad, create_folder};
use super::maps;
use super::output::{write_stdout, Outputs};

#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, default_value = "trackplan-demo")]
    pub out: PathBuf,
}

/// The demo: Fig. 3-4 of the paper on the `demo` preset.
pub const DEMO_STATIONS: usize = 25;
/// The demo's layout seed.
pub const DEMO_SEED: u64 = 11;

pub fn run(a: &DemoArgs) -> Result<()> {
    create_folder(&a.out)?;
    let sc = Scenario::preset(Preset::Demo, DEMO_STATIONS, DEMO_SEED).map_err(bad)?;
    let prepared = Prepared::new(sc);
    let s = prepared.coverage().summary();
    // Every file is staged and written at the end, all or none; the table is printed after.
    let mut files = Outputs::default();
    let mut text = String::new();
    use std::fmt::Write as _;
    files.add(
        &a.out.join("coverage.csv"),
        formats::coverage_csv(prepared.coverage()).into_bytes(),
    );
    let sinr = map_input::coverage_map(&prepared, map_input::MapValue::Sinr, None);
    files.add(&a.out.join("sinr.png"), maps::render(&sinr, maps::PNG)?);
    let scenario_text = scenario::to_toml(prepared.scenario());
    files.add(&a.out.join("scenario.toml"), scenario_text.into_bytes());
    writeln!(text,
        "trackplan demo: preset `demo` (Table 1 with EIRP capped at 20 dBm: 0 dBi antennas), {} stations, seed {}",
        DEMO_STATIONS, DEMO_SEED
    )?;
    writeln!(
        text,
        "{} AUs, {:.1}% with a link, mean loss {:.3}",
        s.aus,
        100.0 * s.linked_share,
        s.mean_p_loss
    )?;
    writeln!(text)?;
    writeln!(
        text,
        "{:>5}  {:<10} {:>5} {:>9} {:>9}   {:>5} {:>9} {:>9}  {:>8}",
        "delta",
        "status",
        "hops",
        "length_m",
        "delivery",
        "hops",
        "length_m",
        "delivery",
        "solve_ms"
    )?;
    writeln!(
        text,
        "{:>5}  {:<10} {:>25}   {:>25}",
        "", "", "planned", "shortest"
    )?;
    for delta in [0.1, 0.9] {
        let request = PlanRequest::new()
            .with_delta(delta)
            .map_err(bad)?
            .with_budget(default_sweep_budget());
        let plan = prepared.plan(&request).map_err(bad)?;
        // Timings vary from run to run; the demo's files must not (the JSON leaves them out).
        let solve_ms = plan.stats().solve_ms;
        let name = format!("plan-{delta}");
        files.add(
            &a.out.join(format!("{name}.json")),
            formats::plan_json(&plan).into_bytes(),
        );
        let map = map_input::coverage_map(&prepared, map_input::MapValue::Sinr, Some(&plan));
        files.add(
            &a.out.join(format!("{name}.png")),
            maps::render(&map, maps::PNG)?,
        );
        files.add(
            &a.out.join(format!("{name}.svg")),
            maps::render(&map, maps::SVG)?,
        );
        let sh = plan.shortest();
        let planned = plan.planned();
        let dash = "-".to_string();
        writeln!(
            text,
            "{:>5}  {:<10} {:>5} {:>9} {:>9}   {:>5} {:>9} {:>9}  {:>8.1}",
            delta,
            plan.status().as_str(),
            planned.map(|p| p.hops.to_string()).unwrap_or(dash.clone()),
            planned
                .map(|p| format!("{:.1}", p.length_m))
                .unwrap_or(dash.clone()),
            planned
                .map(|p| format!("{:.3}", p.delivery_ratio))
                .unwrap_or(dash.clone()),
            sh.map(|p| p.hops.to_string()).unwrap_or(dash.clone()),
            sh.map(|p| format!("{:.1}", p.length_m))
                .unwrap_or(dash.clone()),
            sh.map(|p| format!("{:.3}", p.delivery_ratio))
                .unwrap_or(dash.clone()),
            solve_ms
        )?;
    }
    writeln!(text)?;
    demo_3d(&a.out, &mut files, &mut text)?;
    writeln!(text)?;
    writeln!(text, "files in {}: scenario.toml, coverage.csv, sinr.png, plan-0.1.{{json,png,svg}}, plan-0.9.{{json,png,svg}};", a.out.display())?;
    writeln!(text, "3-D: scenario-3d.toml, coverage-3d.csv, plan-3d-0.8.{{json,png}}, plan-3d-0.9.{{json,png}}, profile-3d-0.9.png, mission-3d-0.9.plan")?;
    files.write()?;
    write_stdout(text.as_bytes())
}

/// Label budget of each 3-D plan of the demo: deterministic, about a second.
const DEMO_3D_LABELS: u64 = 3_000_000;
/// Geographic origin of the 3-D demo's mission file (any city would do).
const DEMO_3D_ORIGIN: (f64, f64) = (48.137, 11.575);
/// Ground altitude there, m above mean sea level (Munich's centre).
const DEMO_3D_GROUND_ALT_M: f64 = 519.0;

/// The demo's 3-D part: the `city` preset with four altitude layers, two speeds, a battery and a
/// no-fly zone.
fn demo_3d(out: &Path, files: &mut Outputs, text: &mut String) -> Result<()> {
    use std::fmt::Write as _;
    let mut raw = scenario::city_3d_demo(DEMO_SEED);
    // The mission's origin and ground altitude, so that scenario-3d.toml re-makes the mission.
    raw.geo = Some(scenario::RawGeo {
        origin_lat_deg: DEMO_3D_ORIGIN.0,
        origin_lon_deg: DEMO_3D_ORIGIN.1,
        ground_alt_m: DEMO_3D_GROUND_ALT_M,
    });
    let sc = raw.validate().map_err(bad)?;
    let prepared = Prepared::new(sc);
    let fl = prepared.scenario().flight();
    writeln!(
        text,
        "3-D: preset `city` (19 LTE sites, UMa-AV, uplink and downlink) at a = 25 m; layers {:?} m, speeds {:?} m/s, a {} Wh battery, no-fly zone `stadium` up to 100 m",
        fl.altitudes_m,
        fl.speeds_m_per_s,
        fl.battery_wh.unwrap_or(0.0)
    )?;
    for (z, map) in prepared.layers() {
        let s = map.summary();
        writeln!(
            text,
            "  at {z:>5.0} m: mean loss {:.3}, SINR {:.1} to {:.1} dB",
            s.mean_p_loss, s.min_sinr_db, s.max_sinr_db
        )?;
    }
    let layers: Vec<(f64, &trackplan::coverage::CoverageMap)> = prepared.layers().collect();
    files.add(
        &out.join("coverage-3d.csv"),
        formats::coverage_csv_layers(&layers).into_bytes(),
    );
    files.add(
        &out.join("scenario-3d.toml"),
        scenario::to_toml(prepared.scenario()).into_bytes(),
    );
    writeln!(
        text,
        "{:>5}  {:<10} {:>6} {:>8} {:>9} {:>9} {:>9} {:>8}   {:>6} {:>9}",
        "delta",
        "status",
        "time_s",
        "bound_s",
        "delivery",
        "energy_kj",
        "gap_s",
        "layers",
        "time_s",
        "delivery"
    )?;
    writeln!(
        text,
        "{:>5}  {:<10} {:>60}   {:>16}",
        "", "", "planned", "shortest"
    )?;
    let budget = Budget {
        time_ms: None,
        max_labels: Some(DEMO_3D_LABELS),
        ..Budget::default()
    };
    for delta in [0.8, 0.9] {
        let request = PlanRequest::new()
            .with_delta(delta)
            .map_err(bad)?
            .with_budget(budget.clone());
        let plan = prepared.plan(&request).map_err(bad)?;
        let name = format!("plan-3d-{delta}");
        files.add(
            &out.join(format!("{name}.json")),
            formats::plan_json(&plan).into_bytes(),
        );
        let map = map_input::coverage_map(&prepared, map_input::MapValue::Sinr, Some(&plan));
        files.add(
            &out.join(format!("{name}.png")),
            maps::render(&map, maps::PNG)?,
        );
        let dash = || "-".to_string();
        let planned = plan.planned();
        let fig = planned.and_then(|p| p.flight);
        let used: Vec<f64> = planned.map_or(Vec::new(), |p| {
            let mut z: Vec<f64> = p
                .path
                .iter()
                .filter_map(|pt| pt.flight.map(|f| f.z_m))
                .filter(|&z| z > 0.0)
                .collect();
            z.sort_by(f64::total_cmp);
            z.dedup();
            z
        });
        writeln!(
            text,
            "{:>5}  {:<10} {:>6} {:>8} {:>9} {:>9} {:>9} {:>8}   {:>6} {:>9}",
            delta,
            plan.status().as_str(),
            planned.map_or(dash(), |p| format!("{:.1}", p.delay_s)),
            plan.lower_bound_s().map_or(dash(), |b| format!("{b:.1}")),
            planned.map_or(dash(), |p| format!("{:.3}", p.delivery_ratio)),
            fig.map_or(dash(), |f| format!("{:.1}", f.energy_j / 1000.0)),
            fig.map_or(dash(), |f| format!("{:.1}", f.longest_gap_s)),
            used.iter()
                .map(|z| format!("{z:.0}"))
                .collect::<Vec<_>>()
                .join("/"),
            plan.shortest()
                .map_or(dash(), |p| format!("{:.1}", p.delay_s)),
            plan.shortest()
                .map_or(dash(), |p| format!("{:.3}", p.delivery_ratio)),
        )?;
        if delta == 0.9 {
            if let Some(profile) = map_input::profile(&prepared, &plan) {
                let png = trackplan::render::render_profile(&profile, maps::PNG, 900, 560)?;
                files.add(&out.join("profile-3d-0.9.png"), png);
            }
            if let Some(planned) = planned {
                let plane = prepared
                    .scenario()
                    .plane()
                    .ok_or_else(|| bad("the 3-D demo scenario has no [geo] table"))?;
                let mission = trackplan::missions::mission_file(
                    &prepared,
                    planned,
                    &plane,
                    trackplan::geo::MissionFormat::QgcPlan,
                    trackplan::missions::mission_options(prepared.scenario()),
                    "trackplan city-3d delta 0.9".to_string(),
                )
                .map_err(bad)?;
                files.add(&out.join("mission-3d-0.9.plan"), mission.text.into_bytes());
            }
        }
    }
    Ok(())
}
