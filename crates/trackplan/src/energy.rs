//! The propulsion energy of a rotary-wing drone, after Zeng, Xu and Zhang, "Energy Minimization for
//! Wireless Communication With Rotary-Wing UAV", IEEE Transactions on Wireless Communications 18(4),
//! 2019, pp. 2329-2345, doi:10.1109/TWC.2019.2902559 (arXiv:1804.02238), eq. (12) and Table I.
//!
//! The power to fly level at speed `V` is
//!
//! ```text
//! P(V) = P0 (1 + 3 V^2 / U_tip^2)                                 blade profile
//!      + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^(1/2)     induced
//!      + d0 rho s A V^3 / 2                                        parasite
//! P0 = delta / 8 rho s A Omega^3 R^3,  Pi = (1 + k) W^(3/2) / sqrt(2 rho A),  v0 = sqrt(W / (2 rho A))
//! ```
//!
//! with the paper's Table I as the default ([`RotorParams::default`]): W = 20 N, rho = 1.225 kg/m^3,
//! R = 0.4 m, A = 0.503 m^2, Omega = 300 rad/s, U_tip = 120 m/s, s = 0.05, d0 = 0.6, delta = 0.012,
//! k = 0.1, which give P0 = 79.86 W, Pi = 88.63 W, a hover power of 168.48 W, the least power near
//! 10.2 m/s and the least energy per metre near 18.3 m/s.
//!
//! The paper models level flight only. trackplan adds, for vertical moves, the power to lift the
//! weight: a climb at rate `v_z` costs `P(0) + W v_z` (hovering plus the rate of potential energy); a
//! descent costs `P(0)` and recovers nothing (rotors do not regenerate; the descent is flown with the
//! hover power, a conservative choice). A position message costs its radio energy on top
//! ([`message_energy_j`]).

use serde::Serialize;

/// Standard gravity, m/s^2 (ISO 80000-3).
pub const STANDARD_GRAVITY_M_PER_S2: f64 = 9.806_65;

/// The rotor and airframe parameters of the propulsion model (Zeng, Xu and Zhang 2019, Table I).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RotorParams {
    /// Aircraft weight `W` (mass times g, payload included), N.
    pub weight_n: f64,
    /// Air density `rho`, kg/m^3.
    pub air_density_kg_per_m3: f64,
    /// Rotor radius `R`, m.
    pub rotor_radius_m: f64,
    /// Rotor disc area `A`, m^2.
    pub rotor_disc_area_m2: f64,
    /// Blade angular velocity `Omega`, rad/s.
    pub blade_angular_velocity_rad_per_s: f64,
    /// Tip speed of the rotor blade `U_tip`, m/s.
    pub tip_speed_m_per_s: f64,
    /// Rotor solidity `s` (blade area over disc area).
    pub rotor_solidity: f64,
    /// Fuselage drag ratio `d0`.
    pub fuselage_drag_ratio: f64,
    /// Profile drag coefficient `delta`.
    pub profile_drag_coefficient: f64,
    /// Incremental correction factor to induced power `k`.
    pub induced_power_correction: f64,
}

impl Default for RotorParams {
    fn default() -> Self {
        RotorParams {
            weight_n: 20.0,
            air_density_kg_per_m3: 1.225,
            rotor_radius_m: 0.4,
            rotor_disc_area_m2: 0.503,
            blade_angular_velocity_rad_per_s: 300.0,
            tip_speed_m_per_s: 120.0,
            rotor_solidity: 0.05,
            fuselage_drag_ratio: 0.6,
            profile_drag_coefficient: 0.012,
            induced_power_correction: 0.1,
        }
    }
}

impl RotorParams {
    /// The same rotor carrying a total mass of `mass_kg` (airframe plus payload): `W = m g`.
    pub fn with_mass_kg(self, mass_kg: f64) -> RotorParams {
        RotorParams {
            weight_n: mass_kg * STANDARD_GRAVITY_M_PER_S2,
            ..self
        }
    }

    /// Blade profile power in hover, `P0 = delta / 8 rho s A Omega^3 R^3`, W.
    pub fn blade_profile_power_w(&self) -> f64 {
        self.profile_drag_coefficient / 8.0
            * self.air_density_kg_per_m3
            * self.rotor_solidity
            * self.rotor_disc_area_m2
            * self.blade_angular_velocity_rad_per_s.powi(3)
            * self.rotor_radius_m.powi(3)
    }

