//! Terrestrial path loss and LoS probability of 3GPP TR 38.901 (Table 7.4.1-1 and Table 7.4.2-1),
//! for the three outdoor scenarios that TR 36.777 Annex B refers to for low UAV heights: RMa,
//! UMa and UMi-Street Canyon.
//!
//! Conventions of the TR (Table 7.4.1-1, notes 1, 5 and 6): the carrier frequency `f_c` enters
//! the formulas in GHz (here every function takes `frequency_hz` and converts), distances and
//! heights are in metres, `c = 3.0e8 m/s` in the breakpoint distances. `d_2D` is the ground
//! distance, `d_3D = √(d_2D² + (h_BS - h_UT)²)`.
//!
//! The functions here are the bare formulas: they check nothing. The validity ranges
//! (`10 m ≤ d_2D ≤ 5 km` or `10 km`, `1.5 m ≤ h_UT ≤ 22.5 m` or `10 m`, ...) are enforced by
//! [`crate::tr36777::AerialChannel`], which is the entry point.

use crate::units::Db;
use std::f64::consts::PI;

/// Speed of light used by TR 38.901 in its breakpoint distances, m/s (Table 7.4.1-1, notes 1
/// and 5: `c = 3.0 × 10⁸ m/s`).
pub const TR38901_SPEED_OF_LIGHT_M_PER_S: f64 = 3.0e8;

/// Effective environment height `h_E` of UMi-Street Canyon, and the value used here for UMa, m.
///
/// TR 38.901 Table 7.4.1-1 note 1: `h_E = 1 m` for UMi; for UMa `h_E = 1 m` with probability
/// `1/(1 + C(d_2D, h_UT))` and otherwise drawn from `{12, 15, ..., h_UT - 1.5}`. `C = 0` for
/// `h_UT < 13 m`; this deterministic model takes `h_E = 1 m` for UMa at every height (the
/// draw would only matter for 13 m ≤ h_UT ≤ 22.5 m, where it shortens the breakpoint).
pub const EFFECTIVE_ENVIRONMENT_HEIGHT_M: f64 = 1.0;

/// Average building height `h` of RMa, m (TR 38.901 Table 7.4.1-1 default).
pub const RMA_BUILDING_HEIGHT_M: f64 = 5.0;

/// Average street width `W` of RMa, m (TR 38.901 Table 7.4.1-1 default).
pub const RMA_STREET_WIDTH_M: f64 = 20.0;

/// A path loss with the standard deviation of its log-normal shadow fading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathLoss {
    /// Median path loss, dB.
    pub loss_db: Db,
    /// Standard deviation of the shadow fading, dB.
    pub sigma_db: Db,
}

/// 3-D distance, m: `d_3D = √(d_2D² + (h_BS - h_UT)²)`.
pub fn distance_3d_m(d2d_m: f64, h_bs_m: f64, h_ut_m: f64) -> f64 {
    d2d_m.hypot(h_bs_m - h_ut_m)
}

/// `20 log10(40π f_c / 3)` with `f_c` in GHz: the free-space loss at 1 m with `c = 3e8 m/s`,
/// dB (32.44 dB at 1 GHz).
pub fn free_space_intercept_db(frequency_hz: f64) -> f64 {
    20.0 * (40.0 * PI * (frequency_hz / 1e9) / 3.0).log10()
}

/// Free-space path loss as TR 38.901 and TR 36.777 write it, dB.
///
/// # Formula
/// `PL_FS = 20 log10(40π d_3D f_c / 3)`, `f_c` in GHz, `d_3D` in m (that is, `20 log10(4π d / λ)`
/// with `c = 3e8 m/s`). 1000 m at 2 GHz: 98.46 dB.
pub fn free_space_db(d3d_m: f64, frequency_hz: f64) -> Db {
    Db(free_space_intercept_db(frequency_hz) + 20.0 * d3d_m.log10())
}

/// RMa breakpoint distance, m (TR 38.901 Table 7.4.1-1, note 5).
///
/// # Formula
/// `d_BP = 2π h_BS h_UT f_c / c`, `f_c` in Hz, `c = 3e8 m/s`. 35 m, 1.5 m, 0.7 GHz: 769.7 m.
pub fn rma_breakpoint_distance_m(h_bs_m: f64, h_ut_m: f64, frequency_hz: f64) -> f64 {
    2.0 * PI * h_bs_m * h_ut_m * frequency_hz / TR38901_SPEED_OF_LIGHT_M_PER_S
}

