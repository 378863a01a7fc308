//! The scenario file's schema (serde, unknown fields rejected) and its defaults.
//!
//! These types mirror the TOML as written; nothing here is checked. [`RawScenario::validate`]
//! (in `validate.rs`) turns them into a [`Scenario`](super::Scenario).

use serde::{Deserialize, Serialize};
use trackplan_radio::{Decoder, LinkDirection, LinkParams, Mcs, RangePolicy};

use super::cellular::{PropagationModel, RawSectors};
use super::flight::{
    RawAirspace, DEFAULT_BATTERY_RESERVE, DEFAULT_CLIMB_RATE_M_PER_S, DEFAULT_DESCENT_RATE_M_PER_S,
    DEFAULT_GAP_LOSS_THRESHOLD,
};

use super::strict;
use super::ScenarioError;

/// A scenario file as written (TOML). Every field but the stations has a default.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    /// Name recorded in outputs and map titles.
    #[serde(default = "default_name")]
    pub name: String,
    /// Seed recorded in every output; also the seed of a random layout that gives none.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The area and its AU size.
    #[serde(default, deserialize_with = "strict::table")]
    pub area: RawArea,
    /// The drone.
    #[serde(default, deserialize_with = "strict::table")]
    pub uav: RawUav,
    /// The radio shared by every station.
    #[serde(default, deserialize_with = "strict::table")]
    pub radio: RawRadio,
    /// The base stations: a random layout or a list (with `networks`: none here, each network
    /// has its own).
    #[serde(default, deserialize_with = "strict::table")]
    pub stations: RawStations,
    /// O, D and delta.
    #[serde(default, deserialize_with = "strict::table")]
    pub mission: RawMission,
    /// Geographic origin: the area's south-west corner (0, 0). Needed for latitude/longitude positions
    /// and for mission files.
    #[serde(default, deserialize_with = "strict::opt_table")]
    pub geo: Option<RawGeo>,
    /// The maximum altitude and the no-fly zones.
    #[serde(
        default,
        deserialize_with = "strict::table",
        skip_serializing_if = "is_default"
    )]
    pub airspace: RawAirspace,
    /// The elevation model under the area.
    #[serde(
        default,
        deserialize_with = "strict::opt_table",
        skip_serializing_if = "Option::is_none"
    )]
    pub terrain: Option<super::RawTerrain>,
    /// The building footprints over the area.
    #[serde(
        default,
        deserialize_with = "strict::opt_table",
        skip_serializing_if = "Option::is_none"
    )]
    pub buildings: Option<super::RawBuildings>,
    /// Several networks, each with its own name, radio and stations, instead of `radio` and
    /// `stations` (`[[networks]]`).
    #[serde(
        default,
        deserialize_with = "strict::opt_table_vec",
        skip_serializing_if = "Option::is_none"
    )]
    pub networks: Option<Vec<super::RawNetwork>>,
}

fn default_name() -> String {
    "scenario".to_string()
}
fn default_seed() -> u64 {
    DEFAULT_SEED
}

/// `[area]`: the rectangle `[0, width_m] x [0, height_m]` and the AU size.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawArea {
    /// Width `X`, m (default 250).
    pub width_m: f64,
    /// Height `Y`, m (default 250).
    pub height_m: f64,
    /// Circumradius `a` of the hexagonal AUs, m (default 5).
    pub au_radius_m: f64,
    /// Which hexagons are AUs: `centres` (default: those whose centre is in the area, the paper's
    /// rule) or `cover` (every hexagon that overlaps the area). Left out of the serde form when
    /// it is the default, so that the records holding a raw scenario (a sweep's `base`) keep their
    /// bytes; the TOML writer always states it.
    #[serde(skip_serializing_if = "is_default")]
    pub au_set: trackplan_hex::AuSet,
}
impl Default for RawArea {
    fn default() -> Self {
        RawArea {
            width_m: 250.0,
            height_m: 250.0,
            au_radius_m: 5.0,
            au_set: trackplan_hex::AuSet::Centres,
        }
    }
}