    /// Induced power in hover, `Pi = (1 + k) W^(3/2) / sqrt(2 rho A)`, W.
    pub fn induced_power_w(&self) -> f64 {
        (1.0 + self.induced_power_correction) * self.weight_n.powf(1.5)
            / (2.0 * self.air_density_kg_per_m3 * self.rotor_disc_area_m2).sqrt()
    }

    /// Mean rotor induced velocity in hover, `v0 = sqrt(W / (2 rho A))`, m/s.
    pub fn hover_induced_velocity_m_per_s(&self) -> f64 {
        (self.weight_n / (2.0 * self.air_density_kg_per_m3 * self.rotor_disc_area_m2)).sqrt()
    }

    /// Propulsion power of level flight at speed `v_m_per_s` >= 0, eq. (12), W.
    pub fn level_power_w(&self, v_m_per_s: f64) -> f64 {
        let v = v_m_per_s;
        let p0 = self.blade_profile_power_w();
        let pi = self.induced_power_w();
        let v0 = self.hover_induced_velocity_m_per_s();
        let blade = p0 * (1.0 + 3.0 * v * v / self.tip_speed_m_per_s.powi(2));
        let r = (v / v0).powi(2);
        // sqrt(1 + r^2/4) - r/2, written as 1 / (sqrt(1 + r^2/4) + r/2) to stay exact at high speed.
        let induced = pi * (1.0 / ((1.0 + r * r / 4.0).sqrt() + r / 2.0)).sqrt();
        let parasite = 0.5
            * self.fuselage_drag_ratio
            * self.air_density_kg_per_m3
            * self.rotor_solidity
            * self.rotor_disc_area_m2
            * v.powi(3);
        blade + induced + parasite
    }

    /// Hover power `P(0) = P0 + Pi`, W.
    pub fn hover_power_w(&self) -> f64 {
        self.level_power_w(0.0)
    }

    /// Power of a vertical move at rate `rate_m_per_s` (> 0 climbing, < 0 descending), W: hover plus
    /// `W v_z` when climbing, hover alone when descending (nothing is recovered).
    pub fn vertical_power_w(&self, rate_m_per_s: f64) -> f64 {
        self.hover_power_w() + self.weight_n * rate_m_per_s.max(0.0)
    }

    /// Energy of a level move of `length_m` at `v_m_per_s` > 0: `P(V) length / V`, J.
    pub fn level_energy_j(&self, length_m: f64, v_m_per_s: f64) -> f64 {
        self.level_power_w(v_m_per_s) * length_m / v_m_per_s
    }

    /// Energy of a vertical move of `height_m` (> 0 up, < 0 down) at `rate_m_per_s` > 0 (the climb
    /// or descent rate, a magnitude), J.
    pub fn vertical_energy_j(&self, height_m: f64, rate_m_per_s: f64) -> f64 {
        let time_s = height_m.abs() / rate_m_per_s;
        self.vertical_power_w(rate_m_per_s * height_m.signum()) * time_s
    }
}

/// The time of a terrain-following move, s: a horizontal `length_m` at speed `v_m_per_s` while
/// the altitude changes by `dz_m` (> 0 up), the vertical speed capped by `climb_m_per_s` and
/// `descent_m_per_s` (magnitudes, > 0):
///
/// ```text
/// t = max(L / V, dz / v_climb, -dz / v_descent)
/// ```
///
/// The autopilot flies the straight line between two waypoints at the horizontal speed unless the
/// slope asks for a vertical speed above its climb or descent rate; it then slows along the track
/// so that neither limit is passed (ArduPilot `AC_WPNav` with `WPNAV_SPEED`, `WPNAV_SPEED_UP` and
/// `WPNAV_SPEED_DN`; PX4 `MPC_XY_CRUISE`, `MPC_Z_V_AUTO_UP` and `MPC_Z_V_AUTO_DN`). Acceleration
/// is left out, as for every move of the graph.
pub fn terrain_move_time_s(
    length_m: f64,
    v_m_per_s: f64,
    dz_m: f64,
    climb_m_per_s: f64,
    descent_m_per_s: f64,
) -> f64 {
    let vertical_s = if dz_m > 0.0 {
        dz_m / climb_m_per_s
    } else {
        -dz_m / descent_m_per_s
    };
    (length_m / v_m_per_s).max(vertical_s)
}

