//! Link budget helpers: received power, thermal noise, downlink and uplink SINR, and the
//! combination of the two directions.
//!
//! Powers in dBm are [`Dbm`], ratios [`Db`]; sums of powers are taken in milliwatts.

use crate::error::RadioError;
use crate::units::{Db, Dbm};
use serde::{Deserialize, Serialize};

/// Thermal noise density used by 3GPP evaluations, dBm/Hz (`kT` at 290 K is -173.98 dBm/Hz;
/// TR 36.814 and TR 38.901 calibrations use -174).
pub const THERMAL_NOISE_DENSITY_DBM_PER_HZ: f64 = -174.0;

/// Received power, dBm.
///
/// # Formula
/// `P_r = P_t + G_t + G_r - PL` (dBm, dBi, dBi, dB).
pub fn received_power_dbm(tx_power: Dbm, tx_gain: Db, rx_gain: Db, path_loss: Db) -> Dbm {
    tx_power + tx_gain + rx_gain - path_loss
}

/// Thermal noise power of a receiver, dBm.
///
/// # Formula
/// `N = -174 dBm/Hz + 10 log10(B) + NF`, `B` in Hz. 10 MHz with NF 9 dB: -95.0 dBm.
///
/// # Errors
/// [`RadioError::InvalidParameter`] naming `bandwidth_hz` (finite, > 0) or `noise_figure_db`
/// (finite, ≥ 0).
pub fn thermal_noise_dbm(bandwidth_hz: f64, noise_figure: Db) -> Result<Dbm, RadioError> {
    if !(bandwidth_hz.is_finite() && bandwidth_hz > 0.0) {
        return Err(RadioError::InvalidParameter {
            field: "bandwidth_hz",
            value: bandwidth_hz,
            reason: "must be finite and > 0",
        });
    }
    if !(noise_figure.0.is_finite() && noise_figure.0 >= 0.0) {
        return Err(RadioError::InvalidParameter {
            field: "noise_figure_db",
            value: noise_figure.0,
            reason: "must be finite and >= 0 dB",
        });
    }
    Ok(Dbm(THERMAL_NOISE_DENSITY_DBM_PER_HZ
        + 10.0 * bandwidth_hz.log10()
        + noise_figure.0))
}

/// Load factor of the interfering sectors: the share of time-frequency resources they
/// transmit on, in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct Load(f64);

impl Load {
    /// A validated load.
    ///
    /// # Errors
    /// [`RadioError::InvalidParameter`] naming `load` outside [0, 1] (or NaN).
    pub fn new(load: f64) -> Result<Load, RadioError> {
        if (0.0..=1.0).contains(&load) {
            Ok(Load(load))
        } else {
            Err(RadioError::InvalidParameter {
                field: "load",
                value: load,
                reason: "must be in [0, 1]",
            })
        }
    }

    /// The load as a fraction.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl TryFrom<f64> for Load {
    type Error = RadioError;
    fn try_from(v: f64) -> Result<Load, RadioError> {
        Load::new(v)
    }
}

impl From<Load> for f64 {
    fn from(l: Load) -> f64 {
        l.0
    }
}

/// Interference-plus-noise level of a downlink receiver, dBm.
///
/// # Formula
/// `N + η Σ_k I_k` in milliwatts (`η` the load, `I_k` every other sector's received power),
/// back to dBm.
pub fn noise_plus_interference_dbm<I: IntoIterator<Item = Dbm>>(
    noise: Dbm,
    interferers: I,
    load: Load,
) -> Dbm {
    let i_mw: f64 = interferers.into_iter().map(Dbm::to_mw).sum();
    Dbm::from_mw(noise.to_mw() + load.get() * i_mw)
}

/// Downlink SINR at the UAV, dB.
///
/// # Formula
/// `SINR = S / (N + η Σ_k I_k)`, all in milliwatts: `S` the serving sector's received power,
/// `N` the UAV receiver's thermal noise ([`thermal_noise_dbm`]), `I_k` the received powers of
/// every other sector, `η` their load. 0 interferers: the SNR.
pub fn downlink_sinr<I: IntoIterator<Item = Dbm>>(
    serving: Dbm,
    noise: Dbm,
    interferers: I,
    load: Load,
) -> Db {
    serving - noise_plus_interference_dbm(noise, interferers, load)
}

