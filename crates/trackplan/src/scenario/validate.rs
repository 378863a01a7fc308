//! Every check of a scenario, written once: [`RawScenario::validate`] resolves defaults, the random
//! layout and geographic positions, and builds the validated [`Scenario`].
//!
//! The sections are checked in file order (area, uav, radio, geo, stations, mission), so the first
//! error reported is the first one in the file. Every message names its field and the allowed range.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trackplan_geo::{GeoError, LocalTangentPlane};
use trackplan_hex::PointM;
use trackplan_radio::{validate_amc_table_for_decoder, Db, Dbm, LinkParams};

use super::cellular::{
    check_height, validate_cellular, validate_sectors, PropagationModel, RawCellular,
};
use super::flight::{polygon, validate_flight, RawAirspace, RawFlight};
use super::network::{check_network_name, in_network};
use super::raw::{RawArea, RawGeo, RawMission, RawRadio, RawStation, RawStations, RawUav};
use super::{
    field_error, Area, GeoOrigin, Mission, Network, Radio, RawNetwork, RawScenario, Scenario,
    ScenarioError, Station, StationSource, Uav, MAX_NETWORKS,
};
use crate::airspace::NoFlyZone;

/// Largest side of the area, m (1000 km).
const MAX_SIDE_M: f64 = 1.0e6;
/// Most AUs a scenario may have.
const MAX_AUS: f64 = 5.0e7;
/// Most stations of a random layout.
const MAX_RANDOM_STATIONS: usize = 1_000_000;
/// Range of a transmit power, dBm.
const POWER_RANGE_DBM: (f64, f64) = (-100.0, 100.0);
/// Range of an antenna gain, dBi.
const GAIN_RANGE_DBI: (f64, f64) = (-50.0, 60.0);
/// Largest height of a station or of the drone, m.
const MAX_HEIGHT_M: f64 = 1.0e5;
/// Range of the drone's ground speed, m/s: below 0.1 m/s a flight of the area's length takes
/// months and its message count has no sensible bound.
const SPEED_RANGE_M_PER_S: (f64, f64) = (0.1, 1.0e4);
/// Range of the message period, s: below 1 ms the drone would send more than a thousand position
/// messages a second, beyond any 802.11 link's frame rate for a 200-byte MPDU.
const MESSAGE_PERIOD_RANGE_S: (f64, f64) = (1.0e-3, 1.0e6);
/// Range of the carrier frequency, Hz (1 MHz to 1 THz).
const FREQUENCY_RANGE_HZ: (f64, f64) = (1.0e6, 1.0e12);
/// Largest absolute latitude of any point of the area, degrees: the east and north axes of the
/// local tangent plane are undefined at the poles and distorted near them.
pub const MAX_ABS_LATITUDE_DEG: f64 = 89.0;
/// Metres per degree of latitude (mean meridian arc of WGS84, 111.32 km), for the extent check.
const M_PER_DEG_LAT: f64 = 111_320.0;
/// Range of the ground altitude at the origin, m above mean sea level: the lowest land (the Dead
/// Sea shore, -430 m) and the highest (Everest, 8849 m), with room for the geoid's undulation
/// (-106 to +85 m) since the plane takes it as an ellipsoidal height.
pub const GROUND_ALT_RANGE_M: (f64, f64) = (-1000.0, 9000.0);
/// Most vertices of all no-fly zones together (each at most [`crate::airspace::MAX_ZONE_VERTICES`]).
const MAX_ZONE_VERTICES_TOTAL: usize = 50_000;
/// Longest scenario name or station label, characters.
const MAX_NAME_CHARS: usize = 1000;