impl RotorParams {
    /// The time, s, and energy, J, of a terrain-following move (see [`terrain_move_time_s`]):
    ///
    /// ```text
    /// E = P(L / t) t + W max(dz, 0)
    /// ```
    ///
    /// the level power (eq. 12) at the horizontal speed flown, `L / t`, plus the rate of potential
    /// energy: the work-energy form Zeng, Xu and Zhang 2019 give for a UAV that climbs or descends
    /// (Section II: the propulsion energy plus `m g` times the change of altitude; the kinetic
    /// term is 0 between two points flown at one speed). As for [`Self::vertical_energy_j`], the
    /// power is taken at the horizontal speed and a descent recovers nothing. With `dz = 0` (or a
    /// slope the horizontal speed rules) the horizontal speed is `V` itself, so the move costs
    /// [`Self::level_energy_j`] plus `W max(dz, 0)`.
    pub fn terrain_move(
        &self,
        length_m: f64,
        v_m_per_s: f64,
        dz_m: f64,
        climb_m_per_s: f64,
        descent_m_per_s: f64,
    ) -> (f64, f64) {
        let level_s = length_m / v_m_per_s;
        let time_s = terrain_move_time_s(length_m, v_m_per_s, dz_m, climb_m_per_s, descent_m_per_s);
        let horizontal_j = if time_s > level_s {
            self.level_power_w(length_m / time_s) * time_s
        } else {
            self.level_energy_j(length_m, v_m_per_s)
        };
        (time_s, horizontal_j + self.weight_n * dz_m.max(0.0))
    }
}

/// Radio energy of one position message: transmit power times airtime, `10^(P_dBm / 10) / 1000 *
/// bits / rate`, J. `rate_bps` is the PHY rate the message is sent at.
pub fn message_energy_j(tx_power_dbm: f64, message_bits: f64, rate_bps: f64) -> f64 {
    10f64.powf(tx_power_dbm / 10.0) / 1000.0 * message_bits / rate_bps
}