/// `[uav]`: the drone and its position messages.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawUav {
    /// Flight altitude above ground, m (default 10).
    pub altitude_m: f64,
    /// Transmit power, dBm (default 20).
    pub tx_power_dbm: f64,
    /// Antenna gain, dBi (default 10).
    pub antenna_gain_dbi: f64,
    /// Ground speed, m/s (default 10).
    pub speed_m_per_s: f64,
    /// One position message every this many seconds (default 1).
    pub message_period_s: f64,
    /// Message (MPDU) size, bytes (default 200).
    pub message_bytes: u64,
    /// What the layers are measured from: `agl` (default, above ground) or `amsl` (above the
    /// datum).
    #[serde(skip_serializing_if = "is_agl")]
    pub altitude_reference: super::AltitudeReference,
    /// Altitude layers above ground, ascending, m (replaces `altitude_m`; several: 3-D flight).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub altitudes_m: Option<Vec<f64>>,
    /// Speeds of horizontal moves, ascending, m/s (replaces `speed_m_per_s`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speeds_m_per_s: Option<Vec<f64>>,
    /// Climb rate of vertical moves, m/s (default 3).
    #[serde(skip_serializing_if = "is_default_climb")]
    pub climb_rate_m_per_s: f64,
    /// Descent rate of vertical moves, m/s (default 2).
    #[serde(skip_serializing_if = "is_default_descent")]
    pub descent_rate_m_per_s: f64,
    /// Mass of the drone without payload, kg (default 2.04: the paper's 20 N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Payload, kg (default 0).
    #[serde(skip_serializing_if = "is_zero")]
    pub payload_kg: f64,
    /// Maximum take-off mass, kg (optional; a payload above it is refused).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_takeoff_mass_kg: Option<f64>,
    /// Battery capacity, Wh (optional: an energy budget).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub battery_wh: Option<f64>,
    /// Share of the battery kept in reserve (default 0.2).
    #[serde(skip_serializing_if = "is_default_reserve")]
    pub battery_reserve: f64,
    /// Steepest glide slope of a fixed-wing landing approach in mission files, degrees in (0, 45]
    /// (default 5, PX4's `FW_LND_ANG` default).
    #[serde(skip_serializing_if = "is_default_landing_slope")]
    pub landing_slope_deg: f64,
}
impl Default for RawUav {
    fn default() -> Self {
        RawUav {
            altitude_m: 10.0,
            tx_power_dbm: 20.0,
            antenna_gain_dbi: 10.0,
            speed_m_per_s: 10.0,
            message_period_s: 1.0,
            message_bytes: 200,
            altitude_reference: super::AltitudeReference::Agl,
            altitudes_m: None,
            speeds_m_per_s: None,
            climb_rate_m_per_s: DEFAULT_CLIMB_RATE_M_PER_S,
            descent_rate_m_per_s: DEFAULT_DESCENT_RATE_M_PER_S,
            mass_kg: None,
            payload_kg: 0.0,
            max_takeoff_mass_kg: None,
            battery_wh: None,
            battery_reserve: DEFAULT_BATTERY_RESERVE,
            landing_slope_deg: trackplan_geo::DEFAULT_LANDING_SLOPE_DEG,
        }
    }
}