impl RawScenario {
    /// Checks every value and resolves defaults, the random layout and geographic positions.
    pub fn validate(self) -> Result<Scenario, ScenarioError> {
        check_name("name", &self.name)?;
        let area = validate_area(&self.area)?;
        let uav = validate_uav(&self.uav)?;
        // One network: its radio is checked before [geo], as the file lists it.
        let single_radio = match &self.networks {
            None => Some(validate_radio(&self.radio, &uav)?),
            Some(list) => {
                check_network_list(&self, list)?;
                None
            }
        };
        let geo = self
            .geo
            .as_ref()
            .map(|g| validate_geo(g, &area))
            .transpose()?;
        let plane = geo
            .map(|g| {
                LocalTangentPlane::new(g.lat_deg, g.lon_deg, g.ground_alt_m).map_err(|e| {
                    ScenarioError::Geo {
                        field: "geo".into(),
                        message: e.to_string(),
                    }
                })
            })
            .transpose()?;
        let frame = Frame {
            area: &area,
            plane: plane.as_ref(),
        };
        // `amsl` layers are checked once converted to heights above ground (below).
        let amsl = self.uav.altitude_reference == super::AltitudeReference::Amsl;
        let (first, stations, networks) = match (single_radio, &self.networks) {
            (Some(radio), _) => {
                check_uav_height(&radio, &uav, amsl)?;
                let (parts, stations) =
                    validate_network(radio, &self.stations, self.seed, &frame, &uav, amsl)?;
                (parts, stations, Vec::new())
            }
            (None, list) => validate_networks(
                list.as_deref().unwrap_or_default(),
                self.seed,
                &frame,
                &uav,
                amsl,
            )?,
        };
        let NetworkParts {
            radio,
            station_defaults,
            station_source,
        } = first;
        let any_cellular =
            radio.cellular.is_some() || networks.iter().any(|n| n.radio.cellular.is_some());
        if amsl && self.terrain.is_some() && any_cellular {
            return Err(field_error(
                "uav.altitude_reference",
                "\"amsl\" layers over [terrain] need the WiFi model: a cellular map takes one height above ground per layer (use \"agl\")",
            ));
        }
        let mission = validate_mission(&self.mission, &frame)?;
        let zones = validate_zones(&self.airspace, &frame, &mission)?;
        let flight = validate_flight(
            &RawFlight {
                altitude_m: uav.altitude_m,
                speed_m_per_s: uav.speed_m_per_s,
                altitudes_m: self.uav.altitudes_m.as_deref(),
                speeds_m_per_s: self.uav.speeds_m_per_s.as_deref(),
                climb_rate_m_per_s: self.uav.climb_rate_m_per_s,
                descent_rate_m_per_s: self.uav.descent_rate_m_per_s,
                mass_kg: self.uav.mass_kg,
                payload_kg: self.uav.payload_kg,
                max_takeoff_mass_kg: self.uav.max_takeoff_mass_kg,
                battery_wh: self.uav.battery_wh,
                battery_reserve: self.uav.battery_reserve,
                max_gap_s: self.mission.max_gap_s,
                gap_loss_threshold: self.mission.gap_loss_threshold,
                altitude_reference: self.uav.altitude_reference,
                ground_alt_m: geo.map_or(0.0, |g| g.ground_alt_m),
                terrain: self.terrain.is_some(),
            },
            &self.airspace,
            zones,
        )?;
        // The lowest layer is the drone's altitude for everything that has one altitude.
        let mut uav = uav;
        uav.altitude_m = flight.altitudes_m[0];
        let radios: Vec<&Radio> = if networks.is_empty() {
            vec![&radio]
        } else {
            networks.iter().map(|n: &Network| &n.radio).collect()
        };
        for (n, r) in radios.into_iter().enumerate() {
            if let Some(c) = &r.cellular {
                for (k, &z) in flight.altitudes_m.iter().enumerate() {
                    check_height(
                        c,
                        &format!("uav.altitudes_m[{k}]"),
                        c.channel.scenario.nominal_station_height_m(),
                        z,
                    )
                    .map_err(for_network(&networks, n))?;
                }
            }
        }
        let los_raw = super::buildings::los_source_of(&self.radio, self.networks.as_deref())?;
        Ok(Scenario {
            name: self.name,
            seed: self.seed,
            area,
            uav,
            radio,
            station_defaults,
            stations,
            station_source,
            mission,
            geo,
            flight,
            terrain: self
                .terrain
                .as_ref()
                .map(|t| super::terrain::validate_terrain(t, geo.is_some()))
                .transpose()?,
            terrain_model: None,
            buildings: self
                .buildings
                .as_ref()
                .map(|b| super::buildings::validate_buildings(b, geo.is_some()))
                .transpose()?,
            buildings_model: None,
            los_source: super::buildings::validate_los_source(
                los_raw,
                self.terrain.is_some() || self.buildings.is_some(),
            )?,
            los_source_given: los_raw.is_some(),
            networks,
        })
    }
}

/// A network's radio, station defaults and station source (its stations are returned apart).
struct NetworkParts {
    radio: Radio,
    station_defaults: (f64, Db),
    station_source: StationSource,
}

/// With `[[networks]]`: a list of 1 to [`MAX_NETWORKS`] networks, and no top-level `[radio]` or
/// `[stations]` (each network has its own).
fn check_network_list(raw: &RawScenario, list: &[RawNetwork]) -> Result<(), ScenarioError> {
    if list.is_empty() {
        return Err(field_error(
            "networks",
            "an empty list: give at least one [[networks]] entry with its name, radio and stations (or no `networks`, and [radio] and [stations])",
        ));
    }
    if list.len() > MAX_NETWORKS {
        return Err(field_error(
            "networks",
            format!("{} networks; at most {MAX_NETWORKS}", list.len()),
        ));
    }
    let given = |a: serde_json::Result<serde_json::Value>,
                 b: serde_json::Result<serde_json::Value>| { a.ok() != b.ok() };
    if given(
        serde_json::to_value(&raw.radio),
        serde_json::to_value(RawRadio::default()),
    ) {
        return Err(field_error(
            "radio",
            "with [[networks]], each network has its own radio: move these fields into [networks.radio]",
        ));
    }
    if given(
        serde_json::to_value(&raw.stations),
        serde_json::to_value(RawStations::default()),
    ) {
        return Err(field_error(
            "stations",
            "with [[networks]], each network has its own stations: move them into [networks.stations]",
        ));
    }
    Ok(())
}

