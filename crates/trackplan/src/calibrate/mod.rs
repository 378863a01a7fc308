//! Calibration of a cellular scenario's radio model from measurement logs: a path-loss offset
//! and a shadowing scale fitted by maximum likelihood that accounts for how the log was made.
//!
//! # The model of a log
//! At a logged position (drone at `z` above ground), the model's RSRP of sector `j` of site `k`
//! is
//!
//! `RSRP_kj = P_RE + G_kj + G_uav - L_k`,  `L_k = PL_k,state + theta + X_k`,
//!
//! with `P_RE = P_sector - 10 log10(12 N_RB)` the power per resource element, `G_kj` the sector's
//! antenna gain towards the drone (TR 38.901), `G_uav` the drone's antenna gain, `PL_k,state` the
//! median path loss of the aerial channel (TR 36.777) in the site's LoS state (LoS with the
//! model's probability `p_k`, else NLoS), `theta` the path-loss offset and
//! `X_k ~ N(0, (s sigma_k,state)^2)` the shadowing, with `s` the shadowing scale. A site's sectors
//! share one LoS state and one shadowing draw; sites are independent of each other and from
//! position to position. This is the model the scenario's loss map evaluates with
//! `[radio] pathloss_offset_db = theta` and `shadowing_scale = s`.
//!
//! # The likelihood
//! A logger records the strongest cells. At position `i`, let `c_i` be the weakest logged RSRP.
//! Then, site by site:
//!
//! - a **logged** site (one or more of its sectors in the log) is seen through its path loss:
//!   each logged sector gives `L = P_RE + G_kj + G_uav - RSRP_kj`, the site's `L_k` is their mean
//!   (one value in the model, where they agree exactly), and it contributes the density
//!   `f_k = p_k phi((L_k - PL_los - theta)/(s sigma_los))/(s sigma_los) + (1 - p_k) (same, NLoS)`;
//! - an **unlogged** site was below the log's weakest cell: its strongest sector
//!   (`G_k* = max_j G_kj`) had `RSRP < c_i`, so `L_k > u_k = P_RE + G_k* + G_uav - c_i`, and it
//!   contributes `P(L_k > u_k) = p_k Q((u_k - PL_los - theta)/(s sigma_los)) + (1 - p_k) (NLoS)`.
//!
//! The log-likelihood is the sum of the logarithms over every site in the model's range at every
//! position. (For a logged site, that its unlogged sectors fell below `c_i` follows from its one
//! `L_k`.) A naive fit, the mean of the serving cells' `L - E[PL]`, ignores that the logged
//! cells are the ones whose shadowing was favourable and underestimates `theta` by several dB.
//!
//! The maximum is found by Newton's method on `(theta, ln s)` with the analytic gradient and
//! Hessian ([`term_ll`]) and a backtracking line search; the standard errors are
//! those of the observed information (the inverse of minus the Hessian), `s` by the delta
//! method. With shadowing correlated between nearby positions, the true errors are larger.
//!
//! The report's `sigma_db` is `s` times the reference sigma: the root mean square of the model's
//! sigmas over the logged sites, `sqrt(mean(p sigma_los^2 + (1 - p) sigma_nlos^2))`.
//!
//! # Per-station offsets
//! Optionally, each station's own offset `theta + d_k`, with `d_k` the mode of its terms'
//! likelihood times a Gaussian prior `N(0, tau^2)` (shrinkage towards the network's offset; a
//! station seldom logged stays near it), given the network's `(theta, s)`. They are reported;
//! the scenario carries the network's offset.
//!
//! # Cross-validation
//! The area is cut into square blocks; each block goes to one of `folds` folds by a hash of its
//! index and the seed. For each fold the model is fitted on the others and predicts the held-out
//! positions' serving RSRP as the expected RSRP of the strongest cell,
//! `E[max_k (P_RE + G_k* + G_uav - L_k)]`, integrated over the independent sites. The report
//! gives the bias (logged minus predicted) and RMSE with the scenario's own values (before) and
//! with the fold's fit (after).

mod log;
mod synth;

pub use log::{parse_log, CalibrationLog, LogFormat, LoggedCell, LoggedPosition, RSRP_RANGE_DBM};
pub use synth::{synthesize, SynthSpec};

use rayon::prelude::*;
use serde::Serialize;
use statrs::function::erf::erfc;
use trackplan_hex::{HexGrid, PointM};
use trackplan_radio::lte_resource_blocks;
use trackplan_radio::{AerialChannel, Direction, RangePolicy, SectorPattern};
use trackplan_render::{ColourScale, HexCell, HexMap};

use crate::scenario::{Cellular, RawScenario, Scenario};

