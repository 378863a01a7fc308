//! The cellular part of a scenario: a 3GPP aerial channel (TR 36.777 Annex B) instead of the
//! paper's free-space rules, sectored stations (TR 38.901 antennas), the link direction, thermal
//! noise and downlink interference, and the LTE CQI table.
//!
//! A scenario is cellular when `[radio] propagation` names an aerial scenario (`uma-av`, `umi-av`,
//! `rma-av`). Its link is then evaluated with the LTE CQI table and its block-error curves; the
//! paper's fields (`noise_plus_interference_dbm` for the uplink, `frequency_hz`, `bandwidth_hz`)
//! keep their meaning.

use std::fmt;

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use trackplan_radio::{
    thermal_noise_dbm, AerialChannel, AerialScenario, Db, Dbm, LinkDirection, Load,
    PropagationRule, RangePolicy, Sector, VerticalPattern,
};

use trackplan_radio::{Leg, MessageLink};

use super::{field_error, ScenarioError};

/// The propagation model a scenario names: one of the paper's rules, or a 3GPP aerial scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PropagationModel {
    /// Free space and two-ray, switched by a rule (the paper).
    Paper(PropagationRule),
    /// A TR 36.777 aerial scenario: LoS probability, LoS/NLoS path loss and shadowing.
    Aerial(AerialScenario),
}

impl Default for PropagationModel {
    fn default() -> Self {
        PropagationModel::Paper(PropagationRule::default())
    }
}

/// The names of every propagation model, as written in files.
pub const PROPAGATION_NAMES: [&str; 7] = [
    "crossover",
    "fresnel",
    "free-space",
    "two-ray",
    "uma-av",
    "umi-av",
    "rma-av",
];

impl PropagationModel {
    /// The model's name as written in files.
    pub fn name(self) -> &'static str {
        match self {
            PropagationModel::Paper(PropagationRule::Crossover) => "crossover",
            PropagationModel::Paper(PropagationRule::Fresnel) => "fresnel",
            PropagationModel::Paper(PropagationRule::FreeSpace) => "free-space",
            PropagationModel::Paper(PropagationRule::TwoRay) => "two-ray",
            PropagationModel::Aerial(AerialScenario::UmaAv) => "uma-av",
            PropagationModel::Aerial(AerialScenario::UmiAv) => "umi-av",
            PropagationModel::Aerial(AerialScenario::RmaAv) => "rma-av",
        }
    }

    /// The model named `name`.
    pub fn from_name(name: &str) -> Option<PropagationModel> {
        [
            PropagationModel::Paper(PropagationRule::Crossover),
            PropagationModel::Paper(PropagationRule::Fresnel),
            PropagationModel::Paper(PropagationRule::FreeSpace),
            PropagationModel::Paper(PropagationRule::TwoRay),
            PropagationModel::Aerial(AerialScenario::UmaAv),
            PropagationModel::Aerial(AerialScenario::UmiAv),
            PropagationModel::Aerial(AerialScenario::RmaAv),
        ]
        .into_iter()
        .find(|m| m.name() == name)
    }
}

impl fmt::Display for PropagationModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for PropagationModel {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for PropagationModel {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        PropagationModel::from_name(&name)
            .ok_or_else(|| serde::de::Error::unknown_variant(&name, &PROPAGATION_NAMES))
    }
}

/// `[stations.sectors]`: the sectors of every station that lists no azimuths of its own.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RawSectors {
    /// Boresight azimuths, degrees counter-clockwise from east (default 30, 150, 270: three
    /// sectors as in 3GPP hexagonal layouts).
    pub azimuths_deg: Vec<f64>,
    /// Mechanical downtilt, degrees (positive down).
    pub mech_tilt_deg: f64,
    /// Electrical downtilt of the vertical array, degrees (positive down).
    pub elec_tilt_deg: f64,
    /// Elements of the vertical array (1: a single element).
    pub elements: u32,
    /// Vertical element spacing, wavelengths.
    pub spacing_wavelengths: f64,
    /// Vertical pattern: `array` (default, TR 38.901 element and array factor) or `envelope`
    /// (the TR 36.814-style smooth main lobe, no nulls or side lobes).
    #[serde(skip_serializing_if = "is_array")]
    pub vertical: VerticalPattern,
}

fn is_array(v: &VerticalPattern) -> bool {
    *v == VerticalPattern::Array
}

