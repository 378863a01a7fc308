//! The server's state: the current scenario, its loss map, the last plan, and
//! every change to them (a new scenario, a station added, moved or removed, a new O, D or delta).
//!
//! Every change goes through the scenario's own validation ([`RawScenario::validate`]), so a request
//! is refused with the message the CLI gives for the same value in a scenario file.

use std::sync::{Arc, Mutex, RwLock};

use trackplan::coverage::AuCoverage;
use trackplan::hex::PointM;
use trackplan::pipeline::{PlanRequest, Prepared};
use trackplan::plan::Plan;
use trackplan::scenario::{to_toml, RawScenario, RawStation, Scenario};

/// Most AUs a scenario may have in the server: the page draws every AU and the coverage answer lists
/// them all (about 60 bytes each). The CLI's own limit (50 million) is for batch work.
pub const MAX_SERVE_AUS: usize = 1_000_000;

/// A request refused for its content: the message names the field, as the CLI's does.
#[derive(Debug, Clone, PartialEq)]
pub struct Refused(pub String);

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Everything derived from one scenario, replaced as a whole when the stations or the radio change.
#[derive(Debug)]
pub struct Loaded {
    /// Counts the loss maps the server has computed: the page refetches the map when it changes.
    pub version: u64,
    /// The scenario in its resolved raw form (stations as a list): the base of every edit.
    pub raw: RawScenario,
    /// The validated scenario, with the current O, D and delta.
    pub scenario: Scenario,
    /// The grid and the loss maps (its O and D are those of the scenario as loaded: planning uses
    /// [`Loaded::request`], which takes them from `scenario`).
    pub prepared: Arc<Prepared>,
    /// The last plan answered, with the scenario it was planned on.
    pub last_plan: Option<Arc<PlannedScenario>>,
}

/// A plan and the scenario it was planned on (for the downloads).
#[derive(Debug)]
pub struct PlannedScenario {
    /// The plan.
    pub plan: Plan,
    /// The scenario, with the O, D and delta of the plan.
    pub scenario: Scenario,
}

impl Loaded {
    /// Validates a raw scenario (with `what` before the message, as the CLI names its input) and
    /// computes its loss map. `version` is the new map's number.
    pub fn new(raw: RawScenario, what: Option<&str>, version: u64) -> Result<Loaded, Refused> {
        let refuse = |e: &dyn std::fmt::Display| match what {
            Some(what) => Refused(format!("{what}: {e}")),
            None => Refused(e.to_string()),
        };
        let scenario = raw.validate().map_err(|e| refuse(&e))?;
        check_size(&scenario).map_err(|e| refuse(&e))?;
        // The resolved form: a random layout becomes the list it draws, so stations can be edited.
        let raw = RawScenario::from_toml(&to_toml(&scenario)).map_err(|e| refuse(&e))?;
        let prepared = Prepared::new(scenario.clone());
        Ok(Loaded {
            version,
            raw,
            scenario,
            prepared: Arc::new(prepared),
            last_plan: None,
        })
    }

    /// The plan request for the scenario's current O, D and delta (validated already), so that
    /// [`Prepared::plan`] makes the plan `trackplan plan` makes of [`to_toml`]'s file.
    pub fn request(&self) -> Result<PlanRequest, Refused> {
        let mission = self.scenario.mission();
        PlanRequest::new()
            .with_origin_m(mission.origin_m)
            .with_destination_m(mission.destination_m)
            .with_delta(mission.delta)
            .map_err(|e| Refused(e.to_string()))
    }

    /// The scenario with another O, D or delta (each `None` keeps the current one), validated as a
    /// scenario file's `[mission]` is. The loss map does not change.
    pub fn with_mission(
        &self,
        origin_m: Option<[f64; 2]>,
        destination_m: Option<[f64; 2]>,
        delta: Option<f64>,
    ) -> Result<(RawScenario, Scenario), Refused> {
        let mut raw = self.raw.clone();
        if let Some(o) = origin_m {
            raw.mission.origin_m = Some(o);
            raw.mission.origin_latlon = None;
        }
        if let Some(d) = destination_m {
            raw.mission.destination_m = Some(d);
            raw.mission.destination_latlon = None;
        }
        if let Some(delta) = delta {
            raw.mission.delta = delta;
        }
        let scenario = raw.clone().validate().map_err(|e| Refused(e.to_string()))?;
        Ok((raw, scenario))
    }
}

/// Refuses a scenario whose grid has more than [`MAX_SERVE_AUS`] AUs (estimated from the areas, before
/// any grid is built).
pub fn check_size(scenario: &Scenario) -> Result<(), String> {
    let area = scenario.area();
    let hexagon_m2 = 1.5 * 3f64.sqrt() * area.au_radius_m * area.au_radius_m;
    let estimate = area.width_m * area.height_m / hexagon_m2;
    if estimate > MAX_SERVE_AUS as f64 * 1.05 {
        return Err(format!(
            "area: about {estimate:.0} AUs, more than the {MAX_SERVE_AUS} the server draws; use a larger area.au_radius_m or the CLI"
        ));
    }
    Ok(())
}