/// `[radio]`: the link shared by every station.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawRadio {
    /// Carrier frequency, Hz (default 2.4e9).
    pub frequency_hz: f64,
    /// Noise plus interference at the station, dBm (default -60).
    pub noise_plus_interference_dbm: f64,
    /// Propagation rule: `crossover` (default), `fresnel`, `free-space`, `two-ray`.
    pub propagation: PropagationModel,
    /// System loss of the free-space and two-ray models, dB (default 0).
    pub system_loss_db: f64,
    /// Channel bandwidth `B`, Hz (default 20e6).
    pub bandwidth_hz: f64,
    /// Symbol rate `R`, Hz (default 13e6).
    pub symbol_rate_hz: f64,
    /// Frame-error model: `paper` (eq. 12) or `nist`.
    pub decoder: Decoder,
    /// The AMC table; absent: the 802.11n 20 MHz MCS0-7 table.
    #[serde(deserialize_with = "strict::opt_table_vec")]
    pub amc: Option<Vec<Mcs>>,
    /// Cellular models: which links a message needs, `uplink` (default), `downlink` or `both`.
    #[serde(skip_serializing_if = "is_default")]
    pub link: LinkDirection,
    /// Cellular models: transmit power of every sector, dBm (default 46).
    #[serde(skip_serializing_if = "is_default_sector_power")]
    pub sector_power_dbm: f64,
    /// Cellular models: noise figure of the UAV's receiver, dB (default 9).
    #[serde(skip_serializing_if = "is_default_uav_noise_figure")]
    pub uav_noise_figure_db: f64,
    /// Cellular models: share of time the other sectors transmit, in [0, 1] (default 0.5).
    #[serde(skip_serializing_if = "is_default_load")]
    pub load: f64,
    /// Cellular models: heights or a frequency outside a model's validity range are refused
    /// (`strict`, default) or evaluated at the range's end with a warning (`clamp`).
    #[serde(skip_serializing_if = "is_default")]
    pub range_policy: RangePolicy,
    /// Cellular models: added to every station-to-drone path loss, LoS and NLoS, dB, in [-40, 40]
    /// (default 0): a calibration of the 3GPP medians to a measured network.
    #[serde(skip_serializing_if = "is_zero")]
    pub pathloss_offset_db: f64,
    /// Cellular models: multiplies the shadow-fading sigmas, LoS and NLoS, in (0, 5] (default 1).
    #[serde(skip_serializing_if = "is_default_shadowing_scale")]
    pub shadowing_scale: f64,
    /// Cellular models: correlation of the shadowing of different sites, in [0, 1] (default 0:
    /// independent; 3GPP system simulations use 0.5).
    #[serde(skip_serializing_if = "is_zero")]
    pub shadowing_site_correlation: f64,
    /// Cellular models: a state keeps the server of highest mean power unless another sector is
    /// stronger by more than this margin, dB, in [0, 20] (default 0: the strongest serves).
    #[serde(skip_serializing_if = "is_zero")]
    pub handover_margin_db: f64,
    /// Cellular models: below this SINR the control channel fails and a message is lost, dB, in
    /// [-20, 0] (default -8).
    #[serde(skip_serializing_if = "is_default_q_out")]
    pub q_out_db: f64,
    /// Cellular models: transmissions of a transport block, HARQ with chase combining, 1-8
    /// (default 4).
    #[serde(skip_serializing_if = "is_default_harq")]
    pub harq_max_tx: u32,
    /// Cellular models: resource blocks allocated to a message (default: the whole channel).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resource_blocks: Option<u32>,
    /// Cellular models: large-scale states drawn per AU and altitude, 16-65536 (default 256).
    #[serde(skip_serializing_if = "is_default_state_draws")]
    pub state_draws: u32,
    /// Cellular models: the hexagonal layout (7, 19 or 37 sites) is tiled around itself, so that
    /// every place has interference from all sides (default false).
    #[serde(skip_serializing_if = "is_false")]
    pub wrap_around: bool,
    /// What decides the LoS state of the 3GPP models, and whether the WiFi model adds the
    /// obstruction loss: `"map"` (default with `[terrain]` or `[buildings]`) or `"statistical"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub los_source: Option<crate::obstruction::LosSource>,
}
impl Default for RawRadio {
    fn default() -> Self {
        let link = LinkParams::default();
        RawRadio {
            frequency_hz: 2.4e9,
            noise_plus_interference_dbm: -60.0,
            propagation: PropagationModel::default(),
            system_loss_db: 0.0,
            bandwidth_hz: link.bandwidth_hz,
            symbol_rate_hz: link.symbol_rate_hz,
            decoder: link.decoder,
            amc: None,
            link: LinkDirection::default(),
            sector_power_dbm: DEFAULT_SECTOR_POWER_DBM,
            uav_noise_figure_db: DEFAULT_UAV_NOISE_FIGURE_DB,
            load: DEFAULT_LOAD,
            range_policy: RangePolicy::default(),
            pathloss_offset_db: 0.0,
            shadowing_scale: DEFAULT_SHADOWING_SCALE,
            shadowing_site_correlation: 0.0,
            handover_margin_db: 0.0,
            q_out_db: trackplan_radio::DEFAULT_Q_OUT_DB,
            harq_max_tx: trackplan_radio::DEFAULT_HARQ_MAX_TX,
            resource_blocks: None,
            state_draws: DEFAULT_STATE_DRAWS,
            wrap_around: false,
            los_source: None,
        }
    }
}

