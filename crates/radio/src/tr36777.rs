//! Aerial-vehicle channels of 3GPP TR 36.777 (V15.0.0) Annex B: RMa-AV, UMa-AV and UMi-AV.
//!
//! For each scenario and UAV height `h_UT` the annex gives the LoS probability (Table B-1), the
//! LoS and NLoS path losses (Table B-2) and the shadow-fading standard deviations (Table B-3).
//! Below a height threshold (10 m for RMa-AV, 22.5 m for UMa-AV and UMi-AV) it refers to the
//! terrestrial TR 38.901 formulas ([`crate::tr38901`]); above it gives its own:
//!
//! | scenario | LoS probability | LoS path loss, σ_SF | NLoS path loss, σ_SF |
//! |---|---|---|---|
//! | RMa-AV, 10 < h ≤ 40 m | `p1 = max(15021 log10 h - 16053, 1000)`, `d1 = max(1350.8 log10 h - 1602, 18)` | `max(23.9 - 1.8 log10 h, 20) log10 d_3D + 20 log10(40π f_c/3)`, `4.2 exp(-0.0046 h)` | `max(PL_LOS, -12 + (35 - 5.3 log10 h) log10 d_3D + 20 log10(40π f_c/3))`, 6 |
//! | RMa-AV, 40 < h ≤ 300 m | 1 | as above | not needed (LoS certain) |
//! | UMa-AV, 22.5 < h ≤ 100 m | `p1 = 4300 log10 h - 3800`, `d1 = max(460 log10 h - 700, 18)` | `28.0 + 22 log10 d_3D + 20 log10 f_c`, `4.64 exp(-0.0066 h)` | `-17.5 + (46 - 7 log10 h) log10 d_3D + 20 log10(40π f_c/3)`, 6 |
//! | UMa-AV, 100 < h ≤ 300 m | 1 | as above | not needed (LoS certain) |
//! | UMi-AV, 22.5 < h ≤ 300 m | `p1 = 233.98 log10 h - 0.95`, `d1 = max(294.05 log10 h - 432.94, 18)` | `max(PL_FS, 30.9 + (22.25 - 0.5 log10 h) log10 d_3D + 20 log10 f_c)`, `max(5 exp(-0.01 h), 2)` | `max(PL_LOS, 32.4 + (43.2 - 7.6 log10 h) log10 d_3D + 20 log10 f_c)`, 8 |
//!
//! with `P_LOS = 1` for `d_2D ≤ d1`, else `d1/d_2D + exp(-d_2D/p1)(1 - d1/d_2D)`; `f_c` in GHz,
//! distances in metres, `PL_FS` the free-space loss ([`crate::tr38901::free_space_db`]). The
//! aerial path losses hold for `d_2D ≤ 10 km` (RMa-AV) and `d_2D ≤ 4 km` (UMa-AV, UMi-AV). The
//! RMa-AV NLoS term is `20 log10(40π f_c/3)` (forty pi), as in the LoS term: code with `4π`
//! there is a known typo. The LoS probabilities were derived for stations at 35, 25 and 10 m
//! (Table B-1, note 1).
//!
//! # Validity ranges used here
//! - UAV height `h_UT`: 1.5-300 m (the annex's height rows).
//! - Station height `h_BS`: 10-150 m (TR 38.901's RMa range; UMa and UMi give only the nominal
//!   25 m and 10 m, other heights are an extrapolation accepted here).
//! - Ground distance `d_2D`: 10 m-5 km in the terrestrial rows (TR 38.901; RMa LoS holds to
//!   10 km but its NLoS only to 5 km); up to 10 km (RMa-AV) or 4 km (UMa-AV, UMi-AV) in the aerial
//!   rows, which give no lower bound; there the 3-D distance must be at least 1 m (the
//!   log-distance formulas diverge at 0; this bound is this crate's).
//! - Carrier frequency: the annex states none. The study is for LTE and evaluates at 700 MHz
//!   (RMa-AV) and 2 GHz (UMa-AV, UMi-AV); this crate accepts 0.5-6 GHz and refuses the rest.
//!
//! Outside these ranges [`AerialChannel::large_scale`] refuses the input
//! ([`crate::RadioError::OutOfRange`], the range in the message) or, under
//! [`RangePolicy::Clamp`], evaluates at the nearest valid value and reports it in
//! [`LargeScale::clamped`].

use crate::error::RadioError;
use crate::tr38901::{self, distance_3d_m, free_space_db, free_space_intercept_db, PathLoss};
use crate::units::Db;
use crate::validity::{Clamped, Range, RangePolicy};
use serde::{Deserialize, Serialize};

/// The aerial scenarios of TR 36.777 Annex B.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum AerialScenario {
    /// Rural macro, aerial vehicles (nominal station height 35 m).
    #[serde(rename = "rma-av")]
    RmaAv,
    /// Urban macro, aerial vehicles (nominal station height 25 m).
    #[serde(rename = "uma-av")]
    UmaAv,
    /// Urban micro, aerial vehicles (nominal station height 10 m).
    #[serde(rename = "umi-av")]
    UmiAv,
}

