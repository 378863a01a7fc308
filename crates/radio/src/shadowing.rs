//! Expected frame loss under the LoS / NLoS mixture and log-normal shadowing.
//!
//! The paper's `P_i` is the expected share of lost messages. With a random LoS state and a
//! shadow fading `X ~ N(0, σ²)` (dB) on the serving link, that is the mean of the frame-loss
//! probability over both, not the loss at the mean power:
//!
//! `E[P_loss] = p_los E_X[P(SINR_los + X_los)] + (1 - p_los) E_X[P(SINR_nlos + X_nlos)]`,
//!
//! where `SINR_state` is the SINR at the state's median path loss. Interference and noise are
//! held at their own mean (only the serving link is shadowed). Each normal expectation is a
//! Gauss-Hermite rule ([`GaussHermite`]):
//! `E[f(μ + X)] ≈ (1/√π) Σ_i w_i f(μ + √2 σ x_i)` with nodes `x_i` and weights `w_i` for the
//! weight `exp(-x²)`; the rule of order `n` is exact for polynomials of degree `2n - 1`.
//!
//! # Accuracy (measured against a 200 001-point trapezoid over ±10σ, in the tests)
//! Gauss-Hermite of order [`DEFAULT_GAUSS_HERMITE_ORDER`] (32) is accurate for smooth loss
//! curves: 8e-10 for a logistic of 4 dB width under σ = 6 dB, 9e-6 at 2 dB, 1.2e-3 at 0.8 dB.
//! But the frame-loss chains of this crate are step functions of the SINR (the AMC switches MCS
//! at thresholds, and each MCS's loss falls steeply above its threshold): on the paper chain
//! (802.11n table, eq. 12) over SINR means 0-30 dB and σ 4-8 dB its worst error is **0.10** in
//! absolute loss probability, which is too much for a map. [`expected_loss_piecewise`] splits the
//! integral at the table's thresholds and uses composite Gauss-Legendre between them
//! ([`expect_normal_piecewise`]): worst error 2.0e-5 on the same sweep, at 144 + 6 per threshold
//! evaluations of the chain instead of 32. Use it for AMC chains; the Gauss-Hermite form is for
//! smooth curves.

use crate::error::RadioError;
use crate::units::Db;
use std::f64::consts::PI;

/// Default order of the Gauss-Hermite rule: 32 nodes per normal expectation.
pub const DEFAULT_GAUSS_HERMITE_ORDER: usize = 32;

/// Largest order [`GaussHermite::new`] accepts (the Newton iteration is reliable well beyond).
pub const MAX_GAUSS_HERMITE_ORDER: usize = 200;