/// UMa / UMi-Street Canyon breakpoint distance with effective antenna heights, m (TR 38.901
/// Table 7.4.1-1, note 1).
///
/// # Formula
/// `d'_BP = 4 h'_BS h'_UT f_c / c`, `h' = h - h_E` ([`EFFECTIVE_ENVIRONMENT_HEIGHT_M`]), `f_c`
/// in Hz, `c = 3e8 m/s`. 25 m, 1.5 m, 2 GHz: 320 m.
pub fn effective_breakpoint_distance_m(h_bs_m: f64, h_ut_m: f64, frequency_hz: f64) -> f64 {
    let h_e = EFFECTIVE_ENVIRONMENT_HEIGHT_M;
    4.0 * (h_bs_m - h_e) * (h_ut_m - h_e) * frequency_hz / TR38901_SPEED_OF_LIGHT_M_PER_S
}

/// RMa LoS probability (TR 38.901 Table 7.4.2-1).
///
/// # Formula
/// `1` for `d_2D ≤ 10 m`, else `exp(-(d_2D - 10) / 1000)`. (Public code with `/100` is wrong.)
pub fn rma_los_probability(d2d_m: f64) -> f64 {
    if d2d_m <= 10.0 {
        1.0
    } else {
        (-(d2d_m - 10.0) / 1000.0).exp()
    }
}

/// UMi-Street Canyon LoS probability (TR 38.901 Table 7.4.2-1).
///
/// # Formula
/// `1` for `d_2D ≤ 18 m`, else `18/d_2D + exp(-d_2D/36) (1 - 18/d_2D)`.
pub fn umi_los_probability(d2d_m: f64) -> f64 {
    if d2d_m <= 18.0 {
        1.0
    } else {
        let r = 18.0 / d2d_m;
        r + (-d2d_m / 36.0).exp() * (1.0 - r)
    }
}

/// UMa LoS probability (TR 38.901 Table 7.4.2-1).
///
/// # Formula
/// `1` for `d_2D ≤ 18 m`, else
/// `[18/d_2D + exp(-d_2D/63)(1 - 18/d_2D)] (1 + C'(h_UT) (5/4) (d_2D/100)³ exp(-d_2D/150))`
/// with `C'(h_UT) = 0` for `h_UT ≤ 13 m` and `((h_UT - 13)/10)^1.5` for `13 m < h_UT ≤ 23 m`.
pub fn uma_los_probability(d2d_m: f64, h_ut_m: f64) -> f64 {
    if d2d_m <= 18.0 {
        return 1.0;
    }
    let r = 18.0 / d2d_m;
    let base = r + (-d2d_m / 63.0).exp() * (1.0 - r);
    let c = if h_ut_m <= 13.0 {
        0.0
    } else {
        ((h_ut_m - 13.0) / 10.0).powf(1.5)
    };
    base * (1.0 + c * 1.25 * (d2d_m / 100.0).powi(3) * (-d2d_m / 150.0).exp())
}

/// RMa `PL_1` at 3-D distance `d` (TR 38.901 Table 7.4.1-1), dB.
fn rma_pl1_db(d_m: f64, frequency_hz: f64) -> f64 {
    let h = RMA_BUILDING_HEIGHT_M;
    let hp = h.powf(1.72);
    free_space_intercept_db(frequency_hz) + 20.0 * d_m.log10() + (0.03 * hp).min(10.0) * d_m.log10()
        - (0.044 * hp).min(14.77)
        + 0.002 * h.log10() * d_m
}

/// RMa LoS path loss (TR 38.901 Table 7.4.1-1), with `h = 5 m`, `W = 20 m`.
///
/// # Formula
/// `PL_1 = 20 log10(40π d_3D f_c/3) + min(0.03 h^1.72, 10) log10(d_3D) - min(0.044 h^1.72, 14.77)
/// + 0.002 log10(h) d_3D` for `d_2D ≤ d_BP` (σ_SF = 4 dB);
/// `PL_2 = PL_1(d_BP) + 40 log10(d_3D / d_BP)` beyond (σ_SF = 6 dB), `d_BP` from
/// [`rma_breakpoint_distance_m`]; `PL_1(d_BP)` is `PL_1` evaluated at distance `d_BP` (as ns-3's
/// `ThreeGppRmaPropagationLossModel` does).
pub fn rma_los(d2d_m: f64, h_bs_m: f64, h_ut_m: f64, frequency_hz: f64) -> PathLoss {
    let d3d = distance_3d_m(d2d_m, h_bs_m, h_ut_m);
    let d_bp = rma_breakpoint_distance_m(h_bs_m, h_ut_m, frequency_hz);
    if d2d_m <= d_bp {
        PathLoss {
            loss_db: Db(rma_pl1_db(d3d, frequency_hz)),
            sigma_db: Db(4.0),
        }
    } else {
        PathLoss {
            loss_db: Db(rma_pl1_db(d_bp, frequency_hz) + 40.0 * (d3d / d_bp).log10()),
            sigma_db: Db(6.0),
        }
    }
}