impl AerialScenario {
    /// The annex's name, e.g. `"UMa-AV"`.
    pub fn name(self) -> &'static str {
        match self {
            AerialScenario::RmaAv => "RMa-AV",
            AerialScenario::UmaAv => "UMa-AV",
            AerialScenario::UmiAv => "UMi-AV",
        }
    }

    /// Height up to which the terrestrial TR 38.901 formulas apply, m (10 m for RMa-AV, 22.5 m
    /// for UMa-AV and UMi-AV).
    pub fn terrestrial_max_height_m(self) -> f64 {
        match self {
            AerialScenario::RmaAv => 10.0,
            AerialScenario::UmaAv | AerialScenario::UmiAv => 22.5,
        }
    }

    /// Height above which the LoS probability is 1 and no NLoS model is given, m (40 m for
    /// RMa-AV, 100 m for UMa-AV; UMi-AV has NLoS up to 300 m, so 300 m).
    pub fn los_certain_above_m(self) -> f64 {
        match self {
            AerialScenario::RmaAv => 40.0,
            AerialScenario::UmaAv => 100.0,
            AerialScenario::UmiAv => 300.0,
        }
    }

    /// Station height the annex's LoS probabilities assume, m (Table B-1, note 1).
    pub fn nominal_station_height_m(self) -> f64 {
        match self {
            AerialScenario::RmaAv => 35.0,
            AerialScenario::UmaAv => 25.0,
            AerialScenario::UmiAv => 10.0,
        }
    }

    /// Largest ground distance of the aerial rows, m (10 km RMa-AV, 4 km UMa-AV and UMi-AV).
    pub fn aerial_max_distance_m(self) -> f64 {
        match self {
            AerialScenario::RmaAv => 10_000.0,
            AerialScenario::UmaAv | AerialScenario::UmiAv => 4_000.0,
        }
    }
}

/// Which row of the annex's tables applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeightBand {
    /// Low UAV: the terrestrial TR 38.901 formulas.
    Terrestrial,
    /// The annex's aerial formulas, LoS and NLoS.
    Aerial,
    /// The annex's aerial LoS formula; LoS is certain and there is no NLoS model.
    AerialLosOnly,
}

/// LoS probability of the aerial rows of TR 36.777 Table B-1.
///
/// # Formula
/// `P_LOS = 1` for `d_2D ≤ d1`, else `d1/d_2D + exp(-d_2D/p1) (1 - d1/d_2D)`; `d1`, `p1` in m.
pub fn aerial_los_probability(d2d_m: f64, p1_m: f64, d1_m: f64) -> f64 {
    if d2d_m <= d1_m {
        1.0
    } else {
        let r = d1_m / d2d_m;
        r + (-d2d_m / p1_m).exp() * (1.0 - r)
    }
}

/// `(p1, d1)` of TR 36.777 Table B-1 for `scenario` at aerial height `h_UT`, m.
///
/// # Formula
/// RMa-AV (10 < h ≤ 40 m): `p1 = max(15021 log10 h - 16053, 1000)`, `d1 = max(1350.8 log10 h - 1602, 18)`;
/// UMa-AV (22.5 < h ≤ 100 m): `p1 = 4300 log10 h - 3800`, `d1 = max(460 log10 h - 700, 18)`;
/// UMi-AV (22.5 < h ≤ 300 m): `p1 = 233.98 log10 h - 0.95`, `d1 = max(294.05 log10 h - 432.94, 18)`.
pub fn aerial_los_parameters_m(scenario: AerialScenario, h_ut_m: f64) -> (f64, f64) {
    let l = h_ut_m.log10();
    match scenario {
        AerialScenario::RmaAv => (
            (15021.0 * l - 16053.0).max(1000.0),
            (1350.8 * l - 1602.0).max(18.0),
        ),
        AerialScenario::UmaAv => (4300.0 * l - 3800.0, (460.0 * l - 700.0).max(18.0)),
        AerialScenario::UmiAv => (233.98 * l - 0.95, (294.05 * l - 432.94).max(18.0)),
    }
}

/// A path loss of the log-distance form `(a + b log10 d_3D) + c`, dB (`d_3D` in m): the annex's
/// formulas with their height and frequency terms evaluated, so that a map at one height
/// computes them once ([`AerialAtHeight`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogDistanceDb {
    /// Constant term, dB.
    pub a: f64,
    /// Slope, dB per decade of distance.
    pub b: f64,
    /// Frequency term, dB.
    pub c: f64,
}

impl LogDistanceDb {
    /// The loss at `log10(d_3D)`, dB: `(a + b log10 d_3D) + c`.
    pub fn at(&self, log10_d3d: f64) -> f64 {
        self.a + self.b * log10_d3d + self.c
    }
}

/// `20 log10 f_c`, `f_c` in GHz: the frequency term of the UMa and UMi formulas, dB.
fn ghz_term_db(frequency_hz: f64) -> f64 {
    20.0 * (frequency_hz / 1e9).log10()
}

