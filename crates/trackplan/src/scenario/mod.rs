//! Scenarios: what is flown where, over which stations, with which radio.
//!
//! A scenario arrives as TOML ([`RawScenario`], serde-facing, unknown fields rejected), or from a
//! built-in [`Preset`]. [`RawScenario::validate`] turns it into a [`Scenario`], whose every value is
//! finite and in range; the rest of the crate trusts a `Scenario` and checks nothing again.
//!
//! - `raw`: the file's schema and its defaults;
//! - `validate`: every check, once, section by section;
//! - `preset`: the built-in scenarios;
//! - `write`: [`to_toml`], a complete commented file that reads back to the same scenario.
//!
//! Defaults where the paper is silent (`docs/model.md`): station height 8 m, speed 10 m/s, one
//! position message a second, the 802.11n MCS0-7 table, the `crossover` propagation rule.

mod buildings;
mod cellular;
mod flight;
mod network;
mod preset;
mod raw;
mod strict;
mod terrain;
mod validate;
mod write;

use trackplan_hex::PointM;
use trackplan_radio::{wavelength_m, Db, Dbm, LinkParams, Mcs, Propagation, PropagationRule};

pub use buildings::{BuildingsModel, BuildingsSpec, RawBuildings};
pub use cellular::{Cellular, PropagationModel, RawSectors, PROPAGATION_NAMES};
pub use flight::{
    default_mass_kg, AltitudeReference, Flight, RawAirspace, RawZone, MIN_HEIGHT_AGL_M,
};
pub use network::{network_seed, Network, RawNetwork, MAX_NETWORKS};
pub use preset::{city_3d_demo, city_two_operators, Preset, UnknownPreset, DEFAULT_STATION_COUNT};
pub use raw::{
    RawArea, RawGeo, RawMission, RawRadio, RawRandomLayout, RawScenario, RawStation, RawStations,
    RawUav, DEFAULT_SEED,
};
pub use terrain::{RawTerrain, TerrainModel, TerrainSpec};
pub use validate::{check_delta, random_positions, GROUND_ALT_RANGE_M};
pub use write::to_toml;

/// Margin of the elevation model's obstruction surface around the area and the stations, m.
pub const MAP_MARGIN_M: f64 = 200.0;

/// Why a map the scenario names could not be attached ([`Scenario::attach_maps`]).
#[derive(Debug, thiserror::Error)]
#[error("{field}: {message}")]
pub struct MapError {
    /// `terrain.dem` or `buildings.file`.
    pub field: &'static str,
    /// What is wrong (naming the file).
    pub message: String,
}

