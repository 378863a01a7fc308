//! Several networks: `[[networks]]`, each with its own name, `radio` and `stations`.
//!
//! A scenario has either the one network of its top-level `[radio]` and `[stations]` (every file
//! written before there were several networks), or a list of networks:
//!
//! ```toml
//! [[networks]]
//! name = "a"                 # letters, digits, `_` and `-`; unique; used in column names
//! [networks.radio]           # the fields of [radio]
//! propagation = "uma-av"
//! [networks.stations]        # the fields of [stations]
//! [[networks.stations.list]]
//! x_m = 500.0
//! y_m = 500.0
//!
//! [[networks]]
//! name = "wifi"
//! ...
//! ```
//!
//! A message is delivered when any network delivers it; `docs/model.md` says when the networks'
//! losses multiply. The stations of every network are one list in network order
//! ([`Scenario::stations`]); a network owns a range of it ([`Network::station_range`]).

use std::ops::Range;

use serde::{Deserialize, Serialize};
use trackplan_radio::Db;

use super::raw::{RawRadio, RawStations};
use super::strict;
use super::{field_error, Radio, Scenario, ScenarioError, StationSource};

/// Most networks of a scenario.
pub const MAX_NETWORKS: usize = 8;
/// Longest network name, characters.
const MAX_NETWORK_NAME_CHARS: usize = 32;

/// One `[[networks]]` entry as written.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawNetwork {
    /// The network's name (required): letters, digits, `_` and `-`, unique in the scenario.
    pub name: Option<String>,
    /// The network's radio: the fields of `[radio]`.
    #[serde(default, deserialize_with = "strict::table")]
    pub radio: RawRadio,
    /// The network's stations: the fields of `[stations]` (required).
    #[serde(default, deserialize_with = "strict::opt_table")]
    pub stations: Option<RawStations>,
}

/// One network of a validated scenario with several networks.
#[derive(Clone, Debug, PartialEq)]
pub struct Network {
    pub(crate) name: String,
    pub(crate) radio: Radio,
    /// Default height (m) and gain of the network's stations, as written back.
    pub(crate) station_defaults: (f64, Db),
    pub(crate) stations: Range<usize>,
    pub(crate) station_source: StationSource,
}

impl Network {
    /// The network's name (in column names: `p_loss_<name>`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The network's radio.
    pub fn radio(&self) -> &Radio {
        &self.radio
    }

    /// The network's stations: a range of [`Scenario::stations`].
    pub fn station_range(&self) -> Range<usize> {
        self.stations.clone()
    }

    /// Where the network's stations came from.
    pub fn station_source(&self) -> &StationSource {
        &self.station_source
    }
}

/// The seed of network `k`'s large-scale states: the scenario's seed for the first network (so
/// that it draws what it would draw alone), SplitMix64's finaliser of the seed and `k` for the
/// others (so that the networks' draws are independent, as the product of their losses assumes).
pub fn network_seed(seed: u64, k: usize) -> u64 {
    use trackplan_radio::mix64;
    if k == 0 {
        seed
    } else {
        mix64(mix64(seed) ^ mix64(k as u64))
    }
}

