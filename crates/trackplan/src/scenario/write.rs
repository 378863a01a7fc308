//! Writing a scenario back as a complete, commented TOML file.

use trackplan_radio::{Decoder, LinkDirection, Mcs, RangePolicy};

use super::{Radio, Scenario, Station, StationSource};

/// A complete, commented TOML scenario that [`Scenario::from_toml`] reads back to the same scenario.
/// Stations are written as an explicit list (a random layout is resolved), with the layout's origin in
/// a comment.
pub fn to_toml(s: &Scenario) -> String {
    let mut out = String::new();
    let mut line = |text: &str| {
        out.push_str(text);
        out.push('\n');
    };
    line(
        "# trackplan scenario. Units are in the field names: _m metres, _dbm, _db, _dbi, _hz, _s.",
    );
    line("# Positions are metres on the area's plane: x east, y north, (0, 0) the south-west corner.");
    line(&format!("name = {}", toml_str(&s.name)));
    line("# Seed recorded in every output (and the seed of a `random` station layout that gives none).");
    line(&format!("seed = {}", s.seed));
    line("");
    line("[area]");
    line(&format!("width_m = {}", f(s.area.width_m)));
    line(&format!("height_m = {}", f(s.area.height_m)));
    line("# Circumradius (= side) of the flat-topped hexagonal Area Units.");
    line(&format!("au_radius_m = {}", f(s.area.au_radius_m)));
    line("# Which hexagons are AUs: centres (those whose centre is in the area, the paper's rule) or");
    line("# cover (every hexagon that overlaps the area, so that every point lies in an AU).");
    line(&format!("au_set = {}", toml_str(s.area.au_set.name())));
    line("");
    line("[uav]");
    match &s.flight.amsl_altitudes_m {
        Some(amsl) => {
            line("# Layers are altitudes above mean sea level (the elevation model's datum).");
            line("altitude_reference = \"amsl\"");
            line(&format!("altitude_m = {}", f(amsl[0])));
        }
        None => {
            line("# Flight altitude above ground (= transmit antenna height Ht).");
            line(&format!("altitude_m = {}", f(s.uav.altitude_m)));
        }
    }
    line(&format!("tx_power_dbm = {}", f(s.uav.tx_power.0)));
    line(&format!("antenna_gain_dbi = {}", f(s.uav.antenna_gain.0)));
    line("# Constant ground speed S (Table 1 gives none; default 10 m/s).");
    line(&format!("speed_m_per_s = {}", f(s.uav.speed_m_per_s)));
    line("# One position message every T seconds (PckRate = 1/T).");
    line(&format!("message_period_s = {}", f(s.uav.message_period_s)));
    line("# Message (MPDU) size D.");
    line(&format!("message_bytes = {}", s.uav.message_bytes));
    line(
        "# Steepest glide slope of a fixed-wing landing approach in mission files, degrees (PX4's",
    );
    line("# FW_LND_ANG): the approach waypoint is at least altitude / tan(slope) from D.");
    line(&format!(
        "landing_slope_deg = {}",
        f(s.uav.landing_slope_deg)
    ));
    write_flight(&mut line, s);
    line("");
    if s.networks.is_empty() {
        write_radio(
            &mut line,
            &s.radio,
            "",
            s.los_source_given.then(|| s.los_source.name()),
        );
    }
    if let Some(g) = s.geo {
        line(
            "# Geographic origin: the area's south-west corner (0, 0); WGS84 degrees, metres AMSL.",
        );
        line("[geo]");
        line(&format!("origin_lat_deg = {}", f(g.lat_deg)));
        line(&format!("origin_lon_deg = {}", f(g.lon_deg)));
        line(&format!("ground_alt_m = {}", f(g.ground_alt_m)));
        line("");
    }
    if let Some(t) = &s.terrain {
        line("# The elevation model under the area (a GeoTIFF, relative to this file).");
        line("[terrain]");
        line(&format!("dem = {}", toml::Value::String(t.dem.clone())));
        line("");
    }
    if let Some(b) = &s.buildings {
        line(
            "# Building footprints with heights above the ground (GeoJSON, relative to this file).",
        );
        line("[buildings]");
        line(&format!("file = {}", toml::Value::String(b.file.clone())));
        if b.crs == trackplan_geo::BuildingCrs::Local {
            line("crs = \"local\"");
        }
        line("");
    }
    line("[mission]");
    line("# O and D, snapped to the AUs that contain them (with [geo], origin_latlon = [LAT, LON] and");
    line("# destination_latlon may replace them).");
    line(&format!(
        "origin_m = [{}, {}]",
        f(s.mission.origin_m.x_m),
        f(s.mission.origin_m.y_m)
    ));
    line(&format!(
        "destination_m = [{}, {}]",
        f(s.mission.destination_m.x_m),
        f(s.mission.destination_m.y_m)
    ));
    line("# Required expected ratio of delivered position messages, in (0, 1].");
    line(&format!("delta = {}", f(s.mission.delta)));
    if let Some((threshold, max_s)) = s.flight.gap {
        line("# Longest time the drone may fly in outage (moves losing at least gap_loss_threshold).");
        line(&format!("max_gap_s = {}", f(max_s)));
        line(&format!("gap_loss_threshold = {}", f(threshold)));
    }
    line("");
    write_airspace(&mut line, s);
    if s.networks.is_empty() {
        write_stations(
            &mut line,
            &s.radio,
            s.station_defaults,
            &s.station_source,
            &s.stations,
            "",
        );
    }
    for n in &s.networks {
        line("# A network: its name (in column names), its radio and its stations.");
        line("[[networks]]");
        line(&format!("name = {}", toml_str(&n.name)));
        line("");
        write_radio(
            &mut line,
            &n.radio,
            "networks.",
            s.los_source_given.then(|| s.los_source.name()),
        );
        write_stations(
            &mut line,
            &n.radio,
            n.station_defaults,
            &n.station_source,
            &s.stations[n.stations.clone()],
            "networks.",
        );
        line("");
    }
    out
}