/// RMa NLoS path loss (TR 38.901 Table 7.4.1-1), with `h = 5 m`, `W = 20 m`; σ_SF = 8 dB.
///
/// # Formula
/// `PL = max(PL_RMa-LOS, PL')`,
/// `PL' = 161.04 - 7.1 log10(W) + 7.5 log10(h) - (24.37 - 3.7 (h/h_BS)²) log10(h_BS)
/// + (43.42 - 3.1 log10(h_BS)) (log10(d_3D) - 3) + 20 log10(f_c) - (3.2 (log10(11.75 h_UT))² - 4.97)`.
pub fn rma_nlos(d2d_m: f64, h_bs_m: f64, h_ut_m: f64, frequency_hz: f64) -> PathLoss {
    let d3d = distance_3d_m(d2d_m, h_bs_m, h_ut_m);
    let (h, w) = (RMA_BUILDING_HEIGHT_M, RMA_STREET_WIDTH_M);
    let fc = frequency_hz / 1e9;
    let lt = (11.75 * h_ut_m).log10();
    let nlos = 161.04 - 7.1 * w.log10() + 7.5 * h.log10()
        - (24.37 - 3.7 * (h / h_bs_m).powi(2)) * h_bs_m.log10()
        + (43.42 - 3.1 * h_bs_m.log10()) * (d3d.log10() - 3.0)
        + 20.0 * fc.log10()
        - (3.2 * lt * lt - 4.97);
    let los = rma_los(d2d_m, h_bs_m, h_ut_m, frequency_hz).loss_db.0;
    PathLoss {
        loss_db: Db(los.max(nlos)),
        sigma_db: Db(8.0),
    }
}

/// UMa LoS path loss (TR 38.901 Table 7.4.1-1); σ_SF = 4 dB.
///
/// # Formula
/// `PL_1 = 28.0 + 22 log10(d_3D) + 20 log10(f_c)` for `d_2D ≤ d'_BP`;
/// `PL_2 = 28.0 + 40 log10(d_3D) + 20 log10(f_c) - 9 log10(d'_BP² + (h_BS - h_UT)²)` beyond,
/// `d'_BP` from [`effective_breakpoint_distance_m`].
pub fn uma_los(d2d_m: f64, h_bs_m: f64, h_ut_m: f64, frequency_hz: f64) -> PathLoss {
    let d3d = distance_3d_m(d2d_m, h_bs_m, h_ut_m);
    let d_bp = effective_breakpoint_distance_m(h_bs_m, h_ut_m, frequency_hz);
    let f = 20.0 * (frequency_hz / 1e9).log10();
    let loss = if d2d_m <= d_bp {
        28.0 + 22.0 * d3d.log10() + f
    } else {
        let dz = h_bs_m - h_ut_m;
        28.0 + 40.0 * d3d.log10() + f - 9.0 * (d_bp * d_bp + dz * dz).log10()
    };
    PathLoss {
        loss_db: Db(loss),
        sigma_db: Db(4.0),
    }
}

/// UMa NLoS path loss (TR 38.901 Table 7.4.1-1); σ_SF = 6 dB.
///
/// # Formula
/// `PL = max(PL_UMa-LOS, PL')`, `PL' = 13.54 + 39.08 log10(d_3D) + 20 log10(f_c) - 0.6 (h_UT - 1.5)`.
pub fn uma_nlos(d2d_m: f64, h_bs_m: f64, h_ut_m: f64, frequency_hz: f64) -> PathLoss {
    let d3d = distance_3d_m(d2d_m, h_bs_m, h_ut_m);
    let nlos =
        13.54 + 39.08 * d3d.log10() + 20.0 * (frequency_hz / 1e9).log10() - 0.6 * (h_ut_m - 1.5);
    let los = uma_los(d2d_m, h_bs_m, h_ut_m, frequency_hz).loss_db.0;
    PathLoss {
        loss_db: Db(los.max(nlos)),
        sigma_db: Db(6.0),
    }
}

/// UMi-Street Canyon LoS path loss (TR 38.901 Table 7.4.1-1); σ_SF = 4 dB.
///
/// # Formula
/// `PL_1 = 32.4 + 21 log10(d_3D) + 20 log10(f_c)` for `d_2D ≤ d'_BP`;
/// `PL_2 = 32.4 + 40 log10(d_3D) + 20 log10(f_c) - 9.5 log10(d'_BP² + (h_BS - h_UT)²)` beyond.
pub fn umi_los(d2d_m: f64, h_bs_m: f64, h_ut_m: f64, frequency_hz: f64) -> PathLoss {
    let d3d = distance_3d_m(d2d_m, h_bs_m, h_ut_m);
    let d_bp = effective_breakpoint_distance_m(h_bs_m, h_ut_m, frequency_hz);
    let f = 20.0 * (frequency_hz / 1e9).log10();
    let loss = if d2d_m <= d_bp {
        32.4 + 21.0 * d3d.log10() + f
    } else {
        let dz = h_bs_m - h_ut_m;
        32.4 + 40.0 * d3d.log10() + f - 9.5 * (d_bp * d_bp + dz * dz).log10()
    };
    PathLoss {
        loss_db: Db(loss),
        sigma_db: Db(4.0),
    }
}