/// A network name: 1 to 32 letters, digits, `_` or `-` (it becomes part of column names).
pub(super) fn check_network_name(field: &str, name: &str) -> Result<(), ScenarioError> {
    let n = name.chars().count();
    if n == 0 || n > MAX_NETWORK_NAME_CHARS {
        return Err(field_error(
            field,
            format!("must be 1 to {MAX_NETWORK_NAME_CHARS} characters, got {n}"),
        ));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
    {
        return Err(field_error(
            field,
            format!(
                "{name:?} contains {c:?}: a network name (part of column names such as p_loss_{name}) may hold only letters, digits, `_` and `-`"
            ),
        ));
    }
    Ok(())
}

/// The error `e` of network `k`'s own fields, with the field named from the file's top:
/// `radio.load` becomes `networks[k].radio.load`.
pub(super) fn in_network(k: usize) -> impl Fn(ScenarioError) -> ScenarioError {
    move |e| match e {
        ScenarioError::Field { field, message } => ScenarioError::Field {
            field: format!("networks[{k}].{field}"),
            message,
        },
        ScenarioError::Geo { field, message } => ScenarioError::Geo {
            field: format!("networks[{k}].{field}"),
            message,
        },
        other => other,
    }
}

impl Scenario {
    /// The networks of a scenario written with `[[networks]]`, in file order; empty for a
    /// scenario of one network (`[radio]` and `[stations]`). With several networks,
    /// [`Scenario::radio`] is the first network's and [`Scenario::stations`] every network's, in
    /// network order.
    pub fn networks(&self) -> &[Network] {
        &self.networks
    }

    /// Whether any network of the scenario has a cellular model.
    pub fn is_cellular(&self) -> bool {
        self.radio.cellular.is_some() || self.networks.iter().any(|n| n.radio.cellular.is_some())
    }

    /// The radio of the network that station `index` (into [`Scenario::stations`]) belongs to.
    pub fn radio_of_station(&self, index: usize) -> &Radio {
        self.networks
            .iter()
            .find(|n| n.stations.contains(&index))
            .map_or(&self.radio, |n| &n.radio)
    }

    /// Network `k` as a scenario of its own: its radio and stations, the seed of its states
    /// ([`network_seed`]), and everything else the scenario's. Station `j` of the view is station
    /// `station_range().start + j` of the scenario.
    pub(crate) fn network_view(&self, k: usize) -> Scenario {
        let n = &self.networks[k];
        Scenario {
            name: self.name.clone(),
            seed: network_seed(self.seed, k),
            area: self.area.clone(),
            uav: self.uav.clone(),
            radio: n.radio.clone(),
            station_defaults: n.station_defaults,
            stations: self.stations[n.stations.clone()].to_vec(),
            station_source: n.station_source.clone(),
            mission: self.mission.clone(),
            geo: self.geo,
            flight: self.flight.clone(),
            terrain: self.terrain.clone(),
            terrain_model: self.terrain_model.clone(),
            buildings: self.buildings.clone(),
            buildings_model: self.buildings_model.clone(),
            los_source: self.los_source,
            los_source_given: self.los_source_given,
            networks: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{city_two_operators, to_toml, Preset, RawScenario};

    /// A scenario of two paper networks over a small area, with `extra` after them.
    fn two(extra: &str) -> String {
        format!(
            "[area]\nwidth_m = 100.0\nheight_m = 100.0\n\n\
             [[networks]]\nname = \"a\"\n[networks.stations]\n\
             [[networks.stations.list]]\nx_m = 10.0\ny_m = 10.0\nlabel = \"one\"\n\n\
             [[networks]]\nname = \"b\"\n[networks.radio]\nfrequency_hz = 5.0e9\n[networks.stations]\n\
             [[networks.stations.list]]\nx_m = 90.0\ny_m = 90.0\nlabel = \"two\"\n{extra}"
        )
    }

    #[test]
    fn a_list_of_networks_reads_into_one_station_list_and_writes_back() {
        let sc = Scenario::from_toml(&two("")).unwrap();
        assert_eq!(sc.networks().len(), 2);
        assert_eq!(sc.stations().len(), 2);
        assert_eq!(sc.networks()[1].station_range(), 1..2);
        assert_eq!(sc.networks()[1].radio().frequency_hz, 5.0e9);
        assert_eq!(sc.radio_of_station(1).frequency_hz, 5.0e9);
        assert_eq!(sc.radio().frequency_hz, 2.4e9);
        let view = sc.network_view(1);
        assert_eq!(view.stations()[0].x_m, 90.0);
        assert_eq!(view.seed(), network_seed(sc.seed(), 1));
        assert_ne!(view.seed(), sc.seed());
        assert_eq!(sc.network_view(0).seed(), sc.seed());
        // The built-in AMC table is written out, so it reads back as a table of its own.
        let same_table = |mut s: Scenario| {
            s.radio.amc_is_default = true;
            for n in &mut s.networks {
                n.radio.amc_is_default = true;
            }
            s
        };
        assert_eq!(same_table(Scenario::from_toml(&to_toml(&sc)).unwrap()), sc);
        let city = city_two_operators(7).validate().unwrap();
        assert_eq!(city.stations().len(), 38);
        let back = Scenario::from_toml(&to_toml(&city)).unwrap();
        assert_eq!(back, city);
        // Both operators wrap around their own layout.
        for n in city.networks() {
            assert_eq!(
                n.radio()
                    .cellular
                    .as_ref()
                    .unwrap()
                    .wrap_translations()
                    .len(),
                6
            );
        }
        // One network in the list is a scenario of one network, but written as a list.
        let text = two("");
        let first = text.split("\n[[networks]]\nname = \"b\"").next().unwrap();
        let one = Scenario::from_toml(first).unwrap();
        assert_eq!(one.networks().len(), 1);
        assert_eq!(
            same_table(Scenario::from_toml(&to_toml(&one)).unwrap()),
            one
        );
    }

    #[test]
    fn bad_network_lists_are_refused_naming_the_field() {
        let single = "[[stations.list]]\nx_m = 1.0\ny_m = 1.0\n";
        let cases: Vec<(String, &str)> = vec![
            (format!("networks = []\n{}", "[stations]\n".to_string() + single), "networks"),
            (two("").replace("name = \"b\"", "name = \"a\""), "networks[1].name"),
            (two("").replacen("name = \"a\"\n", "", 1), "networks[0].name"),
            (two("").replace("name = \"b\"", "name = \"b c\""), "networks[1].name"),
            (
                two("").replace("[networks.radio]\nfrequency_hz = 5.0e9\n[networks.stations]\n[[networks.stations.list]]\nx_m = 90.0\ny_m = 90.0\nlabel = \"two\"\n", ""),
                "networks[1].stations",
            ),
            (two("").replace("label = \"two\"", "label = \"one\""), "networks[1].stations.list[0].label"),
            (two("").replace("frequency_hz = 5.0e9", "frequency_hz = -1.0"), "networks[1].radio.frequency_hz"),
            (two("").replace("x_m = 90.0", "x_m = 190.0"), "networks[1].stations.list[0] position"),
            (format!("[stations]\n{single}\n{}", two("")), "stations"),
            (format!("[radio]\nload = 0.9\n{}", two("")), "radio"),
            (two("").replace("frequency_hz = 5.0e9", "frequency = 5.0e9"), "frequency"),
            (two("").replace("name = \"b\"", "name = \"b\"\nwhat = 1"), "what"),
        ];
        for (text, field) in cases {
            let err = Scenario::from_toml(&text).unwrap_err().to_string();
            assert!(err.contains(field), "{field}: {err}\n{text}");
        }
        // Wrap-around, heights and the like are checked per network too.
        let mut raw = city_two_operators(7);
        raw.networks.as_mut().unwrap()[1]
            .stations
            .as_mut()
            .unwrap()
            .list
            .pop();
        let err = raw.validate().unwrap_err().to_string();
        assert!(err.contains("networks[1].radio.wrap_around"), "{err}");
        let mut raw = city_two_operators(7);
        raw.uav.altitude_m = 400.0;
        let err = raw.validate().unwrap_err().to_string();
        assert!(
            err.contains("networks[0]") && err.contains("uav.altitude_m"),
            "{err}"
        );
        // A scenario of one network is unchanged by all this.
        let city = RawScenario::preset(Preset::City, 0, 7);
        assert!(city.networks.is_none());
        assert!(city.validate().unwrap().networks().is_empty());
    }
}
