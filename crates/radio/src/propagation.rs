//! Propagation models (paper eq. 2-4) and the mean gain over a hexagonal Area Unit (eq. 5-8).
//!
//! All gains here are **linear channel gains without antenna gains**: the received power is
//! `Pr = Pt · Ge · Gr · gain` (eq. 2). Two models, as in `docs/model.md` section 2:
//! - free space, Friis (eq. 3) on the 3-D distance `d`: `(λ / (4π d))²`;
//! - two-ray ground reflection on the ground distance `d*` in its standard form
//!   (Rappaport, *Wireless Communications*, 2nd ed., eq. 4.52; ns-3
//!   `TwoRayGroundPropagationLossModel`): `ht² hr² / d*⁴`. The paper's eq. 4 as printed is a typo.
//!
//! [`PropagationRule`] chooses between them by the ground distance `d*`.
//!
//! # Hexagon mean (eq. 5-8)
//! [`Propagation::hex_mean_gain`] averages the linear gain over a flat-topped hexagon. Since the
//! gain depends only on the ground distance `r` to the station (for a fixed UAV height), the area
//! integral is written in polar coordinates about the station's foot point `P`:
//! `∬ g dA = Σ_edges ± ∫ G(R(θ)) dθ` with the closed-form radial antiderivative
//! `G(R) = ∫₀ᴿ g(r) r dr` (six signed triangles `P, V_i, V_i+1`; exact decomposition). Along an
//! edge at perpendicular distance `p` from `P` the angle is substituted by `w = asinh(s/p)` (`s`
//! the abscissa along the edge), so `dθ = dw / cosh w`, `R = p cosh w`, and the integrand
//! `G(p cosh w) / cosh w` is analytic in a strip `|Im w| < π/2` for both models, whatever `p`,
//! `a` or the height difference. Each edge is split where `R` crosses a breakpoint of `g` (the
//! rule's switch distance and the gain cap, see [`Propagation::gain`]) and integrated by
//! composite 6-point Gauss–Legendre on panels of length ≤ 1 in `w`: relative error below 1e-9
//! (far below the 0.01 dB = 2.3e-3 required), including switch distances inside the hexagon.
//! When the station is far (ground distance ≥ 4 a from the centre) and no breakpoint lies within
//! `a` of that distance, the integrand is smooth over the hexagon and a cheap degree-5 rule
//! (Radon's 7 points on each of the six triangles, 42 evaluations) is used instead; its relative
//! error there is below 1e-5 (4e-5 dB; measured 2e-7 for Friis, 3e-6 for two-ray at 4 a).
//! The tests check both rules against each other, the polar rule against itself with 20x finer
//! panels, both against a 153 600-point subdivided centroid rule (0.01 dB sweep over offsets
//! 0-300 m), and the scipy `dblquad` vectors (agreement 4e-9 dB).

use crate::error::RadioError;
use crate::units::{wavelength_m, Db};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Free-space (Friis) channel gain, linear, without antenna gains (paper eq. 3).
///
/// # Formula
/// `g = (λ / (4π d))²`, `d` in metres (3-D distance), `λ` in metres.
pub fn friis_gain(distance_m: f64, wavelength_m: f64) -> f64 {
    let x = wavelength_m / (4.0 * PI * distance_m);
    x * x
}

/// Free-space path loss in dB (the inverse of [`friis_gain`]).
///
/// # Formula
/// `FSPL = 20 log10(4π d / λ)`, `λ = c / f`; at 2.4 GHz and 100 m it is 80.05 dB:
///
/// ```
/// let loss = trackplan_radio::free_space_path_loss_db(100.0, 2.4e9);
/// assert!((loss.0 - 80.052_008_056_115_5).abs() < 1e-9);
/// ```
pub fn free_space_path_loss_db(distance_m: f64, frequency_hz: f64) -> Db {
    Db(20.0 * (4.0 * PI * distance_m / wavelength_m(frequency_hz)).log10())
}

/// Two-ray ground-reflection channel gain, linear, without antenna gains and with system loss 1.
///
/// # Formula
/// `g = ht² hr² / d*⁴` with `d*` the ground distance and `ht`, `hr` the antenna heights, all in
/// metres (Rappaport eq. 4.52; ns-3 `TwoRayGroundPropagationLossModel`). The paper's eq. 4 as
/// printed, `(Ht Hr)² (L/d*)⁴`, is a typo (`docs/model.md`, section 8.1).
pub fn two_ray_gain(ground_distance_m: f64, ht_m: f64, hr_m: f64) -> f64 {
    let h = ht_m * hr_m;
    let d2 = ground_distance_m * ground_distance_m;
    h * h / (d2 * d2)
}