/// The terms of [`rma_av_los_db`]: `a = 0`, `b = max(23.9 - 1.8 log10 h_UT, 20)`,
/// `c = 20 log10(40π f_c / 3)`.
pub fn rma_av_los_terms(h_ut_m: f64, frequency_hz: f64) -> LogDistanceDb {
    LogDistanceDb {
        a: 0.0,
        b: (23.9 - 1.8 * h_ut_m.log10()).max(20.0),
        c: free_space_intercept_db(frequency_hz),
    }
}

/// The terms of the second argument of [`rma_av_nlos_db`]: `a = -12`,
/// `b = 35 - 5.3 log10 h_UT`, `c = 20 log10(40π f_c / 3)`.
pub fn rma_av_nlos_terms(h_ut_m: f64, frequency_hz: f64) -> LogDistanceDb {
    LogDistanceDb {
        a: -12.0,
        b: 35.0 - 5.3 * h_ut_m.log10(),
        c: free_space_intercept_db(frequency_hz),
    }
}

/// The terms of [`uma_av_los_db`]: `a = 28`, `b = 22`, `c = 20 log10 f_c`.
pub fn uma_av_los_terms(frequency_hz: f64) -> LogDistanceDb {
    LogDistanceDb {
        a: 28.0,
        b: 22.0,
        c: ghz_term_db(frequency_hz),
    }
}

/// The terms of [`uma_av_nlos_db`]: `a = -17.5`, `b = 46 - 7 log10 h_UT`,
/// `c = 20 log10(40π f_c / 3)`.
pub fn uma_av_nlos_terms(h_ut_m: f64, frequency_hz: f64) -> LogDistanceDb {
    LogDistanceDb {
        a: -17.5,
        b: 46.0 - 7.0 * h_ut_m.log10(),
        c: free_space_intercept_db(frequency_hz),
    }
}

/// The terms of the free-space loss: `a = 20 log10(40π f_c / 3)`, `b = 20`, `c = 0`
/// ([`free_space_db`]).
pub fn free_space_terms(frequency_hz: f64) -> LogDistanceDb {
    LogDistanceDb {
        a: free_space_intercept_db(frequency_hz),
        b: 20.0,
        c: 0.0,
    }
}

/// The terms of the second argument of [`umi_av_los_db`]: `a = 30.9`,
/// `b = 22.25 - 0.5 log10 h_UT`, `c = 20 log10 f_c`.
pub fn umi_av_los_terms(h_ut_m: f64, frequency_hz: f64) -> LogDistanceDb {
    LogDistanceDb {
        a: 30.9,
        b: 22.25 - 0.5 * h_ut_m.log10(),
        c: ghz_term_db(frequency_hz),
    }
}

/// The terms of the second argument of [`umi_av_nlos_db`]: `a = 32.4`,
/// `b = 43.2 - 7.6 log10 h_UT`, `c = 20 log10 f_c`.
pub fn umi_av_nlos_terms(h_ut_m: f64, frequency_hz: f64) -> LogDistanceDb {
    LogDistanceDb {
        a: 32.4,
        b: 43.2 - 7.6 * h_ut_m.log10(),
        c: ghz_term_db(frequency_hz),
    }
}

/// RMa-AV LoS path loss, TR 36.777 Table B-2 (10 m < h_UT ≤ 300 m, d_2D ≤ 10 km), dB.
///
/// # Formula
/// `max(23.9 - 1.8 log10 h_UT, 20) log10 d_3D + 20 log10(40π f_c / 3)`, `f_c` in GHz.
pub fn rma_av_los_db(d3d_m: f64, h_ut_m: f64, frequency_hz: f64) -> Db {
    Db(rma_av_los_terms(h_ut_m, frequency_hz).at(d3d_m.log10()))
}

/// RMa-AV NLoS path loss, TR 36.777 Table B-2 (10 m < h_UT ≤ 300 m, d_2D ≤ 10 km), dB.
///
/// # Formula
/// `max(PL_RMa-AV-LOS, -12 + (35 - 5.3 log10 h_UT) log10 d_3D + 20 log10(40π f_c / 3))`.
pub fn rma_av_nlos_db(d3d_m: f64, h_ut_m: f64, frequency_hz: f64) -> Db {
    let nlos = rma_av_nlos_terms(h_ut_m, frequency_hz).at(d3d_m.log10());
    Db(rma_av_los_db(d3d_m, h_ut_m, frequency_hz).0.max(nlos))
}

/// UMa-AV LoS path loss, TR 36.777 Table B-2 (22.5 m < h_UT ≤ 300 m, d_2D ≤ 4 km; no
/// breakpoint, note 1), dB.
///
/// # Formula
/// `28.0 + 22 log10 d_3D + 20 log10 f_c`, `f_c` in GHz.
pub fn uma_av_los_db(d3d_m: f64, frequency_hz: f64) -> Db {
    Db(uma_av_los_terms(frequency_hz).at(d3d_m.log10()))
}

