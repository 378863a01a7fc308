//! The loss map and the link budget of a cellular scenario: 3GPP aerial channels (TR 36.777 Annex
//! B), sectored stations (TR 38.901 antennas), uplink, downlink with interference, or both, and the
//! LTE link layer (CQI selection, transport blocks, HARQ).
//!
//! For an AU centred at `p` and a drone at altitude `z`, and each station `s` within the model's
//! range (with wrap-around, the nearest copy of `s`):
//!
//! - the large-scale channel (LoS probability, LoS and NLoS median path losses and shadow-fading
//!   sigmas) over the ground distance `|p - s|`;
//! - each sector's antenna gain towards the drone.
//!
//! **Joint large-scale states.** The AU's loss `P_i` is the expectation over the LoS state and the
//! shadowing of *every* site, drawn independently per site (or with a common part, `[radio]
//! shadowing_site_correlation`) and shared by the site's sectors. In each state the strongest
//! sector serves (with `handover_margin_db`, the mean-power server keeps the AU unless another is
//! stronger by the margin); the downlink SINR is its power against `kTB + NF` plus `load` times
//! every other sector's power in that state; the uplink SINR is the drone's power at the serving
//! sector against the scenario's noise-plus-interference level; the loss of that state is the link
//! layer's ([`trackplan_radio::MessageLink`]: 1 below `Q_out`, else the CQI feedback would pick,
//! the message's transport blocks and up to `harq_max_tx` transmissions with chase combining).
//! With `both` the two directions share the state and fail independently given it.
//!
//! The expectation is a **seeded Monte Carlo** over `state_draws` states (default 256), seeded per
//! AU from the scenario's seed, the altitude and the AU's index ([`state_seed`]): a map is the same
//! in any thread count, and the same AU has the same value in a map, alone, or in `probe`. Its
//! standard error is `sd / √N` of the per-state losses, reported with the loss (`p_loss_se`).
//!
//! The map reports beside the loss the 10th and 50th percentiles of the SINR over the states
//! (downlink for `downlink` and `both`, uplink for `uplink`), the most frequent server and its
//! share of the states; `rx_power_dbm` and `sinr_db` remain the values at mean powers for that
//! server, and `mcs`/`ber` the CQI and first-transmission BLER at the median SINR.

use serde::Serialize;
use trackplan_hex::{AuId, HexGrid, PointM};
use trackplan_radio::{mix64, SplitMix64};
use trackplan_radio::{
    AerialAtHeight, AerialChannel, Db, Dbm, Direction, LargeScale, LinkDirection, RangePolicy,
    SectorPattern, CQI_TABLE,
};

use crate::lossmap::AuCoverage;
pub use crate::lossmap::CellStates;
use crate::scenario::{Cellular, Scenario};

/// One sector's share of the link budget at a point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SectorBudget {
    /// Index of the station in the scenario.
    pub station: usize,
    /// Index of the sector in the station.
    pub sector: usize,
    /// Boresight azimuth, degrees counter-clockwise from east.
    pub azimuth_deg: f64,
    /// 3-D distance from the antenna to the drone, m.
    pub distance_m: f64,
    /// LoS probability.
    pub p_los: f64,
    /// Median LoS path loss, dB.
    pub pathloss_los_db: f64,
    /// Median NLoS path loss, dB (`None` where LoS is certain).
    pub pathloss_nlos_db: Option<f64>,
    /// Antenna gain of the sector towards the drone, dBi.
    pub antenna_gain_db: f64,
    /// Mean received power (over LoS state and shadowing) in the direction that decides the
    /// association (downlink, or uplink for an uplink-only scenario), dBm.
    pub rx_power_dbm: f64,
    /// Over a map: what decided `p_los` (`"map"`, or `"statistical"` where the map does not
    /// cover the link or the model makes LoS certain).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub los_source: Option<&'static str>,
    /// Over a map: the diffraction loss of the straight line (Deygout), dB; the WiFi model
    /// adds it, the 3GPP models take the obstruction through the NLoS state only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstruction_db: Option<f64>,
}

/// Percentiles of a SINR over the large-scale states, dB.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SinrSpread {
    /// 10th percentile.
    pub p10_db: f64,
    /// Median.
    pub p50_db: f64,
    /// 90th percentile.
    pub p90_db: f64,
}

/// The distribution of a cellular link over the large-scale states at one point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StateSummary {
    /// Number of states drawn.
    pub draws: u32,
    /// Seed of the draws.
    pub seed: u64,
    /// Standard error of the loss, `sd / √N`.
    pub p_loss_se: f64,
    /// Index into the budget's `sectors` of the most frequent server (`None`: no station).
    pub server: Option<usize>,
    /// Share of the states it serves.
    pub serving_share: f64,
    /// Downlink SINR over the states (`None` for `uplink`).
    pub downlink: Option<SinrSpread>,
    /// Uplink SINR over the states (`None` for `downlink`).
    pub uplink: Option<SinrSpread>,
    /// Mean loss of the downlink alone and of the uplink alone (`None` where not needed).
    pub p_loss_downlink: Option<f64>,
    /// As `p_loss_downlink`, uplink.
    pub p_loss_uplink: Option<f64>,
}

/// The whole link budget of a cellular scenario at one point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinkBudget {
    /// Every sector in range, station by station.
    pub sectors: Vec<SectorBudget>,
    /// Index into `sectors` of the serving sector at mean powers, `None` when no station is in
    /// range.
    pub serving: Option<usize>,
    /// Noise at the receiver of the link that is shown (uplink: the scenario's level), dBm.
    pub noise_dbm: f64,
    /// Downlink interference: `load x` the mean power of every other sector, dBm (`None` uplink).
    pub interference_dbm: Option<f64>,
    /// SINR at the mean received power of the serving sector, dB.
    pub sinr_db: f64,
    /// CQI index (into the table) at that SINR, `None` below CQI 1 (cellular: at the median
    /// SINR over the states, `None` below `Q_out`).
    pub mcs: Option<usize>,
    /// Expected loss of a position message (cellular: over the joint large-scale states).
    pub p_loss: f64,
    /// Cellular models: the distribution over the large-scale states.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub states: Option<StateSummary>,
    /// The serving sector as its station and its sector at that station (`None` when no station
    /// is in range).
    pub serving_sector: Option<ServingSector>,
    /// With `link = "both"`: the downlink and the uplink at mean powers, each with its noise,
    /// interference and SINR (the fields above show the downlink).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub directions: Option<Directions>,
}

/// A sector named by its station and its index at that station.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct ServingSector {
    /// Index of the station (in the scenario's station order).
    pub station: usize,
    /// Index of the sector at that station.
    pub sector: usize,
}

/// Both directions of a link at mean powers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Directions {
    /// Station to drone.
    pub downlink: DirectionBudget,
    /// Drone to station.
    pub uplink: DirectionBudget,
}