/// Why a scenario was refused. The message names the field.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML did not parse or has an unknown or mistyped field (the message gives the line).
    #[error("{0}")]
    Toml(String),
    /// A field has a value out of range.
    #[error("{field}: {message}")]
    Field {
        /// The field, as written in the file (`mission.delta`, `stations.list[3].x_m`).
        field: String,
        /// What is wrong with it, with the allowed range.
        message: String,
    },
    /// Positions were given in latitude and longitude, but the conversion failed.
    #[error("{field}: {message}")]
    Geo {
        /// The field, as written in the file.
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

impl RawScenario {
    /// The raw form of a preset as a user asks for it: `bs` random stations (default
    /// [`DEFAULT_STATION_COUNT`]) drawn from `seed` (default [`DEFAULT_SEED`]). A station count for
    /// a preset with a fixed layout (`city`) is refused, naming `bs`.
    pub fn preset_with(
        preset: Preset,
        bs: Option<usize>,
        seed: Option<u64>,
    ) -> Result<RawScenario, ScenarioError> {
        if bs.is_some() && !preset.has_random_layout() {
            return Err(field_error(
                "bs",
                format!("the {preset} preset has a fixed layout of stations"),
            ));
        }
        Ok(RawScenario::preset(
            preset,
            bs.unwrap_or(DEFAULT_STATION_COUNT),
            seed.unwrap_or(DEFAULT_SEED),
        ))
    }
}

pub(crate) fn field_error(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Field {
        field: field.into(),
        message: message.into(),
    }
}

/// The area and its AU size.
#[derive(Clone, Debug, PartialEq)]
pub struct Area {
    /// Width `X` of the area (west to east), m.
    pub width_m: f64,
    /// Height `Y` of the area (south to north), m.
    pub height_m: f64,
    /// Circumradius (= side) `a` of the hexagonal AUs, m.
    pub au_radius_m: f64,
    /// Which hexagons are the AUs.
    pub au_set: trackplan_hex::AuSet,
}

impl Area {
    /// The grid of AUs of the area.
    pub fn grid(&self) -> trackplan_hex::HexGrid {
        trackplan_hex::HexGrid::with_set(self.width_m, self.height_m, self.au_radius_m, self.au_set)
    }
}

/// The drone.
#[derive(Clone, Debug, PartialEq)]
pub struct Uav {
    /// Flight altitude above ground (the transmit antenna height `Ht`), m.
    pub altitude_m: f64,
    /// Transmit power `P_t`.
    pub tx_power: Dbm,
    /// Antenna gain `G_e`, dBi.
    pub antenna_gain: Db,
    /// Ground speed `S`, m/s.
    pub speed_m_per_s: f64,
    /// One position message every `T` seconds.
    pub message_period_s: f64,
    /// Message (MPDU) size `D`, bytes.
    pub message_bytes: u64,
    /// Steepest glide slope of a fixed-wing landing approach, degrees (PX4's `FW_LND_ANG`): the
    /// mission files' approach keeps to it.
    pub landing_slope_deg: f64,
}

/// Radio parameters shared by every station.
#[derive(Clone, Debug, PartialEq)]
pub struct Radio {
    /// Carrier frequency, Hz.
    pub frequency_hz: f64,
    /// Noise plus interference at the station, constant over the area (paper eq. 9).
    pub noise_plus_interference: Dbm,
    /// Which propagation model applies at which distance.
    pub propagation: PropagationRule,
    /// System loss `L` of the free-space and two-ray models.
    pub system_loss: Db,
    /// Bandwidth, symbol rate, frame size and decoder of the link.
    pub link: LinkParams,
    /// The AMC table, lowest threshold first (the paper's models).
    pub amc: Vec<Mcs>,
    /// Whether the AMC table is the built-in one (for printing).
    pub amc_is_default: bool,
    /// The cellular model, when `propagation` names a 3GPP aerial scenario.
    pub cellular: Option<Cellular>,
}

impl Radio {
    /// The propagation model the scenario names.
    pub fn model(&self) -> PropagationModel {
        match &self.cellular {
            Some(c) => PropagationModel::Aerial(c.channel.scenario),
            None => PropagationModel::Paper(self.propagation),
        }
    }

    /// The paper's propagation model these parameters give (unused by a cellular scenario).
    pub fn propagation_model(&self) -> Propagation {
        Propagation {
            rule: self.propagation,
            wavelength_m: wavelength_m(self.frequency_hz),
            system_loss: self.system_loss.to_linear(),
        }
    }
}

/// A base station, in metres on the area's plane.
#[derive(Clone, Debug, PartialEq)]
pub struct Station {
    /// Metres east of the area's south-west corner.
    pub x_m: f64,
    /// Metres north of the area's south-west corner.
    pub y_m: f64,
    /// Antenna height `Hr` above ground, m.
    pub height_m: f64,
    /// Receive antenna gain `G_r`, dBi.
    pub antenna_gain: Db,
    /// Transmit power of the link with this station; `None`: the UAV's.
    pub power: Option<Dbm>,
    /// A name from the station file, if any.
    pub label: Option<String>,
    /// The station's sectors (cellular models); empty with the paper's models, whose stations
    /// have one omnidirectional antenna.
    pub sectors: Vec<trackplan_radio::Sector>,
}

/// Where the stations came from (for printing and records).
#[derive(Clone, Debug, PartialEq)]
pub enum StationSource {
    /// `count` stations drawn uniformly over the area from `seed`.
    Random {
        /// Number of stations.
        count: usize,
        /// Seed of the layout.
        seed: u64,
    },
    /// An explicit list (written in the scenario or read from a station file).
    List,
}

/// The geographic origin of the area's (0, 0) corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoOrigin {
    /// WGS84 latitude of the area's south-west corner, degrees.
    pub lat_deg: f64,
    /// WGS84 longitude of the area's south-west corner, degrees.
    pub lon_deg: f64,
    /// Ground altitude at the origin, m.
    pub ground_alt_m: f64,
}

