//! The flight part of a scenario: altitude layers, speeds, climb and descent rates, the drone's
//! mass and battery, restricted airspace, and the limit on tracking gaps.
//!
//! With one altitude, one speed, no battery and no zone the flight is the paper's (one layer at
//! `uav.altitude_m`, one speed); otherwise it is 3-D: the drone takes off vertically at O and lands
//! vertically at D, and the planner picks the layer and the speed of every move.

use serde::{Deserialize, Serialize};
use trackplan_hex::PointM;

use crate::airspace::NoFlyZone;
use crate::energy::{RotorParams, STANDARD_GRAVITY_M_PER_S2};

use super::{field_error, ScenarioError};

/// Default climb rate, m/s.
pub const DEFAULT_CLIMB_RATE_M_PER_S: f64 = 3.0;
/// Default descent rate, m/s.
pub const DEFAULT_DESCENT_RATE_M_PER_S: f64 = 2.0;
/// Default share of the battery kept in reserve.
pub const DEFAULT_BATTERY_RESERVE: f64 = 0.2;
/// Default maximum altitude above ground, m (the usual limit of open-category drones).
pub const DEFAULT_MAX_ALTITUDE_M: f64 = 120.0;
/// Default outage threshold of the gap limit: a move loses at least this share of its messages.
pub const DEFAULT_GAP_LOSS_THRESHOLD: f64 = 0.5;
/// Most altitude layers.
pub const MAX_LAYERS: usize = 16;
/// Most speeds.
pub const MAX_SPEEDS: usize = 8;

/// The default mass: the paper's 20 N weight, `20 / g` = 2.04 kg.
pub fn default_mass_kg() -> f64 {
    20.0 / STANDARD_GRAVITY_M_PER_S2
}

/// What the altitude layers are measured from (`[uav] altitude_reference`).
///
/// - `agl` (the default): a layer is a height above the ground under the drone. Over an
///   elevation model (`[terrain]`) the drone follows the terrain: at AU `i` on layer `k` it is at
///   `ground(i) + z_k` above the datum, and a level move climbs or descends with the ground.
/// - `amsl`: a layer is an altitude above the datum (mean sea level for most elevation models):
///   a level move stays at one altitude, the height above ground `z_k - ground(i)` varies, and a
///   layer is not flyable over an AU where that height is below [`MIN_HEIGHT_AGL_M`] or above
///   `airspace.max_altitude_m`. Without `[terrain]` the ground is flat at `[geo] ground_alt_m`
///   (0 without `[geo]`), so each layer is one height above it, checked at validation.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum AltitudeReference {
    /// Heights above ground level.
    #[default]
    Agl,
    /// Altitudes above mean sea level (the elevation model's datum).
    Amsl,
}

impl AltitudeReference {
    /// The value as written: `agl` or `amsl`.
    pub fn as_str(self) -> &'static str {
        match self {
            AltitudeReference::Agl => "agl",
            AltitudeReference::Amsl => "amsl",
        }
    }
}

/// Least height above ground of a flyable layer, m: the lowest layer allowed in `agl`
/// (`uav.altitudes_m` >= 0.5), and the clearance below which an `amsl` layer is not flyable over
/// an AU (its centre's ground; the hexagon's other ground is not checked).
pub const MIN_HEIGHT_AGL_M: f64 = 0.5;

/// `[airspace]`: the maximum altitude and the no-fly zones.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RawAirspace {
    /// Highest altitude above ground a layer may have, m (default 120).
    pub max_altitude_m: f64,
    /// No-fly zones (`[[airspace.no_fly]]`).
    pub no_fly: Vec<RawZone>,
}

impl Default for RawAirspace {
    fn default() -> Self {
        RawAirspace {
            max_altitude_m: DEFAULT_MAX_ALTITUDE_M,
            no_fly: Vec::new(),
        }
    }
}

/// One `[[airspace.no_fly]]` zone: a polygon in metres or in latitude and longitude.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct RawZone {
    /// A name, for messages and maps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Vertices `[x_m, y_m]` on the area's plane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon_m: Option<Vec<Vec<f64>>>,
    /// Vertices `[lat_deg, lon_deg]` (needs `[geo]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon_latlon: Option<Vec<Vec<f64>>>,
    /// Floor above ground, m (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor_m: Option<f64>,
    /// Ceiling above ground, m (default: none, the zone goes up without limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceiling_m: Option<f64>,
}

/// The raw flight fields of `[uav]` and `[mission]`.
pub(crate) struct RawFlight<'a> {
    pub altitude_m: f64,
    pub speed_m_per_s: f64,
    pub altitudes_m: Option<&'a [f64]>,
    pub speeds_m_per_s: Option<&'a [f64]>,
    pub climb_rate_m_per_s: f64,
    pub descent_rate_m_per_s: f64,
    pub mass_kg: Option<f64>,
    pub payload_kg: f64,
    pub max_takeoff_mass_kg: Option<f64>,
    pub battery_wh: Option<f64>,
    pub battery_reserve: f64,
    pub max_gap_s: Option<f64>,
    pub gap_loss_threshold: f64,
    /// `[uav] altitude_reference`.
    pub altitude_reference: AltitudeReference,
    /// The ground of a flat world, AMSL (`[geo] ground_alt_m`, 0 without `[geo]`).
    pub ground_alt_m: f64,
    /// Whether the scenario has an elevation model (`[terrain]`).
    pub terrain: bool,
}