/// Crossover distance of the two-ray model, metres: where [`two_ray_gain`] equals [`friis_gain`]
/// taken at the same (ground) distance.
///
/// # Formula
/// `d_c = 4π ht hr / λ` (ns-3 `TwoRayGroundPropagationLossModel`). For ht = 10 m, hr = 8 m at
/// 2.4 GHz, `d_c` = 8048.04 m.
pub fn crossover_distance_m(ht_m: f64, hr_m: f64, wavelength_m: f64) -> f64 {
    4.0 * PI * ht_m * hr_m / wavelength_m
}

/// Ground distance where the first Fresnel zone at mid-path stops clearing the ground, metres
/// (the paper's switch rule, Section 3.3).
///
/// # Formula
/// `r = 0.5 √(λ d*) = min(ht, hr)`, so `d* = 4 min(ht, hr)² / λ`. For 10 m and 8 m at 2.4 GHz it
/// is 2049.42 m, where two-ray jumps 11.88 dB above Friis
/// (`10 log10(π² (ht hr)² / min(ht, hr)⁴)`; 9.94 dB for equal heights).
pub fn fresnel_switch_distance_m(ht_m: f64, hr_m: f64, wavelength_m: f64) -> f64 {
    let h = ht_m.min(hr_m);
    4.0 * h * h / wavelength_m
}

/// Ground distance where `rule` switches from Friis to two-ray, metres, for a UAV at height
/// `z_uav_m` and a station at `z_bs_m`; `None` for the rules that never switch
/// ([`PropagationRule::FreeSpace`], [`PropagationRule::TwoRay`]).
///
/// # Formula
/// Crossover: [`crossover_distance_m`] `= 4π z_uav z_bs / λ`; Fresnel:
/// [`fresnel_switch_distance_m`] `= 4 min(z_uav, z_bs)² / λ`. Each branch of every rule decreases
/// with the ground distance, so over a range of distances the gain's extremes lie at the ends
/// and on either side of this switch (what a coverage bound needs). For 10 m and 8 m at
/// 2.4 GHz: 8048.04 m (crossover), 2049.42 m (Fresnel).
pub fn two_ray_switch_distance_m(
    rule: PropagationRule,
    z_uav_m: f64,
    z_bs_m: f64,
    wavelength_m: f64,
) -> Option<f64> {
    match rule {
        PropagationRule::Crossover => Some(crossover_distance_m(z_uav_m, z_bs_m, wavelength_m)),
        PropagationRule::Fresnel => Some(fresnel_switch_distance_m(z_uav_m, z_bs_m, wavelength_m)),
        PropagationRule::FreeSpace | PropagationRule::TwoRay => None,
    }
}

/// Which propagation model applies at a given ground distance `d*`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PropagationRule {
    /// ns-3's rule (the default): Friis for `d* ≤ d_c` ([`crossover_distance_m`]), two-ray
    /// beyond. Continuous in the ground-distance form; with Friis on the 3-D distance the
    /// mismatch at `d_c` is `10 log10(1 + Δz²/d_c²)` dB (3e-7 dB for Table 1).
    #[default]
    Crossover,
    /// The paper's rule: Friis while the first Fresnel zone clears the ground
    /// (`d* ≤` [`fresnel_switch_distance_m`]), two-ray beyond. Jumps up at the switch.
    Fresnel,
    /// Friis everywhere.
    FreeSpace,
    /// Two-ray everywhere.
    TwoRay,
}

/// A propagation model: a rule, a wavelength and a system loss.
#[derive(Clone, Copy, Debug)]
pub struct Propagation {
    /// Model selection rule.
    pub rule: PropagationRule,
    /// Carrier wavelength, metres.
    pub wavelength_m: f64,
    /// System loss `L`, a linear divisor ≥ 1 applied to both models (default 1).
    pub system_loss: f64,
}

impl Default for Propagation {
    /// Table 1: 2.4 GHz, [`PropagationRule::Crossover`], system loss 1.
    fn default() -> Self {
        Propagation {
            rule: PropagationRule::Crossover,
            wavelength_m: wavelength_m(2.4e9),
            system_loss: 1.0,
        }
    }
}

/// Radial gain profile `g(r)` at ground distance `r` from a station, for one UAV height.
#[derive(Clone, Copy, Debug)]
struct Profile {
    /// Friis constant `(λ/4π)² / L`, m².
    k: f64,
    /// Height difference squared, m².
    dz2: f64,
    /// Two-ray constant `ht² hr² / L`, m⁴.
    c: f64,
    /// Switch ground distance: Friis for `r ≤ rs`, two-ray beyond (0 or ∞ for forced models).
    rs: f64,
    /// `rs²`.
    rs2: f64,
    /// Friis gain cap radius: `g = 1` for `r < rcf` (`r² + Δz² < k`).
    rcf: f64,
    /// Two-ray gain cap radius: `g = 1` for `r < rct` (`r⁴ < c`).
    rct: f64,
}

