//! The rows of a loss map: one AU's values ([`AuCoverage`]) and, for cellular models, their
//! distribution over the large-scale states ([`CellStates`]). `coverage` (the paper's models),
//! `cellular` (the 3GPP models) and `networks` (several networks) all make them.

use serde::Serialize;
use trackplan_hex::AuId;

/// One AU of the loss map; the fields are the columns of `trackplan coverage`'s output.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AuCoverage {
    /// The AU.
    pub id: AuId,
    /// Axial column of the AU's hexagon.
    pub q: i32,
    /// Axial row of the AU's hexagon.
    pub r: i32,
    /// Centre of the AU, metres east.
    pub x_m: f64,
    /// Centre of the AU, metres north.
    pub y_m: f64,
    /// Index of the serving station in the scenario's list.
    pub serving_bs: usize,
    /// Mean received power over the hexagon from the serving station, dBm.
    pub rx_power_dbm: f64,
    /// SINR of the serving station's link (eq. 9), dB.
    pub sinr_db: f64,
    /// Index of the MCS in the AMC table; `None`: no link (SINR below the lowest threshold).
    pub mcs: Option<usize>,
    /// Bit error rate at that MCS (eq. 10-11); 0.5 without a link.
    pub ber: f64,
    /// Probability that a position message arrives (eq. 12).
    pub frame_success: f64,
    /// `P_i = 1 - P_succ`.
    pub p_loss: f64,
    /// Cellular models: the serving sector of the serving station.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub serving_sector: Option<usize>,
    /// Cellular models: the LoS probability of the serving link.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_los: Option<f64>,
    /// Cellular models: the distribution over the large-scale states.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub states: Option<CellStates>,
}

/// The state columns of a cellular AU in the loss map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CellStates {
    /// 10th percentile of the SINR over the states (downlink, or uplink for `uplink`), dB.
    pub sinr_p10_db: f64,
    /// Median of that SINR, dB.
    pub sinr_p50_db: f64,
    /// Share of the states served by `serving_bs` / `serving_sector`.
    pub serving_share: f64,
    /// Standard error of `p_loss` (Monte Carlo over the states).
    pub p_loss_se: f64,
}