impl Default for RawSectors {
    fn default() -> Self {
        RawSectors {
            azimuths_deg: trackplan_radio::TRI_SECTOR_AZIMUTHS_DEG.to_vec(),
            mech_tilt_deg: 6.0,
            elec_tilt_deg: 6.0,
            elements: 8,
            spacing_wavelengths: 0.5,
            vertical: VerticalPattern::Array,
        }
    }
}

/// The cellular radio of a validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Cellular {
    /// The aerial channel model.
    pub channel: AerialChannel,
    /// Which links a position message needs.
    pub direction: LinkDirection,
    /// Transmit power of every sector (downlink), per station unless overridden.
    pub sector_power: Dbm,
    /// Noise figure of the UAV's receiver (downlink).
    pub uav_noise_figure: Db,
    /// Thermal noise of the UAV's receiver, `kTB + NF`.
    pub downlink_noise: Dbm,
    /// Share of time the other sectors transmit (downlink interference).
    pub load: Load,
    /// The LTE CQI table (TS 36.213 Table 7.2.3-1) for the scenario's bandwidth.
    pub cqi_table: Vec<trackplan_radio::Mcs>,
    /// What to do with heights or frequencies outside the model's range.
    pub range_policy: RangePolicy,
    /// The sectors of stations that give no azimuths (as written back to a file).
    pub sector_defaults: RawSectors,
    /// Added to every station-to-drone path loss (`[radio] pathloss_offset_db`).
    pathloss_offset: Db,
    /// Multiplies every shadow-fading sigma (`[radio] shadowing_scale`).
    shadowing_scale: f64,
    /// Correlation of the shadowing of different sites, in [0, 1].
    pub shadowing_site_correlation: f64,
    /// A state keeps the mean-power server unless another sector is stronger by more, dB.
    pub handover_margin: Db,
    /// Large-scale states drawn per AU and altitude.
    pub state_draws: u32,
    /// The message's link layer, downlink (Q_out, CQI, transport blocks, HARQ).
    pub downlink_link: MessageLink,
    /// The same for the uplink (its own MCS-to-TBS table).
    pub uplink_link: MessageLink,
    /// `Q_out`, dB.
    pub q_out: Db,
    /// Transmissions of a transport block.
    pub harq_max_tx: u32,
    /// Resource blocks of a message.
    pub resource_blocks: u32,
    /// Whether the file gave `resource_blocks` (else: the whole channel).
    pub resource_blocks_given: bool,
    /// Whether `wrap_around` was asked for.
    wrap_around: bool,
    /// The translations of the hexagonal layout's images (empty without wrap-around).
    wrap: Vec<[f64; 2]>,
}

impl Cellular {
    /// Whether the layout wraps around itself (`[radio] wrap_around`).
    pub fn wrap_around(&self) -> bool {
        self.wrap_around
    }

    /// The six translations of the layout's images (empty without wrap-around): a station at
    /// `s` is also at `s + t` for each `t`, and each place takes the nearest copy.
    pub fn wrap_translations(&self) -> &[[f64; 2]] {
        &self.wrap
    }

    /// Sets the wrap-around translations (from [`hex_wrap_translations`]).
    pub(crate) fn set_wrap(&mut self, wrap: Vec<[f64; 2]>) {
        self.wrap = wrap;
    }

    /// The offset added to every station-to-drone path loss, LoS and NLoS (`[radio]
    /// pathloss_offset_db`, in [-40, 40] dB; 0 by default).
    pub fn pathloss_offset(&self) -> Db {
        self.pathloss_offset
    }

    /// The factor of every shadow-fading sigma, LoS and NLoS (`[radio] shadowing_scale`, in
    /// (0, 5]; 1 by default).
    pub fn shadowing_scale(&self) -> f64 {
        self.shadowing_scale
    }

    /// The large-scale channel `ls` with the calibration applied: every median path loss plus
    /// [`Self::pathloss_offset`], every sigma times [`Self::shadowing_scale`]. With the defaults
    /// it is `ls` itself, bit for bit.
    pub fn calibrated(&self, mut ls: trackplan_radio::LargeScale) -> trackplan_radio::LargeScale {
        if self.pathloss_offset.0 == 0.0 && self.shadowing_scale == 1.0 {
            return ls;
        }
        let adjust = |pl: &mut trackplan_radio::PathLoss| {
            pl.loss_db = pl.loss_db + self.pathloss_offset;
            pl.sigma_db = Db(pl.sigma_db.0 * self.shadowing_scale);
        };
        adjust(&mut ls.los);
        if let Some(n) = &mut ls.nlos {
            adjust(n);
        }
        ls
    }
}