impl Profile {
    fn new(prop: &Propagation, z_uav_m: f64, z_bs_m: f64) -> Profile {
        let q = prop.wavelength_m / (4.0 * PI);
        let k = q * q / prop.system_loss;
        let dz = z_uav_m - z_bs_m;
        let dz2 = dz * dz;
        let h = z_uav_m * z_bs_m;
        let c = h * h / prop.system_loss;
        let rs = match prop.rule {
            PropagationRule::Crossover => {
                crossover_distance_m(z_uav_m, z_bs_m, prop.wavelength_m).abs()
            }
            PropagationRule::Fresnel => {
                fresnel_switch_distance_m(z_uav_m.abs(), z_bs_m.abs(), prop.wavelength_m)
            }
            PropagationRule::FreeSpace => f64::INFINITY,
            PropagationRule::TwoRay => 0.0,
        };
        Profile {
            k,
            dz2,
            c,
            rs,
            rs2: rs * rs,
            rcf: (k - dz2).max(0.0).sqrt(),
            rct: c.sqrt().sqrt(),
        }
    }

    /// Gain at ground distance `r` (capped at 1).
    #[inline]
    fn gain(&self, r: f64) -> f64 {
        self.gain_r2(r * r)
    }

    /// Gain at squared ground distance `r2` (capped at 1).
    #[inline]
    fn gain_r2(&self, r2: f64) -> f64 {
        let g = if r2 <= self.rs2 {
            self.k / (r2 + self.dz2)
        } else {
            self.c / (r2 * r2)
        };
        g.min(1.0)
    }

    /// Radii (sorted, finite, > 0) where `g` is not smooth.
    fn breakpoints(&self) -> ([f64; 3], usize) {
        let mut out = [0.0; 3];
        let mut n = 0;
        if self.rs > 0.0 && self.rs.is_finite() {
            out[n] = self.rs;
            n += 1;
        }
        if self.rcf > 0.0 && self.rcf < self.rs {
            out[n] = self.rcf;
            n += 1;
        }
        if self.rct > self.rs && self.rct.is_finite() {
            out[n] = self.rct;
            n += 1;
        }
        out[..n].sort_by(f64::total_cmp);
        (out, n)
    }

    /// `∫_{r1}^{r2} g(r) r dr` over a Friis-regime interval.
    fn friis_part(&self, r1: f64, r2: f64) -> f64 {
        let mut s = 0.0;
        let cap_hi = r2.min(self.rcf);
        if cap_hi > r1 {
            s += 0.5 * (cap_hi * cap_hi - r1 * r1);
        }
        let lo = r1.max(self.rcf);
        if r2 > lo {
            let a = lo * lo + self.dz2;
            let b = r2 * r2 + self.dz2;
            s += 0.5 * self.k * ((b - a) / a).ln_1p();
        }
        s
    }

    /// `∫_{r1}^{r2} g(r) r dr` over a two-ray-regime interval.
    fn two_ray_part(&self, r1: f64, r2: f64) -> f64 {
        if self.c == 0.0 {
            return 0.0;
        }
        let mut s = 0.0;
        let cap_hi = r2.min(self.rct);
        if cap_hi > r1 {
            s += 0.5 * (cap_hi * cap_hi - r1 * r1);
        }
        let lo = r1.max(self.rct);
        if r2 > lo {
            s += 0.5 * self.c * (1.0 / (lo * lo) - 1.0 / (r2 * r2));
        }
        s
    }

    /// Radial antiderivative `G(R) = ∫₀ᴿ g(r) r dr` (closed form, piecewise).
    fn radial_integral(&self, big_r: f64) -> f64 {
        if big_r <= self.rs {
            self.friis_part(0.0, big_r)
        } else {
            self.friis_part(0.0, self.rs) + self.two_ray_part(self.rs, big_r)
        }
    }
}