/// Joules in `wh` watt-hours (3600 J per Wh).
pub fn wh_to_j(wh: f64) -> f64 {
    wh * 3600.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Golden-section search for the minimum of a unimodal `f` on `[lo, hi]`.
    fn argmin(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
        let g = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..200 {
            let (a, b) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if f(a) < f(b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        (lo + hi) / 2.0
    }

    #[test]
    fn table_i_gives_the_published_powers() {
        // Zeng, Xu and Zhang 2019, Section II: P0 = 79.86 W, Pi = 88.63 W, hover 168.48 W.
        let p = RotorParams::default();
        assert!(
            (p.blade_profile_power_w() - 79.86).abs() < 0.005,
            "{}",
            p.blade_profile_power_w()
        );
        assert!(
            (p.induced_power_w() - 88.63).abs() < 0.005,
            "{}",
            p.induced_power_w()
        );
        assert!(
            (p.hover_power_w() - 168.48).abs() < 0.01,
            "{}",
            p.hover_power_w()
        );
        assert!((p.hover_induced_velocity_m_per_s() - 4.03).abs() < 0.005);
    }

    #[test]
    fn least_power_and_least_energy_speeds_are_the_published_ones() {
        let p = RotorParams::default();
        // Fig. 2 of the paper: V_mp ~ 10.2 m/s, V_me ~ 18.3 m/s.
        let v_mp = argmin(|v| p.level_power_w(v), 0.0, 40.0);
        assert!((v_mp - 10.2).abs() < 0.1, "{v_mp}");
        let v_me = argmin(|v| p.level_power_w(v) / v, 1.0, 40.0);
        assert!((v_me - 18.3).abs() < 0.1, "{v_me}");
    }

    #[test]
    fn induced_term_matches_the_direct_form_and_mass_sets_the_weight() {
        let p = RotorParams::default();
        let v0 = p.hover_induced_velocity_m_per_s();
        for v in [0.0f64, 3.0, 10.0, 25.0] {
            let direct = p.induced_power_w()
                * ((1.0 + v.powi(4) / (4.0 * v0.powi(4))).sqrt() - v * v / (2.0 * v0 * v0)).sqrt();
            let blade = p.blade_profile_power_w() * (1.0 + 3.0 * v * v / 120f64.powi(2));
            let parasite = 0.5 * 0.6 * 1.225 * 0.05 * 0.503 * v.powi(3);
            assert!((p.level_power_w(v) - (direct + blade + parasite)).abs() < 1e-9);
        }
        let heavy = p.with_mass_kg(3.0);
        assert!((heavy.weight_n - 29.41995).abs() < 1e-9);
        assert!(heavy.hover_power_w() > p.hover_power_w());
        // A payload does not change the blade profile power.
        assert_eq!(heavy.blade_profile_power_w(), p.blade_profile_power_w());
    }

    #[test]
    fn a_terrain_following_move_is_ruled_by_the_slower_axis_and_pays_the_climb() {
        let p = RotorParams::default();
        // A move between AU centres at a = 10 m: L = sqrt(3) 10 = 17.3205 m.
        let l = 3f64.sqrt() * 10.0;
        // Flat: the level move, exactly.
        let (t, e) = p.terrain_move(l, 10.0, 0.0, 3.0, 2.0);
        assert_eq!((t, e), (l / 10.0, p.level_energy_j(l, 10.0)));
        // 2 m up: 0.667 s of climb < 1.732 s of flight, so the time is the level one and the
        // climb adds m g h = 20 N x 2 m = 40 J.
        let (t, e) = p.terrain_move(l, 10.0, 2.0, 3.0, 2.0);
        assert!((t - 1.732_050_8).abs() < 1e-6, "{t}");
        assert!((e - (p.level_energy_j(l, 10.0) + 40.0)).abs() < 1e-9);
        // 9 m up: 3 s at the 3 m/s climb rate; the drone flies 17.32 m in 3 s, 5.7735 m/s.
        // By hand (Table I): P0 = 79.856 W, Pi = 88.628 W, v0 = 4.0285 m/s,
        // blade 79.856 (1 + 3 x 33.333 / 14400) = 80.411 W, induced
        // 88.628 (sqrt(1 + 5.7735^4 / (4 x 4.0285^4)) - 5.7735^2 / (2 x 4.0285^2))^(1/2) = 56.503 W,
        // parasite 0.5 x 0.6 x 1.225 x 0.05 x 0.503 x 5.7735^3 = 1.7787 W: 138.693 W x 3 s =
        // 416.08 J, plus 20 N x 9 m = 180 J.
        let (t, e) = p.terrain_move(l, 10.0, 9.0, 3.0, 2.0);
        assert!((t - 3.0).abs() < 1e-12, "{t}");
        assert!((e - (416.08 + 180.0)).abs() < 0.01, "{e}");
        // 9 m down at 2 m/s: 4.5 s at 3.849 m/s, nothing recovered.
        let (t, e) = p.terrain_move(l, 10.0, -9.0, 3.0, 2.0);
        assert!((t - 4.5).abs() < 1e-12);
        assert!((e - p.level_power_w(l / 4.5) * 4.5).abs() < 1e-9);
        assert_eq!(terrain_move_time_s(l, 10.0, -2.0, 3.0, 2.0), l / 10.0);
    }

    #[test]
    fn climbing_lifts_the_weight_and_descending_recovers_nothing() {
        let p = RotorParams::default();
        // 30 m up at 3 m/s: 10 s of hover plus m g h = 20 N x 30 m.
        let up = p.vertical_energy_j(30.0, 3.0);
        assert!((up - (10.0 * p.hover_power_w() + 600.0)).abs() < 1e-9);
        let down = p.vertical_energy_j(-30.0, 3.0);
        assert!((down - 10.0 * p.hover_power_w()).abs() < 1e-9);
        // 8.66 m level at 10 m/s.
        let level = p.level_energy_j(8.66, 10.0);
        assert!((level - p.level_power_w(10.0) * 0.866).abs() < 1e-9);
        // 20 dBm for 1600 bits at 6.5 Mb/s: 0.1 W x 246 us.
        assert!((message_energy_j(20.0, 1600.0, 6.5e6) - 0.1 * 1600.0 / 6.5e6).abs() < 1e-15);
        assert_eq!(wh_to_j(1.0), 3600.0);
    }
}