/// One direction of the serving link at mean powers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DirectionBudget {
    /// Received power of the serving sector's link, dBm.
    pub rx_power_dbm: f64,
    /// Noise at the receiver, dBm: downlink `kTB + NF`; uplink the scenario's
    /// `noise_plus_interference` (which holds the uplink's interference).
    pub noise_dbm: f64,
    /// Downlink interference: `load x` the mean power of every other sector, dBm (`None` uplink:
    /// it is part of the uplink's level).
    pub interference_dbm: Option<f64>,
    /// SINR, dB: received power against noise plus interference.
    pub sinr_db: f64,
}

/// The best server among `sectors`: the highest mean received power, ties to the lower index.
pub(crate) fn best_server(sectors: &[SectorBudget]) -> Option<usize> {
    best_of(sectors.iter().map(|s| s.rx_power_dbm))
}

/// The index of the highest of `rx_dbm`, ties to the lower index.
fn best_of(rx_dbm: impl IntoIterator<Item = f64>) -> Option<usize> {
    rx_dbm
        .into_iter()
        .enumerate()
        .fold(None, |best: Option<(usize, f64)>, (i, rx)| match best {
            Some((_, b)) if b >= rx => best,
            _ => Some((i, rx)),
        })
        .map(|(i, _)| i)
}

/// The seed of the large-scale states of one place: the scenario's seed, the altitude and the
/// place's index (an AU's index, or a hash of a probed point), each mixed by SplitMix64's
/// finaliser.
pub fn state_seed(seed: u64, altitude_m: f64, index: u64) -> u64 {
    mix64(mix64(mix64(seed) ^ altitude_m.to_bits()) ^ index)
}

/// The index [`state_seed`] uses for a probed point that is not an AU centre: a hash of its
/// coordinates, with the top bit set so that it is no AU's index.
fn point_index(p: PointM) -> u64 {
    mix64(p.x_m.to_bits() ^ mix64(p.y_m.to_bits())) | (1 << 63)
}

/// A station reduced to what the channel needs.
struct Site {
    /// Its position and, with wrap-around, its six copies.
    images: Vec<PointM>,
    height_m: f64,
    /// Its sectors, with their patterns' constants.
    sectors: Vec<SectorPattern>,
    uplink_power: Dbm,
    /// `P_t + G_uav` of the direction that decides the association, mW.
    association_base_mw: f64,
    /// `P_up + G_uav`, mW.
    uplink_base_mw: f64,
}

/// One sector in range of a point: what the association and the SINR need.
#[derive(Clone, Copy, Debug)]
struct SectorRx {
    /// Index of the station, and of its large-scale channel in [`Scratch::channels`].
    station: usize,
    channel: usize,
    sector: usize,
    /// Mean received power in the direction that decides the association, mW.
    rx_mw: f64,
}

/// One site in range, for the draws: a state's channel gain is `g_state · t[z]`, `g_state =
/// 10^(-PL/10)` its median gain and `t[z] = 10^(-σ z/10)` the shadowing of stratum `z` from the
/// state's table ([`Scratch::tables`], one per distinct σ).
#[derive(Clone, Copy, Debug)]
struct SiteDraw {
    /// `P_LoS · 2³²`: a state is LoS when the top 32 bits of its draw are below it.
    los_below: u64,
    /// Median linear gain and shadowing table of the LoS and NLoS states.
    los: (f64, usize),
    nlos: Option<(f64, usize)>,
    /// `P_t G_uav` times the best sector's gain and times the sum of the sectors' gains, mW.
    assoc_best_mw: f64,
    assoc_sum_mw: f64,
    /// `P_up G_uav` times the best sector's gain, mW.
    up_best_mw: f64,
    /// Index into [`Scratch::sectors`] of the site's strongest sector.
    best_sector: usize,
}

/// Strata of the shadowing per draw: the low [`STRATA_BITS`] bits of a draw pick one of
/// `2^STRATA_BITS` equiprobable normal strata ([`trackplan_radio::normal_strata`]).
const STRATA_BITS: u32 = 12;

/// `10^(-σ w z_i / 10)` over the strata `z_i`, for one σ (`w`: the weight of a site's own
/// shadowing, `√(1 - ρ)`).
struct ShadowTable {
    sigma_db: f64,
    /// `-σ ln10 / 10`.
    b: f64,
    values: Vec<f64>,
}

/// What [`Context::evaluate_state`] needs beside the state.
struct StateEval {
    /// Index into the sites of the mean-power server's site.
    camped: usize,
    /// The handover margin, linear.
    margin: f64,
    load: f64,
    n_down: f64,
    n_up: f64,
    need_down: bool,
    need_up: bool,
}

/// One state's server (index into the sites), SINRs (dB; NaN where not needed) and losses.
#[derive(Clone, Copy, Debug)]
struct StateOutcome {
    server: usize,
    sinr_down_db: f64,
    sinr_up_db: f64,
    loss_down: f64,
    loss_up: f64,
}

/// Buffers reused from AU to AU (one per thread), so that an AU allocates nothing.
#[derive(Default)]
struct Scratch {
    /// Per station in range: its large-scale channel and the direction to the drone.
    channels: Vec<(LargeScale, Option<Direction>)>,
    sectors: Vec<SectorRx>,
    sites: Vec<SiteDraw>,
    /// Shadowing tables, one per distinct σ (kept from AU to AU).
    tables: Vec<ShadowTable>,
    /// Per table, the factor of the common shadowing of the current draw.
    common: Vec<f64>,
    gains: Vec<f64>,
    sinr_down: Vec<f64>,
    sinr_up: Vec<f64>,
    counts: Vec<u32>,
    /// Per channel: the station's copy and whether the map blocks the link, where the map
    /// decides its LoS state ([`crate::obstruction`]).
    map_los: Vec<Option<(PointM, bool)>>,
    link: crate::obstruction::LinkScratch,
}

/// The result of the draws at one place.
struct States {
    p_loss: f64,
    p_loss_se: f64,
    /// Index into [`Scratch::sectors`] of the most frequent server, and its share.
    server: usize,
    share: f64,
    down: Option<SinrSpread>,
    up: Option<SinrSpread>,
    loss_down: Option<f64>,
    loss_up: Option<f64>,
    seed: u64,
}

struct Context<'a> {
    cellular: &'a Cellular,
    channel: AerialChannel,
    /// The channel at the map's altitude (`None` if the altitude is refused: no link anywhere).
    at_height: Option<AerialAtHeight>,
    sites: Vec<Site>,
    uav_gain: Db,
    uplink_noise: Dbm,
    /// `kTB + NF` of the drone's receiver, mW.
    downlink_noise_mw: f64,
    altitude_m: f64,
    seed: u64,
    /// The normal strata of the shadowing draws.
    strata: Vec<f64>,
    /// The map that decides the LoS state of the links it covers (`los_source = "map"`).
    los_map: Option<crate::obstruction::Obstacles<'a>>,
}