/// The raw cellular fields of `[radio]`.
pub(crate) struct RawCellular {
    pub scenario: AerialScenario,
    pub frequency_hz: f64,
    pub bandwidth_hz: f64,
    pub link: LinkDirection,
    pub sector_power_dbm: f64,
    pub uav_noise_figure_db: f64,
    pub load: f64,
    pub range_policy: RangePolicy,
    pub amc_given: bool,
    pub pathloss_offset_db: f64,
    pub shadowing_scale: f64,
    pub shadowing_site_correlation: f64,
    pub handover_margin_db: f64,
    pub q_out_db: f64,
    pub harq_max_tx: u32,
    pub resource_blocks: Option<u32>,
    pub state_draws: u32,
    pub wrap_around: bool,
    pub message_bits: u64,
}

fn radio_error(field: &str, e: trackplan_radio::RadioError) -> ScenarioError {
    field_error(field, e.to_string())
}

/// Validates the cellular fields.
pub(crate) fn validate_cellular(raw: &RawCellular) -> Result<Cellular, ScenarioError> {
    if raw.amc_given {
        return Err(field_error(
            "radio.amc",
            "a cellular propagation model uses the LTE CQI table; remove `amc`",
        ));
    }
    let channel = AerialChannel::new(raw.scenario, raw.frequency_hz, raw.range_policy)
        .map_err(|e| radio_error("radio.frequency_hz", e))?;
    let cqi_table = trackplan_radio::cqi_amc_table(raw.bandwidth_hz)
        .map_err(|e| radio_error("radio.bandwidth_hz", e))?;
    if !(-50.0..=80.0).contains(&raw.sector_power_dbm) {
        return Err(field_error(
            "radio.sector_power_dbm",
            format!("must be in [-50, 80], got {}", raw.sector_power_dbm),
        ));
    }
    if !(0.0..=30.0).contains(&raw.uav_noise_figure_db) {
        return Err(field_error(
            "radio.uav_noise_figure_db",
            format!("must be in [0, 30], got {}", raw.uav_noise_figure_db),
        ));
    }
    let uav_noise_figure = Db(raw.uav_noise_figure_db);
    let downlink_noise = thermal_noise_dbm(raw.bandwidth_hz, uav_noise_figure)
        .map_err(|e| radio_error("radio.bandwidth_hz", e))?;
    let load = Load::new(raw.load).map_err(|e| radio_error("radio.load", e))?;
    if !(-40.0..=40.0).contains(&raw.pathloss_offset_db) {
        return Err(field_error(
            "radio.pathloss_offset_db",
            format!("must be in [-40, 40] dB, got {}", raw.pathloss_offset_db),
        ));
    }
    if !(raw.shadowing_scale > 0.0 && raw.shadowing_scale <= 5.0) {
        return Err(field_error(
            "radio.shadowing_scale",
            format!("must be in (0, 5], got {}", raw.shadowing_scale),
        ));
    }
    if !(0.0..=1.0).contains(&raw.shadowing_site_correlation) {
        return Err(field_error(
            "radio.shadowing_site_correlation",
            format!("must be in [0, 1], got {}", raw.shadowing_site_correlation),
        ));
    }
    if !(0.0..=20.0).contains(&raw.handover_margin_db) {
        return Err(field_error(
            "radio.handover_margin_db",
            format!("must be in [0, 20] dB, got {}", raw.handover_margin_db),
        ));
    }
    if !(-20.0..=0.0).contains(&raw.q_out_db) {
        return Err(field_error(
            "radio.q_out_db",
            format!("must be in [-20, 0] dB, got {}", raw.q_out_db),
        ));
    }
    if !(1..=trackplan_radio::MAX_HARQ_TX).contains(&raw.harq_max_tx) {
        return Err(field_error(
            "radio.harq_max_tx",
            format!(
                "must be 1 to {} transmissions, got {}",
                trackplan_radio::MAX_HARQ_TX,
                raw.harq_max_tx
            ),
        ));
    }
    if !(16..=65_536).contains(&raw.state_draws) {
        return Err(field_error(
            "radio.state_draws",
            format!("must be 16 to 65536, got {}", raw.state_draws),
        ));
    }
    let channel_rbs = trackplan_radio::lte_resource_blocks(raw.bandwidth_hz)
        .map_err(|e| radio_error("radio.bandwidth_hz", e))?;
    let resource_blocks = raw.resource_blocks.unwrap_or(channel_rbs);
    if !(1..=channel_rbs).contains(&resource_blocks) {
        return Err(field_error(
            "radio.resource_blocks",
            format!("must be 1 to {channel_rbs} (the channel's), got {resource_blocks}"),
        ));
    }
    let link = |leg| {
        MessageLink::new(
            leg,
            raw.message_bits,
            resource_blocks,
            raw.harq_max_tx,
            raw.q_out_db,
        )
        .map_err(|e| radio_error("radio", e))
    };
    let (downlink_link, uplink_link) = (link(Leg::Downlink)?, link(Leg::Uplink)?);
    Ok(Cellular {
        channel,
        direction: raw.link,
        sector_power: Dbm(raw.sector_power_dbm),
        uav_noise_figure,
        downlink_noise,
        load,
        cqi_table,
        range_policy: raw.range_policy,
        sector_defaults: RawSectors::default(),
        pathloss_offset: Db(raw.pathloss_offset_db),
        shadowing_scale: raw.shadowing_scale,
        shadowing_site_correlation: raw.shadowing_site_correlation,
        handover_margin: Db(raw.handover_margin_db),
        state_draws: raw.state_draws,
        downlink_link,
        uplink_link,
        q_out: Db(raw.q_out_db),
        harq_max_tx: raw.harq_max_tx,
        resource_blocks,
        resource_blocks_given: raw.resource_blocks.is_some(),
        wrap_around: raw.wrap_around,
        wrap: Vec::new(),
    })
}