/// The flight of a validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Flight {
    /// Altitude layers, ascending, m: heights above ground, except for `amsl` layers over an
    /// elevation model ([`Flight::amsl_over_terrain`]), which are altitudes above the datum.
    pub altitudes_m: Vec<f64>,
    /// What the layers were written from.
    pub altitude_reference: AltitudeReference,
    /// The `amsl` layers as written (`None` for `agl`); without `[terrain]` they are converted
    /// to heights above the flat ground in `altitudes_m`.
    pub amsl_altitudes_m: Option<Vec<f64>>,
    /// Speeds of horizontal moves, ascending, m/s.
    pub speeds_m_per_s: Vec<f64>,
    /// Climb rate of vertical moves, m/s.
    pub climb_rate_m_per_s: f64,
    /// Descent rate of vertical moves, m/s.
    pub descent_rate_m_per_s: f64,
    /// Mass of the drone without payload, kg.
    pub mass_kg: f64,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Maximum take-off mass, kg, if stated.
    pub max_takeoff_mass_kg: Option<f64>,
    /// The propulsion model, its weight from mass and payload.
    pub rotor: RotorParams,
    /// Battery capacity, Wh, if any.
    pub battery_wh: Option<f64>,
    /// Share of the battery kept in reserve.
    pub battery_reserve: f64,
    /// Highest altitude a layer may have, m.
    pub max_altitude_m: f64,
    /// The no-fly zones.
    pub zones: Vec<NoFlyZone>,
    /// The buildings as no-fly volumes from the ground to their roofs (set when the buildings
    /// are attached; not written back, not fenced in missions).
    pub buildings: Vec<NoFlyZone>,
    /// The gap limit: the outage threshold and the longest outage allowed, s.
    pub gap: Option<(f64, f64)>,
    /// `amsl` layers over an elevation model: `altitudes_m` are above the datum and the height
    /// above ground varies from AU to AU.
    pub amsl_over_terrain: bool,
    /// The scenario has an elevation model (`[terrain]`).
    pub over_terrain: bool,
}

impl Flight {
    /// Whether the flight is 3-D (several layers or speeds, a battery, zones, or an elevation
    /// model, over which the altitude changes along every path): the drone then
    /// takes off at O and lands at D, and every move has its time, energy and message weight.
    pub fn is_3d(&self) -> bool {
        self.altitudes_m.len() > 1
            || self.over_terrain
            || self.speeds_m_per_s.len() > 1
            || self.battery_wh.is_some()
            || !self.zones.is_empty()
            || !self.buildings.is_empty()
    }

    /// The energy the planner may spend: the battery less its reserve, J.
    pub fn energy_budget_j(&self) -> Option<f64> {
        self.battery_wh
            .map(|wh| crate::energy::wh_to_j(wh) * (1.0 - self.battery_reserve))
    }
}

fn check(field: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(field_error(
            field,
            format!("must be in [{lo}, {hi}], got {v}"),
        ))
    }
}

fn positive_list(
    field: &str,
    values: &[f64],
    lo: f64,
    hi: f64,
    most: usize,
) -> Result<Vec<f64>, ScenarioError> {
    if values.is_empty() || values.len() > most {
        return Err(field_error(
            field,
            format!("give 1 to {most} values, got {}", values.len()),
        ));
    }
    for (k, &v) in values.iter().enumerate() {
        check(&format!("{field}[{k}]"), v, lo, hi)?;
        if k > 0 && v <= values[k - 1] {
            return Err(field_error(
                format!("{field}[{k}]"),
                format!(
                    "values must be ascending and distinct: {} then {v}",
                    values[k - 1]
                ),
            ));
        }
    }
    Ok(values.to_vec())
}