/// `[stations]`: defaults and either a random layout or a list.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawStations {
    /// Default antenna height of every station, m.
    #[serde(default = "default_bs_height")]
    pub height_m: f64,
    /// Default receive antenna gain of every station, dBi.
    #[serde(default = "default_bs_gain")]
    pub antenna_gain_dbi: f64,
    /// A random layout: `count` stations uniform over the area, drawn from `seed`.
    #[serde(default, deserialize_with = "strict::opt_table")]
    pub random: Option<RawRandomLayout>,
    /// Explicit stations.
    #[serde(default, deserialize_with = "strict::table_vec")]
    pub list: Vec<RawStation>,
    /// Cellular models: the sectors of every station that gives no azimuths of its own.
    #[serde(default, skip_serializing_if = "is_default")]
    pub sectors: RawSectors,
}
impl Default for RawStations {
    /// No stations, at the default height and gain.
    fn default() -> Self {
        RawStations {
            height_m: default_bs_height(),
            antenna_gain_dbi: default_bs_gain(),
            random: None,
            list: Vec::new(),
            sectors: RawSectors::default(),
        }
    }
}
pub(super) fn default_bs_height() -> f64 {
    8.0
}
pub(super) fn default_bs_gain() -> f64 {
    10.0
}

/// `random = { count = N, seed = S }`: N stations uniform over the area.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawRandomLayout {
    /// Number of stations.
    pub count: usize,
    /// Seed of the layout (default: the scenario's seed).
    pub seed: Option<u64>,
}

/// One `[[stations.list]]` entry: a position in metres or in latitude and longitude.
#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawStation {
    /// Metres east of the south-west corner.
    pub x_m: Option<f64>,
    /// Metres north of the south-west corner.
    pub y_m: Option<f64>,
    /// WGS84 latitude, degrees (needs `[geo]`).
    pub lat_deg: Option<f64>,
    /// WGS84 longitude, degrees (needs `[geo]`).
    pub lon_deg: Option<f64>,
    /// Antenna height, m (default: `stations.height_m`).
    pub height_m: Option<f64>,
    /// Receive antenna gain, dBi (default: `stations.antenna_gain_dbi`).
    pub antenna_gain_dbi: Option<f64>,
    /// Transmit power of the link with this station, dBm (default: the UAV's `tx_power_dbm`).
    pub power_dbm: Option<f64>,
    /// A name, kept in outputs.
    pub label: Option<String>,
    /// Cellular models: this station's sector azimuths, degrees counter-clockwise from east.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub azimuths_deg: Option<Vec<f64>>,
}