/// Gauss–Legendre 6-point nodes and weights on [-1, 1].
const GL6: [(f64, f64); 6] = [
    (-0.932_469_514_203_152, 0.171_324_492_379_170_35),
    (-0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (-0.238_619_186_083_196_9, 0.467_913_934_572_691_04),
    (0.238_619_186_083_196_9, 0.467_913_934_572_691_04),
    (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152, 0.171_324_492_379_170_35),
];

/// Radon's degree-5 7-point rule on a triangle: barycentric coordinates and weights (sum 1).
const RADON7: [([f64; 3], f64); 7] = [
    ([1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0], 0.225),
    (
        [
            0.059_715_871_789_769_82,
            0.470_142_064_105_115_1,
            0.470_142_064_105_115_1,
        ],
        0.132_394_152_788_506_2,
    ),
    (
        [
            0.470_142_064_105_115_1,
            0.059_715_871_789_769_82,
            0.470_142_064_105_115_1,
        ],
        0.132_394_152_788_506_2,
    ),
    (
        [
            0.470_142_064_105_115_1,
            0.470_142_064_105_115_1,
            0.059_715_871_789_769_82,
        ],
        0.132_394_152_788_506_2,
    ),
    (
        [
            0.797_426_985_353_087_3,
            0.101_286_507_323_456_34,
            0.101_286_507_323_456_34,
        ],
        0.125_939_180_544_827_15,
    ),
    (
        [
            0.101_286_507_323_456_34,
            0.797_426_985_353_087_3,
            0.101_286_507_323_456_34,
        ],
        0.125_939_180_544_827_15,
    ),
    (
        [
            0.101_286_507_323_456_34,
            0.101_286_507_323_456_34,
            0.797_426_985_353_087_3,
        ],
        0.125_939_180_544_827_15,
    ),
];

/// Ground distance from the centre, in units of `a`, beyond which the cheap rule may be used.
const FAR_RATIO: f64 = 4.0;
/// Maximum panel length in the `w = asinh(s/p)` variable.
const MAX_PANEL_W: f64 = 1.0;

/// Vertices of the flat-topped hexagon of circumradius `a` centred at the origin, counterclockwise.
pub fn hexagon_vertices(au_radius_m: f64) -> [[f64; 2]; 6] {
    let layout = trackplan_hex::HexLayout::new(au_radius_m);
    layout
        .vertices(trackplan_hex::PointM::new(0.0, 0.0))
        .map(|v| [v.x_m, v.y_m])
}

/// Area of the regular hexagon of circumradius `a`, m².
///
/// # Formula
/// `A = (3√3 / 2) a²`
pub fn hexagon_area_m2(au_radius_m: f64) -> f64 {
    trackplan_hex::HexLayout::new(au_radius_m).area_m2()
}

impl Propagation {
    /// A validated model for a carrier of `frequency_hz` (system loss 1).
    ///
    /// # Errors
    /// [`RadioError::InvalidParameter`] naming `frequency_hz` when it is not finite and positive.
    pub fn new(rule: PropagationRule, frequency_hz: f64) -> Result<Propagation, RadioError> {
        let p = Propagation {
            rule,
            wavelength_m: wavelength_m(frequency_hz),
            system_loss: 1.0,
        };
        if !(frequency_hz.is_finite() && frequency_hz > 0.0) {
            return Err(RadioError::InvalidParameter {
                field: "frequency_hz",
                value: frequency_hz,
                reason: "must be finite and > 0",
            });
        }
        p.validate()?;
        Ok(p)
    }

    /// Checks `wavelength_m` (finite, > 0) and `system_loss` (finite, ≥ 1).
    ///
    /// # Errors
    /// [`RadioError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), RadioError> {
        if !(self.wavelength_m.is_finite() && self.wavelength_m > 0.0) {
            return Err(RadioError::InvalidParameter {
                field: "wavelength_m",
                value: self.wavelength_m,
                reason: "must be finite and > 0",
            });
        }
        if !(self.system_loss.is_finite() && self.system_loss >= 1.0) {
            return Err(RadioError::InvalidParameter {
                field: "system_loss",
                value: self.system_loss,
                reason: "must be a finite linear divisor >= 1",
            });
        }
        Ok(())
    }

    /// [`two_ray_switch_distance_m`] for this model's rule and wavelength.
    pub fn two_ray_switch_m(&self, z_uav_m: f64, z_bs_m: f64) -> Option<f64> {
        two_ray_switch_distance_m(self.rule, z_uav_m, z_bs_m, self.wavelength_m)
    }

    /// Ground distance where this rule switches from Friis to two-ray, metres, for a UAV at
    /// height `z_uav_m` and a station at `z_bs_m` (`+∞` for free space, 0 for two-ray).
    pub fn switch_distance_m(&self, z_uav_m: f64, z_bs_m: f64) -> f64 {
        Profile::new(self, z_uav_m, z_bs_m).rs
    }

    /// Linear channel gain (no antenna gains) from a UAV at `uav = [x, y, z]` to a station at
    /// `bs = [x, y, z]`, metres.
    ///
    /// # Formula
    /// With `d*` the ground distance and `d` the 3-D distance, heights `ht = z_uav`, `hr = z_bs`:
    /// `g = (λ/(4π d))² / L` where the rule selects Friis (eq. 3), else `g = ht² hr² / (L d*⁴)`
    /// (two-ray, standard form). The result is capped at 1 (0 dB): a passive channel cannot
    /// amplify, and the far-field formulas are invalid where they would exceed it
    /// (`d < λ/4π` ≈ 1 cm for Friis, `d* < √(ht hr)` for two-ray); the cap keeps the hexagon
    /// mean finite when the station's foot lies inside the hexagon.
    pub fn gain(&self, uav: [f64; 3], bs: [f64; 3]) -> f64 {
        let dx = uav[0] - bs[0];
        let dy = uav[1] - bs[1];
        Profile::new(self, uav[2], bs[2]).gain(dx.hypot(dy))
    }

    /// Mean of [`Propagation::gain`] over the flat-topped hexagon of circumradius
    /// `au_radius_m` (> 0) centred at `(cx_m, cy_m)` (vertices at `(cx ± a, cy)` and
    /// `(cx ± a/2, cy ± a√3/2)`), UAV at height `z_uav_m` (= `ht`), station at `bs`
    /// (`bs[2]` = `hr`), all in metres (paper eq. 5-8).
    ///
    /// # Formula
    /// `ḡ = (1/A) ∬_hex g dA`, `A = (3√3/2) a²`; see the module docs for the quadrature and
    /// its accuracy (better than 1e-4 dB; the requirement is 0.01 dB). Cost: 42 gain
    /// evaluations when far, otherwise about 6 edges × (1-4 panels) × 6 points of a closed-form
    /// radial integral.
    pub fn hex_mean_gain(
        &self,
        cx_m: f64,
        cy_m: f64,
        au_radius_m: f64,
        z_uav_m: f64,
        bs: [f64; 3],
    ) -> f64 {
        let prof = Profile::new(self, z_uav_m, bs[2]);
        // Station foot relative to the hexagon centre.
        let px = bs[0] - cx_m;
        let py = bs[1] - cy_m;
        let a = au_radius_m;
        let verts = hexagon_vertices(a);
        let dist = px.hypot(py);
        let (bps, nb) = prof.breakpoints();
        let breakpoint_near = bps[..nb].iter().any(|&rb| (rb - dist).abs() <= 1.05 * a);
        if dist >= FAR_RATIO * a && !breakpoint_near {
            return far_rule(&prof, &verts, px, py);
        }
        let mut total = 0.0;
        for i in 0..6 {
            let v1 = verts[i];
            let v2 = verts[(i + 1) % 6];
            total += edge_integral(
                &prof,
                &bps[..nb],
                [v1[0] - px, v1[1] - py],
                [v2[0] - px, v2[1] - py],
                a,
                MAX_PANEL_W,
            );
        }
        total / hexagon_area_m2(a)
    }
}