/// A change to the stations.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(tag = "action", rename_all = "lowercase", deny_unknown_fields)]
pub enum StationEdit {
    /// A new station at a point, with the scenario's default height and gain.
    Add {
        /// Metres east.
        x_m: f64,
        /// Metres north.
        y_m: f64,
    },
    /// Station `index` to a new point (its height, gain, power and label kept).
    Move {
        /// Index in the scenario's list.
        index: usize,
        /// Metres east.
        x_m: f64,
        /// Metres north.
        y_m: f64,
    },
    /// Station `index` removed.
    Remove {
        /// Index in the scenario's list.
        index: usize,
    },
}

/// Applies a station edit to a resolved raw scenario.
pub fn apply_station_edit(raw: &mut RawScenario, edit: &StationEdit) -> Result<(), Refused> {
    let list = &mut raw.stations.list;
    let n = list.len();
    let check = |index: usize| {
        if index < n {
            Ok(index)
        } else {
            Err(Refused(format!(
                "index: no station {index}; the scenario has {} (0 to {})",
                trackplan::maps::count(n, "station"),
                n.saturating_sub(1)
            )))
        }
    };
    match *edit {
        StationEdit::Add { x_m, y_m } => list.push(RawStation {
            x_m: Some(x_m),
            y_m: Some(y_m),
            ..RawStation::default()
        }),
        StationEdit::Move { index, x_m, y_m } => {
            let s = &mut list[check(index)?];
            s.x_m = Some(x_m);
            s.y_m = Some(y_m);
            s.lat_deg = None;
            s.lon_deg = None;
        }
        StationEdit::Remove { index } => {
            list.remove(check(index)?);
        }
    }
    raw.stations.random = None;
    Ok(())
}

/// The link budget of one AU, as the loss map has it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AuReadout {
    /// The AU's figures, as a row of `trackplan coverage`.
    #[serde(flatten)]
    pub cell: AuCoverage,
    /// The serving station.
    pub serving: ServingStation,
    /// The MCS's name in the AMC table (`None`: no link).
    pub mcs_name: Option<String>,
    /// Its PHY data rate, Mb/s.
    pub mcs_rate_mbps: Option<f64>,
    /// The altitude of the layer read, m.
    pub altitude_m: f64,
    /// For a cellular scenario: `trackplan probe`'s link budget at the point and altitude
    /// (serving sector, SINR, loss; the WiFi fields above do not apply).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probe: Option<trackplan::probe::Probe>,
}

/// The station that serves an AU.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ServingStation {
    /// Index in the scenario's list.
    pub index: usize,
    /// Its label, if any.
    pub label: Option<String>,
    /// Metres east.
    pub x_m: f64,
    /// Metres north.
    pub y_m: f64,
    /// Antenna height, m.
    pub height_m: f64,
    /// Ground distance from the AU's centre, m.
    pub distance_m: f64,
}

/// The read-out of the AU that contains a point: what the loss map has for it (serving station,
/// received power, SINR, MCS, BER, frame success, loss) on altitude layer `layer`. Refused outside
/// the area or for a layer the scenario does not have.
pub fn au_readout(
    prepared: &Prepared,
    x_m: f64,
    y_m: f64,
    layer: usize,
) -> Result<AuReadout, Refused> {
    let area = prepared.scenario().area();
    // A range holds no NaN or infinity.
    if !((0.0..=area.width_m).contains(&x_m) && (0.0..=area.height_m).contains(&y_m)) {
        return Err(Refused(format!(
            "x_m, y_m: ({x_m}, {y_m}) is outside the area [0, {}] x [0, {}] m",
            area.width_m, area.height_m
        )));
    }
    let id = prepared
        .grid()
        .au_containing(PointM::new(x_m, y_m))
        .ok_or_else(|| Refused("the grid has no AU".into()))?;
    let n = prepared.layers().count();
    let (altitude_m, map) = prepared.layers().nth(layer).ok_or_else(|| {
        Refused(format!(
            "layer: no layer {layer}; the scenario has {} (0 to {})",
            trackplan::maps::count(n, "layer"),
            n.saturating_sub(1)
        ))
    })?;
    let cell = map.cell(id).clone();
    let sc = prepared.scenario();
    let probe = sc
        .is_cellular()
        .then(|| trackplan::probe::probe(sc, PointM::new(x_m, y_m), Some(altitude_m)));
    let st = &sc.stations()[cell.serving_bs];
    let mcs = cell
        .mcs
        .and_then(|k| sc.radio_of_station(cell.serving_bs).amc.get(k));
    Ok(AuReadout {
        serving: ServingStation {
            index: cell.serving_bs,
            label: st.label.clone(),
            x_m: st.x_m,
            y_m: st.y_m,
            height_m: st.height_m,
            distance_m: ((st.x_m - cell.x_m).powi(2) + (st.y_m - cell.y_m).powi(2)).sqrt(),
        },
        mcs_name: mcs.map(|m| m.name.clone()),
        mcs_rate_mbps: mcs.map(|m| m.rate_mbps),
        altitude_m,
        probe,
        cell,
    })
}

