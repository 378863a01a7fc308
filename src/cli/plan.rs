//! `trackplan plan`: the fastest path that meets delta, beside the shortest path, with its files
//! (plan JSON, map, profile, mission) and a summary.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Args, ValueEnum};

use trackplan::budgets::default_plan_budget;
use trackplan::formats::{self, PlanFileOptions};
use trackplan::maps::{self as map_input, count};
use trackplan::pipeline::{self, PlanRequest, Prepared};
use trackplan::plan::{PathReport, Plan};
use trackplan::planner::{Budget, Instance};
use trackplan::scenario::DEFAULT_SEED;
use trackplan::simulate::{simulate_plan, SimulationReport};

use super::files::{bad, extension, read_text};
use super::input::{
    check_delta, inputs_of, load_within_memory, plane_of, BudgetArgs, MapValue, ScenarioInput,
};
use super::limits::{self, Deadline, Work};
use super::maps;
use super::output::{self, check_paths, Outputs};

#[derive(Args, Debug)]
pub struct PlanArgs {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// Plan on a planning instance (JSON, from `trackplan export --instance`) instead of a scenario.
    #[arg(long, conflicts_with_all = ["scenario", "preset"])]
    pub instance: Option<PathBuf>,
    /// Required delivery ratio, in (0, 1] (overrides the scenario's).
    #[arg(long, allow_hyphen_values = true)]
    pub delta: Option<f64>,
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// Write the plan as JSON.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the map with both paths: .png or .svg.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// What the map shows.
    #[arg(long, value_enum, default_value = "sinr")]
    pub map_value: MapValue,
    /// Draw the profile along the planned path (altitude, loss, battery against distance): .png or .svg.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Write the planned path as a mission: .plan (QGroundControl), .waypoints (Mission Planner),
    /// .kml or .geojson.
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// Geographic origin (the area's south-west corner) for --export, if the scenario has none.
    #[arg(long, value_name = "LAT,LON", allow_hyphen_values = true)]
    pub origin: Option<String>,
    /// Autopilot of the mission file (`.plan` firmwareType).
    #[arg(long, value_enum, default_value = "px4")]
    pub firmware: FirmwareArg,
    /// Airframe of the mission file (`.plan` vehicleType; take-off and landing commands).
    #[arg(long, value_enum, default_value = "multirotor")]
    pub vehicle: VehicleArg,
    /// How the mission ends: land at D, or return to launch.
    #[arg(long, value_enum, default_value = "land")]
    pub end: EndArg,
    /// Glide slope of a fixed-wing landing approach, degrees in (0, 45] (PX4's FW_LND_ANG)
    /// [default: the scenario's uav.landing_slope_deg, 5 unless it says].
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub landing_slope: Option<f64>,
    /// Fly the planned path N times and compare the simulated delivery ratio with the analytic one.
    #[arg(long, value_name = "N")]
    pub simulate: Option<u64>,
    /// Seed of the simulation [default: the scenario's seed].
    #[arg(long)]
    pub sim_seed: Option<u64>,
    /// Leave stats.solve_ms out of the JSON (null), so that the file is reproducible byte for byte.
    #[arg(long)]
    pub no_timing: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FirmwareArg {
    /// PX4 (MAV_AUTOPILOT 12).
    Px4,
    /// ArduPilot (MAV_AUTOPILOT 3).
    Ardupilot,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum VehicleArg {
    /// A multirotor (MAV_TYPE 2).
    Multirotor,
    /// A fixed wing (MAV_TYPE 1).
    FixedWing,
    /// A VTOL quad-plane (MAV_TYPE 22).
    Vtol,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EndArg {
    /// Land at D.
    Land,
    /// Return to launch (O) and land there.
    Rtl,
}

impl PlanArgs {
    /// The scenario's mission options with the flags over them.
    fn mission_options(
        &self,
        scenario: &trackplan::scenario::Scenario,
    ) -> trackplan::geo::MissionOptions {
        use trackplan::geo::{Firmware, MissionEnd, MissionOptions, Vehicle};
        let base = trackplan::missions::mission_options(scenario);
        MissionOptions {
            firmware: match self.firmware {
                FirmwareArg::Px4 => Firmware::Px4,
                FirmwareArg::Ardupilot => Firmware::ArduPilot,
            },
            vehicle: match self.vehicle {
                VehicleArg::Multirotor => Vehicle::Multirotor,
                VehicleArg::FixedWing => Vehicle::FixedWing,
                VehicleArg::Vtol => Vehicle::Vtol,
            },
            end: match self.end {
                EndArg::Land => MissionEnd::Land,
                EndArg::Rtl => MissionEnd::ReturnToLaunch,
            },
            landing_slope_deg: self.landing_slope.unwrap_or(base.landing_slope_deg),
            ..base
        }
    }
}

/// What `plan` plans on.
enum Source {
    Scenario(Box<Prepared>),
    Instance(Box<Instance>),
}

fn load_instance(path: &Path) -> Result<Instance> {
    trackplan::instance_file::parse(&read_text(path)?)
        .map_err(|e| bad(format!("{}: {e}", path.display())))
}

/// Most simulated position messages of one `plan --simulate` (flights times messages per flight):
/// about 10 s of work on one core.
pub const MAX_SIMULATED_MESSAGES: f64 = 1.0e9;

/// Estimated memory of planning on an instance file of `bytes` bytes: the text, the parsed
/// instance (no larger than its text) and the planner's graph and tables (about as large again).
fn instance_file_estimate(bytes: u64) -> limits::Estimate {
    // An instance file holds about INSTANCE_TEXT_PER_AU bytes per node.
    let nodes = bytes / limits::INSTANCE_TEXT_PER_AU + 1;
    let mut est = limits::estimate(
        nodes,
        Work {
            plan: true,
            ..Work::default()
        },
    );
    est.parts
        .push(("instance text and parsed instance", bytes * 2));
    est
}

pub fn run(a: &PlanArgs, max_memory: Option<u64>) -> Result<()> {
    let job = PlanJob::new(a)?;
    let (source, plan) = job.load_and_plan(max_memory)?;
    let simulation = job.simulate(&source, &plan)?;
    job.write(&source, &plan, simulation.as_ref())
}

/// `plan`'s flags, checked once before any input is read: the formats are known, the values in
/// range, the outputs clear of the inputs, and the budget's clock started.
struct PlanJob<'a> {
    args: &'a PlanArgs,
    budget: Budget,
    /// Every phase counts against the time budget, reading and the loss map included.
    deadline: Deadline,
    delta: Option<f64>,
    map_format: Option<trackplan::render::Format>,
    export_format: Option<trackplan::geo::MissionFormat>,
}

impl<'a> PlanJob<'a> {
    fn new(a: &'a PlanArgs) -> Result<PlanJob<'a>> {
        let budget = a.budget.budget_or(default_plan_budget());
        // Every phase counts against the time budget, reading and the loss map included.
        let deadline = Deadline::new(budget.time_ms);
        let map_format = a.map.as_deref().map(maps::format_of).transpose()?;
        let export_format = a
            .export
            .as_deref()
            .map(|p| trackplan::geo::MissionFormat::from_path(p).map_err(bad))
            .transpose()?;
        if a.out
            .as_deref()
            .is_some_and(|p| extension(p) != "json" && !output::is_stream(p))
        {
            return Err(bad("--out: the plan is written as JSON; use a .json file"));
        }
        if a.export.is_some() && a.instance.is_some() {
            return Err(bad(
                "--export needs a scenario (for the altitude and the origin), not --instance",
            ));
        }
        if let Some(slope) = a.landing_slope.filter(|s| !(*s > 0.0 && *s <= 45.0)) {
            return Err(bad(format!(
                "--landing-slope: landing_slope_deg {slope} must be in (0, 45] degrees"
            )));
        }
        if let Some(n) = a
            .simulate
            .filter(|&n| n == 0 || n > trackplan::simulate::MAX_FLIGHTS)
        {
            return Err(bad(format!(
                "--simulate: give 1 to {} flights, got {n}",
                trackplan::simulate::MAX_FLIGHTS
            )));
        }
        if a.origin.is_some() && a.export.is_none() {
            return Err(bad("--origin is only used with --export"));
        }
        if let Some(d) = a.delta {
            check_delta(d)?;
        }
        let mut outputs: Vec<(&str, &Path)> = Vec::new();
        outputs.extend(a.out.iter().map(|p| ("--out", p.as_path())));
        outputs.extend(a.map.iter().map(|p| ("--map", p.as_path())));
        outputs.extend(a.profile.iter().map(|p| ("--profile", p.as_path())));
        outputs.extend(a.export.iter().map(|p| ("--export", p.as_path())));
        check_paths(
            &outputs,
            &inputs_of(&a.input, a.instance.as_deref().map(|p| ("--instance", p))),
        )?;
        let delta = a.delta.map(check_delta).transpose()?;
        Ok(PlanJob {
            args: a,
            budget,
            deadline,
            delta,
            map_format,
            export_format,
        })
    }

    /// Reads the scenario (and computes its loss maps) or the instance file, and plans.
    fn load_and_plan(&self, max_memory: Option<u64>) -> Result<(Source, Plan)> {
        let (a, delta, deadline, budget) = (self.args, self.delta, &self.deadline, &self.budget);
        Ok(match &a.instance {
            Some(path) => {
                if let Ok(m) = std::fs::metadata(path) {
                    limits::check_memory("plan", &instance_file_estimate(m.len()), max_memory)?;
                }
                let mut instance = load_instance(path)?;
                if let Some(d) = delta {
                    instance.delta = d;
                }
                if instance.o == instance.d {
                    return Err(bad(format!(
                        "the origin and the destination are the same node ({}): there is nothing to plan",
                        instance.o
                    )));
                }
                let solver_budget = Budget {
                    time_ms: deadline.remaining_ms(),
                    ..budget.clone()
                };
                let plan = pipeline::plan_instance(&instance, &solver_budget)
                    .map_err(|e| plan_error(deadline, e))?;
                (Source::Instance(Box::new(instance)), plan)
            }
            None => {
                let svg = self.map_format == Some(maps::SVG);
                let work = Work {
                    coverage: true,
                    instance: true,
                    plan: true,
                    text_bytes_per_au: if svg { limits::SVG_TEXT_PER_AU } else { 0 },
                };
                let sc = load_within_memory(&a.input, "plan", work, max_memory)?;
                let prepared = match deadline.at() {
                    Some(at) => Prepared::new_until(sc, at)
                        .ok_or_else(|| deadline.ran_out("computing the loss map"))?,
                    None => Prepared::new(sc),
                };
                if deadline.passed() {
                    return Err(deadline.ran_out("computing the loss map"));
                }
                let mut request = PlanRequest::new().with_budget(Budget {
                    time_ms: deadline.remaining_ms(),
                    ..budget.clone()
                });
                if let Some(d) = delta {
                    request = request.with_delta(d).map_err(bad)?;
                }
                let plan = prepared
                    .plan(&request)
                    .map_err(|e| plan_error(deadline, e))?;
                (Source::Scenario(Box::new(prepared)), plan)
            }
        })
    }

    /// The Monte Carlo check of `--simulate`, if asked for and there is a path.
    fn simulate(&self, source: &Source, plan: &Plan) -> Result<Option<SimulationReport>> {
        let a = self.args;
        Ok(match (a.simulate, plan.planned()) {
            (Some(flights), Some(planned)) => {
                // An instance file records no message period: one message a second is assumed.
                let period_s = match &source {
                    Source::Scenario(p) => p.scenario().uav().message_period_s,
                    Source::Instance(_) => 1.0,
                };
                let seed = a.sim_seed.or(plan.seed()).unwrap_or(DEFAULT_SEED);
                let per_flight = planned.delay_s / period_s + 1.0;
                if flights as f64 * per_flight > MAX_SIMULATED_MESSAGES {
                    return Err(bad(format!(
                        "--simulate {flights}: {flights} flights of about {per_flight:.0} position messages each \
                         are more than the {MAX_SIMULATED_MESSAGES:.0e} simulated messages allowed; give at most {} flights",
                        ((MAX_SIMULATED_MESSAGES / per_flight).floor() as u64).max(1)
                    )));
                }
                simulate_plan(planned, period_s, flights, seed)
            }
            _ => None,
        })
    }

    /// Writes the files (all or none), then prints the summary.
    fn write(
        &self,
        source: &Source,
        plan: &Plan,
        simulation: Option<&SimulationReport>,
    ) -> Result<()> {
        let (a, export_format, map_format) = (self.args, self.export_format, self.map_format);
        let mut outputs = Outputs::default();
        let mut legs = None;
        let mut notes = Vec::new();
        if let (Some(path), Some(format)) = (&a.export, export_format) {
            let Source::Scenario(p) = &source else {
                return Err(bad(
                    "--export needs a scenario (for the altitude and the origin), not --instance",
                ));
            };
            let plane = plane_of(a.origin.as_deref(), p.scenario(), "--export")?;
            let Some(planned) = plan.planned().filter(|p| !p.path.is_empty()) else {
                return Err(bad("--export: there is no planned path to export"));
            };
            let name = format!("trackplan {} delta {}", p.scenario().name(), plan.delta());
            let file = trackplan::missions::mission_file(
                p,
                planned,
                &plane,
                format,
                a.mission_options(p.scenario()),
                name,
            )
            .map_err(|e| bad(format!("--export: {e}")))?;
            legs = Some(file.legs);
            notes = file.notes;
            if a.origin.is_some() {
                notes.push(format!(
                    "home at {} m above mean sea level: --origin gives no ground altitude ([geo] ground_alt_m does)",
                    plane.origin_alt_m()
                ));
            }
            outputs.add(path, file.text.into_bytes());
        }
        if let Some(path) = &a.out {
            let options = PlanFileOptions {
                timing: !a.no_timing,
                scenario: match &source {
                    Source::Scenario(p) => Some(p.scenario().name()),
                    Source::Instance(_) => None,
                },
                simulation,
                legs: legs.as_ref(),
            };
            outputs.add(path, formats::plan_file_json(plan, &options).into_bytes());
        }
        if let Some(path) = &a.profile {
            let format = maps::format_of(path)?;
            let Source::Scenario(p) = &source else {
                return Err(bad("--profile needs a scenario, not --instance"));
            };
            let Some(profile) = map_input::profile(p, plan) else {
                return Err(bad("--profile: there is no planned path to draw"));
            };
            outputs.add(
                path,
                trackplan::render::render_profile(&profile, format, 900, 560)?,
            );
        }
        if let (Some(path), Some(format)) = (&a.map, map_format) {
            let map = match &source {
                Source::Scenario(p) => map_input::coverage_map(p, a.map_value.into(), Some(plan)),
                Source::Instance(instance) => map_input::instance_map(instance, Some(plan)),
            };
            outputs.add(path, maps::render(&map, format)?);
        }
        outputs.write()?;
        print_plan_summary(plan, a.simulate.is_some(), simulation);
        if let Some(l) = &legs {
            eprintln!(
                "  mission: {} waypoints, {} legs ({:.1} to {:.1} m, acceptance radius {:.1} m); flown {:.1} m, {:.1} s, delivery {:.4} (planned {:.1} m, {:.1} s, {:.4})",
                l.flown.waypoints,
                l.flown.legs,
                l.flown.shortest_leg_m,
                l.flown.longest_leg_m,
                l.acceptance_radius_m,
                l.flown.length_m,
                l.flown.time_s,
                l.flown.delivery_ratio,
                l.planned.length_m,
                l.planned.time_s,
                l.planned.delivery_ratio
            );
        }
        for n in &notes {
            eprintln!("  mission: {n}");
        }
        Ok(())
    }
}

fn print_plan_summary(plan: &Plan, simulated: bool, simulation: Option<&SimulationReport>) {
    let line = |name: &str, p: &PathReport| {
        eprintln!(
            "  {name:<9} {:>5} hops {:>9.1} m {:>8.1} s  delivery {:.4}",
            p.hops, p.length_m, p.delay_s, p.delivery_ratio
        );
        if let Some(f) = p.flight {
            eprintln!(
                "  {:<9} energy {:.1} kJ{}, longest gap {:.1} s",
                "",
                f.energy_j / 1000.0,
                f.battery_left_wh
                    .map(|wh| format!(", battery left {wh:.1} Wh"))
                    .unwrap_or_default(),
                f.longest_gap_s
            );
        }
    };
    eprintln!(
        "status: {}{} (delta = {})",
        plan.status(),
        plan.reason().map(|r| format!(": {r}")).unwrap_or_default(),
        plan.delta()
    );
    if plan.status() == trackplan::plan::PlanStatus::Budget && plan.planned().is_some() {
        eprintln!(
            "  {}; the most delivering of the least-time paths is not proven",
            if plan.least_time_proven() {
                "the planned path's time is proven least"
            } else {
                "the planned path's time is not proven least"
            }
        );
    }
    if let Some(s) = plan.shortest() {
        line("shortest", s);
    }
    if let Some(p) = plan.planned() {
        line("planned", p);
    }
    if plan.is_flight() {
        if let Some(lb) = plan.lower_bound_s() {
            eprintln!("  lower bound: {lb:.1} s");
        }
    } else if let Some(lb) = plan.lower_bound_hops() {
        eprintln!("  lower bound: {lb} hops");
    }
    if simulated && simulation.is_none() && plan.planned().is_some_and(|p| p.hops == 0) {
        eprintln!("  simulation: the path has no move, so no message to simulate");
    }
    if let Some(sim) = simulation {
        eprintln!(
            "  simulated delivery {:.4} (95% interval {:.4} to {:.4}) over {} flights, seed {}",
            sim.delivery_ratio, sim.ci95.0, sim.ci95.1, sim.flights, sim.seed
        );
    }
    let stats = plan.stats();
    eprintln!(
        "  solved in {:.1} ms ({}, {})",
        stats.solve_ms,
        count(stats.labels as usize, "label"),
        count(stats.iterations as usize, "iteration")
    );
}

/// A planning error as `plan` reports it: a pass before the search stopped by the time budget is
/// a resource limit (exit 3), the rest bad input.
fn plan_error(deadline: &Deadline, e: trackplan::plan::PlanningError) -> anyhow::Error {
    match e {
        trackplan::plan::PlanningError::Stopped { phase, .. } => deadline.ran_out(phase),
        e => bad(e),
    }
}