/// `[radio]` (`prefix` `networks.`: a network's), ending with a blank line.
/// `los_source`: the scenario's `[radio] los_source` when the file gave it.
fn write_radio(line: &mut impl FnMut(&str), radio: &Radio, prefix: &str, los_source: Option<&str>) {
    line(&format!("[{prefix}radio]"));
    line(&format!("frequency_hz = {}", f(radio.frequency_hz)));
    line("# Noise plus interference at the station, constant (eq. 9).");
    line(&format!(
        "noise_plus_interference_dbm = {}",
        f(radio.noise_plus_interference.0)
    ));
    line("# crossover (Friis up to 4 pi Ht Hr / lambda, two-ray beyond; continuous), fresnel (the paper's");
    line("# first-Fresnel-zone rule; jumps at its switch), free-space or two-ray (forced).");
    if radio.cellular.is_some() {
        line("# uma-av, umi-av, rma-av: the 3GPP aerial channels of TR 36.777 Annex B (cellular).");
    }
    line(&format!("propagation = {}", toml_str(radio.model().name())));
    if let Some(c) = &radio.cellular {
        line("# Which links a position message needs: uplink (the station hears the drone against");
        line("# noise_plus_interference_dbm), downlink (the drone hears its sector against kTB + NF plus");
        line("# load x the other sectors) or both.");
        line(&format!(
            "link = {}",
            toml_str(match c.direction {
                LinkDirection::Uplink => "uplink",
                LinkDirection::Downlink => "downlink",
                LinkDirection::Both => "both",
            })
        ));
        line(&format!("sector_power_dbm = {}", f(c.sector_power.0)));
        line(&format!(
            "uav_noise_figure_db = {}",
            f(c.uav_noise_figure.0)
        ));
        line(&format!("load = {}", f(c.load.get())));
        if c.pathloss_offset().0 != 0.0 {
            line("# Added to every station-to-drone path loss, LoS and NLoS (calibration), dB.");
            line(&format!(
                "pathloss_offset_db = {}",
                f(c.pathloss_offset().0)
            ));
        }
        if c.shadowing_scale() != 1.0 {
            line("# Multiplies the shadow-fading sigmas, LoS and NLoS (calibration).");
            line(&format!("shadowing_scale = {}", f(c.shadowing_scale())));
        }
        if c.shadowing_site_correlation != 0.0 {
            line("# Correlation of the shadowing of different sites.");
            line(&format!(
                "shadowing_site_correlation = {}",
                f(c.shadowing_site_correlation)
            ));
        }
        if c.handover_margin.0 != 0.0 {
            line("# A state keeps the mean-power server unless another is stronger by this, dB.");
            line(&format!("handover_margin_db = {}", f(c.handover_margin.0)));
        }
        if c.q_out.0 != trackplan_radio::DEFAULT_Q_OUT_DB {
            line("# Below this SINR the control channel fails: the message is lost, dB.");
            line(&format!("q_out_db = {}", f(c.q_out.0)));
        }
        if c.harq_max_tx != trackplan_radio::DEFAULT_HARQ_MAX_TX {
            line("# Transmissions of a transport block (HARQ, chase combining).");
            line(&format!("harq_max_tx = {}", c.harq_max_tx));
        }
        if c.resource_blocks_given {
            line("# Resource blocks allocated to a message.");
            line(&format!("resource_blocks = {}", c.resource_blocks));
        }
        if c.state_draws != super::raw::DEFAULT_STATE_DRAWS {
            line("# Large-scale states drawn per AU and altitude (seeded from `seed`).");
            line(&format!("state_draws = {}", c.state_draws));
        }
        if c.wrap_around() {
            line("# The hexagonal layout is tiled around itself (3GPP wrap-around).");
            line("wrap_around = true");
        }
        line(&format!(
            "range_policy = {}",
            toml_str(match c.range_policy {
                RangePolicy::Strict => "strict",
                RangePolicy::Clamp => "clamp",
            })
        ));
    }
    if let Some(los) = los_source {
        line(
            "# LoS from the terrain and buildings (map) or the model's probability (statistical).",
        );
        line(&format!("los_source = {}", toml_str(los)));
    }
    line("# System loss L of the two-ray and free-space models, dB (>= 0).");
    line(&format!("system_loss_db = {}", f(radio.system_loss.0)));
    line("# Es/N0 = SINR * B / R: B the channel bandwidth, R the symbol rate (52 data subcarriers x 250 k");
    line("# OFDM symbols/s for 802.11n at 20 MHz, 800 ns guard interval).");
    line(&format!("bandwidth_hz = {}", f(radio.link.bandwidth_hz)));
    line(&format!(
        "symbol_rate_hz = {}",
        f(radio.link.symbol_rate_hz)
    ));
    line("# paper: eq. 12, up to (n - k)/2 bit errors corrected (a Singleton bound, very optimistic);");
    line("# nist: ns-3's NistErrorRateModel for the 802.11 convolutional code (realistic).");
    line(&format!(
        "decoder = {}",
        toml_str(match radio.link.decoder {
            Decoder::Paper => "paper",
            Decoder::Nist => "nist",
        })
    ));
    if radio.cellular.is_some() {
        line("# Link adaptation: the LTE CQI table (TS 36.213 Table 7.2.3-1) with its block-error curves.");
        line("");
    } else {
        write_amc(line, radio);
    }
}