/// A Gauss-Hermite rule for `∫ exp(-x²) f(x) dx ≈ Σ w_i f(x_i)`.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussHermite {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussHermite {
    /// The rule of order `n` (n nodes), computed by Newton's iteration on the orthonormal
    /// Hermite recurrence (Press et al., *Numerical Recipes*, 3rd ed., §4.6, `gauher`).
    ///
    /// # Errors
    /// [`RadioError::InvalidParameter`] on `order` outside 1..=[`MAX_GAUSS_HERMITE_ORDER`].
    pub fn new(order: usize) -> Result<GaussHermite, RadioError> {
        if order == 0 || order > MAX_GAUSS_HERMITE_ORDER {
            return Err(RadioError::InvalidParameter {
                field: "order",
                value: order as f64,
                reason: "must be in 1..=200",
            });
        }
        let n = order;
        let nf = n as f64;
        let pim4 = PI.powf(-0.25);
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        let m = n.div_ceil(2);
        let mut z = 0.0f64;
        for i in 0..m {
            // Initial guesses (Numerical Recipes).
            z = match i {
                0 => (2.0 * nf + 1.0).sqrt() - 1.855_75 * (2.0 * nf + 1.0).powf(-0.166_67),
                1 => z - 1.14 * nf.powf(0.426) / z,
                2 => 1.86 * z - 0.86 * nodes[0],
                3 => 1.91 * z - 0.91 * nodes[1],
                _ => 2.0 * z - nodes[i - 2],
            };
            let mut pp = 0.0;
            for _ in 0..100 {
                let mut p1 = pim4;
                let mut p2 = 0.0;
                for j in 0..n {
                    let p3 = p2;
                    p2 = p1;
                    let jf = j as f64;
                    p1 = z * (2.0 / (jf + 1.0)).sqrt() * p2 - (jf / (jf + 1.0)).sqrt() * p3;
                }
                pp = (2.0 * nf).sqrt() * p2;
                let z1 = z;
                z = z1 - p1 / pp;
                if (z - z1).abs() <= 1e-15 * z.abs().max(1.0) {
                    break;
                }
            }
            nodes[i] = z;
            nodes[n - 1 - i] = -z;
            weights[i] = 2.0 / (pp * pp);
            weights[n - 1 - i] = weights[i];
        }
        Ok(GaussHermite { nodes, weights })
    }

    /// Number of nodes.
    pub fn order(&self) -> usize {
        self.nodes.len()
    }

    /// Nodes `x_i` (descending).
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// Weights `w_i` for the weight function `exp(-x²)` (they sum to `√π`).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// `E[f(μ + X)]` for `X ~ N(0, σ²)`.
    ///
    /// # Formula
    /// `(1/√π) Σ_i w_i f(μ + √2 σ x_i)`; `f(μ)` when `σ = 0`.
    pub fn expect_normal<F: Fn(f64) -> f64>(&self, mean: f64, sigma: f64, f: F) -> f64 {
        if sigma == 0.0 {
            return f(mean);
        }
        let s = std::f64::consts::SQRT_2 * sigma;
        let sum: f64 = self
            .nodes
            .iter()
            .zip(&self.weights)
            .map(|(x, w)| w * f(mean + s * x))
            .sum();
        sum / PI.sqrt()
    }
}

/// Gauss-Legendre 6-point nodes and weights on [-1, 1].
const GL6: [(f64, f64); 6] = [
    (-0.932_469_514_203_152, 0.171_324_492_379_170_35),
    (-0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (-0.238_619_186_083_196_9, 0.467_913_934_572_691_04),
    (0.238_619_186_083_196_9, 0.467_913_934_572_691_04),
    (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152, 0.171_324_492_379_170_35),
];

/// Gauss-Legendre 3-point nodes and weights on [-1, 1], for short pieces.
const GL3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 0.555_555_555_555_555_6),
    (0.0, 0.888_888_888_888_889),
    (0.774_596_669_241_483_4, 0.555_555_555_555_555_6),
];

/// Half-width of the domain of [`expect_normal_piecewise`], in standard deviations (the
/// normal mass outside ±6σ is 2.0e-9, the bound of the truncation error for a loss in [0, 1]).
pub const PIECEWISE_HALF_WIDTH_SIGMAS: f64 = 6.0;