/// The sectors of one station from the defaults and the station's own azimuths, if any.
pub(crate) fn validate_sectors(
    field: &str,
    defaults: &RawSectors,
    azimuths_deg: Option<&[f64]>,
) -> Result<Vec<Sector>, ScenarioError> {
    let azimuths = azimuths_deg.unwrap_or(&defaults.azimuths_deg);
    if azimuths.is_empty() || azimuths.len() > 12 {
        return Err(field_error(
            format!("{field}.azimuths_deg"),
            format!("give 1 to 12 azimuths, got {}", azimuths.len()),
        ));
    }
    azimuths
        .iter()
        .enumerate()
        .map(|(k, &az)| {
            if !az.is_finite() {
                return Err(field_error(
                    format!("{field}.azimuths_deg[{k}]"),
                    format!("must be a finite number of degrees, got {az}"),
                ));
            }
            Sector::new(
                az.rem_euclid(360.0),
                defaults.mech_tilt_deg,
                defaults.elec_tilt_deg,
                defaults.elements,
                defaults.spacing_wavelengths,
            )
            .map(|s| s.with_vertical(defaults.vertical))
            .map_err(|e| radio_error(&format!("{field}.sectors"), e))
        })
        .collect()
}

/// Checks a height against the channel's validity range (a UAV altitude or a station height).
pub(crate) fn check_height(
    cellular: &Cellular,
    field: &str,
    h_bs_m: f64,
    h_uav_m: f64,
) -> Result<(), ScenarioError> {
    // A ground distance inside every band's range, so that only the heights are checked.
    let strict = AerialChannel {
        policy: cellular.range_policy,
        ..cellular.channel
    };
    strict
        .large_scale(100.0, h_bs_m, h_uav_m)
        .map(|_| ())
        .map_err(|e| radio_error(field, e))
}

