//! The built-in scenarios.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::raw::{
    default_bs_gain, default_bs_height, RawArea, RawMission, RawRadio, RawRandomLayout,
    RawScenario, RawStations, RawUav,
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
}

impl Preset {
    /// Every preset, in the order the help lists them.
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Demo];

    /// The preset's name as written in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Demo => "demo",
        }
    }

    /// One line saying what the preset is (for `--help`).
    pub fn about(self) -> &'static str {
        match self {
            Preset::Paper => "Table 1 of the paper as printed",
            Preset::Demo => "Table 1 with EIRP capped at 20 dBm (0 dBi antennas): coverage holes",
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
#[error("unknown preset `{0}`: use one of paper, demo")]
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
/// Default seed of a preset without `--seed`.
pub const DEFAULT_SEED: u64 = 7;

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
            },
            mission: RawMission::default(),
            geo: None,
        };
        if preset == Preset::Demo {
            raw.uav.antenna_gain_dbi = 0.0;
            raw.stations.antenna_gain_dbi = 0.0;
        }
        raw
    }
}