/// `E[f(μ + X)]`, `X ~ N(0, σ²)`, for an `f` that is smooth between known breakpoints (the
/// thresholds of an AMC table, where the frame loss jumps).
///
/// # Formula
/// `∫ f(s) φ((s - μ)/σ)/σ ds` over `[μ - 6σ, μ + 6σ]`, split at every breakpoint inside, each
/// piece cut into panels of at most σ/2 and integrated by 6-point Gauss-Legendre (12 points
/// per σ; 144 evaluations plus up to 6 per breakpoint inside), pieces shorter than σ/4 by
/// 3-point Gauss-Legendre. `f(μ)` when `σ = 0`. Unlike [`GaussHermite::expect_normal`] it
/// converges on step functions whose steps are given.
pub fn expect_normal_piecewise<F: Fn(f64) -> f64>(
    mean: f64,
    sigma: f64,
    breaks: &[f64],
    f: F,
) -> f64 {
    if sigma == 0.0 {
        return f(mean);
    }
    let lo = mean - PIECEWISE_HALF_WIDTH_SIGMAS * sigma;
    let hi = mean + PIECEWISE_HALF_WIDTH_SIGMAS * sigma;
    let mut cuts: Vec<f64> = Vec::with_capacity(breaks.len() + 2);
    cuts.push(lo);
    cuts.extend(breaks.iter().copied().filter(|&b| b > lo && b < hi));
    cuts.push(hi);
    cuts.sort_by(f64::total_cmp);
    let norm = 1.0 / (sigma * (2.0 * PI).sqrt());
    let max_panel = 0.5 * sigma;
    let mut sum = 0.0;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let panels = ((b - a) / max_panel).ceil().max(1.0) as usize;
        let h = (b - a) / panels as f64;
        let rule: &[(f64, f64)] = if b - a <= 0.25 * sigma { &GL3 } else { &GL6 };
        for k in 0..panels {
            let mid = a + (k as f64 + 0.5) * h;
            for (x, wt) in rule.iter() {
                let s = mid + 0.5 * h * x;
                let v = f(s);
                // A zero term adds nothing (to the bit): skip its weight.
                if v != 0.0 {
                    let z = (s - mean) / sigma;
                    sum += wt * 0.5 * h * v * (-0.5 * z * z).exp();
                }
            }
        }
    }
    sum * norm
}

/// [`expected_loss`] with [`expect_normal_piecewise`] in place of the Gauss-Hermite rule:
/// `breaks_db` are the SINRs where `loss` jumps (for an AMC table, its `min_sinr_db`s).
pub fn expected_loss_piecewise<F: Fn(Db) -> f64>(
    mix: &SinrMixture,
    breaks_db: &[f64],
    loss: F,
) -> f64 {
    let term = |st: &ShadowedSinr| {
        expect_normal_piecewise(st.sinr_db.0, st.sigma_db.0, breaks_db, |s| loss(Db(s)))
    };
    let mut e = mix.p_los * term(&mix.los);
    if let Some(n) = mix.nlos.as_ref().filter(|_| mix.p_los < 1.0) {
        // Where LoS is certain the NLoS term weighs 0 and adds nothing: not evaluated.
        e += (1.0 - mix.p_los) * term(n);
    }
    e
}

/// [`expect_normal_piecewise`] of a fixed loss chain and σ, tabulated over the mean SINR and
/// linearly interpolated: for a map, where σ is fixed per altitude and state and only the mean
/// SINR varies from cell to cell.
#[derive(Clone, Debug, PartialEq)]
pub struct ExpectedLossTable {
    first_db: f64,
    step_db: f64,
    values: Vec<f64>,
}

impl ExpectedLossTable {
    /// Tabulates `E[loss(μ + X)]`, `X ~ N(0, σ²)`, for `μ` from `min_db` to `max_db` in steps
    /// of `step_db` (breakpoints as in [`expect_normal_piecewise`]).
    ///
    /// # Errors
    /// [`RadioError::InvalidParameter`] naming `sigma_db` (finite, ≥ 0), `step_db` (finite,
    /// > 0) or `max_db` (finite, > `min_db`, at most 100 000 steps).
    pub fn new<F: Fn(Db) -> f64>(
        sigma: Db,
        min_db: f64,
        max_db: f64,
        step_db: f64,
        breaks_db: &[f64],
        loss: F,
    ) -> Result<ExpectedLossTable, RadioError> {
        let bad = |field, value, reason| {
            Err(RadioError::InvalidParameter {
                field,
                value,
                reason,
            })
        };
        if !(sigma.0.is_finite() && sigma.0 >= 0.0) {
            return bad("sigma_db", sigma.0, "must be finite and >= 0");
        }
        if !(step_db.is_finite() && step_db > 0.0) {
            return bad("step_db", step_db, "must be finite and > 0");
        }
        let steps = ((max_db - min_db) / step_db).ceil();
        if !(min_db.is_finite() && max_db.is_finite() && (1.0..=1e5).contains(&steps)) {
            return bad(
                "max_db",
                max_db,
                "must be finite, above min_db, within 100000 steps",
            );
        }
        let values = (0..=steps as usize)
            .map(|k| {
                let mu = min_db + k as f64 * step_db;
                expect_normal_piecewise(mu, sigma.0, breaks_db, |s| loss(Db(s)))
            })
            .collect();
        Ok(ExpectedLossTable {
            first_db: min_db,
            step_db,
            values,
        })
    }