/// `ln 10 / 10`: dB to natural log units.
const DB_TO_LN: f64 = std::f64::consts::LN_10 / 10.0;

/// The index in `tables` of the table of `sigma_db` (added if new): `10^(-σ w z_i / 10)` over
/// the strata `z_i`.
fn table_for(tables: &mut Vec<ShadowTable>, strata: &[f64], sigma_db: f64, w: f64) -> usize {
    if let Some(i) = tables
        .iter()
        .position(|t| t.sigma_db.to_bits() == sigma_db.to_bits())
    {
        return i;
    }
    let b = -sigma_db * DB_TO_LN;
    tables.push(ShadowTable {
        sigma_db,
        b,
        values: strata.iter().map(|z| (b * w * z).exp()).collect(),
    });
    tables.len() - 1
}

/// The value at rank `⌈p N⌉` (1-based) of `values` (reordered): the inverted-CDF percentile.
fn percentile(values: &mut [f64], p: f64) -> f64 {
    let n = values.len();
    let k = ((p * n as f64).ceil() as usize).clamp(1, n) - 1;
    *values.select_nth_unstable_by(k, f64::total_cmp).1
}

/// p10, p50 and (if `full`, else NaN) p90 of `values`.
fn spread(values: &mut [f64], full: bool) -> SinrSpread {
    SinrSpread {
        p10_db: percentile(values, 0.1),
        p50_db: percentile(values, 0.5),
        p90_db: if full {
            percentile(values, 0.9)
        } else {
            f64::NAN
        },
    }
}