/// An error about the drone's altitude from network `n`'s model: the field stays the drone's,
/// the message names the network (nothing to add with one network).
fn for_network(networks: &[Network], n: usize) -> impl Fn(ScenarioError) -> ScenarioError + '_ {
    move |e| match (e, networks.get(n)) {
        (ScenarioError::Field { field, message }, Some(net)) => ScenarioError::Field {
            field,
            message: format!("networks[{n}] ({}): {message}", net.name),
        },
        (e, _) => e,
    }
}

/// Every network of `[[networks]]`: names, radios, stations, and station labels that are unique
/// across the networks. Returns the first network's parts, every station in network order, and
/// the networks.
fn validate_networks(
    list: &[RawNetwork],
    seed: u64,
    frame: &Frame,
    uav: &Uav,
    amsl: bool,
) -> Result<(NetworkParts, Vec<Station>, Vec<Network>), ScenarioError> {
    let mut stations: Vec<Station> = Vec::new();
    let mut networks: Vec<Network> = Vec::new();
    for (k, n) in list.iter().enumerate() {
        let at = in_network(k);
        let name = n.name.as_deref().ok_or_else(|| {
            field_error(
                format!("networks[{k}].name"),
                "missing: every network needs a name (letters, digits, `_`, `-`)",
            )
        })?;
        check_network_name(&format!("networks[{k}].name"), name)?;
        if let Some(j) = networks.iter().position(|o| o.name == name) {
            return Err(field_error(
                format!("networks[{k}].name"),
                format!("{name:?} is also the name of networks[{j}]: network names must be unique"),
            ));
        }
        let raw_stations = n.stations.as_ref().ok_or_else(|| {
            field_error(
                format!("networks[{k}].stations"),
                "missing: every network needs its stations ([networks.stations] with `random` or a list)",
            )
        })?;
        let radio = validate_radio(&n.radio, uav).map_err(&at)?;
        check_uav_height(&radio, uav, amsl).map_err(|e| match e {
            ScenarioError::Field { field, message } => ScenarioError::Field {
                field,
                message: format!("networks[{k}] ({name}): {message}"),
            },
            e => e,
        })?;
        let (parts, own) =
            validate_network(radio, raw_stations, seed, frame, uav, amsl).map_err(&at)?;
        // A label names one station: no two networks may share one.
        for (j, st) in own.iter().enumerate() {
            let Some(label) = &st.label else { continue };
            if let Some(other) = stations
                .iter()
                .position(|o| o.label.as_ref() == Some(label))
            {
                let net = networks
                    .iter()
                    .position(|x| x.stations.contains(&other))
                    .unwrap_or(0);
                return Err(field_error(
                    format!("networks[{k}].stations.list[{j}].label"),
                    format!(
                        "{label:?} is also the label of a station of networks[{net}] ({}): station labels must be unique across the networks",
                        networks[net].name
                    ),
                ));
            }
        }
        let range = stations.len()..stations.len() + own.len();
        stations.extend(own);
        networks.push(Network {
            name: name.to_string(),
            radio: parts.radio,
            station_defaults: parts.station_defaults,
            stations: range,
            station_source: parts.station_source,
        });
    }
    let first = NetworkParts {
        radio: networks[0].radio.clone(),
        station_defaults: networks[0].station_defaults,
        station_source: networks[0].station_source.clone(),
    };
    Ok((first, stations, networks))
}

/// The drone's altitude against a cellular model's validity range (`amsl` layers are checked
/// once converted to heights above ground).
fn check_uav_height(radio: &Radio, uav: &Uav, amsl: bool) -> Result<(), ScenarioError> {
    match &radio.cellular {
        Some(c) if !amsl => check_height(
            c,
            "uav.altitude_m",
            c.channel.scenario.nominal_station_height_m(),
            uav.altitude_m,
        ),
        _ => Ok(()),
    }
}

/// One network's stations over its radio: the stations, their density, wrap-around and the
/// heights the radio's model allows (against the drone's altitude, unless the layers are `amsl`).
fn validate_network(
    mut radio: Radio,
    raw: &RawStations,
    seed: u64,
    frame: &Frame,
    uav: &Uav,
    amsl: bool,
) -> Result<(NetworkParts, Vec<Station>), ScenarioError> {
    if let Some(c) = &mut radio.cellular {
        c.sector_defaults = raw.sectors.clone();
    }
    let (station_defaults, stations, station_source) =
        validate_stations(raw, seed, frame, radio.cellular.is_some())?;
    check_station_density(frame.area, stations.len())?;
    if let Some(c) = &mut radio.cellular {
        if c.wrap_around() {
            let sites: Vec<(f64, f64)> = stations.iter().map(|s| (s.x_m, s.y_m)).collect();
            c.set_wrap(super::cellular::hex_wrap_translations(&sites)?);
        }
    }
    if let Some(c) = radio.cellular.as_ref().filter(|_| !amsl) {
        for (k, st) in stations.iter().enumerate() {
            let field = match station_source {
                StationSource::List => format!("stations.list[{k}].height_m"),
                StationSource::Random { .. } => "stations.height_m".to_string(),
            };
            check_height(c, &field, st.height_m, uav.altitude_m)?;
        }
    }
    Ok((
        NetworkParts {
            radio,
            station_defaults,
            station_source,
        },
        stations,
    ))
}