/// Uplink SINR at the station, dB: the received power of the UAV over the station's
/// noise-plus-interference level (the paper's eq. 9 with its constant `N + I`).
///
/// # Formula
/// `SINR = P_r - (N + I)` (dBm - dBm).
pub fn uplink_sinr(received: Dbm, noise_plus_interference: Dbm) -> Db {
    received - noise_plus_interference
}

/// Which links a message needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum LinkDirection {
    /// The station receives the UAV (the paper).
    #[default]
    Uplink,
    /// The UAV receives its serving sector.
    Downlink,
    /// Both (e.g. a request and its answer).
    Both,
}

/// Loss probability of a message given the loss probabilities of the two directions.
///
/// # Formula
/// Uplink `P_up`; downlink `P_down`; both `1 - (1 - P_up)(1 - P_down)`: the message succeeds only
/// if both frames do, and the two frame outcomes are taken as **independent** (separate noise,
/// fast fading and interference). When the two losses are themselves expectations over a
/// shared LoS state and shadowing, combine inside the expectation instead
/// ([`crate::shadowing::expected_loss_both`]): the independent product of two means understates
/// the correlation of the two directions on the same path.
pub fn combine_loss(direction: LinkDirection, p_loss_up: f64, p_loss_down: f64) -> f64 {
    match direction {
        LinkDirection::Uplink => p_loss_up,
        LinkDirection::Downlink => p_loss_down,
        LinkDirection::Both => 1.0 - (1.0 - p_loss_up) * (1.0 - p_loss_down),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thermal_noise_values() {
        let n = thermal_noise_dbm(10e6, Db(9.0)).unwrap();
        assert!((n.0 - (-95.0)).abs() < 1e-12);
        let n = thermal_noise_dbm(20e6, Db(0.0)).unwrap();
        assert!((n.0 - (-100.989_700_043_360_2)).abs() < 1e-9);
        assert!(thermal_noise_dbm(0.0, Db(9.0))
            .unwrap_err()
            .to_string()
            .contains("bandwidth_hz"));
        assert!(thermal_noise_dbm(1e6, Db(-1.0))
            .unwrap_err()
            .to_string()
            .contains("noise_figure_db"));
    }

    #[test]
    fn downlink_sinr_sums_in_milliwatts() {
        let load = Load::new(0.5).unwrap();
        // Noise -95 dBm; two interferers at -90 dBm (1e-9 mW each) at load 0.5.
        let n = Dbm(-95.0);
        let got = downlink_sinr(Dbm(-80.0), n, [Dbm(-90.0), Dbm(-90.0)], load);
        let want = -80.0 - 10.0 * (10f64.powf(-9.5) + 0.5 * 2e-9).log10();
        assert!((got.0 - want).abs() < 1e-9, "{got:?} {want}");
        // No interferers, or zero load: the SNR.
        assert!((downlink_sinr(Dbm(-80.0), n, [], load).0 - 15.0).abs() < 1e-12);
        let zero = Load::new(0.0).unwrap();
        assert!((downlink_sinr(Dbm(-80.0), n, [Dbm(-60.0)], zero).0 - 15.0).abs() < 1e-12);
        assert!((uplink_sinr(Dbm(-80.0), Dbm(-93.0)).0 - 13.0).abs() < 1e-12);
        assert_eq!(
            received_power_dbm(Dbm(46.0), Db(17.0), Db(0.0), Db(120.0)),
            Dbm(-57.0)
        );
    }

    #[test]
    fn load_range_and_serde() {
        assert!(Load::new(1.5).unwrap_err().to_string().contains("load"));
        assert!(Load::new(f64::NAN).is_err());
        assert!(serde_json::from_str::<Load>("1.2").is_err());
        assert_eq!(serde_json::from_str::<Load>("0.7").unwrap().get(), 0.7);
        assert_eq!(
            serde_json::to_string(&Load::new(0.25).unwrap()).unwrap(),
            "0.25"
        );
    }

    #[test]
    fn directions_combine() {
        assert_eq!(combine_loss(LinkDirection::Uplink, 0.1, 0.3), 0.1);
        assert_eq!(combine_loss(LinkDirection::Downlink, 0.1, 0.3), 0.3);
        assert!((combine_loss(LinkDirection::Both, 0.1, 0.3) - 0.37).abs() < 1e-15);
        assert_eq!(
            serde_json::to_string(&LinkDirection::Both).unwrap(),
            "\"both\""
        );
        assert_eq!(LinkDirection::default(), LinkDirection::Uplink);
    }
}