/// Why a calibration was refused.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The scenario is not cellular.
    #[error(
        "calibration needs a cellular scenario (`[radio] propagation` = uma-av, umi-av or rma-av)"
    )]
    NotCellular,
    /// A line of the log is wrong.
    #[error("line {line}: {message}")]
    Line {
        /// Line of the log (from 1).
        line: usize,
        /// What is wrong, naming the column.
        message: String,
    },
    /// The log or the options as a whole are wrong.
    #[error("{0}")]
    Input(String),
    /// The fit failed or its values are outside the scenario's ranges.
    #[error("{0}")]
    Fit(String),
}

/// How to calibrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrateOptions {
    /// Folds of the spatially blocked cross-validation (2 or more; 0: none).
    pub folds: usize,
    /// Side of the cross-validation's square blocks, m.
    pub block_m: f64,
    /// Seed of the assignment of blocks to folds.
    pub seed: u64,
    /// Per-station offsets: the standard deviation `tau` (dB) of the Gaussian prior that shrinks
    /// each station's offset towards the network's; `None`: none fitted.
    pub station_prior_db: Option<f64>,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            folds: 5,
            block_m: 500.0,
            seed: 0,
            station_prior_db: None,
        }
    }
}

/// One station's offset, shrunk towards the network's.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StationOffset {
    /// Index of the station in the scenario.
    pub station: usize,
    /// Its label, if any.
    pub label: Option<String>,
    /// Its offset: the network's plus its deviation, dB.
    pub offset_db: f64,
    /// Its deviation from the network's offset (the posterior mode under the prior), dB.
    pub deviation_db: f64,
    /// Standard error of the deviation (posterior curvature), dB.
    pub se_db: f64,
    /// Positions where one of its sectors was logged.
    pub logged_positions: usize,
}

/// Bias and RMSE of predicted serving RSRP (logged minus predicted), dB.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Score {
    /// Mean of logged minus predicted, dB.
    pub bias_db: f64,
    /// Root mean square of logged minus predicted, dB.
    pub rmse_db: f64,
}

/// The spatially blocked cross-validation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CrossValidation {
    /// Folds asked for.
    pub folds: usize,
    /// Folds with positions both held out and left to fit on.
    pub folds_used: usize,
    /// Side of the blocks, m.
    pub block_m: f64,
    /// Seed of the assignment of blocks to folds.
    pub seed: u64,
    /// Held-out positions scored.
    pub positions: usize,
    /// With the scenario's own offset and scale.
    pub before: Score,
    /// With each fold's fit on the other folds.
    pub after: Score,
}

/// The calibration's figures (the `--report` JSON).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// The aerial channel model fitted.
    pub model: String,
    /// How the shadowing is fitted: `"scale"` (the model's LoS and NLoS sigmas times one scale).
    pub sigma_fit: &'static str,
    /// Fitted path-loss offset, dB (`[radio] pathloss_offset_db`).
    pub offset_db: f64,
    /// Its standard error, dB.
    pub offset_se_db: f64,
    /// Fitted shadowing scale (`[radio] shadowing_scale`).
    pub shadowing_scale: f64,
    /// Its standard error.
    pub shadowing_scale_se: f64,
    /// The fitted shadowing sigma: the scale times `reference_sigma_db`, dB.
    pub sigma_db: f64,
    /// Its standard error, dB.
    pub sigma_se_db: f64,
    /// Root mean square of the model's sigmas over the logged sites, dB.
    pub reference_sigma_db: f64,
    /// The scenario's offset before the fit, dB.
    pub prior_offset_db: f64,
    /// The scenario's shadowing scale before the fit.
    pub prior_shadowing_scale: f64,
    /// Logged positions.
    pub positions: usize,
    /// Logged cells (rows).
    pub cells: usize,
    /// Site terms of the likelihood (logged and censored).
    pub site_terms: usize,
    /// Log-likelihood at the fit.
    pub log_likelihood: f64,
    /// Newton iterations.
    pub iterations: usize,
    /// The naive offset: the mean over serving cells of the logged path loss minus the model's
    /// mean path loss, dB (biased by the selection of the strongest cells).
    pub naive_offset_db: f64,
    /// The standard deviation of the same differences, dB.
    pub naive_sigma_db: f64,
    /// The spatially blocked cross-validation (`None` with `folds` 0).
    pub cross_validation: Option<CrossValidation>,
    /// The prior's standard deviation of the per-station offsets, dB (`None`: not fitted).
    pub station_prior_db: Option<f64>,
    /// Per-station offsets shrunk towards the network's (empty unless asked for); the fitted
    /// scenario carries the network's offset only.
    pub stations: Vec<StationOffset>,
}