impl<'a> Context<'a> {
    fn new(scenario: &'a Scenario, cellular: &'a Cellular, altitude_m: f64) -> Context<'a> {
        let uav = scenario.uav();
        let channel = AerialChannel {
            policy: RangePolicy::Clamp,
            ..cellular.channel
        };
        Context {
            cellular,
            channel,
            at_height: channel.at_height(altitude_m).ok(),
            sites: scenario
                .stations()
                .iter()
                .map(|s| {
                    let uplink_power = s.power.unwrap_or(uav.tx_power);
                    let tx = if cellular.direction == LinkDirection::Uplink {
                        uplink_power
                    } else {
                        cellular.sector_power
                    };
                    let at = PointM::new(s.x_m, s.y_m);
                    let mut images = vec![at];
                    images.extend(
                        cellular
                            .wrap_translations()
                            .iter()
                            .map(|t| PointM::new(s.x_m + t[0], s.y_m + t[1])),
                    );
                    Site {
                        images,
                        height_m: s.height_m,
                        sectors: s.sectors.iter().map(SectorPattern::new).collect(),
                        uplink_power,
                        association_base_mw: (tx + uav.antenna_gain).to_mw(),
                        uplink_base_mw: (uplink_power + uav.antenna_gain).to_mw(),
                    }
                })
                .collect(),
            uav_gain: uav.antenna_gain,
            uplink_noise: scenario.radio().noise_plus_interference,
            downlink_noise_mw: cellular.downlink_noise.to_mw(),
            altitude_m,
            seed: scenario.seed(),
            strata: trackplan_radio::normal_strata(1 << STRATA_BITS),
            los_map: scenario.obstacles(),
        }
    }

    /// The large-scale channel to every site in range (its nearest copy), with each sector's
    /// gain and mean power, into `scratch`.
    fn budget(&self, p: PointM, scratch: &mut Scratch) {
        scratch.channels.clear();
        scratch.sectors.clear();
        scratch.sites.clear();
        scratch.map_los.clear();
        let max_d = self.channel.scenario.aerial_max_distance_m();
        let Some(at_height) = &self.at_height else {
            return;
        };
        for (k, site) in self.sites.iter().enumerate() {
            // The nearest copy, by squared distance (no square root per copy).
            let d2 = |q: &PointM| (q.x_m - p.x_m).powi(2) + (q.y_m - p.y_m).powi(2);
            let position = site
                .images
                .iter()
                .copied()
                .min_by(|a, b| d2(a).total_cmp(&d2(b)))
                .expect("a site has a position");
            let d2d = position.distance_m(p);
            if d2d > max_d {
                continue;
            }
            let Ok(ls) = at_height.large_scale(d2d, site.height_m) else {
                continue;
            };
            let mut ls = self.cellular.calibrated(ls);
            // The map's LoS state where it covers the link and the model has an NLoS state.
            let map_los = self
                .los_map
                .as_ref()
                .filter(|_| ls.nlos.is_some())
                .and_then(|m| {
                    let p_los = m.p_los(
                        position,
                        site.height_m,
                        p,
                        self.altitude_m,
                        &mut scratch.link,
                    )?;
                    ls.p_los = p_los;
                    Some((position, p_los == 0.0))
                });
            scratch.map_los.push(map_los);
            let direction = Direction::towards([
                p.x_m - position.x_m,
                p.y_m - position.y_m,
                self.altitude_m - site.height_m,
            ]);
            // P_t G_uav E[g] in mW; times each sector's linear gain.
            let base_mw = site.association_base_mw * at_height.mean_gain_linear(&ls);
            let channel = scratch.channels.len();
            let first = scratch.sectors.len();
            let (mut best, mut best_gain, mut sum_gain) = (first, f64::NEG_INFINITY, 0.0);
            for (j, sector) in site.sectors.iter().enumerate() {
                let gain = sector.gain_linear(direction.as_ref());
                if gain > best_gain {
                    (best, best_gain) = (scratch.sectors.len(), gain);
                }
                sum_gain += gain;
                scratch.sectors.push(SectorRx {
                    station: k,
                    channel,
                    sector: j,
                    rx_mw: base_mw * gain,
                });
            }
            let own = (1.0 - self.cellular.shadowing_site_correlation).sqrt();
            let mut state = |pl: &trackplan_radio::PathLoss| {
                let t = table_for(&mut scratch.tables, &self.strata, pl.sigma_db.0, own);
                ((-pl.loss_db).to_linear(), t)
            };
            let los = state(&ls.los);
            let nlos = ls.nlos.as_ref().map(state);
            scratch.sites.push(SiteDraw {
                los_below: (ls.p_los.clamp(0.0, 1.0) * 4_294_967_296.0) as u64,
                los,
                nlos,
                assoc_best_mw: site.association_base_mw * best_gain,
                assoc_sum_mw: site.association_base_mw * sum_gain,
                up_best_mw: site.uplink_base_mw * best_gain,
                best_sector: best,
            });
            scratch.channels.push((ls, direction));
        }
    }

    /// The antenna gain (dBi) and mean received power (dBm) of one sector of `scratch`:
    /// `P_t + G_sector + G_uav + 10 log10 E[g]`.
    fn sector_db(&self, scratch: &Scratch, s: &SectorRx) -> (Db, f64) {
        self.sector_db_towards(scratch, s, self.cellular.direction == LinkDirection::Uplink)
    }

    /// The sector's antenna gain and its link's mean received power, dBm, on the uplink (the
    /// drone's transmit power) or the downlink (the sector's).
    fn sector_db_towards(&self, scratch: &Scratch, s: &SectorRx, uplink: bool) -> (Db, f64) {
        let (ls, direction) = &scratch.channels[s.channel];
        let site = &self.sites[s.station];
        let gain = site.sectors[s.sector].gain_dbi(direction.as_ref());
        let tx = if uplink {
            site.uplink_power
        } else {
            self.cellular.sector_power
        };
        let mean_gain_db = 10.0 * ls.mean_gain_linear().log10();
        (gain, (tx + gain + self.uav_gain + Db(mean_gain_db)).0)
    }

    /// The SINR at mean powers of sector `i` of `scratch`, and the downlink interference (mW):
    /// uplink against the scenario's level, downlink against `kTB + NF` plus `load x` every
    /// other sector's mean power.
    fn mean_sinr(&self, scratch: &Scratch, i: usize) -> (Db, f64) {
        let sectors = &scratch.sectors;
        let interference_mw: f64 = sectors
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, o)| o.rx_mw)
            .sum::<f64>()
            * self.cellular.load.get();
        let n = match self.cellular.direction {
            LinkDirection::Uplink => self.uplink_noise,
            _ => Dbm::from_mw(self.downlink_noise_mw + interference_mw),
        };
        let (_, rx_dbm) = self.sector_db(scratch, &sectors[i]);
        (Dbm(rx_dbm) - n, interference_mw)
    }

    /// The expectation over the joint large-scale states (module docs) of the sites in
    /// `scratch`, seeded by `seed`; `None` when no station is in range.
    /// With `full`, every percentile of both directions; else (a map) p10 and p50 of the
    /// direction shown only.
    fn states(&self, scratch: &mut Scratch, seed: u64, full: bool) -> Option<States> {
        let mean_best = best_of(scratch.sectors.iter().map(|s| s.rx_mw))?;
        let c = self.cellular;
        let n = c.state_draws as usize;
        let camped = scratch
            .sites
            .iter()
            .position(|s| s.best_sector == mean_best)
            .expect("the mean-power server is its site's strongest sector");
        let margin = Db(c.handover_margin.0).to_linear();
        let rho = c.shadowing_site_correlation;
        let common_w = rho.sqrt();
        let load = c.load.get();
        let (n_down, n_up) = (self.downlink_noise_mw, self.uplink_noise.to_mw());
        let (need_down, need_up) = match c.direction {
            LinkDirection::Uplink => (false, true),
            LinkDirection::Downlink => (true, false),
            LinkDirection::Both => (true, true),
        };
        let Scratch {
            sites,
            tables,
            common,
            gains,
            sinr_down,
            sinr_up,
            counts,
            ..
        } = scratch;
        gains.clear();
        gains.resize(sites.len(), 0.0);
        sinr_down.clear();
        sinr_up.clear();
        counts.clear();
        counts.resize(sites.len(), 0);
        let mut rng = SplitMix64::new(seed);
        let (mut sum, mut sum2, mut sum_down, mut sum_up) = (0.0, 0.0, 0.0, 0.0);
        let eval = StateEval {
            camped,
            margin,
            load,
            n_down,
            n_up,
            need_down,
            need_up,
        };
        let mask = (1u64 << STRATA_BITS) - 1;
        for _ in 0..n {
            if rho > 0.0 {
                let c = rng.normal() * common_w;
                common.clear();
                common.extend(tables.iter().map(|t| (t.b * c).exp()));
            }
            for (k, s) in sites.iter().enumerate() {
                // One draw per site: the top 32 bits decide the LoS state, the low bits pick
                // the shadowing's stratum.
                let r = rng.next_u64();
                let (g, t) = match s.nlos {
                    Some(nlos) if (r >> 32) >= s.los_below => nlos,
                    _ => s.los,
                };
                let mut gain = g * tables[t].values[(r & mask) as usize];
                if rho > 0.0 {
                    gain *= common[t];
                }
                gains[k] = gain;
            }
            let o = self.evaluate_state(&eval, sites, gains);
            counts[o.server] += 1;
            let mut success = 1.0;
            if need_down {
                sinr_down.push(o.sinr_down_db);
                sum_down += o.loss_down;
                success *= 1.0 - o.loss_down;
            }
            if need_up {
                sinr_up.push(o.sinr_up_db);
                sum_up += o.loss_up;
                success *= 1.0 - o.loss_up;
            }
            let loss = 1.0 - success;
            sum += loss;
            sum2 += loss * loss;
        }
        let nf = n as f64;
        let mean = sum / nf;
        let var = ((sum2 / nf - mean * mean) * nf / (nf - 1.0)).max(0.0);
        let mode = (0..counts.len()).fold(0, |b, k| if counts[k] > counts[b] { k } else { b });
        Some(States {
            p_loss: mean.clamp(0.0, 1.0),
            p_loss_se: (var / nf).sqrt(),
            server: sites[mode].best_sector,
            share: f64::from(counts[mode]) / nf,
            down: need_down.then(|| spread(sinr_down, full)),
            up: (need_up && (full || !need_down)).then(|| spread(sinr_up, full)),
            loss_down: need_down.then_some(sum_down / nf),
            loss_up: need_up.then_some(sum_up / nf),
            seed,
        })
    }

    /// One large-scale state: the sites' channel gains `gains` (linear, shadowing included), the
    /// server (the strongest sector, or the mean-power one within the handover margin), both
    /// SINRs and both losses (module docs).
    fn evaluate_state(&self, e: &StateEval, sites: &[SiteDraw], gains: &[f64]) -> StateOutcome {
        let c = self.cellular;
        let (mut total, mut best, mut best_k) = (0.0, f64::NEG_INFINITY, 0);
        for (k, (s, &g)) in sites.iter().zip(gains).enumerate() {
            total += s.assoc_sum_mw * g;
            let bk = s.assoc_best_mw * g;
            if bk > best {
                (best, best_k) = (bk, k);
            }
        }
        if e.margin > 1.0 {
            let held = sites[e.camped].assoc_best_mw * gains[e.camped];
            if held * e.margin >= best {
                (best, best_k) = (held, e.camped);
            }
        }
        let mut o = StateOutcome {
            server: best_k,
            sinr_down_db: f64::NAN,
            sinr_up_db: f64::NAN,
            loss_down: 0.0,
            loss_up: 0.0,
        };
        if e.need_down {
            let sinr = best / (e.n_down + e.load * (total - best).max(0.0));
            o.sinr_down_db = 10.0 * sinr.log10();
            o.loss_down = c.downlink_link.loss(o.sinr_down_db);
        }
        if e.need_up {
            let sinr = sites[best_k].up_best_mw * gains[best_k] / e.n_up;
            o.sinr_up_db = 10.0 * sinr.log10();
            o.loss_up = c.uplink_link.loss(o.sinr_up_db);
        }
        o
    }

    /// The CQI (index into the table) and first-transmission BLER at `sinr_db`: `(None, 1)`
    /// below `Q_out`.
    fn cqi_at(&self, sinr_db: f64) -> (Option<usize>, f64) {
        let link = match self.cellular.direction {
            LinkDirection::Uplink => &self.cellular.uplink_link,
            _ => &self.cellular.downlink_link,
        };
        match link.cqi_at(sinr_db) {
            Some(cqi) => {
                let e = &CQI_TABLE[usize::from(cqi) - 1];
                (Some(usize::from(cqi) - 1), e.bler(Db(sinr_db)))
            }
            None => (None, 1.0),
        }
    }

    /// The link budget at `p`, with the expected loss.
    fn link_budget(&self, p: PointM, seed: u64) -> LinkBudget {
        let mut scratch = Scratch::default();
        self.budget(p, &mut scratch);
        let mean_best = best_of(scratch.sectors.iter().map(|s| s.rx_mw));
        let states = self.states(&mut scratch, seed, true);
        let sectors = scratch
            .sectors
            .iter()
            .map(|s| {
                let ls = &scratch.channels[s.channel].0;
                let (gain, rx_dbm) = self.sector_db(&scratch, s);
                SectorBudget {
                    station: s.station,
                    sector: s.sector,
                    azimuth_deg: self.sites[s.station].sectors[s.sector].sector().azimuth_deg,
                    distance_m: ls.d3d_m,
                    p_los: ls.p_los,
                    pathloss_los_db: ls.los.loss_db.0,
                    pathloss_nlos_db: ls.nlos.map(|n| n.loss_db.0),
                    antenna_gain_db: gain.0,
                    rx_power_dbm: rx_dbm,
                    los_source: self.los_map.map(|_| match scratch.map_los[s.channel] {
                        Some(_) => crate::obstruction::LosSource::Map.name(),
                        None => crate::obstruction::LosSource::Statistical.name(),
                    }),
                    obstruction_db: self.los_map.and_then(|m| {
                        let (at, _) = scratch.map_los[s.channel]?;
                        let site = &self.sites[s.station];
                        let station = m.above_ground(at.x_m, at.y_m, site.height_m)?;
                        let drone = m.above_ground(p.x_m, p.y_m, self.altitude_m)?;
                        let wl = trackplan_radio::wavelength_m(self.channel.frequency_hz);
                        Some(
                            m.link(station, drone, wl, &mut Scratch::default().link)
                                .obstruction_db,
                        )
                    }),
                }
            })
            .collect();
        let (Some(i), Some(st)) = (mean_best, states) else {
            return LinkBudget {
                sectors,
                serving: None,
                noise_dbm: self.noise().0,
                interference_dbm: None,
                sinr_db: f64::NEG_INFINITY,
                mcs: None,
                p_loss: 1.0,
                states: None,
                serving_sector: None,
                directions: None,
            };
        };
        let (sinr, interference_mw) = self.mean_sinr(&scratch, i);
        let (noise, interference) = match self.cellular.direction {
            LinkDirection::Uplink => (self.uplink_noise, None),
            _ => (
                self.cellular.downlink_noise,
                Some(Dbm::from_mw(interference_mw).0),
            ),
        };
        let shown = st.down.or(st.up).expect("a direction is shown");
        let directions = (self.cellular.direction == LinkDirection::Both).then(|| {
            let (_, down_rx) = self.sector_db_towards(&scratch, &scratch.sectors[i], false);
            let (_, up_rx) = self.sector_db_towards(&scratch, &scratch.sectors[i], true);
            let down_n = Dbm::from_mw(self.downlink_noise_mw + interference_mw);
            Directions {
                downlink: DirectionBudget {
                    rx_power_dbm: down_rx,
                    noise_dbm: self.cellular.downlink_noise.0,
                    interference_dbm: Some(Dbm::from_mw(interference_mw).0),
                    sinr_db: (Dbm(down_rx) - down_n).0,
                },
                uplink: DirectionBudget {
                    rx_power_dbm: up_rx,
                    noise_dbm: self.uplink_noise.0,
                    interference_dbm: None,
                    sinr_db: (Dbm(up_rx) - self.uplink_noise).0,
                },
            }
        });
        let serving_sector = Some(ServingSector {
            station: scratch.sectors[i].station,
            sector: scratch.sectors[i].sector,
        });
        LinkBudget {
            directions,
            serving_sector,
            sectors,
            serving: Some(i),
            noise_dbm: noise.0,
            interference_dbm: interference,
            sinr_db: sinr.0,
            mcs: self.cqi_at(shown.p50_db).0,
            p_loss: st.p_loss,
            states: Some(StateSummary {
                draws: self.cellular.state_draws,
                seed: st.seed,
                p_loss_se: st.p_loss_se,
                server: Some(st.server),
                serving_share: st.share,
                downlink: st.down,
                uplink: st.up,
                p_loss_downlink: st.loss_down,
                p_loss_uplink: st.loss_up,
            }),
        }
    }

    fn noise(&self) -> Dbm {
        match self.cellular.direction {
            LinkDirection::Uplink => self.uplink_noise,
            _ => self.cellular.downlink_noise,
        }
    }
}