/// `[stations]` (`prefix` `networks.`: a network's) and its list.
fn write_stations(
    line: &mut impl FnMut(&str),
    radio: &Radio,
    defaults: (f64, trackplan_radio::Db),
    source: &StationSource,
    stations: &[Station],
    prefix: &str,
) {
    line(&format!("[{prefix}stations]"));
    line("# Defaults for every station below. Each station entry has x_m and y_m (or, with");
    line("# [geo], lat_deg and lon_deg) and may set height_m, antenna_gain_dbi, power_dbm (the transmit");
    line("# power of the link with this station, default the UAV's) and label.");
    line(&format!("height_m = {}", f(defaults.0)));
    line(&format!("antenna_gain_dbi = {}", f(defaults.1 .0)));
    if let Some(c) = &radio.cellular {
        let d = &c.sector_defaults;
        line("# Sectors of every station without azimuths_deg of its own (TR 38.901 antennas):");
        line("# azimuths counter-clockwise from east, tilts positive down, a vertical array of elements.");
        line(&format!("[{prefix}stations.sectors]"));
        line(&format!("azimuths_deg = {}", f_list(&d.azimuths_deg)));
        line(&format!("mech_tilt_deg = {}", f(d.mech_tilt_deg)));
        line(&format!("elec_tilt_deg = {}", f(d.elec_tilt_deg)));
        line(&format!("elements = {}", d.elements));
        line(&format!(
            "spacing_wavelengths = {}",
            f(d.spacing_wavelengths)
        ));
        if d.vertical == trackplan_radio::VerticalPattern::Envelope {
            line("# The vertical pattern: the smooth envelope (TR 36.814 style) instead of the array.");
            line("vertical = \"envelope\"");
        }
    }
    match source {
        StationSource::Random { count, seed } => line(&format!(
            "# {count} stations drawn uniformly over the area with seed {seed}; to draw them anew, replace\n\
             # the list with: random = {{ count = {count}, seed = {seed} }}"
        )),
        StationSource::List => line(&format!("# {} stations.", stations.len())),
    }
    for st in stations {
        line("");
        line(&format!("[[{prefix}stations.list]]"));
        if let Some(label) = &st.label {
            line(&format!("label = {}", toml_str(label)));
        }
        line(&format!("x_m = {}", f(st.x_m)));
        line(&format!("y_m = {}", f(st.y_m)));
        if st.height_m != defaults.0 {
            line(&format!("height_m = {}", f(st.height_m)));
        }
        if st.antenna_gain != defaults.1 {
            line(&format!("antenna_gain_dbi = {}", f(st.antenna_gain.0)));
        }
        if let Some(p) = st.power {
            line(&format!("power_dbm = {}", f(p.0)));
        }
        if let Some(c) = &radio.cellular {
            let azimuths: Vec<f64> = st.sectors.iter().map(|x| x.azimuth_deg).collect();
            if azimuths != c.sector_defaults.azimuths_deg {
                line(&format!("azimuths_deg = {}", f_list(&azimuths)));
            }
        }
    }
}