/// UMi-Street Canyon NLoS path loss (TR 38.901 Table 7.4.1-1); σ_SF = 7.82 dB.
///
/// # Formula
/// `PL = max(PL_UMi-LOS, PL')`,
/// `PL' = 35.3 log10(d_3D) + 22.4 + 21.3 log10(f_c) - 0.3 (h_UT - 1.5)`.
pub fn umi_nlos(d2d_m: f64, h_bs_m: f64, h_ut_m: f64, frequency_hz: f64) -> PathLoss {
    let d3d = distance_3d_m(d2d_m, h_bs_m, h_ut_m);
    let nlos =
        35.3 * d3d.log10() + 22.4 + 21.3 * (frequency_hz / 1e9).log10() - 0.3 * (h_ut_m - 1.5);
    let los = umi_los(d2d_m, h_bs_m, h_ut_m, frequency_hz).loss_db.0;
    PathLoss {
        loss_db: Db(los.max(nlos)),
        sigma_db: Db(7.82),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn breakpoints() {
        assert!(close(
            rma_breakpoint_distance_m(35.0, 1.5, 0.7e9),
            769.690,
            1e-3
        ));
        assert!(close(
            effective_breakpoint_distance_m(25.0, 1.5, 2e9),
            320.0,
            1e-9
        ));
        assert!(close(
            effective_breakpoint_distance_m(10.0, 1.5, 2e9),
            120.0,
            1e-9
        ));
    }

    #[test]
    fn los_probabilities_hand_values() {
        assert_eq!(rma_los_probability(10.0), 1.0);
        assert!(close(rma_los_probability(1010.0), (-1.0f64).exp(), 1e-15));
        assert_eq!(umi_los_probability(18.0), 1.0);
        // 18/100 + exp(-100/36) * 0.82
        assert!(close(umi_los_probability(100.0), 0.230_984_75, 1e-6));
        // UMa, h_UT <= 13 m: 18/100 + exp(-100/63) * 0.82
        assert!(close(uma_los_probability(100.0, 1.5), 0.347_670_84, 1e-6));
        // UMa, h_UT = 20 m: C' = 0.7^1.5; times (1 + C' 1.25 exp(-2/3))
        let c = 0.7f64.powf(1.5);
        let want = 0.347_670_84 * (1.0 + c * 1.25 * (-100.0f64 / 150.0).exp());
        assert!(close(uma_los_probability(100.0, 20.0), want, 1e-6));
    }

    #[test]
    fn path_losses_hand_values() {
        // UMa LoS, 200 m, 25 m / 1.5 m, 2 GHz (before the 320 m breakpoint).
        let d3 = (200.0f64 * 200.0 + 23.5 * 23.5).sqrt();
        let want = 28.0 + 22.0 * d3.log10() + 20.0 * 2f64.log10();
        assert!(close(uma_los(200.0, 25.0, 1.5, 2e9).loss_db.0, want, 1e-9));
        // Beyond the breakpoint: PL_2; continuous at d'_BP to within the d_3D/d_2D difference.
        let a = uma_los(320.0, 25.0, 1.5, 2e9).loss_db.0;
        let b = uma_los(320.0 + 1e-9, 25.0, 1.5, 2e9).loss_db.0;
        assert!(close(a, b, 0.05), "{a} {b}");
        // FSPL at 1000 m, 2 GHz.
        assert!(close(free_space_db(1000.0, 2e9).0, 98.463, 1e-3));
        // NLoS is never below LoS.
        for d in [20.0, 100.0, 500.0, 2000.0, 4900.0] {
            assert!(uma_nlos(d, 25.0, 1.5, 2e9).loss_db.0 >= uma_los(d, 25.0, 1.5, 2e9).loss_db.0);
            assert!(umi_nlos(d, 10.0, 1.5, 2e9).loss_db.0 >= umi_los(d, 10.0, 1.5, 2e9).loss_db.0);
            assert!(
                rma_nlos(d, 35.0, 1.5, 0.7e9).loss_db.0 >= rma_los(d, 35.0, 1.5, 0.7e9).loss_db.0
            );
        }
        assert_eq!(rma_los(100.0, 35.0, 1.5, 0.7e9).sigma_db, Db(4.0));
        assert_eq!(rma_los(1000.0, 35.0, 1.5, 0.7e9).sigma_db, Db(6.0));
        assert_eq!(umi_nlos(100.0, 10.0, 1.5, 2e9).sigma_db, Db(7.82));
    }
}