    /// The expected loss at mean SINR `mean`: linear interpolation, the end values outside the
    /// tabulated range (choose it wide enough that they are the limits 1 and 0).
    pub fn get(&self, mean: Db) -> f64 {
        let x = (mean.0 - self.first_db) / self.step_db;
        let last = self.values.len() - 1;
        if x.is_nan() || x <= 0.0 {
            return self.values[0];
        }
        if x >= last as f64 {
            return self.values[last];
        }
        let i = x.floor() as usize;
        let t = x - i as f64;
        self.values[i] * (1.0 - t) + self.values[i + 1] * t
    }
}

/// The SINR of one LoS state at its median path loss, with the state's shadow-fading σ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowedSinr {
    /// SINR at the median path loss of the state, dB.
    pub sinr_db: Db,
    /// Standard deviation of the shadow fading, dB.
    pub sigma_db: Db,
}

/// The SINR of a link under the LoS / NLoS mixture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SinrMixture {
    /// LoS probability, in [0, 1].
    pub p_los: f64,
    /// The LoS state.
    pub los: ShadowedSinr,
    /// The NLoS state; `None` when LoS is certain (then `p_los` must be 1).
    pub nlos: Option<ShadowedSinr>,
}

/// Expected frame loss over the LoS state and the log-normal shadowing of the serving link.
///
/// # Formula
/// `p_los E_X[loss(SINR_los + X_los)] + (1 - p_los) E_X[loss(SINR_nlos + X_nlos)]`, each
/// expectation by `rule` ([`GaussHermite::expect_normal`]); `loss` maps an SINR to a frame-loss
/// probability, e.g. `|s| evaluate_link(s, &table, &params).p_loss`. Without an NLoS state the
/// NLoS term is dropped (its weight `1 - p_los` is then 0).
pub fn expected_loss<F: Fn(Db) -> f64>(mix: &SinrMixture, rule: &GaussHermite, loss: F) -> f64 {
    let term = |st: &ShadowedSinr| rule.expect_normal(st.sinr_db.0, st.sigma_db.0, |s| loss(Db(s)));
    let mut e = mix.p_los * term(&mix.los);
    if let Some(n) = &mix.nlos {
        e += (1.0 - mix.p_los) * term(n);
    }
    e
}