/// The six translations that tile a hexagonal layout of `3R² + 3R + 1` sites (7, 19 or 37: a
/// centre and `R` rings, as in 3GPP evaluations) around itself, for wrap-around.
///
/// # Formula
/// With the nearest neighbour of the centre at distance `D` and angle `θ`, the sites are at
/// `i a₁ + j a₂` (`a₁ = D(cos θ, sin θ)`, `a₂` that turned by 60°) with hex distance at most `R`;
/// the cluster tiles the plane under `T = (R + 1) a₁ + R a₂` and its turns by multiples of 60°
/// (`|T|² = (3R² + 3R + 1) D²`: 19 sites, `√19 D`).
///
/// # Errors
/// A field error on `radio.wrap_around` when the stations are not such a layout (within 1 mm).
pub(crate) fn hex_wrap_translations(sites: &[(f64, f64)]) -> Result<Vec<[f64; 2]>, ScenarioError> {
    let refuse = |why: String| {
        field_error(
            "radio.wrap_around",
            format!("needs the stations of a hexagonal layout of 7, 19 or 37 sites: {why}"),
        )
    };
    let n = sites.len();
    let Some(rings) = (1..=3).find(|r| 3 * r * r + 3 * r + 1 == n) else {
        return Err(refuse(format!("got {n} stations")));
    };
    let (cx, cy) = sites
        .iter()
        .fold((0.0, 0.0), |(x, y), s| (x + s.0, y + s.1));
    let (cx, cy) = (cx / n as f64, cy / n as f64);
    let dist = |a: (f64, f64), b: (f64, f64)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    let centre = *sites
        .iter()
        .min_by(|a, b| dist(**a, (cx, cy)).total_cmp(&dist(**b, (cx, cy))))
        .expect("a layout has sites");
    let neighbour = *sites
        .iter()
        .filter(|s| dist(**s, centre) > 1e-3)
        .min_by(|a, b| dist(**a, centre).total_cmp(&dist(**b, centre)))
        .expect("a layout has more than one site");
    let d = dist(neighbour, centre);
    let theta = (neighbour.1 - centre.1).atan2(neighbour.0 - centre.0);
    let a1 = [d * theta.cos(), d * theta.sin()];
    let (s60, c60) = (std::f64::consts::FRAC_PI_3.sin(), 0.5);
    let a2 = [a1[0] * c60 - a1[1] * s60, a1[0] * s60 + a1[1] * c60];
    let r = rings as i64;
    let mut seen = vec![false; n];
    for i in -r..=r {
        for j in -r..=r {
            if (i + j).abs() > r {
                continue;
            }
            let p = (
                centre.0 + i as f64 * a1[0] + j as f64 * a2[0],
                centre.1 + i as f64 * a1[1] + j as f64 * a2[1],
            );
            match sites.iter().position(|s| dist(*s, p) < 1e-3) {
                Some(k) if !seen[k] => seen[k] = true,
                _ => return Err(refuse(format!("no station at ({:.1}, {:.1})", p.0, p.1))),
            }
        }
    }
    let t = [
        (r + 1) as f64 * a1[0] + r as f64 * a2[0],
        (r + 1) as f64 * a1[1] + r as f64 * a2[1],
    ];
    Ok((0..6)
        .map(|k| {
            let (s, c) = (f64::from(k) * std::f64::consts::FRAC_PI_3).sin_cos();
            [t[0] * c - t[1] * s, t[0] * s + t[1] * c]
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_19_site_cluster_tiles_the_plane_under_its_wrap_translations() {
        let d = 500.0;
        let sites = super::super::preset::city_sites((1000.0, 1000.0), d);
        let t = hex_wrap_translations(&sites).unwrap();
        assert_eq!(t.len(), 6);
        for v in &t {
            // |T| = sqrt(19) D.
            assert!(((v[0].hypot(v[1])) - 19f64.sqrt() * d).abs() < 1e-2);
        }
        // The images of the cluster and the cluster itself: 133 sites on the lattice, no two
        // within D of each other (a tiling: no overlap).
        let mut all: Vec<(f64, f64)> = sites.clone();
        for v in &t {
            all.extend(sites.iter().map(|s| (s.0 + v[0], s.1 + v[1])));
        }
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert!((a.0 - b.0).hypot(a.1 - b.1) > d - 1e-2);
            }
        }
        // Every lattice point within 2.5 D of the cluster's edge is covered (no hole).
        let a1 = [d, 0.0];
        let a2 = [d * 0.5, d * 3f64.sqrt() / 2.0];
        for i in -6i32..=6 {
            for j in -6i32..=6 {
                let p = (
                    1000.0 + f64::from(i) * a1[0] + f64::from(j) * a2[0],
                    1000.0 + f64::from(i) * a1[1] + f64::from(j) * a2[1],
                );
                if (p.0 - 1000.0).hypot(p.1 - 1000.0) > 4.0 * d {
                    continue;
                }
                assert!(
                    all.iter().any(|s| (s.0 - p.0).hypot(s.1 - p.1) < 1e-2),
                    "{p:?}"
                );
            }
        }
        // A 7-site layout, and a layout that is none.
        let seven = &sites[..7];
        assert_eq!(hex_wrap_translations(seven).unwrap().len(), 6);
        let err = hex_wrap_translations(&sites[..18]).unwrap_err().to_string();
        assert!(err.contains("radio.wrap_around"), "{err}");
        let mut moved = sites.clone();
        moved[3].0 += 20.0;
        let err = hex_wrap_translations(&moved).unwrap_err().to_string();
        assert!(err.contains("radio.wrap_around"), "{err}");
    }
}