impl CalibrationReport {
    /// The report as pretty-printed JSON with a final newline (the `--report` file).
    pub fn to_json(&self) -> String {
        let mut json =
            serde_json::to_string_pretty(self).expect("a report of numbers and strings serialises");
        json.push('\n');
        json
    }
}

/// One position's held-out residual (from the cross-validation: the position's fold fitted on
/// the other folds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual {
    /// Metres east.
    pub x_m: f64,
    /// Metres north.
    pub y_m: f64,
    /// Logged serving RSRP minus the fitted model's expected strongest RSRP, dB.
    pub residual_db: f64,
}

/// A fitted scenario with its report.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The scenario with `[radio] pathloss_offset_db` and `shadowing_scale` set to the fit.
    pub scenario: Scenario,
    /// The figures.
    pub report: CalibrationReport,
    /// Held-out residuals of the cross-validation, fold by fold (none without it).
    pub residuals: Vec<Residual>,
}

/// The model's view of one site at one position.
#[derive(Clone, Copy, Debug)]
struct SiteTerm {
    p_los: f64,
    mu_los_db: f64,
    sd_los_db: f64,
    /// NaN where LoS is certain.
    mu_nlos_db: f64,
    sd_nlos_db: f64,
    /// `P_RE + G_uav + max_j G_kj`, dBm: the site's strongest RSRP is this minus `L_k`.
    a_best_dbm: f64,
    /// Logged: the site's path loss `L_k`; censored: the bound `u_k` below which it would have
    /// been logged; dB.
    x_db: f64,
    logged: bool,
    /// Index of the station.
    station: usize,
}

impl SiteTerm {
    fn states(&self) -> [(f64, f64, f64); 2] {
        [
            (self.p_los, self.mu_los_db, self.sd_los_db),
            (1.0 - self.p_los, self.mu_nlos_db, self.sd_nlos_db),
        ]
    }

    fn mean_pl_db(&self) -> f64 {
        if self.p_los >= 1.0 {
            self.mu_los_db
        } else {
            self.p_los * self.mu_los_db + (1.0 - self.p_los) * self.mu_nlos_db
        }
    }
}

/// The terms of one position.
#[derive(Clone, Debug)]
struct PositionTerms {
    x_m: f64,
    y_m: f64,
    sites: Vec<SiteTerm>,
    serving_rsrp_dbm: f64,
    /// The serving cell's path loss minus the model's mean (the naive fit's residual), dB.
    naive_residual_db: f64,
}

const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;

/// `ln phi(z)`, the log density of the standard normal.
fn ln_phi(z: f64) -> f64 {
    -0.5 * z * z - LN_SQRT_2PI
}

/// `ln Q(z) = ln P(Z > z)` for the standard normal, accurate in the far upper tail.
///
/// # Formula
/// `Q(z) = erfc(z / sqrt 2) / 2`; for `z > 30`, the asymptotic series
/// `ln Q(z) = ln phi(z) - ln z + ln(1 - 1/z^2 + 3/z^4)` (Abramowitz and Stegun 26.2.12).
fn ln_q(z: f64) -> f64 {
    if z > 30.0 {
        let z2 = z * z;
        ln_phi(z) - z.ln() + (1.0 - 1.0 / z2 + 3.0 / (z2 * z2)).ln()
    } else {
        (0.5 * erfc(z / std::f64::consts::SQRT_2)).ln()
    }
}