/// UMa-AV NLoS path loss, TR 36.777 Table B-2 (h_UT ≤ 100 m, d_2D ≤ 4 km), dB.
///
/// # Formula
/// `-17.5 + (46 - 7 log10 h_UT) log10 d_3D + 20 log10(40π f_c / 3)`, `f_c` in GHz. (The annex
/// takes no maximum with the LoS loss here.)
pub fn uma_av_nlos_db(d3d_m: f64, h_ut_m: f64, frequency_hz: f64) -> Db {
    Db(uma_av_nlos_terms(h_ut_m, frequency_hz).at(d3d_m.log10()))
}

/// UMi-AV LoS path loss, TR 36.777 Table B-2 (22.5 m < h_UT ≤ 300 m, d_2D ≤ 4 km), dB.
///
/// # Formula
/// `max(PL_FS, 30.9 + (22.25 - 0.5 log10 h_UT) log10 d_3D + 20 log10 f_c)`, `PL_FS` the free-space
/// loss (note 3; [`free_space_db`]).
pub fn umi_av_los_db(d3d_m: f64, h_ut_m: f64, frequency_hz: f64) -> Db {
    let av = umi_av_los_terms(h_ut_m, frequency_hz).at(d3d_m.log10());
    Db(free_space_db(d3d_m, frequency_hz).0.max(av))
}

/// UMi-AV NLoS path loss, TR 36.777 Table B-2 (22.5 m < h_UT ≤ 300 m, d_2D ≤ 4 km), dB.
///
/// # Formula
/// `max(PL_UMi-AV-LOS, 32.4 + (43.2 - 7.6 log10 h_UT) log10 d_3D + 20 log10 f_c)`.
pub fn umi_av_nlos_db(d3d_m: f64, h_ut_m: f64, frequency_hz: f64) -> Db {
    let nlos = umi_av_nlos_terms(h_ut_m, frequency_hz).at(d3d_m.log10());
    Db(umi_av_los_db(d3d_m, h_ut_m, frequency_hz).0.max(nlos))
}

/// Shadow-fading standard deviations of the aerial rows, TR 36.777 Table B-3: `(LoS, NLoS)`, dB.
///
/// # Formula
/// RMa-AV: `4.2 exp(-0.0046 h)`, 6; UMa-AV: `4.64 exp(-0.0066 h)`, 6;
/// UMi-AV: `max(5 exp(-0.01 h), 2)`, 8.
pub fn aerial_shadow_sigmas_db(scenario: AerialScenario, h_ut_m: f64) -> (Db, Db) {
    match scenario {
        AerialScenario::RmaAv => (Db(4.2 * (-0.0046 * h_ut_m).exp()), Db(6.0)),
        AerialScenario::UmaAv => (Db(4.64 * (-0.0066 * h_ut_m).exp()), Db(6.0)),
        AerialScenario::UmiAv => (Db((5.0 * (-0.01 * h_ut_m).exp()).max(2.0)), Db(8.0)),
    }
}

/// Large-scale channel between one station and one UAV position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LargeScale {
    /// Which row of the annex applied.
    pub band: HeightBand,
    /// 3-D distance the path losses were evaluated at, m.
    pub d3d_m: f64,
    /// LoS probability.
    pub p_los: f64,
    /// LoS path loss and its shadow-fading σ.
    pub los: PathLoss,
    /// NLoS path loss and σ; `None` where the annex makes LoS certain and gives no NLoS model.
    pub nlos: Option<PathLoss>,
    /// Inputs clamped into range under [`RangePolicy::Clamp`]: ground distance, UAV height,
    /// station height, 3-D distance, in that order (`None` where not clamped).
    pub clamped: [Option<Clamped>; 4],
}

impl LargeScale {
    /// Mean linear channel gain over the LoS state and the log-normal shadowing.
    ///
    /// # Formula
    /// `E[10^(-(PL + X)/10)] = Σ_state p_state 10^(-PL_state/10) exp((σ_state ln10 / 10)² / 2)`,
    /// `X ~ N(0, σ²)` in dB (the mean of a log-normal variable); states LoS (`p_los`) and NLoS
    /// (`1 - p_los`).
    pub fn mean_gain_linear(&self) -> f64 {
        self.mean_gain_linear_with(lognormal_mean_factor)
    }

    /// [`Self::mean_gain_linear`] with the log-normal factor `exp((σ ln10 / 10)² / 2)` of each
    /// state given by `factor` ([`lognormal_mean_factor`], or a cached value of it).
    pub fn mean_gain_linear_with(&self, factor: impl Fn(Db) -> f64) -> f64 {
        let term = |pl: &PathLoss| (-pl.loss_db).to_linear() * factor(pl.sigma_db);
        let mut g = self.p_los * term(&self.los);
        if let Some(n) = &self.nlos {
            g += (1.0 - self.p_los) * term(n);
        }
        g
    }

    /// Whether any input was clamped.
    pub fn was_clamped(&self) -> bool {
        self.clamped.iter().any(Option::is_some)
    }
}

/// An aerial channel model: scenario, carrier and range policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AerialChannel {
    /// The scenario.
    pub scenario: AerialScenario,
    /// Carrier frequency used by the formulas, Hz (after clamping, if any).
    pub frequency_hz: f64,
    /// What to do with inputs out of range.
    pub policy: RangePolicy,
    /// The frequency clamp, if [`RangePolicy::Clamp`] moved the given frequency.
    pub frequency_clamped: Option<Clamped>,
}