/// The no-fly zones, each a validated polygon; O or D inside a zone (at any altitude the drone
/// passes on its way up or down) is refused with the zone's name.
fn validate_zones(
    airspace: &RawAirspace,
    frame: &Frame,
    mission: &Mission,
) -> Result<Vec<NoFlyZone>, ScenarioError> {
    let total: usize = airspace
        .no_fly
        .iter()
        .map(|z| {
            z.polygon_m.as_ref().map_or(0, Vec::len) + z.polygon_latlon.as_ref().map_or(0, Vec::len)
        })
        .sum();
    if total > MAX_ZONE_VERTICES_TOTAL {
        return Err(field_error(
            "airspace.no_fly",
            format!(
                "{total} vertices in all; the zones may have at most {MAX_ZONE_VERTICES_TOTAL} together (each move is tested against every edge near it)"
            ),
        ));
    }
    airspace
        .no_fly
        .iter()
        .enumerate()
        .map(|(k, z)| {
            let field = format!("airspace.no_fly[{k}]");
            let name = z.name.clone().unwrap_or_else(|| format!("zone {k}"));
            check_name(&format!("{field}.name"), &name)?;
            let points = match (&z.polygon_m, &z.polygon_latlon) {
                (Some(p), None) => polygon(&format!("{field}.polygon_m"), p, |f, x, y| {
                    Ok(PointM::new(finite(f, x)?, finite(f, y)?))
                })?,
                (None, Some(p)) => {
                    polygon(&format!("{field}.polygon_latlon"), p, |f, lat, lon| {
                        frame.to_local(f, (f, f), lat, lon)
                    })?
                }
                _ => {
                    return Err(field_error(
                        field,
                        "give either polygon_m or polygon_latlon",
                    ))
                }
            };
            let zone = NoFlyZone::new(
                name.clone(),
                &points,
                z.floor_m.unwrap_or(0.0),
                z.ceiling_m.unwrap_or(f64::INFINITY),
            )
            .map_err(|e| field_error(&field, format!("{name}: {e}")))?;
            for (what, p) in [("O", mission.origin_m), ("D", mission.destination_m)] {
                // The drone takes off and lands vertically: any zone above O or D is in the way.
                if zone.contains_ground(p) {
                    return Err(field_error(
                        &field,
                        format!(
                            "{what} ({}, {}) lies inside the no-fly zone {name}",
                            p.x_m, p.y_m
                        ),
                    ));
                }
            }
            Ok(zone)
        })
        .collect()
}

fn validate_area(raw: &RawArea) -> Result<Area, ScenarioError> {
    let area = Area {
        width_m: positive("area.width_m", raw.width_m)?,
        height_m: positive("area.height_m", raw.height_m)?,
        au_radius_m: positive("area.au_radius_m", raw.au_radius_m)?,
        au_set: raw.au_set,
    };
    within("area.width_m", area.width_m, 0.0, MAX_SIDE_M)?;
    within("area.height_m", area.height_m, 0.0, MAX_SIDE_M)?;
    for (field, side_m) in [
        ("area.width_m", area.width_m),
        ("area.height_m", area.height_m),
    ] {
        if side_m < area.au_radius_m {
            return Err(field_error(
                field,
                format!(
                    "{side_m} m is less than area.au_radius_m = {} m: the area must be at least one AU across in each direction",
                    area.au_radius_m
                ),
            ));
        }
    }
    if area.au_radius_m * 1.5 > area.width_m.max(area.height_m) * 1e3 {
        return Err(field_error(
            "area.au_radius_m",
            "is far larger than the area",
        ));
    }
    // The cover holds up to one more column and row than the centres.
    let extra = match area.au_set {
        trackplan_hex::AuSet::Centres => 1.0,
        trackplan_hex::AuSet::Cover => 2.0,
    };
    let cells = (area.width_m / (1.5 * area.au_radius_m) + extra)
        * (area.height_m / (1.732 * area.au_radius_m) + extra);
    if cells > MAX_AUS {
        return Err(field_error(
            "area",
            format!(
                "{} m x {} m at au_radius_m = {} gives about {cells:.0} AUs; at most 50 million are supported",
                area.width_m, area.height_m, area.au_radius_m
            ),
        ));
    }
    Ok(area)
}