/// `Q(z)` for the standard normal.
fn q(z: f64) -> f64 {
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// The log-likelihood of one site term, its gradient and its Hessian in `(theta, ln s)`:
/// `[ll, g_theta, g_lns, h_theta_theta, h_theta_lns, h_lns_lns]` (module docs).
///
/// # Formula
/// With `z = (x - PL - theta)/(s sd)`, `sigma = s sd`, per state: logged, `ln g = ln phi(z) -
/// ln sigma`, gradient `(z/sigma, z^2 - 1)`, Hessian `(-1/sigma^2, -2z/sigma, -2z^2)`;
/// censored, `ln g = ln Q(z)` with the hazard `h = phi/Q` (`h' = h(h - z)`), gradient
/// `(h/sigma, z h)`, Hessian `(-h(h - z)/sigma^2, -(h/sigma)(1 + z(h - z)), -z h(1 + z(h - z)))`.
/// The mixture over the states with posterior weights `r`: gradient `sum r d`, Hessian
/// `sum r (D + d d^T) - (sum r d)(sum r d)^T`.
fn term_ll(t: &SiteTerm, theta: f64, s: f64) -> [f64; 6] {
    let mut lg = [f64::NEG_INFINITY; 2];
    let mut d = [[0.0; 2]; 2];
    let mut hs = [[0.0; 3]; 2];
    for (i, (w, mu, sd)) in t.states().into_iter().enumerate() {
        if w <= 0.0 || sd.is_nan() || sd <= 0.0 {
            continue;
        }
        let sigma = s * sd;
        let z = (t.x_db - mu - theta) / sigma;
        if t.logged {
            lg[i] = w.ln() + ln_phi(z) - sigma.ln();
            d[i] = [z / sigma, z * z - 1.0];
            hs[i] = [-1.0 / (sigma * sigma), -2.0 * z / sigma, -2.0 * z * z];
        } else {
            let lq = ln_q(z);
            let h = (ln_phi(z) - lq).exp();
            lg[i] = w.ln() + lq;
            d[i] = [h / sigma, z * h];
            let k = h - z;
            hs[i] = [
                -h * k / (sigma * sigma),
                -(h / sigma) * (1.0 + z * k),
                -z * h * (1.0 + z * k),
            ];
        }
    }
    let m = lg[0].max(lg[1]);
    let (e0, e1) = ((lg[0] - m).exp(), (lg[1] - m).exp());
    let sum = e0 + e1;
    let r = [e0 / sum, e1 / sum];
    let g = [
        r[0] * d[0][0] + r[1] * d[1][0],
        r[0] * d[0][1] + r[1] * d[1][1],
    ];
    let mut out = [m + sum.ln(), g[0], g[1], 0.0, 0.0, 0.0];
    for i in 0..2 {
        if r[i] == 0.0 {
            continue;
        }
        out[3] += r[i] * (hs[i][0] + d[i][0] * d[i][0]);
        out[4] += r[i] * (hs[i][1] + d[i][0] * d[i][1]);
        out[5] += r[i] * (hs[i][2] + d[i][1] * d[i][1]);
    }
    out[3] -= g[0] * g[0];
    out[4] -= g[0] * g[1];
    out[5] -= g[1] * g[1];
    out
}

/// The log-likelihood of `terms`, its gradient and Hessian in `v = (theta, ln s)` (as
/// [`term_ll`]). Summed in fixed chunks, so the result does not depend on the thread count.
fn log_likelihood(terms: &[SiteTerm], v: [f64; 2]) -> [f64; 6] {
    let s = v[1].exp();
    let add = |a: [f64; 6], b: [f64; 6]| std::array::from_fn(|i| a[i] + b[i]);
    let parts: Vec<[f64; 6]> = terms
        .par_chunks(2048)
        .map(|chunk| {
            chunk
                .iter()
                .fold([0.0; 6], |acc, t| add(acc, term_ll(t, v[0], s)))
        })
        .collect();
    parts.into_iter().fold([0.0; 6], add)
}

/// The Hessian of [`log_likelihood`]'s result as a matrix.
fn hessian_of(f: &[f64; 6]) -> [[f64; 2]; 2] {
    [[f[3], f[4]], [f[4], f[5]]]
}

struct Fit {
    v: [f64; 2],
    ll: f64,
    /// Inverse of minus the Hessian at the fit.
    covariance: [[f64; 2]; 2],
    iterations: usize,
}

/// Maximises the log-likelihood from `start` (module docs).
fn maximise(terms: &[SiteTerm], start: [f64; 2]) -> Result<Fit, CalibrationError> {
    let mut v = start;
    let mut f = log_likelihood(terms, v);
    if !f[0].is_finite() {
        return Err(CalibrationError::Fit(
            "the log-likelihood is not finite at the starting point".into(),
        ));
    }
    let mut iterations = 0;
    for _ in 0..100 {
        iterations += 1;
        let g = [f[1], f[2]];
        let h = hessian_of(&f);
        // Newton's direction where -H is positive definite, else a scaled gradient step.
        let (a, b, c) = (-h[0][0], -h[0][1], -h[1][1]);
        let det = a * c - b * b;
        let mut d = if a > 0.0 && det > 0.0 {
            [(c * g[0] - b * g[1]) / det, (a * g[1] - b * g[0]) / det]
        } else {
            [g[0] / a.abs().max(1.0), g[1] / c.abs().max(1.0)]
        };
        // At most 5 dB and a factor e^0.5 per step.
        let cap = (d[0].abs() / 5.0).max(d[1].abs() / 0.5).max(1.0);
        d = [d[0] / cap, d[1] / cap];
        let slope = g[0] * d[0] + g[1] * d[1];
        if slope < 1e-10 {
            break;
        }
        let mut t = 1.0;
        loop {
            let w = [v[0] + t * d[0], v[1] + t * d[1]];
            let fw = log_likelihood(terms, w);
            if fw[0].is_finite() && fw[0] >= f[0] + 1e-4 * t * slope {
                v = w;
                f = fw;
                break;
            }
            t *= 0.5;
            if t < 1e-12 {
                return Err(CalibrationError::Fit(
                    "the line search found no ascent (the log-likelihood is flat or not smooth here)"
                        .into(),
                ));
            }
        }
    }
    let h = hessian_of(&f);
    let (a, b, c) = (-h[0][0], -h[0][1], -h[1][1]);
    let det = a * c - b * b;
    if !(a > 0.0 && det > 0.0) {
        return Err(CalibrationError::Fit(
            "the fit is not at a maximum (the information matrix is not positive definite): \
             the log holds too little to fit both values"
                .into(),
        ));
    }
    Ok(Fit {
        v,
        ll: f[0],
        covariance: [[c / det, -b / det], [-b / det, a / det]],
        iterations,
    })
}

/// Per-station offsets given the network's fit `(theta, s)`: station `k`'s deviation `d_k`
/// maximises `sum over its terms of ll(theta + d_k, s) - d_k^2 / (2 tau^2)` (a Gaussian prior
/// that shrinks it towards 0), by Newton's method in one variable; its standard error is
/// `1 / sqrt(-ll'' + 1/tau^2)` at the mode.
fn station_offsets(
    scenario: &Scenario,
    positions: &[PositionTerms],
    theta: f64,
    s: f64,
    tau_db: f64,
) -> Vec<StationOffset> {
    let n = scenario.stations().len();
    let mut by_station: Vec<Vec<SiteTerm>> = vec![Vec::new(); n];
    for p in positions {
        for t in &p.sites {
            by_station[t.station].push(*t);
        }
    }
    let prior = 1.0 / (tau_db * tau_db);
    by_station
        .par_iter()
        .enumerate()
        .map(|(k, terms)| {
            let curve = |d: f64| {
                terms.iter().fold((0.0, 0.0, 0.0), |acc, t| {
                    let r = term_ll(t, theta + d, s);
                    (acc.0 + r[0], acc.1 + r[1], acc.2 + r[3])
                })
            };
            let objective = |c: (f64, f64, f64), d: f64| c.0 - 0.5 * prior * d * d;
            let mut d = 0.0;
            let mut c = curve(d);
            for _ in 0..50 {
                let g = c.1 - prior * d;
                let h = c.2 - prior;
                let mut step = if h < 0.0 { -g / h } else { g.signum() };
                step = step.clamp(-5.0, 5.0);
                let mut accepted = false;
                for _ in 0..40 {
                    let cn = curve(d + step);
                    if cn.0.is_finite() && objective(cn, d + step) >= objective(c, d) {
                        d += step;
                        c = cn;
                        accepted = true;
                        break;
                    }
                    step *= 0.5;
                }
                if !accepted || step.abs() < 1e-9 {
                    break;
                }
            }
            let info = (prior - c.2).max(prior);
            StationOffset {
                station: k,
                label: scenario.stations()[k].label.clone(),
                offset_db: theta + d,
                deviation_db: d,
                se_db: 1.0 / info.sqrt(),
                logged_positions: terms.iter().filter(|t| t.logged).count(),
            }
        })
        .collect()
}

/// The expected RSRP of the strongest cell at a position, dBm (module docs), under offset
/// `theta` and scale `s`: `lo + ∫_lo^hi (1 - F(x)) dx` with `F(x) = Π_k P(RSRP_k* <= x)`,
/// trapezoid rule in steps of at most 0.5 dB between a level the strongest site exceeds with
/// probability `1 - 2e-8` and one no site reaches but with that probability.
fn expected_best_rsrp_dbm(sites: &[SiteTerm], theta: f64, s: f64) -> f64 {
    fn states(t: &SiteTerm, theta: f64, s: f64) -> impl Iterator<Item = (f64, f64, f64)> {
        let a = t.a_best_dbm;
        t.states()
            .into_iter()
            .filter(|&(w, _, sd)| w > 0.0 && sd > 0.0)
            .map(move |(w, mu, sd)| (w, a - mu - theta, s * sd))
    }
    let states = |t: &SiteTerm| states(t, theta, s);
    // lo: the largest over sites of their lowest state's mean - 5.5 sigma.
    let lo = sites
        .iter()
        .map(|t| {
            states(t)
                .map(|(_, m, sd)| m - 5.5 * sd)
                .fold(f64::INFINITY, f64::min)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let reach = |t: &SiteTerm| {
        states(t)
            .map(|(_, m, sd)| m + 5.5 * sd)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let hi = sites.iter().map(reach).fold(f64::NEG_INFINITY, f64::max);
    let active: Vec<&SiteTerm> = sites.iter().filter(|t| reach(t) > lo).collect();
    let step = 0.5;
    let n = ((hi - lo) / step).ceil().max(1.0) as usize;
    let h = (hi - lo) / n as f64;
    let cdf = |x: f64| -> f64 {
        active
            .iter()
            .map(|t| {
                // P(a - L <= x) = P(L >= a - x).
                states(t)
                    .map(|(w, m, sd)| w * (1.0 - q((x - m) / sd)))
                    .sum::<f64>()
            })
            .product()
    };
    let mut integral = 0.0;
    for i in 0..=n {
        let x = lo + i as f64 * h;
        let wgt = if i == 0 || i == n { 0.5 } else { 1.0 };
        integral += wgt * (1.0 - cdf(x));
    }
    lo + integral * h
}

fn score(pairs: impl Iterator<Item = f64>) -> Score {
    let (mut n, mut sum, mut sq) = (0usize, 0.0, 0.0);
    for e in pairs {
        n += 1;
        sum += e;
        sq += e * e;
    }
    let n = n.max(1) as f64;
    Score {
        bias_db: sum / n,
        rmse_db: (sq / n).sqrt(),
    }
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The model's per-position constants of a log (module docs).
fn build_terms(
    scenario: &Scenario,
    cellular: &Cellular,
    log: &CalibrationLog,
) -> Result<Vec<PositionTerms>, CalibrationError> {
    let n_rb = lte_resource_blocks(scenario.radio().link.bandwidth_hz)
        .map_err(|e| CalibrationError::Input(format!("radio.bandwidth_hz: {e}")))?;
    let p_re = cellular.sector_power.0 - 10.0 * (12.0 * f64::from(n_rb)).log10();
    let g_uav = scenario.uav().antenna_gain.0;
    let channel = AerialChannel {
        policy: RangePolicy::Clamp,
        ..cellular.channel
    };
    let max_d = channel.scenario.aerial_max_distance_m();
    let stations = scenario.stations();
    let patterns: Vec<Vec<SectorPattern>> = stations
        .iter()
        .map(|s| s.sectors.iter().map(SectorPattern::new).collect())
        .collect();
    log.positions
        .par_iter()
        .map(|p| {
            let at = channel
                .at_height(p.alt_m)
                .map_err(|e| CalibrationError::Line {
                    line: p.line,
                    message: format!("alt_m: {e}"),
                })?;
            let point = PointM::new(p.x_m, p.y_m);
            let c_dbm = p
                .cells
                .iter()
                .map(|c| c.rsrp_dbm)
                .fold(f64::INFINITY, f64::min);
            let mut sites = Vec::with_capacity(stations.len());
            let mut serving = None;
            for (k, st) in stations.iter().enumerate() {
                let d2d = PointM::new(st.x_m, st.y_m).distance_m(point);
                let logged: Vec<_> = p.cells.iter().filter(|c| c.station == k).collect();
                let ls = if d2d > max_d {
                    None
                } else {
                    at.large_scale(d2d, st.height_m).ok()
                };
                let Some(ls) = ls else {
                    if let Some(c) = logged.first() {
                        return Err(CalibrationError::Line {
                            line: c.line,
                            message: format!("station {k} is outside the model's range here"),
                        });
                    }
                    continue;
                };
                let direction =
                    Direction::towards([p.x_m - st.x_m, p.y_m - st.y_m, p.alt_m - st.height_m]);
                let gain = |j: usize| patterns[k][j].gain_dbi(direction.as_ref()).0;
                let a_best = p_re
                    + g_uav
                    + (0..patterns[k].len())
                        .map(gain)
                        .fold(f64::NEG_INFINITY, f64::max);
                let (x_db, is_logged) = if logged.is_empty() {
                    (a_best - c_dbm, false)
                } else {
                    let sum: f64 = logged
                        .iter()
                        .map(|c| p_re + g_uav + gain(c.sector) - c.rsrp_dbm)
                        .sum();
                    (sum / logged.len() as f64, true)
                };
                let term = SiteTerm {
                    p_los: ls.p_los,
                    mu_los_db: ls.los.loss_db.0,
                    sd_los_db: ls.los.sigma_db.0,
                    mu_nlos_db: ls.nlos.map_or(f64::NAN, |n| n.loss_db.0),
                    sd_nlos_db: ls.nlos.map_or(f64::NAN, |n| n.sigma_db.0),
                    a_best_dbm: a_best,
                    x_db,
                    logged: is_logged,
                    station: k,
                };
                if let Some(c) = logged.iter().find(|c| c.serving) {
                    let l = p_re + g_uav + gain(c.sector) - c.rsrp_dbm;
                    serving = Some((c.rsrp_dbm, l - term.mean_pl_db()));
                }
                sites.push(term);
            }
            let (serving_rsrp_dbm, naive_residual_db) =
                serving.expect("a validated position has one serving cell in range");
            Ok(PositionTerms {
                x_m: p.x_m,
                y_m: p.y_m,
                sites,
                serving_rsrp_dbm,
                naive_residual_db,
            })
        })
        .collect()
}

fn flatten(positions: &[&PositionTerms]) -> Vec<SiteTerm> {
    positions
        .iter()
        .flat_map(|p| p.sites.iter().copied())
        .collect()
}

/// Fits the path-loss offset and the shadowing scale of `scenario` to `log` (module docs), and
/// cross-validates the fit.
///
/// # Errors
/// [`CalibrationError::NotCellular`]; [`CalibrationError::Input`] for bad options;
/// [`CalibrationError::Fit`] when the fit fails or its values are outside the scenario's ranges
/// (offset within ±40 dB, scale in (0, 5]).
pub fn calibrate(
    scenario: &Scenario,
    log: &CalibrationLog,
    options: &CalibrateOptions,
) -> Result<Calibration, CalibrationError> {
    if !scenario.networks().is_empty() {
        return Err(CalibrationError::Input(format!(
            "calibration fits one network: this scenario has {} [[networks]]; calibrate a scenario of one of them",
            scenario.networks().len()
        )));
    }
    let cellular = scenario
        .radio()
        .cellular
        .as_ref()
        .ok_or(CalibrationError::NotCellular)?;
    if options.folds == 1 {
        return Err(CalibrationError::Input(format!(
            "folds: must be 0 (no cross-validation) or at least 2, got {}",
            options.folds
        )));
    }
    if !(options.block_m.is_finite() && options.block_m > 0.0) {
        return Err(CalibrationError::Input(format!(
            "block_m: must be a positive length, got {}",
            options.block_m
        )));
    }
    if log.positions.is_empty() {
        return Err(CalibrationError::Input("the log has no positions".into()));
    }
    if let Some(tau) = options.station_prior_db {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(CalibrationError::Input(format!(
                "station_prior_db: must be a positive number of dB, got {tau}"
            )));
        }
    }
    let positions = build_terms(scenario, cellular, log)?;
    let all: Vec<&PositionTerms> = positions.iter().collect();
    let terms = flatten(&all);
    let n = positions.len() as f64;
    let naive_offset = positions.iter().map(|p| p.naive_residual_db).sum::<f64>() / n;
    let naive_sigma = (positions
        .iter()
        .map(|p| (p.naive_residual_db - naive_offset).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let fit = maximise(&terms, [naive_offset, 0.0])?;
    let (theta, s) = (fit.v[0], fit.v[1].exp());
    let logged: Vec<&SiteTerm> = terms.iter().filter(|t| t.logged).collect();
    let reference_sigma = (logged
        .iter()
        .map(|t| {
            let nlos = if t.p_los < 1.0 {
                (1.0 - t.p_los) * t.sd_nlos_db.powi(2)
            } else {
                0.0
            };
            t.p_los * t.sd_los_db.powi(2) + nlos
        })
        .sum::<f64>()
        / logged.len().max(1) as f64)
        .sqrt();
    let se_theta = fit.covariance[0][0].sqrt();
    let se_s = s * fit.covariance[1][1].sqrt();

    // Cross-validation.
    let area = scenario.area();
    let nbx = (area.width_m / options.block_m).ceil().max(1.0) as u64;
    let fold_of = |p: &PositionTerms| {
        let bx = (p.x_m / options.block_m).floor().max(0.0) as u64;
        let by = (p.y_m / options.block_m).floor().max(0.0) as u64;
        (splitmix64(options.seed ^ splitmix64(by * nbx + bx)) % options.folds.max(1) as u64)
            as usize
    };
    let folds: Vec<usize> = positions.iter().map(fold_of).collect();
    let prior = (cellular.pathloss_offset().0, cellular.shadowing_scale());
    let mut before = Vec::new();
    let mut after = Vec::new();
    let mut folds_used = 0;
    let mut residuals = Vec::with_capacity(positions.len());
    for f in 0..options.folds {
        let train: Vec<&PositionTerms> = positions
            .iter()
            .zip(&folds)
            .filter(|&(_, &g)| g != f)
            .map(|(p, _)| p)
            .collect();
        let test: Vec<&PositionTerms> = positions
            .iter()
            .zip(&folds)
            .filter(|&(_, &g)| g == f)
            .map(|(p, _)| p)
            .collect();
        if train.is_empty() || test.is_empty() {
            continue;
        }
        let fold_fit = maximise(&flatten(&train), fit.v)?;
        let (ft, fs) = (fold_fit.v[0], fold_fit.v[1].exp());
        folds_used += 1;
        let scored: Vec<(f64, f64)> = test
            .par_iter()
            .map(|p| {
                (
                    p.serving_rsrp_dbm - expected_best_rsrp_dbm(&p.sites, prior.0, prior.1),
                    p.serving_rsrp_dbm - expected_best_rsrp_dbm(&p.sites, ft, fs),
                )
            })
            .collect();
        before.extend(scored.iter().map(|e| e.0));
        after.extend(scored.iter().map(|e| e.1));
        residuals.extend(test.iter().zip(&scored).map(|(p, e)| Residual {
            x_m: p.x_m,
            y_m: p.y_m,
            residual_db: e.1,
        }));
    }

    let stations = match options.station_prior_db {
        Some(tau) => station_offsets(scenario, &positions, theta, s, tau),
        None => Vec::new(),
    };
    let report = CalibrationReport {
        model: cellular.channel.scenario.name().to_string(),
        sigma_fit: "scale",
        offset_db: theta,
        offset_se_db: se_theta,
        shadowing_scale: s,
        shadowing_scale_se: se_s,
        sigma_db: s * reference_sigma,
        sigma_se_db: se_s * reference_sigma,
        reference_sigma_db: reference_sigma,
        prior_offset_db: prior.0,
        prior_shadowing_scale: prior.1,
        positions: positions.len(),
        cells: log.cell_count(),
        site_terms: terms.len(),
        log_likelihood: fit.ll,
        iterations: fit.iterations,
        naive_offset_db: naive_offset,
        naive_sigma_db: naive_sigma,
        cross_validation: (options.folds > 0).then(|| CrossValidation {
            folds: options.folds,
            folds_used,
            block_m: options.block_m,
            seed: options.seed,
            positions: before.len(),
            before: score(before.into_iter()),
            after: score(after.into_iter()),
        }),
        station_prior_db: options.station_prior_db,
        stations,
    };
    Ok(Calibration {
        scenario: with_calibration(scenario, theta, s)?,
        report,
        residuals,
    })
}

/// `scenario` with `[radio] pathloss_offset_db = offset_db` and `shadowing_scale = scale`,
/// validated as a file's values are.
///
/// # Errors
/// [`CalibrationError::Fit`] naming the field when a value is outside its range.
pub fn with_calibration(
    scenario: &Scenario,
    offset_db: f64,
    scale: f64,
) -> Result<Scenario, CalibrationError> {
    let mut raw = RawScenario::from_toml(&crate::scenario::to_toml(scenario))
        .map_err(|e| CalibrationError::Fit(format!("the scenario does not read back: {e}")))?;
    raw.radio.pathloss_offset_db = offset_db;
    raw.radio.shadowing_scale = scale;
    raw.validate()
        .map_err(|e| CalibrationError::Fit(format!("the fitted values are refused: {e}")))
}

/// The residual map: the mean held-out residual (logged serving RSRP minus the expected
/// strongest RSRP of the fit on the other folds, dB) over the positions in each hexagon of
/// circumradius `bin_m` (at least the scenario's AU radius; a log is sparser than the AUs).
pub fn residual_map(scenario: &Scenario, residuals: &[Residual], bin_m: f64) -> HexMap {
    let area = scenario.area();
    let radius_m = if bin_m.is_finite() {
        bin_m.max(area.au_radius_m)
    } else {
        area.au_radius_m
    };
    let grid = HexGrid::with_set(area.width_m, area.height_m, radius_m, area.au_set);
    let mut sums = vec![(0.0, 0usize); grid.len()];
    for r in residuals {
        if let Some(id) = grid.au_containing(PointM::new(r.x_m, r.y_m)) {
            let s = &mut sums[id.index()];
            s.0 += r.residual_db;
            s.1 += 1;
        }
    }
    let cells = grid
        .ids()
        .zip(&sums)
        .filter(|(_, s)| s.1 > 0)
        .map(|(id, s)| {
            let c = grid.centre(id);
            HexCell {
                x_m: c.x_m,
                y_m: c.y_m,
                value: Some(s.0 / s.1 as f64),
            }
        })
        .collect();
    HexMap {
        title: format!("{}: calibration residuals", scenario.name()),
        stations_source: Some(crate::maps::stations_source(scenario)),
        scale: ColourScale::Percentile {
            lower: 2.0,
            upper: 98.0,
        },
        zones: Vec::new(),
        width_m: area.width_m,
        height_m: area.height_m,
        au_radius_m: radius_m,
        cells,
        value_label: "RSRP logged - fitted (dB)".into(),
        value_range: None,
        stations_m: scenario.stations().iter().map(|s| (s.x_m, s.y_m)).collect(),
        origin_m: None,
        destination_m: None,
        altitude_range_m: None,
        paths: Vec::new(),
    }
}

#[cfg(test)]
mod tests;