/// The flight asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    /// O, on the area's plane.
    pub origin_m: PointM,
    /// D, on the area's plane.
    pub destination_m: PointM,
    /// Required expected ratio of delivered position messages, in (0, 1].
    pub delta: f64,
}

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
///
/// Only [`RawScenario::validate`] builds one, so every value is finite and in range; the fields are
/// read through accessors and cannot be changed but through methods that check them again.
pub struct Scenario {
    pub(crate) name: String,
    pub(crate) seed: u64,
    pub(crate) area: Area,
    pub(crate) uav: Uav,
    pub(crate) radio: Radio,
    /// Default height (m) and gain of the stations, as written back by [`to_toml`].
    pub(crate) station_defaults: (f64, Db),
    pub(crate) stations: Vec<Station>,
    pub(crate) station_source: StationSource,
    pub(crate) mission: Mission,
    pub(crate) geo: Option<GeoOrigin>,
    pub(crate) flight: Flight,
    /// `[terrain]`, if given.
    pub(crate) terrain: Option<TerrainSpec>,
    /// The elevation model, once the caller has read it ([`Scenario::with_terrain`]).
    pub(crate) terrain_model: Option<TerrainModel>,
    /// `[buildings]`, if given.
    pub(crate) buildings: Option<BuildingsSpec>,
    /// The buildings, once the caller has read them ([`Scenario::with_buildings`]).
    pub(crate) buildings_model: Option<BuildingsModel>,
    /// What decides the 3GPP models' LoS state (`[radio] los_source`, its default resolved).
    pub(crate) los_source: crate::obstruction::LosSource,
    /// Whether `los_source` was written in the file (so that it is written back).
    pub(crate) los_source_given: bool,
    /// `[[networks]]`, if given (then `radio` is the first network's and `stations` every
    /// network's); empty for a scenario of one network.
    pub(crate) networks: Vec<Network>,
}

impl Scenario {
    /// Parses and validates a scenario file.
    pub fn from_toml(text: &str) -> Result<Scenario, ScenarioError> {
        RawScenario::from_toml(text)?.validate()
    }

    /// A built-in preset with `count` stations drawn from `seed`.
    pub fn preset(preset: Preset, count: usize, seed: u64) -> Result<Scenario, ScenarioError> {
        RawScenario::preset(preset, count, seed).validate()
    }

    /// The same scenario with another threshold.
    pub fn with_delta(mut self, delta: f64) -> Result<Scenario, ScenarioError> {
        check_delta("mission.delta", delta)?;
        self.mission.delta = delta;
        Ok(self)
    }

