//! The built-in scenarios.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use trackplan_radio::{AerialScenario, LinkDirection};

use super::cellular::PropagationModel;
use super::flight::RawZone;
use super::network::RawNetwork;
use super::raw::{
    default_bs_gain, default_bs_height, RawArea, RawMission, RawRadio, RawRandomLayout,
    RawScenario, RawStation, RawStations, RawUav,
};

/// The built-in scenarios.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// Table 1 of the paper as printed, with the defaults of `docs/model.md` where it is silent.
    Paper,
    /// Table 1 with one change: EIRP capped at 20 dBm (the European limit at 2.4 GHz), that is 0 dBi
    /// antennas at both ends instead of 10 dBi. It gives coverage holes at 5 stations and almost none
    /// at 35.
    Demo,
    /// A cellular city: 19 tri-sector sites on the 3GPP urban-macro hexagonal layout (500 m between
    /// sites) at 25 m over 2 km x 2 km, 2 GHz, 10 MHz, the UMa-AV aerial channel, messages that need
    /// both the uplink and the downlink.
    City,
}

impl Preset {
    /// Every preset, in the order the help lists them.
    pub const ALL: [Preset; 3] = [Preset::Paper, Preset::Demo, Preset::City];

    /// The preset's name as written in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Demo => "demo",
            Preset::City => "city",
        }
    }

    /// Whether the preset's stations are a random layout (`--bs`, `--seed`); `city` has a fixed one.
    pub fn has_random_layout(self) -> bool {
        self != Preset::City
    }

    /// One line saying what the preset is (for `--help`).
    pub fn about(self) -> &'static str {
        match self {
            Preset::Paper => "Table 1 of the paper as printed",
            Preset::Demo => "Table 1 with EIRP capped at 20 dBm (0 dBi antennas): coverage holes",
            Preset::City => "19 tri-sector LTE sites, 500 m apart, UMa-AV, uplink and downlink",
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown preset name.
#[derive(Debug, thiserror::Error)]
#[error("unknown preset `{0}`: use one of paper, demo, city")]
pub struct UnknownPreset(pub String);

impl FromStr for Preset {
    type Err = UnknownPreset;

    fn from_str(s: &str) -> Result<Preset, UnknownPreset> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| UnknownPreset(s.to_string()))
    }
}

/// Default number of stations of a preset without `--bs`.
pub const DEFAULT_STATION_COUNT: usize = 25;

impl RawScenario {
    /// The raw form of a preset.
    pub fn preset(preset: Preset, count: usize, seed: u64) -> RawScenario {
        let mut raw = RawScenario {
            name: preset.name().to_string(),
            seed,
            area: RawArea::default(),
            uav: RawUav::default(),
            radio: RawRadio::default(),
            stations: RawStations {
                height_m: default_bs_height(),
                antenna_gain_dbi: default_bs_gain(),
                random: Some(RawRandomLayout {
                    count,
                    seed: Some(seed),
                }),
                list: Vec::new(),
                sectors: Default::default(),
            },
            mission: RawMission::default(),
            geo: None,
            airspace: Default::default(),
            terrain: None,
            buildings: None,
            networks: None,
        };
        match preset {
            Preset::Paper => {}
            Preset::Demo => {
                raw.uav.antenna_gain_dbi = 0.0;
                raw.stations.antenna_gain_dbi = 0.0;
            }
            Preset::City => city(&mut raw),
        }
        raw
    }
}

/// Distance between neighbouring sites of the `city` preset, m (3GPP urban macro).
pub const CITY_SITE_DISTANCE_M: f64 = 500.0;

/// The `city` preset: 19 sites (a centre and two hexagonal rings) over 2 km x 2 km. Powers and
/// noise as in the 3GPP aerial-vehicle evaluations: 46 dBm per sector, a 23 dBm drone with a 0 dBi
/// antenna, a 9 dB noise figure in the drone, and at the station kTB (-104 dBm at 10 MHz) plus a 5
/// dB noise figure and 3 dB of interference rise: -96 dBm. Half of the other sectors' power
/// interferes (load 0.5). The drone flies at 50 m.
fn city(raw: &mut RawScenario) {
    let side_m = 2000.0;
    let centre = (side_m / 2.0, side_m / 2.0);
    raw.area = RawArea {
        width_m: side_m,
        height_m: side_m,
        au_radius_m: 10.0,
        // Not the paper's area: every point of it lies in an AU.
        au_set: trackplan_hex::AuSet::Cover,
    };
    raw.uav.altitude_m = 50.0;
    raw.uav.tx_power_dbm = 23.0;
    raw.uav.antenna_gain_dbi = 0.0;
    raw.radio.frequency_hz = 2.0e9;
    raw.radio.bandwidth_hz = 10.0e6;
    raw.radio.propagation = PropagationModel::Aerial(AerialScenario::UmaAv);
    raw.radio.link = LinkDirection::Both;
    raw.radio.noise_plus_interference_dbm = -96.0;
    raw.radio.wrap_around = true;
    raw.stations.height_m = 25.0;
    raw.stations.antenna_gain_dbi = 0.0;
    raw.stations.random = None;
    raw.stations.list = city_sites(centre, CITY_SITE_DISTANCE_M)
        .into_iter()
        .enumerate()
        .map(|(k, (x, y))| RawStation {
            x_m: Some(x),
            y_m: Some(y),
            label: Some(format!("site {k}")),
            ..RawStation::default()
        })
        .collect();
}