fn validate_uav(raw: &RawUav) -> Result<Uav, ScenarioError> {
    Ok(Uav {
        altitude_m: check_altitude("uav.altitude_m", raw.altitude_m)?,
        tx_power: power("uav.tx_power_dbm", raw.tx_power_dbm)?,
        antenna_gain: gain("uav.antenna_gain_dbi", raw.antenna_gain_dbi)?,
        speed_m_per_s: within(
            "uav.speed_m_per_s",
            raw.speed_m_per_s,
            SPEED_RANGE_M_PER_S.0,
            SPEED_RANGE_M_PER_S.1,
        )?,
        message_period_s: within(
            "uav.message_period_s",
            raw.message_period_s,
            MESSAGE_PERIOD_RANGE_S.0,
            MESSAGE_PERIOD_RANGE_S.1,
        )?,
        message_bytes: if (1..=1_000_000).contains(&raw.message_bytes) {
            raw.message_bytes
        } else {
            return Err(field_error(
                "uav.message_bytes",
                format!("must be in [1, 1000000], got {}", raw.message_bytes),
            ));
        },
        landing_slope_deg: landing_slope("uav.landing_slope_deg", raw.landing_slope_deg)?,
    })
}

/// A fixed-wing glide slope, degrees in (0, [`trackplan_geo::MAX_LANDING_SLOPE_DEG`]].
fn landing_slope(field: &str, deg: f64) -> Result<f64, ScenarioError> {
    let max = trackplan_geo::MAX_LANDING_SLOPE_DEG;
    if deg > 0.0 && deg <= max {
        Ok(deg)
    } else {
        Err(field_error(
            field,
            format!("must be in (0, {max}] degrees, got {deg}"),
        ))
    }
}

fn validate_radio(r: &RawRadio, uav: &Uav) -> Result<Radio, ScenarioError> {
    let amc_is_default = r.amc.is_none();
    let amc = r
        .amc
        .clone()
        .unwrap_or_else(trackplan_radio::default_amc_table);
    validate_amc_table_for_decoder(&amc, r.decoder)
        .map_err(|e| field_error("radio.amc", e.to_string()))?;
    // The policy picks the later of equal thresholds: the earlier entry could never be chosen.
    if let Some(k) = (1..amc.len()).find(|&k| amc[k].min_sinr_db == amc[k - 1].min_sinr_db) {
        return Err(field_error(
            format!("radio.amc[{k}].min_sinr_db"),
            format!(
                "{} dB is also the threshold of radio.amc[{}] ({}), which could then never be chosen: thresholds must increase strictly",
                amc[k].min_sinr_db,
                k - 1,
                amc[k - 1].name
            ),
        ));
    }
    let system_loss_db = within("radio.system_loss_db", r.system_loss_db, 0.0, 200.0)?;
    let frequency_hz = within(
        "radio.frequency_hz",
        r.frequency_hz,
        FREQUENCY_RANGE_HZ.0,
        FREQUENCY_RANGE_HZ.1,
    )?;
    let bandwidth_hz = positive_within("radio.bandwidth_hz", r.bandwidth_hz, 1.0e12)?;
    let (propagation, cellular) = match r.propagation {
        PropagationModel::Paper(rule) => (rule, None),
        PropagationModel::Aerial(scenario) => {
            let raw = RawCellular {
                scenario,
                frequency_hz,
                bandwidth_hz,
                link: r.link,
                sector_power_dbm: finite("radio.sector_power_dbm", r.sector_power_dbm)?,
                uav_noise_figure_db: finite("radio.uav_noise_figure_db", r.uav_noise_figure_db)?,
                load: finite("radio.load", r.load)?,
                range_policy: r.range_policy,
                amc_given: !amc_is_default,
                pathloss_offset_db: finite("radio.pathloss_offset_db", r.pathloss_offset_db)?,
                shadowing_scale: finite("radio.shadowing_scale", r.shadowing_scale)?,
                shadowing_site_correlation: finite(
                    "radio.shadowing_site_correlation",
                    r.shadowing_site_correlation,
                )?,
                handover_margin_db: finite("radio.handover_margin_db", r.handover_margin_db)?,
                q_out_db: finite("radio.q_out_db", r.q_out_db)?,
                harq_max_tx: r.harq_max_tx,
                resource_blocks: r.resource_blocks,
                state_draws: r.state_draws,
                wrap_around: r.wrap_around,
                message_bits: uav.message_bytes * 8,
            };
            (Default::default(), Some(validate_cellular(&raw)?))
        }
    };
    if cellular.is_none() {
        for (field, given) in [
            ("radio.pathloss_offset_db", r.pathloss_offset_db != 0.0),
            (
                "radio.shadowing_scale",
                r.shadowing_scale != super::raw::DEFAULT_SHADOWING_SCALE,
            ),
            (
                "radio.shadowing_site_correlation",
                r.shadowing_site_correlation != 0.0,
            ),
            ("radio.handover_margin_db", r.handover_margin_db != 0.0),
            (
                "radio.q_out_db",
                r.q_out_db != trackplan_radio::DEFAULT_Q_OUT_DB,
            ),
            (
                "radio.harq_max_tx",
                r.harq_max_tx != trackplan_radio::DEFAULT_HARQ_MAX_TX,
            ),
            ("radio.resource_blocks", r.resource_blocks.is_some()),
            (
                "radio.state_draws",
                r.state_draws != super::raw::DEFAULT_STATE_DRAWS,
            ),
            ("radio.wrap_around", r.wrap_around),
        ] {
            if given {
                return Err(field_error(
                    field,
                    "needs a cellular propagation model (uma-av, umi-av or rma-av)",
                ));
            }
        }
    }
    if cellular.is_none() && r.link != Default::default() {
        return Err(field_error(
            "radio.link",
            "downlink and both need a cellular propagation model (uma-av, umi-av or rma-av)",
        ));
    }
    Ok(Radio {
        frequency_hz,
        noise_plus_interference: Dbm(within(
            "radio.noise_plus_interference_dbm",
            r.noise_plus_interference_dbm,
            -250.0,
            50.0,
        )?),
        propagation,
        system_loss: Db(system_loss_db),
        link: LinkParams {
            bandwidth_hz,
            symbol_rate_hz: positive_within("radio.symbol_rate_hz", r.symbol_rate_hz, 1.0e12)?,
            frame_bits: uav.message_bytes * 8,
            decoder: r.decoder,
        },
        amc,
        amc_is_default,
        cellular,
    })
}