/// `[mission]`: O, D and the delivery threshold.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawMission {
    /// O, m; absent: (0, 0).
    #[serde(deserialize_with = "strict::opt_pair")]
    pub origin_m: Option<[f64; 2]>,
    /// D, m; absent: (X, Y).
    #[serde(deserialize_with = "strict::opt_pair")]
    pub destination_m: Option<[f64; 2]>,
    /// O as [latitude, longitude] (needs `[geo]`).
    #[serde(deserialize_with = "strict::opt_pair")]
    pub origin_latlon: Option<[f64; 2]>,
    /// D as [latitude, longitude] (needs `[geo]`).
    #[serde(deserialize_with = "strict::opt_pair")]
    pub destination_latlon: Option<[f64; 2]>,
    /// Required expected ratio of delivered position messages, in (0, 1] (default 0.5).
    pub delta: f64,
    /// Longest time the drone may fly in outage (moves losing at least `gap_loss_threshold` of
    /// their messages), s (optional).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_gap_s: Option<f64>,
    /// The loss at which a move counts as an outage for `max_gap_s` (default 0.5).
    #[serde(skip_serializing_if = "is_default_gap_threshold")]
    pub gap_loss_threshold: f64,
}
impl Default for RawMission {
    fn default() -> Self {
        RawMission {
            origin_m: None,
            destination_m: None,
            origin_latlon: None,
            destination_latlon: None,
            delta: 0.5,
            max_gap_s: None,
            gap_loss_threshold: DEFAULT_GAP_LOSS_THRESHOLD,
        }
    }
}

/// `[geo]`: the geographic position of the area's south-west corner.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawGeo {
    /// WGS84 latitude, degrees.
    pub origin_lat_deg: f64,
    /// WGS84 longitude, degrees.
    pub origin_lon_deg: f64,
    /// Ground altitude at the origin, m (default 0).
    #[serde(default)]
    pub ground_alt_m: f64,
}

impl RawScenario {
    /// Parses a scenario file without validating it.
    pub fn from_toml(text: &str) -> Result<RawScenario, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Toml(e.to_string()))
    }
}

/// Default seed of a scenario, and of a preset without `--seed`.
pub const DEFAULT_SEED: u64 = 7;
/// Default sector transmit power of the cellular models, dBm (46 dBm: a 3GPP macro cell at 10 MHz).
pub const DEFAULT_SECTOR_POWER_DBM: f64 = 46.0;
/// Default noise figure of the UAV's receiver, dB (9 dB: the 3GPP UE).
pub const DEFAULT_UAV_NOISE_FIGURE_DB: f64 = 9.0;
/// Default downlink load of the other sectors.
pub const DEFAULT_LOAD: f64 = 0.5;
/// Default number of large-scale states drawn per AU and altitude (cellular models).
pub const DEFAULT_STATE_DRAWS: u32 = 256;
/// Default scale of the shadow-fading sigmas of the cellular models (1: the 3GPP sigmas).
pub const DEFAULT_SHADOWING_SCALE: f64 = 1.0;

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}
fn is_default_sector_power(v: &f64) -> bool {
    *v == DEFAULT_SECTOR_POWER_DBM
}
fn is_default_uav_noise_figure(v: &f64) -> bool {
    *v == DEFAULT_UAV_NOISE_FIGURE_DB
}
fn is_default_load(v: &f64) -> bool {
    *v == DEFAULT_LOAD
}
fn is_default_shadowing_scale(v: &f64) -> bool {
    *v == DEFAULT_SHADOWING_SCALE
}
fn is_default_q_out(v: &f64) -> bool {
    *v == trackplan_radio::DEFAULT_Q_OUT_DB
}
fn is_default_harq(v: &u32) -> bool {
    *v == trackplan_radio::DEFAULT_HARQ_MAX_TX
}
fn is_default_state_draws(v: &u32) -> bool {
    *v == DEFAULT_STATE_DRAWS
}
fn is_false(v: &bool) -> bool {
    !*v
}
fn is_default_landing_slope(v: &f64) -> bool {
    *v == trackplan_geo::DEFAULT_LANDING_SLOPE_DEG
}
fn is_agl(v: &super::AltitudeReference) -> bool {
    *v == super::AltitudeReference::Agl
}
fn is_default_climb(v: &f64) -> bool {
    *v == DEFAULT_CLIMB_RATE_M_PER_S
}
fn is_default_descent(v: &f64) -> bool {
    *v == DEFAULT_DESCENT_RATE_M_PER_S
}
fn is_default_reserve(v: &f64) -> bool {
    *v == DEFAULT_BATTERY_RESERVE
}
fn is_default_gap_threshold(v: &f64) -> bool {
    *v == DEFAULT_GAP_LOSS_THRESHOLD
}
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}
