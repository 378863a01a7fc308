//! trackplan-radio: the radio model of trackplan (`docs/model.md` sections 2-3 and 9; Bekhti et al., Wireless Days
//! 2016, Section 3.3, eq. 2-16).
//!
//! - `units`: [`Dbm`] and [`Db`] newtypes, wavelength.
//! - `propagation`: Friis (eq. 3), two-ray (standard form, not eq. 4 as printed), the switch
//!   rules, and the mean gain over a hexagonal Area Unit (eq. 5-8).
//! - `link`: AMC (802.11n MCS0-7), Es/N0, BER (eq. 10-11), frame success (eq. 12 or the ns-3
//!   NIST model), `N_max` (eq. 15) and move loss (eq. 16).
//!
//! Cellular models (3GPP), beside the paper's:
//! - `tr36777`: the aerial channels RMa-AV, UMa-AV, UMi-AV of TR 36.777 Annex B (LoS
//!   probability, LoS / NLoS path loss, shadow-fading σ), [`AerialChannel`]; over
//! - `tr38901`: the terrestrial TR 38.901 formulas the annex uses for low UAVs.
//! - `validity`: validity ranges, refused or clamped ([`RangePolicy`]).
//! - `shadowing`: the expected frame loss over the LoS state and log-normal shadowing.
//! - `antenna`: the TR 38.901 sector element, downtilt, vertical array, [`Sector`].
//! - `budget`: kTB noise, downlink / uplink SINR, [`LinkDirection`].
//! - `lte`: the TS 36.213 CQI table as an AMC preset with a BLER model.
//! - `harq`: the message's link layer: Q_out, CQI selection, transport blocks, HARQ.
//! - `draws`: seeded draws of the large-scale states (SplitMix64, normal quantiles).
//!
//! Everything is a pure function: no I/O, no printing, no global state. Configuration errors
//! are [`RadioError`]s naming the field.

// Libraries print nothing and touch no files (ARCHITECTURE.md); `crates/clippy.toml` lists the
// file functions these deny.
#![deny(
    clippy::print_stdout,
    clippy::print_stderr,
    clippy::disallowed_methods,
    clippy::disallowed_types
)]
#![deny(missing_docs)]
// Every type a public item mentions can be named by its callers.
#![warn(unnameable_types)]

mod antenna;
mod budget;
mod diffraction;
mod draws;
mod error;
mod harq;
mod link;
mod lte;
mod propagation;
mod shadowing;
mod tr36777;
mod tr38901;
mod units;
mod validity;

pub use antenna::{
    compass_bearing_to_azimuth_deg, element_gain_dbi, global_to_local_deg,
    vertical_array_factor_db, Direction, Sector, SectorPattern, VerticalPattern,
    DEFAULT_ELEMENT_SPACING_WAVELENGTHS, TRI_SECTOR_AZIMUTHS_DEG,
};
pub use budget::{
    combine_loss, downlink_sinr, noise_plus_interference_dbm, received_power_dbm,
    thermal_noise_dbm, uplink_sinr, LinkDirection, Load,
};
pub use diffraction::{deygout_loss, fresnel_parameter, knife_edge_loss, ProfilePoint};
pub use draws::{mix64, normal_strata, SplitMix64};
pub use error::RadioError;
pub use harq::{Leg, MessageLink, DEFAULT_HARQ_MAX_TX, DEFAULT_Q_OUT_DB, MAX_HARQ_TX};
pub use link::{
    ber_gray, binomial_cdf, bpsk_ser, coded_bits, default_amc_table, evaluate_link,
    expected_delivered_frames, frame_success, move_loss, mqam_ser, n_max, paper_frame_success,
    validate_amc_table_for_decoder, Decoder, LinkOutcome, LinkParams, Mcs, Modulation,
};
pub use lte::{
    cqi_amc_table, evaluate_lte_link, lte_breakpoints_db, lte_resource_blocks,
    validate_amc_table_for_lte, CqiEntry, LteLossCursor, LteLossCurve, LteOutcome, CQI_TABLE,
};
pub use propagation::{
    crossover_distance_m, free_space_path_loss_db, fresnel_switch_distance_m, friis_gain,
    two_ray_gain, Propagation, PropagationRule,
};
pub use shadowing::{
    expect_normal_piecewise, expected_loss, expected_loss_both, expected_loss_piecewise,
    ExpectedLossTable, GaussHermite, ShadowedSinr, SinrMixture, DEFAULT_GAUSS_HERMITE_ORDER,
};
pub use tr36777::{
    rma_av_los_db, rma_av_nlos_db, uma_av_los_db, uma_av_nlos_db, umi_av_los_db, umi_av_nlos_db,
    AerialAtHeight, AerialChannel, AerialScenario, HeightBand, LargeScale,
};
pub use tr38901::{
    effective_breakpoint_distance_m, free_space_db, rma_breakpoint_distance_m, PathLoss,
};
pub use units::{wavelength_m, Db, Dbm};
pub use validity::{Clamped, RangePolicy};