/// The 19 sites of a two-ring hexagonal layout around `centre`, `d` apart: the centre, six at `d`,
/// six at `2d` and six at `sqrt(3) d` between them.
pub fn city_sites(centre: (f64, f64), d: f64) -> Vec<(f64, f64)> {
    let at = |r: f64, deg: f64| {
        let a = deg.to_radians();
        // Rounded to the millimetre, so that the written file reads back exactly.
        let round = |v: f64| (v * 1000.0).round() / 1000.0;
        (round(centre.0 + r * a.cos()), round(centre.1 + r * a.sin()))
    };
    let mut sites = vec![centre];
    sites.extend((0..6).map(|k| at(d, 60.0 * k as f64)));
    for k in 0..6 {
        sites.push(at(2.0 * d, 60.0 * k as f64));
        sites.push(at(3f64.sqrt() * d, 60.0 * k as f64 + 30.0));
    }
    sites
}

/// The 3-D part of `trackplan demo`: the `city` preset at a = 25 m, flown at 30, 60, 90 or 120 m at
/// 10 or 15 m/s on a 60 Wh battery (20 % reserve), around a stadium closed to drones up to 100 m.
pub fn city_3d_demo(seed: u64) -> RawScenario {
    let mut raw = RawScenario::preset(Preset::City, 0, seed);
    raw.name = "city-3d".to_string();
    raw.area.au_radius_m = 25.0;
    raw.uav.altitudes_m = Some(vec![30.0, 60.0, 90.0, 120.0]);
    raw.uav.speeds_m_per_s = Some(vec![10.0, 15.0]);
    raw.uav.battery_wh = Some(60.0);
    raw.airspace.no_fly = vec![RawZone {
        name: Some("stadium".to_string()),
        polygon_m: Some(vec![
            vec![800.0, 800.0],
            vec![1200.0, 800.0],
            vec![1200.0, 1200.0],
            vec![800.0, 1200.0],
        ]),
        polygon_latlon: None,
        floor_m: None,
        ceiling_m: Some(100.0),
    }];
    raw
}

/// The `city` preset served by two operators (`[[networks]]`): `a`, the preset's 19 sites, and
/// `b`, the same layout turned by 30° about the area's centre (its sectors too), so that b's
/// sites stand between a's; the two share only the centre mast. Both are LTE at 2 GHz with the
/// preset's settings.
pub fn city_two_operators(seed: u64) -> RawScenario {
    let city = RawScenario::preset(Preset::City, 0, seed);
    let mut b = city.stations.clone();
    let (cx, cy) = (1000.0, 1000.0);
    let (sin, cos) = 30f64.to_radians().sin_cos();
    let round = |v: f64| (v * 1000.0).round() / 1000.0;
    for (k, st) in b.list.iter_mut().enumerate() {
        let (x, y) = (st.x_m.unwrap_or(cx) - cx, st.y_m.unwrap_or(cy) - cy);
        st.x_m = Some(round(cx + x * cos - y * sin));
        st.y_m = Some(round(cy + x * sin + y * cos));
        st.label = Some(format!("b site {k}"));
    }
    for az in &mut b.sectors.azimuths_deg {
        *az += 30.0;
    }
    let mut raw = city.clone();
    raw.name = "city-two-operators".to_string();
    raw.radio = RawRadio::default();
    raw.stations = RawStations::default();
    raw.networks = Some(vec![
        RawNetwork {
            name: Some("a".to_string()),
            radio: city.radio.clone(),
            stations: Some(city.stations.clone()),
        },
        RawNetwork {
            name: Some("b".to_string()),
            radio: city.radio,
            stations: Some(b),
        },
    ]);
    raw
}