/// Degree-5 rule on the six centre-vertex triangles; returns the mean gain.
fn far_rule(prof: &Profile, verts: &[[f64; 2]; 6], px: f64, py: f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..6 {
        let v1 = verts[i];
        let v2 = verts[(i + 1) % 6];
        for (b, w) in RADON7.iter() {
            // Third vertex is the centre (0, 0).
            let x = b[0] * v1[0] + b[1] * v2[0] - px;
            let y = b[0] * v1[1] + b[1] * v2[1] - py;
            sum += w * prof.gain_r2(x * x + y * y);
        }
    }
    sum / 6.0
}

/// Signed `∫ G(R(θ)) dθ` over the angle that edge `v1 → v2` (relative to the station foot)
/// subtends at the origin.
fn edge_integral(
    prof: &Profile,
    bps: &[f64],
    v1: [f64; 2],
    v2: [f64; 2],
    a: f64,
    max_panel_w: f64,
) -> f64 {
    let ex = v2[0] - v1[0];
    let ey = v2[1] - v1[1];
    let len = ex.hypot(ey);
    let (ux, uy) = (ex / len, ey / len);
    // Signed perpendicular distance from the origin to the edge line.
    let cross = v1[0] * uy - v1[1] * ux;
    let p = cross.abs();
    if p <= 1e-12 * a {
        // The origin is on the edge line: the triangle is degenerate, its sweep is zero.
        return 0.0;
    }
    let s1 = v1[0] * ux + v1[1] * uy;
    let s2 = s1 + len;
    let w1 = (s1 / p).asinh();
    let w2 = (s2 / p).asinh();
    // Split points: where R = p cosh w crosses a breakpoint radius.
    let mut cuts = [0.0f64; 8];
    let mut nc = 0;
    cuts[nc] = w1;
    nc += 1;
    for &rb in bps {
        if rb > p {
            let wb = (rb / p).acosh();
            for w in [-wb, wb] {
                if w > w1 && w < w2 {
                    cuts[nc] = w;
                    nc += 1;
                }
            }
        }
    }
    cuts[nc] = w2;
    nc += 1;
    cuts[..nc].sort_by(f64::total_cmp);
    let mut sum = 0.0;
    for j in 0..nc - 1 {
        let (lo, hi) = (cuts[j], cuts[j + 1]);
        let span = hi - lo;
        if span <= 0.0 {
            continue;
        }
        let panels = (span / max_panel_w).ceil().max(1.0) as usize;
        let h = span / panels as f64;
        for k in 0..panels {
            let mid = lo + (k as f64 + 0.5) * h;
            for (x, wt) in GL6.iter() {
                let w = mid + 0.5 * h * x;
                let ch = w.cosh();
                sum += wt * 0.5 * h * prof.radial_integral(p * ch) / ch;
            }
        }
    }
    sum.copysign(cross)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent reference: each of the six centre triangles split into n² congruent
    /// sub-triangles, gain at each sub-triangle's centroid (exact area weights).
    pub(crate) fn brute_mean(
        prop: &Propagation,
        cx: f64,
        cy: f64,
        a: f64,
        z: f64,
        bs: [f64; 3],
        n: usize,
    ) -> f64 {
        let verts = hexagon_vertices(a);
        let mut sum = 0.0;
        let mut count = 0usize;
        for t in 0..6 {
            let v1 = verts[t];
            let v2 = verts[(t + 1) % 6];
            // Triangle (0, v1, v2) with lattice e1 = v1/n, e2 = v2/n.
            let e1 = [v1[0] / n as f64, v1[1] / n as f64];
            let e2 = [v2[0] / n as f64, v2[1] / n as f64];
            for i in 0..n {
                for j in 0..n - i {
                    // Upward sub-triangle centroid: (i + 1/3, j + 1/3).
                    let mut pts = vec![(i as f64 + 1.0 / 3.0, j as f64 + 1.0 / 3.0)];
                    if i + j + 1 < n {
                        // Downward sub-triangle centroid: (i + 2/3, j + 2/3).
                        pts.push((i as f64 + 2.0 / 3.0, j as f64 + 2.0 / 3.0));
                    }
                    for (u, v) in pts {
                        let x = cx + u * e1[0] + v * e2[0];
                        let y = cy + u * e1[1] + v * e2[1];
                        sum += prop.gain([x, y, z], bs);
                        count += 1;
                    }
                }
            }
        }
        sum / count as f64
    }

    fn db_diff(a: f64, b: f64) -> f64 {
        (10.0 * (a / b).log10()).abs()
    }

    #[test]
    fn radial_integral_matches_numeric() {
        let prop = Propagation {
            rule: PropagationRule::Fresnel,
            ..Propagation::default()
        };
        let prof = Profile::new(&prop, 10.0, 8.0);
        // Trapezoid on a fine grid across the Fresnel switch (2049 m).
        let big_r = 2100.0;
        let n = 2_000_000;
        let h = big_r / n as f64;
        let mut s = 0.0;
        for i in 0..n {
            let r = (i as f64 + 0.5) * h;
            s += prof.gain(r) * r * h;
        }
        let exact = prof.radial_integral(big_r);
        assert!((s / exact - 1.0).abs() < 1e-6, "{s} vs {exact}");
    }

    #[test]
    fn hex_mean_matches_subdivision_near_and_far() {
        let prop = Propagation::default();
        for &(dx, dy, z, zb) in &[
            (0.0, 0.0, 10.0, 8.0),
            (0.0, 0.0, 10.0, 9.9),
            (1.0, 2.0, 10.0, 8.0),
            (4.33, 2.5, 10.0, 9.5),
            (5.0, 0.0, 10.0, 8.0),
            (12.0, -7.0, 10.0, 8.0),
            (30.0, 5.0, 10.0, 8.0),
            (150.0, 0.0, 30.0, 8.0),
        ] {
            let bs = [100.0 + dx, 50.0 + dy, zb];
            let q = prop.hex_mean_gain(100.0, 50.0, 5.0, z, bs);
            let b = brute_mean(&prop, 100.0, 50.0, 5.0, z, bs, 160);
            assert!(
                db_diff(q, b) < 2e-3,
                "offset ({dx},{dy}) z={z} zb={zb}: {q} vs {b}"
            );
        }
    }

    #[test]
    fn hex_mean_handles_switch_inside_hexagon() {
        // Fresnel switch at 2049.42 m for 10 m / 8 m: put the hexagon across it.
        let prop = Propagation {
            rule: PropagationRule::Fresnel,
            ..Propagation::default()
        };
        let ds = prop.switch_distance_m(10.0, 8.0);
        for &(off, a) in &[(0.0, 5.0), (2.0, 5.0), (-3.0, 5.0), (10.0, 25.0)] {
            let bs = [0.0, 0.0, 8.0];
            let q = prop.hex_mean_gain(ds + off, 0.0, a, 10.0, bs);
            // The centroid rule converges only as O(1/n) across the 11.88 dB jump, towards the
            // quadrature (measured at off = -3: 5.6e-3 dB at n = 400, 1.5e-3 at 800, 5.9e-4 at
            // 1600, 2.2e-4 at 3200), hence n = 800 and 3e-3 dB here.
            let b = brute_mean(&prop, ds + off, 0.0, a, 10.0, bs, 800);
            assert!(db_diff(q, b) < 3e-3, "off {off} a {a}: {q} vs {b}");
        }
        // Forced two-ray with the station under the hexagon uses the gain cap; still finite.
        let tr = Propagation {
            rule: PropagationRule::TwoRay,
            ..Propagation::default()
        };
        let q = tr.hex_mean_gain(0.0, 0.0, 5.0, 10.0, [1.0, 1.0, 8.0]);
        let b = brute_mean(&tr, 0.0, 0.0, 5.0, 10.0, [1.0, 1.0, 8.0], 160);
        assert!(q.is_finite() && db_diff(q, b) < 5e-3, "{q} vs {b}");
    }

    #[test]
    fn hex_mean_is_within_0_01_db_over_a_sweep_of_offsets() {
        // The claim: 0.01 dB. Sweep offsets 0..300 m in three directions and three heights.
        let prop = Propagation::default();
        let a = 5.0;
        let mut worst: f64 = 0.0;
        for &dz in &[0.5, 2.0, 10.0] {
            for &ang in &[0.0f64, 0.4, 1.3] {
                let mut off = 0.0;
                while off <= 300.0 {
                    let bs = [off * ang.cos(), off * ang.sin(), 8.0];
                    let q = prop.hex_mean_gain(0.0, 0.0, a, 8.0 + dz, bs);
                    let b = brute_mean(&prop, 0.0, 0.0, a, 8.0 + dz, bs, 60);
                    worst = worst.max(db_diff(q, b));
                    off += if off < 30.0 { 1.7 } else { 23.0 };
                }
            }
        }
        // Brute force with n = 60 is itself good to ~1e-3 dB at the hardest (dz = 0.5) case.
        assert!(worst < 0.01, "worst {worst} dB");
    }

    fn polar_mean(prof: &Profile, a: f64, px: f64, py: f64, max_panel_w: f64) -> f64 {
        let verts = hexagon_vertices(a);
        let (bps, nb) = prof.breakpoints();
        let mut total = 0.0;
        for i in 0..6 {
            let v1 = verts[i];
            let v2 = verts[(i + 1) % 6];
            total += edge_integral(
                prof,
                &bps[..nb],
                [v1[0] - px, v1[1] - py],
                [v2[0] - px, v2[1] - py],
                a,
                max_panel_w,
            );
        }
        total / hexagon_area_m2(a)
    }

    #[test]
    fn polar_rule_self_converges_in_hard_places() {
        // Panels of 1.0 (used) against panels of 0.05 in w: stations on edges, next to
        // vertices, at the centre, tiny or zero height differences, every rule.
        let a = 5.0;
        let h = a * 3f64.sqrt() / 2.0;
        let spots = [
            (0.0, 0.0),
            (a, 0.0),
            (a - 1e-6, 1e-7),
            (0.75 * a, 0.5 * h),
            (0.75 * a + 1e-5, 0.5 * h),
            (0.0, h),
            (0.0, h + 1e-3),
            (2.0 * a, 0.3),
            (-3.0, -4.0),
        ];
        let mut worst: f64 = 0.0;
        for rule in [
            PropagationRule::Crossover,
            PropagationRule::Fresnel,
            PropagationRule::FreeSpace,
            PropagationRule::TwoRay,
        ] {
            let prop = Propagation {
                rule,
                ..Propagation::default()
            };
            for &zb in &[8.0, 9.99, 10.0] {
                let prof = Profile::new(&prop, 10.0, zb);
                for &(px, py) in &spots {
                    let coarse = polar_mean(&prof, a, px, py, MAX_PANEL_W);
                    let fine = polar_mean(&prof, a, px, py, 0.05);
                    assert!(
                        coarse.is_finite() && coarse > 0.0,
                        "{rule:?} {zb} ({px},{py})"
                    );
                    worst = worst.max((coarse / fine - 1.0).abs());
                }
            }
        }
        assert!(worst < 1e-9, "worst relative difference {worst:e}");
    }

    #[test]
    fn far_rule_agrees_with_polar_rule() {
        // The far rule is used from 4a on; check it there and beyond, for several heights and
        // directions, against the polar quadrature.
        let verts = hexagon_vertices(5.0);
        let mut worst: f64 = 0.0;
        for (rule, zb) in [
            (PropagationRule::Crossover, 10.0),
            (PropagationRule::Crossover, 8.0),
            (PropagationRule::Crossover, 0.0),
            (PropagationRule::TwoRay, 8.0),
        ] {
            let prop = Propagation {
                rule,
                ..Propagation::default()
            };
            let prof = Profile::new(&prop, 10.0, zb);
            let (bps, nb) = prof.breakpoints();
            for &ang in &[0.0f64, 0.3, std::f64::consts::FRAC_PI_6, 1.0] {
                for &d in &[20.0, 25.0, 40.0, 100.0, 1000.0] {
                    let (px, py) = (d * ang.cos(), d * ang.sin());
                    let far = far_rule(&prof, &verts, px, py);
                    let mut polar = 0.0;
                    for i in 0..6 {
                        let v1 = verts[i];
                        let v2 = verts[(i + 1) % 6];
                        polar += edge_integral(
                            &prof,
                            &bps[..nb],
                            [v1[0] - px, v1[1] - py],
                            [v2[0] - px, v2[1] - py],
                            5.0,
                            MAX_PANEL_W,
                        );
                    }
                    polar /= hexagon_area_m2(5.0);
                    worst = worst.max((far / polar - 1.0).abs());
                }
            }
        }
        // Measured: 2.1e-7 for Friis, 3.0e-6 for two-ray; the documented bound is 1e-5.
        assert!(worst < 1e-5, "far rule worst relative error {worst:e}");
    }

    #[test]
    fn gain_selects_models_by_rule() {
        let lambda = wavelength_m(2.4e9);
        let p = Propagation::default();
        let dc = crossover_distance_m(10.0, 8.0, lambda);
        let near = p.gain([0.0, 0.0, 10.0], [100.0, 0.0, 8.0]);
        assert!((near - friis_gain((100.0f64 * 100.0 + 4.0).sqrt(), lambda)).abs() < 1e-20);
        let far = p.gain([0.0, 0.0, 10.0], [dc * 2.0, 0.0, 8.0]);
        assert!((far / two_ray_gain(dc * 2.0, 10.0, 8.0) - 1.0).abs() < 1e-12);
        let fs = Propagation {
            rule: PropagationRule::FreeSpace,
            ..p
        };
        let g = fs.gain([0.0, 0.0, 10.0], [dc * 2.0, 0.0, 8.0]);
        assert!((g / friis_gain((4.0 * dc * dc + 4.0).sqrt(), lambda) - 1.0).abs() < 1e-12);
        let lossy = Propagation {
            system_loss: 2.0,
            ..p
        };
        let gl = lossy.gain([0.0, 0.0, 10.0], [100.0, 0.0, 8.0]);
        assert!((gl * 2.0 / near - 1.0).abs() < 1e-12);
        // Cap at 1: right on top of the station with no height difference.
        assert_eq!(p.gain([0.0, 0.0, 8.0], [0.0, 0.0, 8.0]), 1.0);
    }

    #[test]
    fn two_ray_switch_distances() {
        let lambda = wavelength_m(2.4e9);
        let c = two_ray_switch_distance_m(PropagationRule::Crossover, 10.0, 8.0, lambda).unwrap();
        assert!((c - 8048.04).abs() < 0.01, "{c}");
        let f = two_ray_switch_distance_m(PropagationRule::Fresnel, 10.0, 8.0, lambda).unwrap();
        assert!((f - 2049.42).abs() < 0.01, "{f}");
        assert_eq!(
            two_ray_switch_distance_m(PropagationRule::FreeSpace, 10.0, 8.0, lambda),
            None
        );
        assert_eq!(
            two_ray_switch_distance_m(PropagationRule::TwoRay, 10.0, 8.0, lambda),
            None
        );
        let p = Propagation::default();
        assert_eq!(p.two_ray_switch_m(10.0, 8.0), Some(c));
        // Agrees with the hexagon profile's switch for the switching rules.
        assert_eq!(p.switch_distance_m(10.0, 8.0), c);
    }

    #[test]
    fn validation_names_fields() {
        assert!(Propagation::new(PropagationRule::Fresnel, 2.4e9).is_ok());
        let e = Propagation::new(PropagationRule::Fresnel, -1.0).unwrap_err();
        assert!(e.to_string().contains("frequency_hz"), "{e}");
        let bad = Propagation {
            system_loss: 0.5,
            ..Propagation::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("system_loss"));
    }

    #[test]
    fn rule_serde_names() {
        let names = ["crossover", "fresnel", "free-space", "two-ray"];
        let rules = [
            PropagationRule::Crossover,
            PropagationRule::Fresnel,
            PropagationRule::FreeSpace,
            PropagationRule::TwoRay,
        ];
        for (n, r) in names.iter().zip(rules) {
            assert_eq!(serde_json::to_string(&r).unwrap(), format!("\"{n}\""));
            let v: PropagationRule = serde_json::from_str(&format!("\"{n}\"")).unwrap();
            assert_eq!(v, r);
        }
        assert_eq!(PropagationRule::default(), PropagationRule::Crossover);
    }

    #[test]
    fn quadrature_rules_are_exact_to_their_degree() {
        // Gauss-Legendre 6: exact for x^10 on [-1, 1] (2/11).
        let gl: f64 = GL6.iter().map(|(x, w)| w * x.powi(10)).sum();
        assert!((gl - 2.0 / 11.0).abs() < 1e-14);
        let wsum: f64 = GL6.iter().map(|(_, w)| w).sum();
        assert!((wsum - 2.0).abs() < 1e-14);
        // Radon 7: exact for degree 5 on the reference triangle: mean of u^3 v^2 = 2*3!2!/7!.
        let r: f64 = RADON7
            .iter()
            .map(|(b, w)| w * b[0].powi(3) * b[1].powi(2))
            .sum();
        assert!((r - 2.0 * 6.0 * 2.0 / 5040.0).abs() < 1e-15, "{r}");
        let wsum: f64 = RADON7.iter().map(|(_, w)| w).sum();
        assert!((wsum - 1.0).abs() < 1e-15);
    }
}