/// Expected loss of a message that needs both the uplink and the downlink of the same
/// station-UAV path.
///
/// # Formula
/// `Σ_state p_state E_Z[1 - (1 - loss_up(SINR_up + σ_up Z)) (1 - loss_down(SINR_down + σ_down Z))]`,
/// `Z ~ N(0, 1)`: the two directions share the LoS state (`up.p_los` is used) and the shadow
/// fading (one `Z`, scaled by each direction's σ: large-scale reciprocity of the same path),
/// and their frame errors are independent given the large-scale state (separate noise, fast
/// fading and interference). `down.nlos` is used when present, else `up.nlos`. Integrated by
/// [`expect_normal_piecewise`] in `Z`, split where either loss jumps (`breaks_up_db`,
/// `breaks_down_db`: the SINRs of the jumps, e.g. the AMC thresholds). The losses must lie in
/// [0, 1]: where the loss of one direction is 1 the other's is not evaluated. Each loss is used
/// only in `1 - loss`, so a loss below `2⁻⁵⁴` may be given as 0 (as
/// [`crate::lte::LteLossCurve::loss_in_product`] does) without changing the result.
pub fn expected_loss_both<F: Fn(Db) -> f64, G: Fn(Db) -> f64>(
    up: &SinrMixture,
    down: &SinrMixture,
    breaks_up_db: &[f64],
    breaks_down_db: &[f64],
    loss_up: F,
    loss_down: G,
) -> f64 {
    let term = |u: &ShadowedSinr, d: &ShadowedSinr| {
        let (su, sd) = (u.sigma_db.0, d.sigma_db.0);
        let mut zb: Vec<f64> = Vec::with_capacity(breaks_up_db.len() + breaks_down_db.len());
        if su > 0.0 {
            zb.extend(breaks_up_db.iter().map(|b| (b - u.sinr_db.0) / su));
        }
        if sd > 0.0 {
            zb.extend(breaks_down_db.iter().map(|b| (b - d.sinr_db.0) / sd));
        }
        let sigma_z = if su > 0.0 || sd > 0.0 { 1.0 } else { 0.0 };
        // A link that is lost loses the message whatever the other: `1 - 0 (1 - l)` is 1, so
        // the other is not evaluated. The weaker link (lower mean SINR) is the one more often
        // lost: it is evaluated first.
        let down_first = d.sinr_db.0 < u.sinr_db.0;
        expect_normal_piecewise(0.0, sigma_z, &zb, |z| {
            let up = || loss_up(Db(u.sinr_db.0 + su * z));
            let down = || loss_down(Db(d.sinr_db.0 + sd * z));
            let (first, second): (&dyn Fn() -> f64, &dyn Fn() -> f64) = if down_first {
                (&down, &up)
            } else {
                (&up, &down)
            };
            let l1 = first();
            if l1 == 1.0 {
                return 1.0;
            }
            let l2 = second();
            let (lu, ld) = if down_first { (l2, l1) } else { (l1, l2) };
            1.0 - (1.0 - lu) * (1.0 - ld)
        })
    };
    let mut e = up.p_los * term(&up.los, &down.los);
    if let (Some(u), Some(d)) = (&up.nlos, down.nlos.as_ref().or(up.nlos.as_ref())) {
        // Where LoS is certain the NLoS term weighs 0 and adds nothing: not evaluated.
        if up.p_los < 1.0 {
            e += (1.0 - up.p_los) * term(u, d);
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::{default_amc_table, evaluate_link, LinkParams};

    /// Brute force: trapezoid over ±10σ with 200 001 points.
    fn brute_normal<F: Fn(f64) -> f64>(mean: f64, sigma: f64, f: F) -> f64 {
        let n = 200_000;
        let (a, b) = (-10.0, 10.0);
        let h = (b - a) / n as f64;
        let mut s = 0.0;
        for i in 0..=n {
            let z = a + i as f64 * h;
            let w = if i == 0 || i == n { 0.5 } else { 1.0 };
            s += w * f(mean + sigma * z) * (-0.5 * z * z).exp();
        }
        s * h / (2.0 * PI).sqrt()
    }

    #[test]
    fn low_orders_match_closed_forms() {
        let g = GaussHermite::new(1).unwrap();
        assert_eq!(g.nodes(), &[0.0]);
        assert!((g.weights()[0] - PI.sqrt()).abs() < 1e-14);
        let g = GaussHermite::new(2).unwrap();
        assert!((g.nodes()[0] - 0.5f64.sqrt()).abs() < 1e-14);
        assert!((g.weights()[0] - PI.sqrt() / 2.0).abs() < 1e-14);
        // Order 3: 0, ±√(3/2); weights 2√π/3, √π/6.
        let g = GaussHermite::new(3).unwrap();
        assert!((g.nodes()[0] - 1.5f64.sqrt()).abs() < 1e-14);
        assert!(g.nodes()[1].abs() < 1e-14);
        assert!((g.weights()[1] - 2.0 * PI.sqrt() / 3.0).abs() < 1e-14);
        assert!(GaussHermite::new(0).is_err());
        assert!(GaussHermite::new(201).is_err());
    }

    #[test]
    fn exact_for_polynomials_and_accurate_for_smooth_functions() {
        for n in [5usize, 16, 32, 64, 100] {
            let g = GaussHermite::new(n).unwrap();
            let wsum: f64 = g.weights().iter().sum();
            assert!((wsum / PI.sqrt() - 1.0).abs() < 1e-12, "n {n}");
            // Normal moments: E[X^2] = σ², E[X^4] = 3σ⁴ (degree ≤ 2n - 1).
            let s = 3.0;
            assert!((g.expect_normal(0.0, s, |x| x * x) - 9.0).abs() < 1e-10);
            if n >= 3 {
                assert!((g.expect_normal(0.0, s, |x| x.powi(4)) - 243.0).abs() < 1e-8);
            }
        }
        // Log-normal mean: E[10^((μ+X)/10)] = 10^(μ/10) exp((σ ln10/10)²/2).
        let g = GaussHermite::new(DEFAULT_GAUSS_HERMITE_ORDER).unwrap();
        let (mu, s) = (3.0, 8.0);
        let got = g.expect_normal(mu, s, |x| 10f64.powf(x / 10.0));
        let k = s * std::f64::consts::LN_10 / 10.0;
        let want = 10f64.powf(mu / 10.0) * (k * k / 2.0).exp();
        assert!((got / want - 1.0).abs() < 1e-10, "{got} {want}");
        // A smooth loss curve (logistic in dB): against brute force.
        for width in [0.8, 2.0, 4.0] {
            let f = |x: f64| 1.0 / (1.0 + ((x - 5.0) / width).exp());
            for mu in [-5.0, 0.0, 5.0, 12.0] {
                let a = g.expect_normal(mu, 6.0, f);
                let b = brute_normal(mu, 6.0, f);
                let p = expect_normal_piecewise(mu, 6.0, &[], f);
                // Measured: Gauss-Hermite 1.2e-3 at width 0.8 dB, 9.4e-6 at 2 dB, 8e-10 at
                // 4 dB; piecewise 2.3e-8 or better.
                let tol = if width < 1.0 { 2e-3 } else { 2e-5 };
                assert!((a - b).abs() < tol, "width {width} mu {mu}: {a} {b}");
                assert!((p - b).abs() < 1e-7, "width {width} mu {mu}: {p} {b}");
            }
        }
    }

    /// Worst absolute error of both rules against brute force on a chain, over SINR means
    /// 0-30 dB and σ 4, 6, 8 dB: `(gauss_hermite, piecewise)`.
    fn worst_errors<F: Fn(f64) -> f64>(f: F, breaks: &[f64]) -> (f64, f64) {
        let g = GaussHermite::new(DEFAULT_GAUSS_HERMITE_ORDER).unwrap();
        let (mut gh, mut pw): (f64, f64) = (0.0, 0.0);
        for &sigma in &[4.0, 6.0, 8.0] {
            for k in 0..=30 {
                let mu = k as f64 + 0.3;
                let b = brute_normal(mu, sigma, &f);
                gh = gh.max((g.expect_normal(mu, sigma, &f) - b).abs());
                pw = pw.max((expect_normal_piecewise(mu, sigma, breaks, &f) - b).abs());
            }
        }
        (gh, pw)
    }

    #[test]
    fn expected_loss_matches_brute_force_on_the_paper_chain() {
        let table = default_amc_table();
        let params = LinkParams::default();
        let loss = |s: f64| evaluate_link(Db(s), &table, &params).p_loss;
        let breaks: Vec<f64> = table.iter().map(|m| m.min_sinr_db).collect();
        let (gh, pw) = worst_errors(loss, &breaks);
        // Measured: Gauss-Hermite (order 32) 0.100 on this step-like chain (the documented
        // failure mode); piecewise 2.0e-5.
        assert!(gh > 0.05 && gh < 0.11, "gauss-hermite worst {gh}");
        assert!(pw < 5e-5, "piecewise worst {pw}");
    }

    #[test]
    fn tabulated_expected_loss_interpolates() {
        let table = default_amc_table();
        let params = LinkParams::default();
        let loss = |s: Db| evaluate_link(s, &table, &params).p_loss;
        let breaks: Vec<f64> = table.iter().map(|m| m.min_sinr_db).collect();
        let t = ExpectedLossTable::new(Db(4.0), -20.0, 50.0, 0.05, &breaks, loss).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let mu = -5.0 + 0.173 * k as f64;
            let direct = expect_normal_piecewise(mu, 4.0, &breaks, |s| loss(Db(s)));
            worst = worst.max((t.get(Db(mu)) - direct).abs());
        }
        // Interpolation error at 0.05 dB steps and σ = 4 dB: measured 4.7e-6.
        assert!(worst < 1e-4, "worst {worst}");
        // The ±6σ truncation leaves out 2e-9 of the mass.
        assert!(
            (t.get(Db(-100.0)) - 1.0).abs() < 1e-8,
            "{}",
            t.get(Db(-100.0))
        );
        assert!(t.get(Db(100.0)) < 1e-9, "{}", t.get(Db(100.0)));
        assert!(ExpectedLossTable::new(Db(4.0), 0.0, 0.0, 0.05, &breaks, loss).is_err());
        assert!(ExpectedLossTable::new(Db(-1.0), 0.0, 1.0, 0.05, &breaks, loss).is_err());
    }

    #[test]
    fn mixture_weights_the_states() {
        let g = GaussHermite::new(16).unwrap();
        let step = |s: Db| if s.0 < 0.0 { 1.0 } else { 0.0 };
        let mix = SinrMixture {
            p_los: 0.7,
            los: ShadowedSinr {
                sinr_db: Db(20.0),
                sigma_db: Db(0.0),
            },
            nlos: Some(ShadowedSinr {
                sinr_db: Db(-20.0),
                sigma_db: Db(0.0),
            }),
        };
        assert!((expected_loss(&mix, &g, step) - 0.3).abs() < 1e-15);
        let certain = SinrMixture {
            p_los: 1.0,
            nlos: None,
            ..mix
        };
        assert_eq!(expected_loss(&certain, &g, step), 0.0);
        // A shadowed link at its threshold loses half of the time (symmetric rule).
        let half = SinrMixture {
            p_los: 1.0,
            los: ShadowedSinr {
                sinr_db: Db(0.0),
                sigma_db: Db(6.0),
            },
            nlos: None,
        };
        // Even order: no node on the step, nodes symmetric, so exactly one half.
        assert!((expected_loss(&half, &g, step) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn both_directions_share_the_shadowing() {
        let g = GaussHermite::new(DEFAULT_GAUSS_HERMITE_ORDER).unwrap();
        let step = |s: Db| if s.0 < 0.0 { 1.0 } else { 0.0 };
        let st = ShadowedSinr {
            sinr_db: Db(0.0),
            sigma_db: Db(6.0),
        };
        let mix = SinrMixture {
            p_los: 1.0,
            los: st,
            nlos: None,
        };
        // Identical, fully correlated links: both fail together, so the loss is one link's
        // (0.5), not the independent 1 - 0.5² = 0.75.
        let both = expected_loss_both(&mix, &mix, &[0.0], &[0.0], step, step);
        let one = expected_loss(&mix, &g, step);
        assert!((both - one).abs() < 1e-8, "{both} {one}");
        // With a perfect downlink it is the uplink alone.
        let perfect = |_: Db| 0.0;
        assert!((expected_loss_both(&mix, &mix, &[0.0], &[], step, perfect) - one).abs() < 1e-8);
        // Piecewise agrees: the step at 0 dB under σ = 6 dB loses one half.
        assert!((expected_loss_piecewise(&mix, &[0.0], step) - 0.5).abs() < 1e-8);
    }
}