    /// The same scenario with the drone at `altitude_m` (checked as `uav.altitude_m` is, and
    /// against the cellular model's validity range).
    pub fn with_altitude(mut self, altitude_m: f64) -> Result<Scenario, ScenarioError> {
        self.uav.altitude_m = validate::check_altitude("--altitude", altitude_m)?;
        if altitude_m > self.flight.max_altitude_m {
            return Err(field_error(
                "--altitude",
                format!(
                    "{altitude_m} m is above airspace.max_altitude_m = {} m",
                    self.flight.max_altitude_m
                ),
            ));
        }
        if self.flight.altitudes_m.len() == 1 {
            self.flight.altitudes_m = vec![altitude_m];
        }
        for radio in std::iter::once(&self.radio).chain(self.networks.iter().map(|n| &n.radio)) {
            if let Some(c) = &radio.cellular {
                let h_bs = c.channel.scenario.nominal_station_height_m();
                cellular::check_height(c, "--altitude", h_bs, altitude_m)?;
            }
        }
        Ok(self)
    }

    /// The geographic frame of the area, if the scenario has an origin.
    pub fn plane(&self) -> Option<trackplan_geo::LocalTangentPlane> {
        let g = self.geo?;
        trackplan_geo::LocalTangentPlane::new(g.lat_deg, g.lon_deg, g.ground_alt_m).ok()
    }

    /// The scenario's name (recorded in outputs).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The seed recorded in every output.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The area and its AU size.
    pub fn area(&self) -> &Area {
        &self.area
    }

    /// The drone.
    pub fn uav(&self) -> &Uav {
        &self.uav
    }

    /// The radio parameters shared by every station (with several networks: the first
    /// network's; see [`Scenario::networks`] and [`Scenario::radio_of_station`]).
    pub fn radio(&self) -> &Radio {
        &self.radio
    }

    /// The base stations (with several networks: every network's, in network order).
    pub fn stations(&self) -> &[Station] {
        &self.stations
    }

    /// Where the stations came from.
    pub fn station_source(&self) -> &StationSource {
        &self.station_source
    }

    /// The flight asked for.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// The geographic origin, if any.
    pub fn geo(&self) -> Option<GeoOrigin> {
        self.geo
    }

    /// `[terrain]`: the elevation model's file, if the scenario names one.
    pub fn terrain_spec(&self) -> Option<&TerrainSpec> {
        self.terrain.as_ref()
    }

    /// The elevation model, if attached.
    pub fn terrain(&self) -> Option<&crate::terrain::Terrain> {
        self.terrain_model.as_ref().map(|t| t.0.as_ref())
    }

    /// Attaches the elevation model that `[terrain]` names (read by the caller); checks that it
    /// has data under O and D.
    pub fn with_terrain(
        mut self,
        terrain: crate::terrain::Terrain,
    ) -> Result<Scenario, crate::terrain::TerrainError> {
        terrain.check_endpoints(self.mission.origin_m, self.mission.destination_m)?;
        self.terrain_model = Some(TerrainModel(std::sync::Arc::new(terrain)));
        Ok(self)
    }

    /// The rectangle the elevation model must serve: the area and every station, with `margin_m`
    /// around.
    pub fn terrain_extent(&self, margin_m: f64) -> crate::terrain::Extent {
        let mut e = crate::terrain::Extent {
            x_min_m: 0.0,
            y_min_m: 0.0,
            x_max_m: self.area.width_m,
            y_max_m: self.area.height_m,
        };
        for s in &self.stations {
            e.x_min_m = e.x_min_m.min(s.x_m);
            e.y_min_m = e.y_min_m.min(s.y_m);
            e.x_max_m = e.x_max_m.max(s.x_m);
            e.y_max_m = e.y_max_m.max(s.y_m);
        }
        crate::terrain::Extent {
            x_min_m: e.x_min_m - margin_m,
            y_min_m: e.y_min_m - margin_m,
            x_max_m: e.x_max_m + margin_m,
            y_max_m: e.y_max_m + margin_m,
        }
    }

    /// `[buildings]`: the footprints' file and frame, if the scenario names them.
    pub fn buildings_spec(&self) -> Option<&BuildingsSpec> {
        self.buildings.as_ref()
    }

    /// The buildings, if attached.
    pub fn buildings(&self) -> Option<&crate::buildings::Buildings> {
        self.buildings_model.as_ref().map(|b| b.0.as_ref())
    }