/// The link budget of a cellular scenario at `point`, the drone at `altitude_m`. The states are
/// seeded from the point (the AU that contains it has its own seed in the map).
pub fn link_budget(
    scenario: &Scenario,
    cellular: &Cellular,
    point: PointM,
    altitude_m: f64,
) -> LinkBudget {
    let ctx = Context::new(scenario, cellular, altitude_m);
    let seed = state_seed(ctx.seed, altitude_m, point_index(point));
    ctx.link_budget(point, seed)
}

/// The loss map of a cellular scenario over `grid`, the drone at `altitude_m`; `None` once
/// `deadline` has passed (read between slices of about 10 ms, [`crate::stop::par_map_until`]).
/// Parallel over AUs; the result does not depend on the thread count.
pub fn compute_until(
    scenario: &Scenario,
    cellular: &Cellular,
    grid: &HexGrid,
    altitude_m: f64,
    deadline: Option<std::time::Instant>,
) -> Option<Vec<AuCoverage>> {
    let ctx = Context::new(scenario, cellular, altitude_m);
    let stop = crate::stop::Stop::at(deadline);
    crate::stop::par_map_until(grid.len(), &stop, Scratch::default, |scratch, k| {
        ctx.cell(grid, AuId::new(k), scratch)
    })
}

/// The map's value of one AU of a cellular scenario.
pub fn cell(
    scenario: &Scenario,
    cellular: &Cellular,
    grid: &HexGrid,
    id: AuId,
    altitude_m: f64,
) -> AuCoverage {
    Context::new(scenario, cellular, altitude_m).cell(grid, id, &mut Scratch::default())
}