fn validate_geo(g: &RawGeo, area: &Area) -> Result<GeoOrigin, ScenarioError> {
    let origin = GeoOrigin {
        lat_deg: finite("geo.origin_lat_deg", g.origin_lat_deg)?,
        lon_deg: finite("geo.origin_lon_deg", g.origin_lon_deg)?,
        ground_alt_m: within(
            "geo.ground_alt_m",
            g.ground_alt_m,
            GROUND_ALT_RANGE_M.0,
            GROUND_ALT_RANGE_M.1,
        )?,
    };
    let max = MAX_ABS_LATITUDE_DEG;
    if !(-max..=max).contains(&origin.lat_deg) {
        return Err(field_error(
            "geo.origin_lat_deg",
            format!(
                "must be in [-{max}, {max}] (the local tangent plane is undefined at the poles), got {}",
                origin.lat_deg
            ),
        ));
    }
    let north_edge_deg = origin.lat_deg + area.height_m / M_PER_DEG_LAT;
    if north_edge_deg > max {
        return Err(field_error(
            "geo.origin_lat_deg",
            format!(
                "the area's north edge ({} m north of {}) reaches latitude {north_edge_deg:.2}; every point must lie within [-{max}, {max}]",
                area.height_m, origin.lat_deg
            ),
        ));
    }
    if !(-180.0..=180.0).contains(&origin.lon_deg) {
        return Err(field_error("geo.origin_lon_deg", "must be in [-180, 180]"));
    }
    Ok(origin)
}

/// Where positions are resolved: the area, and the geographic frame if the scenario has an origin.
struct Frame<'a> {
    area: &'a Area,
    plane: Option<&'a LocalTangentPlane>,
}

impl Frame<'_> {
    /// A latitude/longitude position of `field` on the area's plane. `lat_field` and `lon_field`
    /// name its two parts in messages.
    fn to_local(
        &self,
        field: &str,
        (lat_field, lon_field): (&str, &str),
        lat: f64,
        lon: f64,
    ) -> Result<PointM, ScenarioError> {
        let plane = self.plane.ok_or_else(|| {
            field_error(field, "latitude/longitude positions need a [geo] origin")
        })?;
        let geo = |e: GeoError| ScenarioError::Geo {
            field: field.to_string(),
            message: e.to_string(),
        };
        let lat = trackplan_geo::check_lat_deg(lat_field, lat).map_err(geo)?;
        let lon = trackplan_geo::check_lon_deg(lon_field, lon).map_err(geo)?;
        // A point beyond the plane's reach would be folded onto the area: refused.
        Ok(plane
            .to_local_near("position", lat, lon)
            .map_err(geo)?
            .into())
    }

    /// Refuses a point outside the area.
    fn inside(&self, field: &str, p: PointM) -> Result<PointM, ScenarioError> {
        let tol = 1e-9;
        let a = self.area;
        if p.x_m < -tol || p.y_m < -tol || p.x_m > a.width_m + tol || p.y_m > a.height_m + tol {
            return Err(field_error(
                field,
                format!(
                    "({}, {}) lies outside the area [0, {}] x [0, {}] m",
                    p.x_m, p.y_m, a.width_m, a.height_m
                ),
            ));
        }
        Ok(p)
    }
}

type Stations = ((f64, Db), Vec<Station>, StationSource);