/// Lowest carrier frequency accepted by [`AerialChannel`], Hz.
pub const AERIAL_MIN_FREQUENCY_HZ: f64 = 0.5e9;
/// Highest carrier frequency accepted by [`AerialChannel`], Hz.
pub const AERIAL_MAX_FREQUENCY_HZ: f64 = 6.0e9;

impl AerialChannel {
    /// A model for `scenario` at `frequency_hz`.
    ///
    /// # Errors
    /// [`RadioError::OutOfRange`] when the frequency is outside 0.5-6 GHz under
    /// [`RangePolicy::Strict`] (or NaN).
    pub fn new(
        scenario: AerialScenario,
        frequency_hz: f64,
        policy: RangePolicy,
    ) -> Result<AerialChannel, RadioError> {
        let range = Range {
            model: scenario.name(),
            field: "frequency_ghz",
            min: AERIAL_MIN_FREQUENCY_HZ / 1e9,
            max: AERIAL_MAX_FREQUENCY_HZ / 1e9,
            unit: "GHz",
        };
        let (f_ghz, note) = range.apply(frequency_hz / 1e9, policy)?;
        Ok(AerialChannel {
            scenario,
            frequency_hz: f_ghz * 1e9,
            policy,
            frequency_clamped: note,
        })
    }

    /// The height band that applies at UAV height `h_ut_m` (no range check).
    pub fn band(&self, h_ut_m: f64) -> HeightBand {
        let s = self.scenario;
        if h_ut_m <= s.terrestrial_max_height_m() {
            HeightBand::Terrestrial
        } else if h_ut_m <= s.los_certain_above_m() {
            HeightBand::Aerial
        } else {
            HeightBand::AerialLosOnly
        }
    }

    /// LoS probability, path losses and shadow-fading σ between a station at height `h_bs_m`
    /// and a UAV at height `h_ut_m`, `d2d_m` apart on the ground (all metres).
    ///
    /// Terrestrial band: TR 38.901 RMa / UMa / UMi-Street Canyon ([`crate::tr38901`]); aerial
    /// bands: the annex's formulas (module docs).
    ///
    /// # Errors
    /// [`RadioError::OutOfRange`] naming the input and its range (module docs) under
    /// [`RangePolicy::Strict`], or for NaN inputs.
    pub fn large_scale(
        &self,
        d2d_m: f64,
        h_bs_m: f64,
        h_ut_m: f64,
    ) -> Result<LargeScale, RadioError> {
        self.at_height(h_ut_m)?.large_scale(d2d_m, h_bs_m)
    }

    /// The channel at UAV height `h_ut_m`, with the terms that depend only on the height and
    /// the frequency evaluated once: [`AerialAtHeight::large_scale`] gives exactly (bit for bit)
    /// what [`Self::large_scale`] gives at that height.
    ///
    /// # Errors
    /// [`RadioError::OutOfRange`] on `h_ut_m` as [`Self::large_scale`].
    pub fn at_height(&self, h_ut_m: f64) -> Result<AerialAtHeight, RadioError> {
        let s = self.scenario;
        let (h_ut, c_ut) = Range {
            model: s.name(),
            field: "h_ut_m",
            min: 1.5,
            max: 300.0,
            unit: "m",
        }
        .apply(h_ut_m, self.policy)?;
        let band = self.band(h_ut);
        let f = self.frequency_hz;
        let (sigma_los, sigma_nlos) = aerial_shadow_sigmas_db(s, h_ut);
        let (los, nlos) = match s {
            AerialScenario::RmaAv => (rma_av_los_terms(h_ut, f), rma_av_nlos_terms(h_ut, f)),
            AerialScenario::UmaAv => (uma_av_los_terms(f), uma_av_nlos_terms(h_ut, f)),
            AerialScenario::UmiAv => (umi_av_los_terms(h_ut, f), umi_av_nlos_terms(h_ut, f)),
        };
        Ok(AerialAtHeight {
            channel: *self,
            h_ut,
            c_ut,
            band,
            sigma_los,
            sigma_nlos,
            los_parameters: aerial_los_parameters_m(s, h_ut),
            los,
            nlos,
            free_space: free_space_terms(f),
            lognormal_factors: [
                lognormal_mean_factor(sigma_los),
                lognormal_mean_factor(sigma_nlos),
            ],
        })
    }
}

/// `E[10^(-X/10)]` for `X ~ N(0, σ²)` in dB: the log-normal mean factor of
/// [`LargeScale::mean_gain_linear`].
///
/// # Formula
/// `exp((σ ln10 / 10)² / 2)`.
pub fn lognormal_mean_factor(sigma: Db) -> f64 {
    let s = sigma.0 * std::f64::consts::LN_10 / 10.0;
    (0.5 * s * s).exp()
}