impl Context<'_> {
    fn cell(&self, grid: &HexGrid, id: AuId, scratch: &mut Scratch) -> AuCoverage {
        let centre = grid.centre(id);
        let axial = grid.axial(id);
        self.budget(centre, scratch);
        let seed = state_seed(self.seed, self.altitude_m, id.index() as u64);
        let base = AuCoverage {
            id,
            q: axial.q,
            r: axial.r,
            x_m: centre.x_m,
            y_m: centre.y_m,
            serving_bs: 0,
            rx_power_dbm: f64::NEG_INFINITY,
            sinr_db: f64::NEG_INFINITY,
            mcs: None,
            ber: 1.0,
            frame_success: 0.0,
            p_loss: 1.0,
            serving_sector: None,
            p_los: None,
            states: Some(CellStates {
                sinr_p10_db: f64::NEG_INFINITY,
                sinr_p50_db: f64::NEG_INFINITY,
                serving_share: 0.0,
                p_loss_se: 0.0,
            }),
        };
        let Some(st) = self.states(scratch, seed, false) else {
            return base;
        };
        let s = scratch.sectors[st.server];
        let (_, rx_dbm) = self.sector_db(scratch, &s);
        let (sinr, _) = self.mean_sinr(scratch, st.server);
        let shown = st.down.or(st.up).expect("a direction is shown");
        let (mcs, ber) = self.cqi_at(shown.p50_db);
        AuCoverage {
            serving_bs: s.station,
            rx_power_dbm: rx_dbm,
            sinr_db: sinr.0,
            mcs,
            ber,
            frame_success: 1.0 - st.p_loss,
            p_loss: st.p_loss,
            serving_sector: Some(s.sector),
            p_los: Some(scratch.channels[s.channel].0.p_los),
            states: Some(CellStates {
                sinr_p10_db: shown.p10_db,
                sinr_p50_db: shown.p50_db,
                serving_share: st.share,
                p_loss_se: st.p_loss_se,
            }),
            ..base
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Preset, RawScenario, RawStation};
    use rand::{Rng, SeedableRng};
    use trackplan_radio::{element_gain_dbi, global_to_local_deg, vertical_array_factor_db};

    /// The nearest copy of a station from `p` (the station itself without wrap-around).
    fn nearest_copy(c: &Cellular, st: (f64, f64), p: PointM) -> PointM {
        let mut best = PointM::new(st.0, st.1);
        for t in c.wrap_translations() {
            let q = PointM::new(st.0 + t[0], st.1 + t[1]);
            if q.distance_m(p) < best.distance_m(p) {
                best = q;
            }
        }
        best
    }

    /// One sector's gain towards `p` at `z` from the formulas one by one (array factor by its
    /// direct sum), dBi.
    fn sector_gain_dbi(
        s: &trackplan_radio::Sector,
        from: PointM,
        h: f64,
        p: PointM,
        z: f64,
    ) -> f64 {
        let (dx, dy, dz) = (p.x_m - from.x_m, p.y_m - from.y_m, z - h);
        let r = (dx * dx + dy * dy + dz * dz).sqrt();
        let (zen, az) = ((dz / r).acos().to_degrees(), dy.atan2(dx).to_degrees());
        let (zl, al) = global_to_local_deg(zen, az, s.azimuth_deg, s.mech_tilt_deg);
        element_gain_dbi(zl, al).0
            + vertical_array_factor_db(s.elements, s.spacing_wavelengths, zl, s.elec_tilt_deg).0
    }

    /// The mean powers at one point from the formulas one by one: (serving station and sector,
    /// its rx power, the runner-up's, the SINR at mean powers).
    fn reference(
        sc: &Scenario,
        c: &Cellular,
        p: PointM,
        z: f64,
    ) -> ((usize, usize), f64, f64, f64) {
        let channel = AerialChannel {
            policy: RangePolicy::Clamp,
            ..c.channel
        };
        let uav = sc.uav();
        let downlink = c.direction != LinkDirection::Uplink;
        let mut rows = Vec::new();
        for (k, st) in sc.stations().iter().enumerate() {
            let at = nearest_copy(c, (st.x_m, st.y_m), p);
            let d2d = at.distance_m(p);
            let ls = channel.large_scale(d2d, st.height_m, z).unwrap();
            let mean_db = 10.0 * ls.mean_gain_linear().log10();
            let up_power = st.power.unwrap_or(uav.tx_power);
            for (j, s) in st.sectors.iter().enumerate() {
                let gain = sector_gain_dbi(s, at, st.height_m, p, z);
                let tx = if downlink {
                    c.sector_power.0
                } else {
                    up_power.0
                };
                rows.push(((k, j), tx + gain + uav.antenna_gain.0 + mean_db));
            }
        }
        let i = (0..rows.len()).fold(0, |b, i| if rows[i].1 > rows[b].1 { i } else { b });
        let runner_up = (0..rows.len())
            .filter(|&j| j != i)
            .map(|j| rows[j].1)
            .fold(f64::NEG_INFINITY, f64::max);
        let interference: f64 = (0..rows.len())
            .filter(|&j| j != i)
            .map(|j| 10f64.powf(rows[j].1 / 10.0))
            .sum::<f64>()
            * c.load.get();
        let n = if downlink {
            10.0 * (c.downlink_noise.to_mw() + interference).log10()
        } else {
            sc.radio().noise_plus_interference.0
        };
        (rows[i].0, rows[i].1, runner_up, rows[i].1 - n)
    }

    #[test]
    fn mean_powers_and_wrapped_distances_match_the_formulas_one_by_one() {
        let sc = Scenario::preset(Preset::City, 0, 7).unwrap();
        let mut variant = sc.clone();
        // A second antenna: a bare element, tilted mechanically only.
        for st in &mut variant.stations {
            for s in &mut st.sectors {
                *s = trackplan_radio::Sector::new(s.azimuth_deg, 10.0, 0.0, 1, 0.5).unwrap();
            }
        }
        let (mut worst_sinr, mut checked, mut ties): (f64, usize, usize) = (0.0, 0, 0);
        for scenario in [&sc, &variant] {
            for direction in [LinkDirection::Downlink, LinkDirection::Uplink] {
                let mut c = scenario.radio().cellular.clone().unwrap();
                c.direction = direction;
                c.state_draws = 16;
                for z in [15.0, 45.0, 120.0] {
                    for k in 0..60 {
                        let p = PointM::new(17.0 + 33.0 * k as f64, 1990.0 - 31.0 * k as f64);
                        let b = link_budget(scenario, &c, p, z);
                        let s = &b.sectors[b.serving.unwrap()];
                        let (id, rx, runner_up, sinr) = reference(scenario, &c, p, z);
                        if (s.station, s.sector) != id {
                            assert!(rx - runner_up < 1e-9, "{direction:?} z {z} {p:?}");
                            ties += 1;
                            continue;
                        }
                        assert!((s.rx_power_dbm - rx).abs() < 1e-9);
                        worst_sinr = worst_sinr.max((b.sinr_db - sinr).abs());
                        checked += 1;
                    }
                }
            }
        }
        assert!(worst_sinr < 1e-9, "{worst_sinr}");
        assert!(checked > 600 && ties < 10, "{checked} {ties}");
        // Wrap-around by hand: from the corner (0, 0), the nearest copy of the centre site
        // (1000, 1000) is (-1000, 133.97) = (1000, 1000) - T, T = 3 a1 + 2 a2 with a1 = (500, 0),
        // a2 = (250, 433.01): 1008.93 m away (1414.21 m without wrap-around).
        let c = sc.radio().cellular.as_ref().unwrap();
        let b = link_budget(&sc, c, PointM::new(0.0, 0.0), 25.0);
        let d = b
            .sectors
            .iter()
            .find(|s| s.station == 0)
            .unwrap()
            .distance_m;
        assert!((d - 1_008.934_681_944_834).abs() < 1e-6, "{d}");
    }

    /// Two stations, one sector each, facing the point between them.
    fn two_sites(direction: &str) -> Scenario {
        let mut raw = RawScenario::preset(Preset::City, 0, 7);
        raw.radio.wrap_around = false;
        raw.radio.link = match direction {
            "both" => LinkDirection::Both,
            "uplink" => LinkDirection::Uplink,
            _ => LinkDirection::Downlink,
        };
        raw.stations.list = vec![
            RawStation {
                x_m: Some(600.0),
                y_m: Some(1000.0),
                azimuths_deg: Some(vec![0.0]),
                ..RawStation::default()
            },
            RawStation {
                x_m: Some(1500.0),
                y_m: Some(1000.0),
                azimuths_deg: Some(vec![180.0]),
                ..RawStation::default()
            },
        ];
        raw.validate().unwrap()
    }

    #[test]
    fn a_hand_computed_state_of_two_sites_one_los_one_nlos() {
        let sc = two_sites("both");
        let c = sc.radio().cellular.as_ref().unwrap();
        let (p, z) = (PointM::new(900.0, 1000.0), 60.0);
        let ctx = Context::new(&sc, c, z);
        let mut scratch = Scratch::default();
        ctx.budget(p, &mut scratch);
        assert_eq!(scratch.sites.len(), 2);
        // Site 0 (300 m) LoS with shadowing +0.5 sigma; site 1 (600 m) NLoS with -1 sigma.
        let f = 2.0;
        let (sigma_los, sigma_nlos) = (4.64 * (-0.0066 * z).exp(), 6.0);
        let d3d = |d: f64| (d * d + (z - 25.0) * (z - 25.0)).sqrt();
        let pl0 = 28.0 + 22.0 * d3d(300.0).log10() + 20.0 * f64::log10(f) + 0.5 * sigma_los;
        let pl1 = -17.5
            + (46.0 - 7.0 * z.log10()) * d3d(600.0).log10()
            + 20.0 * (40.0 * std::f64::consts::PI * f / 3.0).log10()
            - 1.0 * sigma_nlos;
        let g0 = sector_gain_dbi(
            &sc.stations()[0].sectors[0],
            PointM::new(600.0, 1000.0),
            25.0,
            p,
            z,
        );
        let g1 = sector_gain_dbi(
            &sc.stations()[1].sectors[0],
            PointM::new(1500.0, 1000.0),
            25.0,
            p,
            z,
        );
        let (rx0, rx1) = (46.0 + g0 - pl0, 46.0 + g1 - pl1);
        // The stronger serves; the other interferes at load 0.5.
        let (serving, s_db, i_db, g_serv, pl_serv) = if rx0 >= rx1 {
            (0, rx0, rx1, g0, pl0)
        } else {
            (1, rx1, rx0, g1, pl1)
        };
        let mw = |db: f64| 10f64.powf(db / 10.0);
        let noise_mw = mw(-174.0 + 70.0 + 9.0);
        let sinr_down = s_db - 10.0 * (noise_mw + 0.5 * mw(i_db)).log10();
        let sinr_up = 23.0 + g_serv - pl_serv + 96.0;
        let gains = [mw(-pl0), mw(-pl1)];
        let e = StateEval {
            camped: 0,
            margin: 1.0,
            load: 0.5,
            n_down: ctx.downlink_noise_mw,
            n_up: ctx.uplink_noise.to_mw(),
            need_down: true,
            need_up: true,
        };
        let o = ctx.evaluate_state(&e, &scratch.sites, &gains);
        assert_eq!(o.server, serving);
        assert!(
            (o.sinr_down_db - sinr_down).abs() < 1e-9,
            "{} {sinr_down}",
            o.sinr_down_db
        );
        assert!(
            (o.sinr_up_db - sinr_up).abs() < 1e-9,
            "{} {sinr_up}",
            o.sinr_up_db
        );
        let want_down = c.downlink_link.loss_exact(sinr_down);
        let want_up = c.uplink_link.loss_exact(sinr_up);
        assert!((o.loss_down - want_down).abs() < 1e-9 && (o.loss_up - want_up).abs() < 1e-9);
        // The median gains the draws scale: 10^(-PL/10) of each state.
        assert!((scratch.sites[0].los.0 / mw(-(pl0 - 0.5 * sigma_los)) - 1.0).abs() < 1e-9);
        let nlos1 = scratch.sites[1].nlos.unwrap().0;
        assert!((nlos1 / mw(-(pl1 + sigma_nlos)) - 1.0).abs() < 1e-9);
        // A handover margin 0.1 dB above the difference keeps the other server in this state;
        // 0.1 dB below it does not.
        let diff = (rx0 - rx1).abs();
        for (m, kept) in [(diff + 0.1, true), (diff - 0.1, false)] {
            let held = StateEval {
                camped: 1 - serving,
                margin: Db(m).to_linear(),
                ..e
            };
            let got = ctx.evaluate_state(&held, &scratch.sites, &gains).server;
            assert_eq!(got == 1 - serving, kept, "margin {m} dB");
        }
    }

    #[test]
    fn the_expectation_is_within_its_standard_error_of_a_long_run() {
        let sc = Scenario::preset(Preset::City, 0, 7).unwrap();
        let mut long = sc.radio().cellular.clone().unwrap();
        long.state_draws = 65_536;
        let short = sc.radio().cellular.as_ref().unwrap();
        let mut worst: f64 = 0.0;
        for (k, z) in [(0, 1.5), (1, 30.0), (2, 60.0), (3, 120.0)] {
            for j in 0..6 {
                let p = PointM::new(
                    140.0 + 330.0 * j as f64 + 10.0 * k as f64,
                    170.0 + 290.0 * j as f64,
                );
                let a = link_budget(&sc, short, p, z);
                let b = link_budget(&sc, &long, p, z);
                let (sa, sb) = (a.states.unwrap(), b.states.unwrap());
                let bound = 4.0 * (sa.p_loss_se.powi(2) + sb.p_loss_se.powi(2)).sqrt() + 1e-3;
                let d = (a.p_loss - b.p_loss).abs();
                assert!(
                    d < bound,
                    "z {z} {p:?}: {} {} ({bound})",
                    a.p_loss,
                    b.p_loss
                );
                worst = worst.max(d / bound);
                // The standard error is sd / sqrt(N): of order sqrt(p (1 - p) / 256) at most.
                assert!(sa.p_loss_se <= (a.p_loss * (1.0 - a.p_loss) / 255.0).sqrt() + 1e-12);
            }
        }
        assert!(worst < 1.0);
    }

    #[test]
    fn maps_do_not_depend_on_the_thread_count_and_agree_with_single_aus() {
        let sc = Scenario::preset(Preset::City, 0, 7).unwrap();
        let c = sc.radio().cellular.as_ref().unwrap();
        let grid = HexGrid::new(2000.0, 2000.0, 60.0);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| compute_until(&sc, c, &grid, 60.0, None).unwrap())
        };
        let one = run(1);
        assert_eq!(one, run(2));
        for id in (0..grid.len()).step_by(37) {
            assert_eq!(cell(&sc, c, &grid, AuId::new(id), 60.0), one[id]);
        }
        // Another seed draws other states.
        let mut raw = RawScenario::preset(Preset::City, 0, 8);
        raw.seed = 8;
        let other = raw.validate().unwrap();
        let c8 = other.radio().cellular.as_ref().unwrap();
        let map8 = compute_until(&other, c8, &grid, 60.0, None).unwrap();
        assert!(map8.iter().zip(&one).any(|(a, b)| a.p_loss != b.p_loss));
    }

    /// An independent Monte Carlo of the downlink SINR at one point: the formulas one by one,
    /// other random numbers (ChaCha8, Box-Muller normals), every site's state drawn; returns the
    /// median SINR over `n` states, dB.
    fn independent_median_sinr(
        sc: &Scenario,
        c: &Cellular,
        p: PointM,
        z: f64,
        n: usize,
        seed: u64,
    ) -> f64 {
        let channel = AerialChannel {
            policy: RangePolicy::Clamp,
            ..c.channel
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let sites: Vec<(LargeScale, Vec<f64>)> = sc
            .stations()
            .iter()
            .map(|st| {
                let at = nearest_copy(c, (st.x_m, st.y_m), p);
                let ls = channel
                    .large_scale(at.distance_m(p), st.height_m, z)
                    .unwrap();
                let gains = st
                    .sectors
                    .iter()
                    .map(|s| sector_gain_dbi(s, at, st.height_m, p, z))
                    .collect();
                (ls, gains)
            })
            .collect();
        let noise_mw = c.downlink_noise.to_mw();
        let mut sinrs: Vec<f64> = (0..n)
            .map(|_| {
                let mut rx = Vec::new();
                for (ls, gains) in &sites {
                    let los = ls.nlos.is_none() || rng.random::<f64>() < ls.p_los;
                    let pl = if los { ls.los } else { ls.nlos.unwrap() };
                    let (u1, u2): (f64, f64) = (rng.random(), rng.random());
                    let x =
                        (-2.0 * (1.0 - u1).ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                    for g in gains {
                        rx.push(10f64.powf(
                            (c.sector_power.0 + g - pl.loss_db.0 - pl.sigma_db.0 * x) / 10.0,
                        ));
                    }
                }
                let best = rx.iter().cloned().fold(0.0, f64::max);
                let total: f64 = rx.iter().sum();
                10.0 * (best / (noise_mw + c.load.get() * (total - best))).log10()
            })
            .collect();
        sinrs.sort_by(f64::total_cmp);
        sinrs[(n as f64 * 0.5).ceil() as usize - 1]
    }

    #[test]
    fn the_city_loses_little_at_every_altitude_and_its_median_sinr_is_reproduced_independently() {
        let sc = Scenario::preset(Preset::City, 0, 7).unwrap();
        let c = sc.radio().cellular.as_ref().unwrap();
        let grid = HexGrid::new(2000.0, 2000.0, 50.0);
        for z in [1.5, 30.0, 60.0, 120.0] {
            let map = compute_until(&sc, c, &grid, z, None).unwrap();
            let mean_loss = map.iter().map(|a| a.p_loss).sum::<f64>() / map.len() as f64;
            assert!(mean_loss < 0.05, "z {z}: mean loss {mean_loss}");
            let mut ours: Vec<f64> = map
                .iter()
                .step_by(5)
                .map(|a| a.states.unwrap().sinr_p50_db)
                .collect();
            let mut theirs: Vec<f64> = map
                .iter()
                .step_by(5)
                .map(|a| {
                    independent_median_sinr(
                        &sc,
                        c,
                        PointM::new(a.x_m, a.y_m),
                        z,
                        400,
                        a.id.index() as u64,
                    )
                })
                .collect();
            let med = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            let (a, b) = (med(&mut ours), med(&mut theirs));
            assert!(
                (a - b).abs() < 0.5,
                "z {z}: area median of sinr_p50 {a} against {b}"
            );
        }
    }

    #[test]
    fn bad_cellular_values_name_their_field() {
        let text = crate::scenario::to_toml(&Scenario::preset(Preset::City, 0, 7).unwrap());
        for (value, field) in [
            ("harq_max_tx = 0", "radio.harq_max_tx"),
            ("harq_max_tx = 9", "radio.harq_max_tx"),
            ("q_out_db = nan", "radio.q_out_db"),
            (
                "shadowing_site_correlation = 1.5",
                "radio.shadowing_site_correlation",
            ),
            (
                "shadowing_site_correlation = -0.1",
                "radio.shadowing_site_correlation",
            ),
            ("handover_margin_db = -1.0", "radio.handover_margin_db"),
            ("resource_blocks = 51", "radio.resource_blocks"),
            ("state_draws = 3", "radio.state_draws"),
        ] {
            let bad = text.replacen("load = 0.5\n", &format!("load = 0.5\n{value}\n"), 1);
            let err = Scenario::from_toml(&bad).unwrap_err().to_string();
            assert!(err.contains(field), "{value}: {err}");
        }
        // Wrap-around needs a hexagonal layout.
        let mut raw = RawScenario::preset(Preset::City, 0, 7);
        raw.stations.list.pop();
        let err = raw.validate().unwrap_err().to_string();
        assert!(err.contains("radio.wrap_around"), "{err}");
    }
}