fn validate_stations(
    raw: &RawStations,
    scenario_seed: u64,
    frame: &Frame,
    cellular: bool,
) -> Result<Stations, ScenarioError> {
    let default_height = positive_within("stations.height_m", raw.height_m, MAX_HEIGHT_M)?;
    let default_gain = gain("stations.antenna_gain_dbi", raw.antenna_gain_dbi)?;
    let sectors = |field: &str, azimuths: Option<&[f64]>| {
        if cellular {
            validate_sectors(field, &raw.sectors, azimuths)
        } else if azimuths.is_some() {
            Err(field_error(
                format!("{field}.azimuths_deg"),
                "sectors need a cellular propagation model (uma-av, umi-av or rma-av)",
            ))
        } else {
            Ok(Vec::new())
        }
    };
    let default_sectors = sectors("stations", None)?;
    let at_default = |p: PointM| Station {
        x_m: p.x_m,
        y_m: p.y_m,
        height_m: default_height,
        antenna_gain: default_gain,
        power: None,
        label: None,
        sectors: default_sectors.clone(),
    };
    let (stations, source) = match (&raw.random, raw.list.is_empty()) {
        (Some(_), false) => {
            return Err(field_error(
                "stations",
                "give either `random` or `list`, not both",
            ))
        }
        (None, true) => return Err(field_error(
            "stations",
            "no stations: give `random = { count = N }` or at least one [[stations.list]] entry",
        )),
        (Some(random), true) => {
            if random.count == 0 {
                return Err(field_error("stations.random.count", "must be at least 1"));
            }
            if random.count > MAX_RANDOM_STATIONS {
                return Err(field_error("stations.random.count", "at most 1000000"));
            }
            let seed = random.seed.unwrap_or(scenario_seed);
            let stations = random_positions(random.count, seed, frame.area)
                .into_iter()
                .map(|p| at_default(p.into()))
                .collect();
            let source = StationSource::Random {
                count: random.count,
                seed,
            };
            (stations, source)
        }
        (None, false) => {
            let stations = raw
                .list
                .iter()
                .enumerate()
                .map(|(k, s)| {
                    let field = format!("stations.list[{k}]");
                    let mut station = validate_station(&field, s, frame, &at_default)?;
                    if s.azimuths_deg.is_some() {
                        station.sectors = sectors(&field, s.azimuths_deg.as_deref())?;
                    }
                    Ok(station)
                })
                .collect::<Result<_, ScenarioError>>()?;
            (stations, StationSource::List)
        }
    };
    Ok(((default_height, default_gain), stations, source))
}

fn validate_station(
    field: &str,
    s: &RawStation,
    frame: &Frame,
    at_default: &impl Fn(PointM) -> Station,
) -> Result<Station, ScenarioError> {
    let position = match (s.x_m, s.y_m, s.lat_deg, s.lon_deg) {
        (Some(x), Some(y), None, None) => PointM::new(
            finite(&format!("{field}.x_m"), x)?,
            finite(&format!("{field}.y_m"), y)?,
        ),
        (None, None, Some(lat), Some(lon)) => frame.to_local(
            field,
            (&format!("{field}.lat_deg"), &format!("{field}.lon_deg")),
            lat,
            lon,
        )?,
        _ => {
            return Err(field_error(
                field,
                "give either x_m and y_m, or lat_deg and lon_deg",
            ))
        }
    };
    let mut station = at_default(frame.inside(&format!("{field} position"), position)?);
    if let Some(h) = s.height_m {
        station.height_m = positive_within(&format!("{field}.height_m"), h, MAX_HEIGHT_M)?;
    }
    if let Some(g) = s.antenna_gain_dbi {
        station.antenna_gain = gain(&format!("{field}.antenna_gain_dbi"), g)?;
    }
    if let Some(p) = s.power_dbm {
        station.power = Some(power(&format!("{field}.power_dbm"), p)?);
    }
    if let Some(label) = &s.label {
        check_name(&format!("{field}.label"), label)?;
    }
    station.label = s.label.clone();
    Ok(station)
}