/// The flight fields of `[uav]` that differ from the paper's single layer and speed.
fn write_flight(line: &mut impl FnMut(&str), s: &Scenario) {
    let fl = &s.flight;
    if fl.altitudes_m.len() > 1 {
        match &fl.amsl_altitudes_m {
            Some(amsl) => {
                line("# Altitude layers AMSL (replace altitude_m): the planner picks the layer.");
                line(&format!("altitudes_m = {}", f_list(amsl)));
            }
            None => {
                line("# Altitude layers above ground (replace altitude_m): the planner picks the layer.");
                line(&format!("altitudes_m = {}", f_list(&fl.altitudes_m)));
            }
        }
    }
    if fl.speeds_m_per_s.len() > 1 {
        line("# Speeds of horizontal moves (replace speed_m_per_s): the planner picks the speed.");
        line(&format!("speeds_m_per_s = {}", f_list(&fl.speeds_m_per_s)));
    }
    if !fl.is_3d() {
        return;
    }
    line("# Vertical moves: take-off at O, landing at D, layer changes.");
    line(&format!(
        "climb_rate_m_per_s = {}",
        f(fl.climb_rate_m_per_s)
    ));
    line(&format!(
        "descent_rate_m_per_s = {}",
        f(fl.descent_rate_m_per_s)
    ));
    line("# Rotary-wing propulsion (Zeng, Xu and Zhang 2019): the weight is (mass + payload) g.");
    line(&format!("mass_kg = {}", f(fl.mass_kg)));
    line(&format!("payload_kg = {}", f(fl.payload_kg)));
    if let Some(m) = fl.max_takeoff_mass_kg {
        line(&format!("max_takeoff_mass_kg = {}", f(m)));
    }
    if let Some(wh) = fl.battery_wh {
        line("# The battery and the share kept in reserve: the energy budget of the plan.");
        line(&format!("battery_wh = {}", f(wh)));
        line(&format!("battery_reserve = {}", f(fl.battery_reserve)));
    }
}

/// `[airspace]` when it differs from the default (120 m, no zone).
fn write_airspace(line: &mut impl FnMut(&str), s: &Scenario) {
    let fl = &s.flight;
    if fl.zones.is_empty() && fl.max_altitude_m == super::flight::DEFAULT_MAX_ALTITUDE_M {
        return;
    }
    line("# Restricted airspace: the highest layer allowed and the no-fly zones (metres).");
    line("[airspace]");
    line(&format!("max_altitude_m = {}", f(fl.max_altitude_m)));
    for z in &fl.zones {
        line("");
        line("[[airspace.no_fly]]");
        line(&format!("name = {}", toml_str(z.name())));
        let pts: Vec<String> = z
            .polygon()
            .iter()
            .map(|p| format!("[{}, {}]", f(p.x_m), f(p.y_m)))
            .collect();
        line(&format!("polygon_m = [{}]", pts.join(", ")));
        if z.floor_m() > 0.0 {
            line(&format!("floor_m = {}", f(z.floor_m())));
        }
        if z.ceiling_m().is_finite() {
            line(&format!("ceiling_m = {}", f(z.ceiling_m())));
        }
    }
    line("");
}

/// The 802.11n-style AMC table of the paper's models.
fn write_amc(line: &mut impl FnMut(&str), radio: &Radio) {
    line("# AMC table: the highest MCS whose SINR threshold is met is used; below the lowest, no link.");
    if radio.amc_is_default {
        line("# (this is the built-in 802.11n 20 MHz single-stream table; remove it to use the default)");
    }
    line("amc = [");
    for m in &radio.amc {
        line(&format!(
            "  {{ name = {}, modulation = {}, code_rate = {}, rate_mbps = {}, min_sinr_db = {} }},",
            toml_str(&m.name),
            toml_str(&serde_plain_modulation(m)),
            f(m.code_rate),
            f(m.rate_mbps),
            f(m.min_sinr_db)
        ));
    }
    line("]");
    line("");
}

/// A list of floats as TOML.
fn f_list(xs: &[f64]) -> String {
    let items: Vec<String> = xs.iter().map(|&x| f(x)).collect();
    format!("[{}]", items.join(", "))
}

fn serde_plain_modulation(m: &Mcs) -> String {
    serde_json::to_value(m.modulation)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// A float as TOML: shortest round-trip form, always with a decimal point or exponent.
fn f(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn toml_str(s: &str) -> String {
    // TOML basic strings share JSON's escapes for everything we write.
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".to_string())
}