/// Validates the flight fields; `zones` are the validated no-fly zones.
pub(crate) fn validate_flight(
    raw: &RawFlight,
    airspace: &RawAirspace,
    zones: Vec<NoFlyZone>,
) -> Result<Flight, ScenarioError> {
    let max_altitude_m = check(
        "airspace.max_altitude_m",
        airspace.max_altitude_m,
        1.0,
        1.0e5,
    )?;
    let written = match raw.altitudes_m {
        Some(list) => positive_list("uav.altitudes_m", list, MIN_HEIGHT_AGL_M, 1.0e5, MAX_LAYERS)?,
        None => vec![raw.altitude_m],
    };
    let field_of = |k: usize| match raw.altitudes_m {
        Some(_) => format!("uav.altitudes_m[{k}]"),
        None => "uav.altitude_m".to_string(),
    };
    let amsl = raw.altitude_reference == AltitudeReference::Amsl;
    let amsl_over_terrain = amsl && raw.terrain;
    // `amsl` over flat ground: each layer is one height above it.
    let altitudes_m: Vec<f64> = if amsl && !raw.terrain {
        written.iter().map(|z| z - raw.ground_alt_m).collect()
    } else {
        written.clone()
    };
    for (k, &z) in altitudes_m.iter().enumerate() {
        if amsl_over_terrain {
            // Checked AU by AU against the elevation model (crate::layered).
            continue;
        }
        if amsl && z < MIN_HEIGHT_AGL_M {
            return Err(field_error(
                field_of(k),
                format!(
                    "{} m AMSL is {z} m above the flat ground at geo.ground_alt_m = {} m (at least {MIN_HEIGHT_AGL_M} m; give [terrain] for ground that varies)",
                    written[k], raw.ground_alt_m
                ),
            ));
        }
        if z > max_altitude_m {
            let what = if amsl {
                format!(
                    "{} m AMSL is {z} m above the ground at geo.ground_alt_m = {} m, above airspace.max_altitude_m = {max_altitude_m} m",
                    written[k], raw.ground_alt_m
                )
            } else {
                format!("{z} m is above airspace.max_altitude_m = {max_altitude_m} m")
            };
            return Err(field_error(field_of(k), what));
        }
    }
    let speeds_m_per_s = match raw.speeds_m_per_s {
        Some(list) => positive_list("uav.speeds_m_per_s", list, 0.1, 200.0, MAX_SPEEDS)?,
        None => vec![raw.speed_m_per_s],
    };
    let climb = check("uav.climb_rate_m_per_s", raw.climb_rate_m_per_s, 0.1, 50.0)?;
    let descent = check(
        "uav.descent_rate_m_per_s",
        raw.descent_rate_m_per_s,
        0.1,
        50.0,
    )?;
    let mass_kg = check(
        "uav.mass_kg",
        raw.mass_kg.unwrap_or_else(default_mass_kg),
        0.01,
        1e4,
    )?;
    let payload_kg = check("uav.payload_kg", raw.payload_kg, 0.0, 1e4)?;
    let max_takeoff_mass_kg = raw
        .max_takeoff_mass_kg
        .map(|m| check("uav.max_takeoff_mass_kg", m, 0.01, 1e4))
        .transpose()?;
    if let Some(mtom) = max_takeoff_mass_kg {
        if mass_kg + payload_kg > mtom {
            return Err(field_error(
                "uav.payload_kg",
                format!(
                    "{payload_kg} kg on a {mass_kg} kg drone is above its maximum take-off mass of {mtom} kg"
                ),
            ));
        }
    }
    let battery_wh = raw
        .battery_wh
        .map(|wh| {
            if wh.is_finite() && wh > 0.0 && wh <= 1e6 {
                Ok(wh)
            } else {
                Err(field_error(
                    "uav.battery_wh",
                    format!("must be in (0, 1000000], got {wh}"),
                ))
            }
        })
        .transpose()?;
    let battery_reserve = check("uav.battery_reserve", raw.battery_reserve, 0.0, 0.95)?;
    let gap = raw
        .max_gap_s
        .map(|g| {
            let g = check("mission.max_gap_s", g, 0.0, 1e6)?;
            let t = check(
                "mission.gap_loss_threshold",
                raw.gap_loss_threshold,
                1e-6,
                1.0,
            )?;
            Ok::<_, ScenarioError>((t, g))
        })
        .transpose()?;
    Ok(Flight {
        altitudes_m,
        altitude_reference: raw.altitude_reference,
        amsl_altitudes_m: amsl.then_some(written),
        speeds_m_per_s,
        climb_rate_m_per_s: climb,
        descent_rate_m_per_s: descent,
        mass_kg,
        payload_kg,
        max_takeoff_mass_kg,
        rotor: RotorParams::default().with_mass_kg(mass_kg + payload_kg),
        battery_wh,
        battery_reserve,
        max_altitude_m,
        zones,
        buildings: Vec::new(),
        gap,
        amsl_over_terrain,
        over_terrain: raw.terrain,
    })
}

/// The vertices of a raw polygon as points, each a pair; `to_point` converts a pair (metres, or
/// latitude and longitude) and names the vertex in its errors.
pub(crate) fn polygon(
    field: &str,
    vertices: &[Vec<f64>],
    mut to_point: impl FnMut(&str, f64, f64) -> Result<PointM, ScenarioError>,
) -> Result<Vec<PointM>, ScenarioError> {
    vertices
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let f = format!("{field}[{k}]");
            match v.as_slice() {
                [a, b] => to_point(&f, *a, *b),
                _ => Err(field_error(f, format!("give 2 numbers, got {}", v.len()))),
            }
        })
        .collect()
}