fn validate_mission(m: &RawMission, frame: &Frame) -> Result<Mission, ScenarioError> {
    let point =
        |name: &str, metres: Option<[f64; 2]>, latlon: Option<[f64; 2]>, default: PointM| {
            let (m_field, ll_field) = (
                format!("mission.{name}_m"),
                format!("mission.{name}_latlon"),
            );
            match (metres, latlon) {
                (Some(_), Some(_)) => Err(field_error(
                    &m_field,
                    format!("give {name}_m or {name}_latlon, not both"),
                )),
                (Some([x, y]), None) => Ok(PointM::new(
                    finite(&format!("{m_field}[0]"), x)?,
                    finite(&format!("{m_field}[1]"), y)?,
                )),
                (None, Some([lat, lon])) => frame.to_local(
                    &ll_field,
                    (&format!("{ll_field}[0]"), &format!("{ll_field}[1]")),
                    lat,
                    lon,
                ),
                (None, None) => Ok(default),
            }
        };
    let area = frame.area;
    let origin_m = point("origin", m.origin_m, m.origin_latlon, PointM::new(0.0, 0.0))?;
    let destination_m = point(
        "destination",
        m.destination_m,
        m.destination_latlon,
        PointM::new(area.width_m, area.height_m),
    )?;
    frame.inside("mission.origin_m (O)", origin_m)?;
    frame.inside("mission.destination_m (D)", destination_m)?;
    let layout = trackplan_hex::HexLayout::new(area.au_radius_m);
    if layout.axial_containing(origin_m) == layout.axial_containing(destination_m) {
        return Err(field_error(
            "mission.destination_m (D)",
            format!(
                "({}, {}) lies in the same AU as O ({}, {}) at au_radius_m = {}: there is nothing to plan; move D or O",
                destination_m.x_m, destination_m.y_m, origin_m.x_m, origin_m.y_m, area.au_radius_m
            ),
        ));
    }
    check_delta("mission.delta", m.delta)?;
    Ok(Mission {
        origin_m,
        destination_m,
        delta: m.delta,
    })
}

/// `count` positions uniform over the area, from a ChaCha8 stream seeded with `seed` (x then y for
/// each station, so a layout is a prefix of any larger layout from the same seed).
pub fn random_positions(count: usize, seed: u64, area: &Area) -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let x = rng.random::<f64>() * area.width_m;
            let y = rng.random::<f64>() * area.height_m;
            (x, y)
        })
        .collect()
}

/// A name written into outputs (titles, KML, SVG, CSV): no control characters (XML 1.0 forbids most
/// of them, and none belongs in a title), at most [`MAX_NAME_CHARS`] characters.
fn check_name(field: &str, name: &str) -> Result<(), ScenarioError> {
    if let Some((k, c)) = name.chars().enumerate().find(|(_, c)| c.is_control()) {
        return Err(field_error(
            field,
            format!(
                "contains the control character U+{:04X} at character {k}; names may hold any printable text",
                c as u32
            ),
        ));
    }
    let n = name.chars().count();
    if n > MAX_NAME_CHARS {
        return Err(field_error(
            field,
            format!("is {n} characters long; at most {MAX_NAME_CHARS}"),
        ));
    }
    Ok(())
}

fn finite(field: &str, value: f64) -> Result<f64, ScenarioError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(field_error(
            field,
            format!("must be a finite number, got {value}"),
        ))
    }
}

/// A finite value in `[lo, hi]` (physically sensible limits, so that nothing downstream overflows).
fn within(field: &str, value: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
    let value = finite(field, value)?;
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(field_error(
            field,
            format!("must be in [{lo}, {hi}], got {value}"),
        ))
    }
}

fn positive(field: &str, value: f64) -> Result<f64, ScenarioError> {
    let value = finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(field_error(field, format!("must be > 0, got {value}")))
    }
}

/// A value > 0 and at most `hi`.
fn positive_within(field: &str, value: f64, hi: f64) -> Result<f64, ScenarioError> {
    within(field, positive(field, value)?, 0.0, hi)
}

fn power(field: &str, dbm: f64) -> Result<Dbm, ScenarioError> {
    Ok(Dbm(within(
        field,
        dbm,
        POWER_RANGE_DBM.0,
        POWER_RANGE_DBM.1,
    )?))
}

fn gain(field: &str, dbi: f64) -> Result<Db, ScenarioError> {
    Ok(Db(within(field, dbi, GAIN_RANGE_DBI.0, GAIN_RANGE_DBI.1)?))
}

/// More stations than AUs (beyond a thousand) cannot be told apart by the loss map, and each one
/// costs a hexagon mean in every AU near it: such a layout is refused rather than computed for
/// minutes.
fn check_station_density(area: &Area, stations: usize) -> Result<(), ScenarioError> {
    let aus = (area.width_m / (1.5 * area.au_radius_m) + 1.0)
        * (area.height_m / (1.732 * area.au_radius_m) + 1.0);
    let most = aus.max(1000.0);
    if stations as f64 > most {
        return Err(field_error(
            "stations",
            format!(
                "{stations} stations on about {aus:.0} AUs: at most one station per AU (or 1000) is supported"
            ),
        ));
    }
    Ok(())
}

/// A flight altitude above ground: > 0 and at most the largest height.
pub(crate) fn check_altitude(field: &str, altitude_m: f64) -> Result<f64, ScenarioError> {
    positive_within(field, altitude_m, MAX_HEIGHT_M)
}

/// delta must lie in (0, 1].
pub fn check_delta(field: &str, delta: f64) -> Result<f64, ScenarioError> {
    let delta = finite(field, delta)?;
    if delta > 0.0 && delta <= 1.0 {
        Ok(delta)
    } else {
        Err(field_error(
            field,
            format!("must be in (0, 1], got {delta}"),
        ))
    }
}