    /// Attaches the buildings that `[buildings]` names (read by the caller); checks that O and
    /// D are outside every footprint, and makes each footprint a no-fly volume from the ground
    /// to its roof ([`Flight::buildings`]).
    pub fn with_buildings(
        mut self,
        buildings: crate::buildings::Buildings,
    ) -> Result<Scenario, crate::buildings::BuildingsError> {
        buildings.check_endpoints(self.mission.origin_m, self.mission.destination_m)?;
        self.flight.buildings = buildings.zones();
        self.buildings_model = Some(BuildingsModel(std::sync::Arc::new(buildings)));
        Ok(self)
    }

    /// What decides the LoS state of the 3GPP models (`[radio] los_source`).
    pub fn los_source(&self) -> crate::obstruction::LosSource {
        self.los_source
    }

    /// The map of obstacles (terrain, buildings) once attached, when `los_source` is `"map"`:
    /// what the radio maps are computed over. `None`: the flat, statistical model.
    pub fn obstacles(&self) -> Option<crate::obstruction::Obstacles<'_>> {
        if self.los_source != crate::obstruction::LosSource::Map {
            return None;
        }
        let (terrain, buildings) = (self.terrain(), self.buildings());
        (terrain.is_some() || buildings.is_some())
            .then_some(crate::obstruction::Obstacles { terrain, buildings })
    }

    /// Reads and attaches every map the scenario names (`[terrain] dem`, `[buildings] file`):
    /// `read` is given the file name as written and returns the name to show in messages and
    /// the bytes (the caller resolves the name, e.g. beside the scenario file, and does the I/O).
    /// The one way front ends attach maps, so that the CLI and Python compute the same maps.
    pub fn attach_maps(
        mut self,
        mut read: impl FnMut(&str) -> Result<(String, Vec<u8>), String>,
    ) -> Result<Scenario, MapError> {
        let err = |field: &'static str| move |message: String| MapError { field, message };
        if let (Some(spec), Some(plane)) = (self.terrain.clone(), self.plane()) {
            let (shown, bytes) = read(&spec.dem).map_err(err("terrain.dem"))?;
            let terrain = crate::terrain::Terrain::from_geotiff(
                &shown,
                &bytes,
                plane,
                self.area.width_m,
                self.area.height_m,
                self.terrain_extent(MAP_MARGIN_M),
            )
            .map_err(|e| err("terrain.dem")(e.to_string()))?;
            self = self
                .with_terrain(terrain)
                .map_err(|e| err("terrain.dem")(e.to_string()))?;
        }
        if let Some(spec) = self.buildings.clone() {
            let (shown, bytes) = read(&spec.file).map_err(err("buildings.file"))?;
            let plane = self.plane();
            let buildings =
                crate::buildings::Buildings::from_geojson(&shown, &bytes, spec.crs, plane.as_ref())
                    .map_err(|e| err("buildings.file")(e.to_string()))?;
            self = self
                .with_buildings(buildings)
                .map_err(|e| err("buildings.file")(e.to_string()))?;
        }
        Ok(self)
    }

    /// Whether the scenario names a map (`[terrain]` or `[buildings]`) that is not attached yet:
    /// a front end that reads no files must refuse such a scenario rather than compute flat maps.
    pub fn missing_maps(&self) -> Option<&'static str> {
        if self.terrain.is_some() && self.terrain_model.is_none() {
            Some("[terrain] dem")
        } else if self.buildings.is_some() && self.buildings_model.is_none() {
            Some("[buildings] file")
        } else {
            None
        }
    }

    /// The flight: altitude layers, speeds, energy, airspace and the gap limit.
    pub fn flight(&self) -> &Flight {
        &self.flight
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_differ_by_the_antenna_gains() {
        let paper = Scenario::preset(Preset::Paper, 25, 7).unwrap();
        let demo = Scenario::preset(Preset::Demo, 25, 7).unwrap();
        assert_eq!(paper.stations.len(), 25);
        assert_eq!(paper.stations, {
            let mut s = demo.stations.clone();
            for st in &mut s {
                st.antenna_gain = Db(10.0);
            }
            s
        });
        assert_eq!(paper.uav.antenna_gain, Db(10.0));
        assert_eq!(demo.uav.antenna_gain, Db(0.0));
        assert_eq!(demo.stations[0].antenna_gain, Db(0.0));
    }

    #[test]
    fn random_layouts_are_reproducible_and_nested() {
        let area = Area {
            width_m: 250.0,
            height_m: 250.0,
            au_radius_m: 5.0,
            au_set: trackplan_hex::AuSet::Centres,
        };
        let a = random_positions(10, 3, &area);
        assert_eq!(a, random_positions(10, 3, &area));
        assert_eq!(&random_positions(20, 3, &area)[..10], &a[..]);
        assert_ne!(a, random_positions(10, 4, &area));
        assert!(a
            .iter()
            .all(|&(x, y)| (0.0..250.0).contains(&x) && (0.0..250.0).contains(&y)));
    }

    #[test]
    fn printed_scenario_reads_back_identically() {
        for preset in [Preset::Paper, Preset::Demo] {
            let s = Scenario::preset(preset, 12, 99).unwrap();
            let text = to_toml(&s);
            let back = Scenario::from_toml(&text).unwrap();
            assert_eq!(back.stations, s.stations);
            assert_eq!(back.radio.amc, s.radio.amc);
            assert_eq!(back.uav, s.uav);
            assert_eq!(back.mission, s.mission);
            assert_eq!(back.seed, s.seed);
        }
    }

    fn minimal(extra: &str) -> String {
        format!("[stations]\nrandom = {{ count = 3 }}\n{extra}")
    }

    #[test]
    fn the_au_set_is_read_defaulted_written_and_set_by_the_presets() {
        use trackplan_hex::AuSet;
        let default = Scenario::from_toml(&minimal("")).unwrap();
        assert_eq!(default.area.au_set, AuSet::Centres);
        let text = format!("[area]\nau_set = \"cover\"\n{}", minimal(""));
        let cover = Scenario::from_toml(&text).unwrap();
        assert_eq!(cover.area.au_set, AuSet::Cover);
        assert_eq!(cover.area.grid().len(), 1003);
        assert_eq!(default.area.grid().len(), 986);
        let text = format!("[area]\nau_set = \"all\"\n{}", minimal(""));
        let err = Scenario::from_toml(&text).unwrap_err().to_string();
        assert!(err.contains("au_set") && err.contains("cover"), "{err}");
        for (s, set) in [
            (
                Scenario::preset(Preset::Paper, 5, 1).unwrap(),
                AuSet::Centres,
            ),
            (
                Scenario::preset(Preset::Demo, 5, 1).unwrap(),
                AuSet::Centres,
            ),
            (Scenario::preset(Preset::City, 0, 1).unwrap(), AuSet::Cover),
            (city_3d_demo(1).validate().unwrap(), AuSet::Cover),
        ] {
            assert_eq!(s.area.au_set, set, "{}", s.name);
            let text = to_toml(&s);
            assert!(text.contains(&format!("au_set = \"{set}\"")), "{}", s.name);
            assert_eq!(Scenario::from_toml(&text).unwrap().area, s.area);
        }
    }

    #[test]
    fn bad_values_name_their_field() {
        let cases = [
            ("[area]\nau_radius_m = 0.0\n", "area.au_radius_m"),
            ("[area]\nau_radius_m = -1.0\n", "area.au_radius_m"),
            ("[mission]\ndelta = 1.5\n", "mission.delta"),
            ("[mission]\ndelta = 0.0\n", "mission.delta"),
            ("[mission]\ndelta = nan\n", "mission.delta"),
            ("[uav]\naltitude_m = nan\n", "uav.altitude_m"),
            ("[uav]\ntx_power_dbm = 1e300\n", "uav.tx_power_dbm"),
            ("[uav]\nmessage_bytes = 100000000000\n", "uav.message_bytes"),
            ("[area]\nwidth_m = 1e300\n", "area.width_m"),
            ("[mission]\norigin_m = [-5.0, 0.0]\n", "mission.origin_m"),
            (
                "[mission]\ndestination_m = [10.0, 900.0]\n",
                "mission.destination_m",
            ),
        ];
        for (extra, field) in cases {
            // Tables after [stations] would nest; put the extra table first.
            let text = format!("{extra}{}", minimal(""));
            let err = Scenario::from_toml(&text).unwrap_err().to_string();
            assert!(err.contains(field), "{extra:?}: {err}");
        }
    }

    #[test]
    fn the_cellular_calibration_is_checked_and_written_back_only_when_set() {
        let city = Scenario::preset(Preset::City, 0, 7).unwrap();
        let text = to_toml(&city);
        assert!(!text.contains("pathloss_offset_db") && !text.contains("shadowing_scale"));
        let c = city.radio().cellular.as_ref().unwrap();
        assert_eq!((c.pathloss_offset(), c.shadowing_scale()), (Db(0.0), 1.0));
        let set = text.replacen(
            "load = 0.5\n",
            "load = 0.5\npathloss_offset_db = -3.5\nshadowing_scale = 1.25\n",
            1,
        );
        let back = Scenario::from_toml(&set).unwrap();
        let c = back.radio().cellular.as_ref().unwrap();
        assert_eq!((c.pathloss_offset(), c.shadowing_scale()), (Db(-3.5), 1.25));
        assert_eq!(Scenario::from_toml(&to_toml(&back)).unwrap(), back);
        for (value, field) in [
            ("pathloss_offset_db = 41.0", "radio.pathloss_offset_db"),
            ("pathloss_offset_db = nan", "radio.pathloss_offset_db"),
            ("shadowing_scale = 0.0", "radio.shadowing_scale"),
            ("shadowing_scale = 5.5", "radio.shadowing_scale"),
            ("shadowing_scale = inf", "radio.shadowing_scale"),
        ] {
            let bad = text.replacen("load = 0.5\n", &format!("load = 0.5\n{value}\n"), 1);
            let err = Scenario::from_toml(&bad).unwrap_err().to_string();
            assert!(err.contains(field), "{value}: {err}");
        }
        // The smooth vertical envelope reads back, and reaches every sector.
        let env = text.replacen(
            "spacing_wavelengths = 0.5\n",
            "spacing_wavelengths = 0.5\nvertical = \"envelope\"\n",
            1,
        );
        let back = Scenario::from_toml(&env).unwrap();
        assert!(back.stations.iter().all(|st| st
            .sectors
            .iter()
            .all(|s| s.vertical == trackplan_radio::VerticalPattern::Envelope)));
        assert_eq!(Scenario::from_toml(&to_toml(&back)).unwrap(), back);
        // The paper's models have no such fields to calibrate.
        let err = Scenario::from_toml(&format!("[radio]\nshadowing_scale = 2.0\n{}", minimal("")))
            .unwrap_err()
            .to_string();
        assert!(err.contains("radio.shadowing_scale"), "{err}");
    }

    #[test]
    fn unknown_fields_and_missing_stations_are_refused() {
        let err = Scenario::from_toml("[area]\nwidth = 3.0\n[stations]\nrandom = { count = 3 }\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("width"), "{err}");
        let err = Scenario::from_toml("[stations]\n").unwrap_err().to_string();
        assert!(err.contains("stations"), "{err}");
        let err = Scenario::from_toml("[stations]\n[[stations.list]]\nx_m = 500.0\ny_m = 1.0\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("stations.list[0]"), "{err}");
    }
}