/// [`AerialChannel::at_height`]: an aerial channel at one UAV height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AerialAtHeight {
    channel: AerialChannel,
    /// The height used (after clamping) and its clamp note.
    h_ut: f64,
    c_ut: Option<Clamped>,
    band: HeightBand,
    /// Shadow-fading σ of the aerial rows at this height.
    sigma_los: Db,
    sigma_nlos: Db,
    /// `(p1, d1)` of the aerial LoS probability at this height.
    los_parameters: (f64, f64),
    /// The aerial LoS and NLoS formulas' terms at this height (for UMi-AV and RMa-AV NLoS, the
    /// second argument of their maximum).
    los: LogDistanceDb,
    nlos: LogDistanceDb,
    free_space: LogDistanceDb,
    /// [`lognormal_mean_factor`] of the two aerial σ.
    lognormal_factors: [f64; 2],
}

impl AerialAtHeight {
    /// The height band at this height.
    pub fn band(&self) -> HeightBand {
        self.band
    }

    /// [`AerialChannel::large_scale`] at this height.
    ///
    /// # Errors
    /// As [`AerialChannel::large_scale`], for `h_bs_m`, `d2d_m` and the 3-D distance.
    pub fn large_scale(&self, d2d_m: f64, h_bs_m: f64) -> Result<LargeScale, RadioError> {
        let s = self.channel.scenario;
        let model = s.name();
        let (h_ut, c_ut, band) = (self.h_ut, self.c_ut, self.band);
        let policy = self.channel.policy;
        let (h_bs, c_bs) = Range {
            model,
            field: "h_bs_m",
            min: 10.0,
            max: 150.0,
            unit: "m",
        }
        .apply(h_bs_m, policy)?;
        let (dmin, dmax) = match band {
            HeightBand::Terrestrial => (10.0, 5_000.0),
            _ => (0.0, s.aerial_max_distance_m()),
        };
        let (d2d, c_d2d) = Range {
            model,
            field: "d2d_m",
            min: dmin,
            max: dmax,
            unit: "m",
        }
        .apply(d2d_m, policy)?;
        let f = self.channel.frequency_hz;
        if band == HeightBand::Terrestrial {
            let (p_los, los, nlos) = match s {
                AerialScenario::RmaAv => (
                    tr38901::rma_los_probability(d2d),
                    tr38901::rma_los(d2d, h_bs, h_ut, f),
                    tr38901::rma_nlos(d2d, h_bs, h_ut, f),
                ),
                AerialScenario::UmaAv => (
                    tr38901::uma_los_probability(d2d, h_ut),
                    tr38901::uma_los(d2d, h_bs, h_ut, f),
                    tr38901::uma_nlos(d2d, h_bs, h_ut, f),
                ),
                AerialScenario::UmiAv => (
                    tr38901::umi_los_probability(d2d),
                    tr38901::umi_los(d2d, h_bs, h_ut, f),
                    tr38901::umi_nlos(d2d, h_bs, h_ut, f),
                ),
            };
            return Ok(LargeScale {
                band,
                d3d_m: distance_3d_m(d2d, h_bs, h_ut),
                p_los,
                los,
                nlos: Some(nlos),
                clamped: [c_d2d, c_ut, c_bs, None],
            });
        }
        let (d3d, c_d3d) = Range {
            model,
            field: "d3d_m",
            min: 1.0,
            max: f64::INFINITY,
            unit: "m",
        }
        .apply(distance_3d_m(d2d, h_bs, h_ut), policy)?;
        let l = d3d.log10();
        let los_db = match s {
            AerialScenario::RmaAv | AerialScenario::UmaAv => self.los.at(l),
            AerialScenario::UmiAv => self.free_space.at(l).max(self.los.at(l)),
        };
        let los = PathLoss {
            loss_db: Db(los_db),
            sigma_db: self.sigma_los,
        };
        let (p_los, nlos) = if band == HeightBand::AerialLosOnly {
            (1.0, None)
        } else {
            let (p1, d1) = self.los_parameters;
            let nlos_db = match s {
                AerialScenario::RmaAv | AerialScenario::UmiAv => los_db.max(self.nlos.at(l)),
                AerialScenario::UmaAv => self.nlos.at(l),
            };
            (
                aerial_los_probability(d2d, p1, d1),
                Some(PathLoss {
                    loss_db: Db(nlos_db),
                    sigma_db: self.sigma_nlos,
                }),
            )
        };
        Ok(LargeScale {
            band,
            d3d_m: d3d,
            p_los,
            los,
            nlos,
            clamped: [c_d2d, c_ut, c_bs, c_d3d],
        })
    }