/// The server's state: the loaded scenario, the plan counter, and a lock that orders the changes that
/// recompute the loss map.
#[derive(Debug)]
pub struct AppState {
    /// The loaded scenario.
    pub loaded: RwLock<Arc<Loaded>>,
    /// The plans: one at a time, the newest request winning (an older request's plan is stopped
    /// and its result discarded).
    pub plans: Arc<super::plans::PlanSlot>,
    /// Held while a new loss map is computed, so that two edits do not race.
    pub edits: Mutex<()>,
    /// Base map tile URL template given on the command line, if any.
    pub tiles: Option<String>,
}

impl AppState {
    /// The state serving `loaded`.
    pub fn new(loaded: Loaded, tiles: Option<String>) -> AppState {
        AppState {
            loaded: RwLock::new(Arc::new(loaded)),
            plans: Arc::default(),
            edits: Mutex::new(()),
            tiles,
        }
    }

    /// The loaded scenario now.
    pub fn current(&self) -> Arc<Loaded> {
        self.loaded
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Replaces the scenario (a new file or preset): computes its loss map; the last plan is dropped.
    /// Blocks: call from a blocking thread.
    pub fn load(&self, raw: RawScenario, what: Option<&str>) -> Result<Arc<Loaded>, Refused> {
        let _edit = self.edits.lock().unwrap_or_else(|e| e.into_inner());
        let version = self.current().version + 1;
        let loaded = Arc::new(Loaded::new(raw, what, version)?);
        *self.loaded.write().unwrap_or_else(|e| e.into_inner()) = loaded.clone();
        Ok(loaded)
    }

    /// Applies a station edit: validates the scenario, computes the new loss map; the last plan is
    /// dropped. O, D and delta set meanwhile by a plan request are kept. Blocks: call from a blocking
    /// thread.
    pub fn edit_stations(&self, edit: &StationEdit) -> Result<Arc<Loaded>, Refused> {
        let _edit = self.edits.lock().unwrap_or_else(|e| e.into_inner());
        let base = self.current();
        let mut raw = base.raw.clone();
        apply_station_edit(&mut raw, edit)?;
        // The messages of a scenario file: `stations.list[25]: ...`.
        let mut loaded = Loaded::new(raw, None, base.version + 1)?;
        let mut slot = self.loaded.write().unwrap_or_else(|e| e.into_inner());
        // A plan request may have moved O or D while the map was computed: keep its mission (valid,
        // since the area did not change).
        let mut raw = loaded.raw.clone();
        raw.mission = slot.raw.mission.clone();
        if let Ok(scenario) = raw.clone().validate() {
            loaded.raw = raw;
            loaded.scenario = scenario;
        }
        let loaded = Arc::new(loaded);
        *slot = loaded.clone();
        Ok(loaded)
    }

    /// Sets O, D and delta (validated as a scenario's `[mission]`); returns the new state.
    pub fn set_mission(
        &self,
        origin_m: Option<[f64; 2]>,
        destination_m: Option<[f64; 2]>,
        delta: Option<f64>,
    ) -> Result<Arc<Loaded>, Refused> {
        let mut slot = self.loaded.write().unwrap_or_else(|e| e.into_inner());
        let (raw, scenario) = slot.with_mission(origin_m, destination_m, delta)?;
        let next = Arc::new(Loaded {
            version: slot.version,
            raw,
            scenario,
            prepared: slot.prepared.clone(),
            last_plan: slot.last_plan.clone(),
        });
        *slot = next.clone();
        Ok(next)
    }

    /// Records a plan made on map `version`; refused when the map changed meanwhile.
    pub fn record_plan(&self, version: u64, planned: PlannedScenario) -> Result<(), Refused> {
        let mut slot = self.loaded.write().unwrap_or_else(|e| e.into_inner());
        if slot.version != version {
            return Err(Refused(
                "the stations or the scenario changed while planning; plan again".into(),
            ));
        }
        let mut next = Loaded {
            version: slot.version,
            raw: slot.raw.clone(),
            scenario: slot.scenario.clone(),
            prepared: slot.prepared.clone(),
            last_plan: None,
        };
        next.last_plan = Some(Arc::new(planned));
        *slot = Arc::new(next);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trackplan::pipeline::Prepared;
    use trackplan::planner::Budget;
    use trackplan::scenario::Preset;

    fn demo() -> Loaded {
        Loaded::new(
            RawScenario::preset(Preset::Demo, 5, 7),
            Some("preset demo"),
            1,
        )
        .unwrap()
    }

    #[test]
    fn the_instance_is_the_one_the_cli_builds_from_the_written_file() {
        let loaded = demo();
        let (raw, scenario) = loaded
            .with_mission(Some([30.0, 40.0]), Some([200.0, 180.0]), Some(0.8))
            .unwrap();
        let moved = Loaded {
            raw,
            scenario,
            ..demo()
        };
        let budget = Budget {
            time_ms: None,
            max_labels: Some(1_000_000),
            ..Budget::default()
        };
        let ours = moved
            .prepared
            .plan(&moved.request().unwrap().with_budget(budget.clone()))
            .unwrap();
        // What `trackplan plan` does with the file `trackplan scenario` would write.
        let file = Prepared::new(Scenario::from_toml(&to_toml(&moved.scenario)).unwrap());
        let cli = file
            .plan(&trackplan::pipeline::PlanRequest::new().with_budget(budget))
            .unwrap();
        assert_eq!(ours.delta(), 0.8);
        // Byte for byte as `trackplan plan --out --no-timing` (the solve time is the machine's).
        let file = |p: &Plan| {
            trackplan::formats::plan_file_json(
                p,
                &trackplan::formats::PlanFileOptions {
                    timing: false,
                    scenario: None,
                    simulation: None,
                    legs: None,
                },
            )
        };
        assert_eq!(file(&ours), file(&cli));
    }

    #[test]
    fn mission_values_are_refused_with_the_scenario_file_messages() {
        let loaded = demo();
        let err = loaded.with_mission(None, None, Some(1.5)).unwrap_err();
        assert_eq!(err.0, "mission.delta: must be in (0, 1], got 1.5");
        let err = loaded
            .with_mission(Some([-5.0, 0.0]), None, None)
            .unwrap_err();
        assert!(err.0.starts_with("mission.origin_m (O)"), "{err}");
    }

    #[test]
    fn station_edits_add_move_and_remove_and_name_a_bad_index() {
        let mut raw = demo().raw;
        assert_eq!(raw.stations.list.len(), 5);
        apply_station_edit(&mut raw, &StationEdit::Add { x_m: 1.0, y_m: 2.0 }).unwrap();
        assert_eq!(raw.stations.list.len(), 6);
        assert_eq!(raw.stations.list[5].x_m, Some(1.0));
        apply_station_edit(
            &mut raw,
            &StationEdit::Move {
                index: 0,
                x_m: 9.0,
                y_m: 8.0,
            },
        )
        .unwrap();
        assert_eq!(raw.stations.list[0].y_m, Some(8.0));
        apply_station_edit(&mut raw, &StationEdit::Remove { index: 5 }).unwrap();
        assert_eq!(raw.stations.list.len(), 5);
        let err = apply_station_edit(&mut raw, &StationEdit::Remove { index: 5 }).unwrap_err();
        assert_eq!(
            err.0,
            "index: no station 5; the scenario has 5 stations (0 to 4)"
        );
        // Outside the area: the scenario's own message.
        let err = Loaded::new(
            {
                let mut r = raw.clone();
                apply_station_edit(
                    &mut r,
                    &StationEdit::Add {
                        x_m: 900.0,
                        y_m: 1.0,
                    },
                )
                .unwrap();
                r
            },
            None,
            2,
        )
        .unwrap_err();
        assert!(err.0.contains("stations.list[5]"), "{err}");
    }

    #[test]
    fn the_readout_is_the_coverage_row_of_the_au_under_the_point() {
        let loaded = demo();
        let r = au_readout(&loaded.prepared, 125.0, 125.0, 0).unwrap();
        let id = loaded
            .prepared
            .grid()
            .au_containing(PointM::new(125.0, 125.0))
            .unwrap();
        assert_eq!(&r.cell, loaded.prepared.coverage().cell(id));
        assert_eq!(r.serving.index, r.cell.serving_bs);
        assert_eq!(r.mcs_name.is_some(), r.cell.mcs.is_some());
        let err = au_readout(&loaded.prepared, 251.0, 3.0, 0).unwrap_err();
        assert!(err.0.starts_with("x_m, y_m: (251, 3) is outside"), "{err}");
    }

    #[test]
    fn oversized_areas_are_refused_before_any_grid_is_built() {
        let mut raw = RawScenario::preset(Preset::Paper, 5, 7);
        raw.area.width_m = 20_000.0;
        raw.area.height_m = 20_000.0;
        let err = Loaded::new(raw, Some("scenario"), 1).unwrap_err();
        assert!(err.0.starts_with("scenario: area: about"), "{err}");
    }
}