    /// [`LargeScale::mean_gain_linear`] of a channel of this height, with the log-normal factors
    /// of the aerial σ computed once (any other σ, as in the terrestrial rows, is computed).
    pub fn mean_gain_linear(&self, ls: &LargeScale) -> f64 {
        let factor = |sigma: Db| {
            if sigma.0.to_bits() == self.sigma_los.0.to_bits() {
                self.lognormal_factors[0]
            } else if sigma.0.to_bits() == self.sigma_nlos.0.to_bits() {
                self.lognormal_factors[1]
            } else {
                lognormal_mean_factor(sigma)
            }
        };
        ls.mean_gain_linear_with(factor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ch(s: AerialScenario, f: f64) -> AerialChannel {
        AerialChannel::new(s, f, RangePolicy::Strict).unwrap()
    }

    #[test]
    fn issue_reference_values() {
        // UMa-AV, UAV 100 m, 1000 m, station 25 m, 2 GHz.
        let l = ch(AerialScenario::UmaAv, 2e9)
            .large_scale(1000.0, 25.0, 100.0)
            .unwrap();
        assert_eq!(l.band, HeightBand::Aerial);
        assert!((l.p_los - 0.8533).abs() < 5e-5, "{}", l.p_los);
        assert!((l.los.loss_db.0 - 100.05).abs() < 5e-3, "{:?}", l.los);
        assert!((l.nlos.unwrap().loss_db.0 - 117.00).abs() < 5e-3);
        // UMi-AV, 50 m, 500 m, station 10 m, 2 GHz.
        let l = ch(AerialScenario::UmiAv, 2e9)
            .large_scale(500.0, 10.0, 50.0)
            .unwrap();
        assert!((l.p_los - 0.3789).abs() < 5e-5, "{}", l.p_los);
        assert!((l.los.loss_db.0 - 94.71).abs() < 5e-3, "{:?}", l.los);
        // RMa-AV, 30 m, 1000 m, station 35 m, 0.7 GHz.
        let l = ch(AerialScenario::RmaAv, 0.7e9)
            .large_scale(1000.0, 35.0, 30.0)
            .unwrap();
        assert!((l.p_los - 0.9087).abs() < 5e-5, "{}", l.p_los);
        assert!((l.los.loss_db.0 - 93.07).abs() < 5e-3, "{:?}", l.los);
    }

    #[test]
    fn bands_and_certain_los() {
        let uma = ch(AerialScenario::UmaAv, 2e9);
        assert_eq!(uma.band(22.5), HeightBand::Terrestrial);
        assert_eq!(uma.band(22.6), HeightBand::Aerial);
        assert_eq!(uma.band(100.0), HeightBand::Aerial);
        assert_eq!(uma.band(100.1), HeightBand::AerialLosOnly);
        let l = uma.large_scale(1000.0, 25.0, 150.0).unwrap();
        assert_eq!((l.p_los, l.nlos), (1.0, None));
        let rma = ch(AerialScenario::RmaAv, 0.7e9);
        assert_eq!(rma.large_scale(500.0, 35.0, 60.0).unwrap().nlos, None);
        let umi = ch(AerialScenario::UmiAv, 2e9);
        assert!(umi.large_scale(500.0, 10.0, 250.0).unwrap().nlos.is_some());
        // Terrestrial band: TR 38.901 UMa.
        let l = uma.large_scale(200.0, 25.0, 1.5).unwrap();
        assert_eq!(l.band, HeightBand::Terrestrial);
        assert_eq!(l.los, tr38901::uma_los(200.0, 25.0, 1.5, 2e9));
        assert_eq!(l.p_los, tr38901::uma_los_probability(200.0, 1.5));
        // Directly above the station in the aerial band: fine (d_3D = 75 m).
        let l = uma.large_scale(0.0, 25.0, 100.0).unwrap();
        assert_eq!(l.p_los, 1.0);
        assert!((l.d3d_m - 75.0).abs() < 1e-12);
    }

    #[test]
    fn rma_av_nlos_uses_forty_pi() {
        // -12 + (35 - 5.3 log10 30) log10 d + 20 log10(40 pi 0.7 / 3): 4 pi would be 20 dB lower.
        let d = 1000.0f64.hypot(5.0);
        let want = -12.0 + (35.0 - 5.3 * 30f64.log10()) * d.log10() + 29.343_6;
        let got = rma_av_nlos_db(d, 30.0, 0.7e9).0;
        assert!((got - want).abs() < 1e-3, "{got} {want}");
        assert!(got > rma_av_los_db(d, 30.0, 0.7e9).0);
    }

    #[test]
    fn ranges_refuse_or_clamp() {
        let uma = ch(AerialScenario::UmaAv, 2e9);
        let e = uma
            .large_scale(5000.0, 25.0, 100.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("UMa-AV") && e.contains("d2d_m") && e.contains("[0, 4000] m"),
            "{e}"
        );
        let e = uma.large_scale(100.0, 25.0, 400.0).unwrap_err().to_string();
        assert!(e.contains("h_ut_m") && e.contains("[1.5, 300] m"), "{e}");
        let e = uma.large_scale(5.0, 25.0, 10.0).unwrap_err().to_string();
        assert!(e.contains("d2d_m") && e.contains("[10, 5000] m"), "{e}");
        let e = uma.large_scale(100.0, 5.0, 10.0).unwrap_err().to_string();
        assert!(e.contains("h_bs_m") && e.contains("[10, 150] m"), "{e}");
        let e = AerialChannel::new(AerialScenario::UmaAv, 28e9, RangePolicy::Strict)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("frequency_ghz") && e.contains("[0.5, 6] GHz"),
            "{e}"
        );
        // Clamp: evaluated at the range end, reported.
        let c = AerialChannel::new(AerialScenario::UmaAv, 2e9, RangePolicy::Clamp).unwrap();
        let l = c.large_scale(5000.0, 25.0, 100.0).unwrap();
        let want = uma.large_scale(4000.0, 25.0, 100.0).unwrap();
        assert_eq!(l.los, want.los);
        assert!(l.was_clamped());
        assert_eq!(l.clamped[0].unwrap().used, 4000.0);
        let f = AerialChannel::new(AerialScenario::UmaAv, 28e9, RangePolicy::Clamp).unwrap();
        assert_eq!(f.frequency_hz, 6e9);
        assert!(f.frequency_clamped.is_some());
        assert!(uma.large_scale(f64::NAN, 25.0, 100.0).is_err());
        // 3-D distance floor of 1 m in the aerial rows.
        let e = ch(AerialScenario::UmiAv, 2e9)
            .large_scale(0.0, 30.0, 30.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("d3d_m"), "{e}");
    }

    #[test]
    fn mean_gain_includes_the_lognormal_factor() {
        let l = ch(AerialScenario::UmaAv, 2e9)
            .large_scale(1000.0, 25.0, 100.0)
            .unwrap();
        let n = l.nlos.unwrap();
        let f = |pl: &PathLoss| {
            let s = pl.sigma_db.0 * std::f64::consts::LN_10 / 10.0;
            10f64.powf(-pl.loss_db.0 / 10.0) * (s * s / 2.0).exp()
        };
        let want = l.p_los * f(&l.los) + (1.0 - l.p_los) * f(&n);
        assert!((l.mean_gain_linear() / want - 1.0).abs() < 1e-12);
        assert!(l.mean_gain_linear() > l.p_los * (-l.los.loss_db).to_linear());
    }

    #[test]
    fn scenario_serde_names() {
        for (s, n) in [
            (AerialScenario::RmaAv, "\"rma-av\""),
            (AerialScenario::UmaAv, "\"uma-av\""),
            (AerialScenario::UmiAv, "\"umi-av\""),
        ] {
            assert_eq!(serde_json::to_string(&s).unwrap(), n);
            assert_eq!(serde_json::from_str::<AerialScenario>(n).unwrap(), s);
        }
    }

    #[test]
    fn hoisted_terms_give_the_annex_expressions_bit_for_bit() {
        // The annex's expressions as written (module docs), term by term, for every scenario.
        let fs = |d: f64, f: f64| {
            20.0 * (40.0 * std::f64::consts::PI * (f / 1e9) / 3.0).log10() + 20.0 * d.log10()
        };
        let annex = |s: AerialScenario, d: f64, h: f64, f: f64| -> (f64, f64) {
            let i = free_space_intercept_db(f);
            let g = 20.0 * (f / 1e9).log10();
            match s {
                AerialScenario::RmaAv => {
                    let los = (23.9 - 1.8 * h.log10()).max(20.0) * d.log10() + i;
                    (
                        los,
                        los.max(-12.0 + (35.0 - 5.3 * h.log10()) * d.log10() + i),
                    )
                }
                AerialScenario::UmaAv => (
                    28.0 + 22.0 * d.log10() + g,
                    -17.5 + (46.0 - 7.0 * h.log10()) * d.log10() + i,
                ),
                AerialScenario::UmiAv => {
                    let los = fs(d, f).max(30.9 + (22.25 - 0.5 * h.log10()) * d.log10() + g);
                    (
                        los,
                        los.max(32.4 + (43.2 - 7.6 * h.log10()) * d.log10() + g),
                    )
                }
            }
        };
        let mut n = 0;
        for s in [
            AerialScenario::RmaAv,
            AerialScenario::UmaAv,
            AerialScenario::UmiAv,
        ] {
            for f in [0.7e9, 2e9, 3.5e9] {
                let c = AerialChannel::new(s, f, RangePolicy::Clamp).unwrap();
                for h in [5.0, 15.0, 23.0, 30.0, 45.0, 60.0, 99.0, 120.0, 300.0] {
                    let at = c.at_height(h).unwrap();
                    for k in 0..400 {
                        let d2d = k as f64 * 12.7;
                        let ls = at.large_scale(d2d, 25.0).unwrap();
                        assert_eq!(ls, c.large_scale(d2d, 25.0, h).unwrap());
                        assert_eq!(
                            at.mean_gain_linear(&ls).to_bits(),
                            ls.mean_gain_linear().to_bits()
                        );
                        if ls.band == HeightBand::Terrestrial {
                            continue;
                        }
                        let (los, nlos) = annex(s, ls.d3d_m, h, f);
                        assert_eq!(ls.los.loss_db.0.to_bits(), los.to_bits(), "{s:?} {h} {d2d}");
                        if let Some(pl) = ls.nlos {
                            assert_eq!(pl.loss_db.0.to_bits(), nlos.to_bits(), "{s:?} {h} {d2d}");
                        }
                        n += 1;
                    }
                }
            }
        }
        assert!(n > 15_000, "{n}");
        // The height's errors come first, as in large_scale.
        let strict = ch(AerialScenario::UmaAv, 2e9);
        assert!(strict
            .at_height(400.0)
            .unwrap_err()
            .to_string()
            .contains("h_ut_m"));
    }
}
