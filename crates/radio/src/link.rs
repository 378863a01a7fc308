//! From SINR to frame loss (paper eq. 9-16): AMC, symbol and bit error rates, frame success,
//! and the loss of a move between two Area Units.
//!
//! Pipeline ([`evaluate_link`]): SINR → MCS ([`select_mcs`], highest threshold met; the default
//! table is 802.11n, IEEE 802.11-2020 Table 19-27) → `Es/N0 = SINR·B/R` ([`es_n0`]) → BER
//! ([`ber_gray`], eq. 10-11 with Gray coding) → frame success ([`frame_success`], eq. 12 or the
//! ns-3 NIST model) → `P_i = 1 - P_succ`. Eq. 15-16: [`n_max`], [`move_loss`].

use crate::error::RadioError;
use crate::units::Db;
use serde::{Deserialize, Serialize};
use statrs::function::beta::checked_beta_reg;
use statrs::function::erf::erfc;

/// Modulation of an MCS.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Modulation {
    /// BPSK, M = 2.
    Bpsk,
    /// QPSK (4-QAM), M = 4.
    Qpsk,
    /// 16-QAM.
    Qam16,
    /// 64-QAM.
    Qam64,
    /// 256-QAM.
    Qam256,
}

impl Modulation {
    /// Bits per symbol, `log2(M)`.
    pub fn bits_per_symbol(self) -> u32 {
        match self {
            Modulation::Bpsk => 1,
            Modulation::Qpsk => 2,
            Modulation::Qam16 => 4,
            Modulation::Qam64 => 6,
            Modulation::Qam256 => 8,
        }
    }

    /// Constellation size `M`.
    pub fn order(self) -> u32 {
        1 << self.bits_per_symbol()
    }
}

/// One modulation and coding scheme of an AMC table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mcs {
    /// Display name, e.g. `"MCS3"`.
    pub name: String,
    /// Modulation.
    pub modulation: Modulation,
    /// Code rate `CR = k/n`, in (0, 1].
    pub code_rate: f64,
    /// PHY data rate, Mb/s.
    pub rate_mbps: f64,
    /// Minimum SINR for this MCS to be selected, dB.
    pub min_sinr_db: f64,
}

/// The default AMC table: IEEE 802.11n (HT), 20 MHz, one spatial stream, 800 ns guard
/// interval, MCS0-7 (IEEE 802.11-2020 Table 19-27), 6.5 ... 65 Mb/s.
///
/// Thresholds (`docs/model.md`, section 3.2): the standard's minimum sensitivities -82, -79, -77, -74, -70, -66,
/// -65, -64 dBm over a -101 dBm thermal floor (20 MHz) with a 10 dB noise figure and a 5 dB
/// margin: 4, 7, 9, 12, 16, 20, 21, 22 dB.
pub fn default_amc_table() -> Vec<Mcs> {
    use Modulation::*;
    let rows: [(Modulation, f64, f64, f64); 8] = [
        (Bpsk, 1.0 / 2.0, 6.5, 4.0),
        (Qpsk, 1.0 / 2.0, 13.0, 7.0),
        (Qpsk, 3.0 / 4.0, 19.5, 9.0),
        (Qam16, 1.0 / 2.0, 26.0, 12.0),
        (Qam16, 3.0 / 4.0, 39.0, 16.0),
        (Qam64, 2.0 / 3.0, 52.0, 20.0),
        (Qam64, 3.0 / 4.0, 58.5, 21.0),
        (Qam64, 5.0 / 6.0, 65.0, 22.0),
    ];
    rows.iter()
        .enumerate()
        .map(
            |(i, &(modulation, code_rate, rate_mbps, min_sinr_db))| Mcs {
                name: format!("MCS{i}"),
                modulation,
                code_rate,
                rate_mbps,
                min_sinr_db,
            },
        )
        .collect()
}

/// Checks an AMC table: non-empty; each entry with a non-empty name, `code_rate` finite in
/// (0, 1], `rate_mbps` finite and > 0, `min_sinr_db` finite; thresholds non-decreasing.
///
/// # Errors
/// [`RadioError::EmptyAmcTable`], [`RadioError::InvalidMcsField`] or
/// [`RadioError::UnsortedThresholds`], naming the entry (index and name) and the field.
pub fn validate_amc_table(table: &[Mcs]) -> Result<(), RadioError> {
    if table.is_empty() {
        return Err(RadioError::EmptyAmcTable);
    }
    let mut previous: Option<f64> = None;
    for (index, m) in table.iter().enumerate() {
        let bad = |field: &'static str, value: f64, reason: &'static str| {
            Err(RadioError::InvalidMcsField {
                index,
                name: m.name.clone(),
                field,
                value,
                reason,
            })
        };
        if m.name.trim().is_empty() {
            return bad("name", f64::NAN, "must not be empty");
        }
        if !(m.code_rate.is_finite() && m.code_rate > 0.0 && m.code_rate <= 1.0) {
            return bad("code_rate", m.code_rate, "must be in (0, 1]");
        }
        if !(m.rate_mbps.is_finite() && m.rate_mbps > 0.0) {
            return bad("rate_mbps", m.rate_mbps, "must be finite and > 0");
        }
        if !m.min_sinr_db.is_finite() {
            return bad("min_sinr_db", m.min_sinr_db, "must be finite");
        }
        if let Some(prev) = previous {
            if m.min_sinr_db < prev {
                return Err(RadioError::UnsortedThresholds {
                    index,
                    name: m.name.clone(),
                    value: m.min_sinr_db,
                    previous: prev,
                });
            }
        }
        previous = Some(m.min_sinr_db);
    }
    Ok(())
}

/// [`validate_amc_table`], plus the decoder's own needs: [`Decoder::Nist`] only knows the
/// 802.11 code rates 1/2, 2/3, 3/4 and 5/6.
///
/// # Errors
/// As [`validate_amc_table`]; [`RadioError::InvalidMcsField`] on `code_rate` for a rate the
/// NIST model has no distance spectrum for.
pub fn validate_amc_table_for_decoder(table: &[Mcs], decoder: Decoder) -> Result<(), RadioError> {
    validate_amc_table(table)?;
    if decoder == Decoder::Nist {
        for (index, m) in table.iter().enumerate() {
            if nist_b_value(m.code_rate).is_none() {
                return Err(RadioError::InvalidMcsField {
                    index,
                    name: m.name.clone(),
                    field: "code_rate",
                    value: m.code_rate,
                    reason: "the nist decoder supports only 1/2, 2/3, 3/4 and 5/6",
                });
            }
        }
    }
    Ok(())
}

/// The AMC policy: index of the MCS with the highest threshold that `sinr` meets
/// (`sinr ≥ min_sinr_db`; among equal thresholds the later entry), `None` below every threshold
/// (or for a NaN SINR): no link, `P_i = 1`.
pub fn select_mcs(table: &[Mcs], sinr: Db) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, m) in table.iter().enumerate() {
        if sinr.0 >= m.min_sinr_db && best.is_none_or(|b| m.min_sinr_db >= table[b].min_sinr_db) {
            best = Some(i);
        }
    }
    best
}

/// Energy per symbol over noise density from the SINR (paper, Section 3.3).
///
/// # Formula
/// `Es/N0 = SINR · B / R` (linear), i.e. `Es/N0 [dB] = SINR [dB] + 10 log10(B/R)`, with `B` the
/// channel bandwidth (Hz) and `R` the symbol rate (symbols/s). The paper calls this Es/N0;
/// ns-3's YANS error model computes the same quantity and calls it EbNo.
pub fn es_n0(sinr: Db, bandwidth_hz: f64, symbol_rate_hz: f64) -> Db {
    Db(sinr.0 + 10.0 * (bandwidth_hz / symbol_rate_hz).log10())
}

/// BPSK symbol (= bit) error rate, paper eq. 10.
///
/// # Formula
/// `P_sym = ½ erfc(√(Es/N0))`, `Es/N0` linear. At 0, 4, 8, 10 dB: 7.865e-2, 1.250e-2,
/// 1.909e-4, 3.872e-6.
pub fn bpsk_ser(es_n0_linear: f64) -> f64 {
    0.5 * erfc(es_n0_linear.max(0.0).sqrt())
}

/// Square M-QAM symbol error rate, paper eq. 11 (M = 4 is QPSK).
///
/// # Formula
/// `P_sym = 1 - (1 - q)²` with `q = (1 - 1/√M) erfc(√(3 Es / (2 (M-1) N0)))`, evaluated as
/// `q (2 - q)` (the same value, without the cancellation of `1 - (1 - q)²` when `q` is tiny).
/// Meant for square constellations (M = 4, 16, 64, 256); returns NaN for `m < 2`.
pub fn mqam_ser(m: u32, es_n0_linear: f64) -> f64 {
    if m < 2 {
        return f64::NAN;
    }
    let mf = f64::from(m);
    let q =
        (1.0 - 1.0 / mf.sqrt()) * erfc((3.0 * es_n0_linear.max(0.0) / (2.0 * (mf - 1.0))).sqrt());
    q * (2.0 - q)
}

/// Bit error rate with Gray coding (paper, after eq. 11).
///
/// # Formula
/// `BER = P_sym / log2(M)`, `P_sym` from eq. 10 (BPSK) or eq. 11 (QAM).
pub fn ber_gray(modulation: Modulation, es_n0_linear: f64) -> f64 {
    let ser = match modulation {
        Modulation::Bpsk => bpsk_ser(es_n0_linear),
        m => mqam_ser(m.order(), es_n0_linear),
    };
    ser / f64::from(modulation.bits_per_symbol())
}

/// Binomial cumulative distribution `P(X ≤ k)`, `X ~ Bin(n, p)`.
///
/// # Formula
/// `Σ_{b=0..k} C(n,b) pᵇ (1-p)ⁿ⁻ᵇ = I_{1-p}(n - k, k + 1)` (regularized incomplete beta,
/// statrs `beta_reg`); no factorials. Exact edge cases: 1 for `k ≥ n` or `p ≤ 0`, 0 for
/// `p ≥ 1` and `k < n`; NaN for a NaN `p`. n = 3000, p = 0.01, k = 45 gives 0.996213912691592:
///
/// ```
/// let p = trackplan_radio::binomial_cdf(45, 3000, 0.01);
/// assert!((p - 0.996_213_912_691_592).abs() < 1e-12);
/// ```
pub fn binomial_cdf(k: u64, n: u64, p: f64) -> f64 {
    if p.is_nan() {
        return f64::NAN;
    }
    if k >= n || p <= 0.0 {
        return 1.0;
    }
    if p >= 1.0 {
        return 0.0;
    }
    checked_beta_reg((n - k) as f64, (k + 1) as f64, 1.0 - p).unwrap_or(f64::NAN)
}

/// Which frame decoder turns the bit error rate into a frame success probability.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Decoder {
    /// Paper eq. 12: a block code correcting up to `(n - k)/2` errors (the Singleton bound;
    /// far more optimistic than any real code).
    #[default]
    Paper,
    /// ns-3 `NistErrorRateModel` (G. Pei and T. Henderson, "Validation of OFDM error rate
    /// model in ns-3", Boeing, 2010; ns-3-dev `src/wifi/model/nist-error-rate-model.cc`):
    /// uncoded BER from the SINR, then the union bound of the 802.11 convolutional code
    /// (K = 7, hard decision, punctured) with its distance spectrum. See
    /// [`nist_ber`], [`nist_pe`], [`nist_frame_success`].
    Nist,
}

/// Number of coded bits for `k` information bits at code rate `cr`, as in the reference
/// vectors: `n = floor(k / CR)` with a relative tolerance of 4 ulp, so that a rate stored as
/// `0.8333333333333334` still gives 1920 for k = 1600 (3/4 gives 2133).
pub fn coded_bits(k: u64, code_rate: f64) -> u64 {
    (k as f64 / code_rate * (1.0 + 4.0 * f64::EPSILON)).floor() as u64
}

/// Frame success, paper eq. 12, from the bit error rate.
///
/// # Formula
/// `k` = frame bits, `n = floor(k / CR)` ([`coded_bits`]), `t = floor((n - k)/2)`,
/// `P_succ = Σ_{b=0..t} C(n,b) BERᵇ (1-BER)ⁿ⁻ᵇ = BinomialCDF(t; n, BER)`.
/// NaN for a code rate outside (0, 1].
pub fn paper_frame_success(ber: f64, code_rate: f64, frame_bits: u64) -> f64 {
    if !(code_rate > 0.0 && code_rate <= 1.0) {
        return f64::NAN;
    }
    let n = coded_bits(frame_bits, code_rate).max(frame_bits);
    let t = (n - frame_bits) / 2;
    binomial_cdf(t, n, ber)
}

/// ns-3's `b` value for an 802.11 code rate (1/2 → 1, 2/3 → 2, 3/4 → 3, 5/6 → 5).
fn nist_b_value(code_rate: f64) -> Option<u8> {
    const RATES: [(f64, u8); 4] = [(0.5, 1), (2.0 / 3.0, 2), (0.75, 3), (5.0 / 6.0, 5)];
    RATES
        .iter()
        .find(|(r, _)| (code_rate - r).abs() < 1e-6)
        .map(|&(_, b)| b)
}

/// Uncoded bit error rate of ns-3's `NistErrorRateModel` at linear SNR `snr`.
///
/// # Formula
/// (ns-3 `src/wifi/model/nist-error-rate-model.cc`, `GetBpskBer`, `GetQpskBer`, `GetQamBer`)
/// BPSK `½ erfc(√snr)`; QPSK `½ erfc(√(snr/2))`; M-QAM (M ≥ 16)
/// `(√M - 1)/(√M log2 √M) · erfc(√(snr / (2(M-1)/3)))`.
pub fn nist_ber(modulation: Modulation, snr_linear: f64) -> f64 {
    let snr = snr_linear.max(0.0);
    match modulation {
        Modulation::Bpsk => 0.5 * erfc(snr.sqrt()),
        Modulation::Qpsk => 0.5 * erfc((snr / 2.0).sqrt()),
        m => {
            let mf = f64::from(m.order());
            let sq = mf.sqrt();
            let z = (snr / (2.0 * (mf - 1.0) / 3.0)).sqrt();
            (sq - 1.0) / (sq * sq.log2()) * erfc(z)
        }
    }
}

/// Probability of a decoding (first-event) error per bit of the 802.11 convolutional code,
/// union bound over its distance spectrum, as ns-3 `NistErrorRateModel::CalculatePe`.
///
/// # Formula
/// `D = √(4 p (1-p))`; rate 1/2: `Pe = ½ Σ c_d D^d` (d = 10, 12, ..., 26);
/// rate 2/3, 3/4, 5/6: `Pe = 1/(2b) Σ c_d D^d` with `b` = 2, 3, 5 and the coefficients of
/// Frenger et al. (tables 3.1.1-3.1.2 in ns-3) and Haccoun & Bégin (1984, table V) for 5/6.
/// `None` for any other code rate.
pub fn nist_pe(ber: f64, code_rate: f64) -> Option<f64> {
    let b = nist_b_value(code_rate)?;
    let d = (4.0 * ber * (1.0 - ber)).sqrt();
    let poly = |first_exp: i32, step: i32, coeffs: &[f64]| -> f64 {
        coeffs
            .iter()
            .enumerate()
            .map(|(i, c)| c * d.powi(first_exp + step * i as i32))
            .sum()
    };
    let pe = match b {
        1 => {
            0.5 * poly(
                10,
                2,
                &[
                    36.0,
                    211.0,
                    1404.0,
                    11633.0,
                    77433.0,
                    502690.0,
                    3322763.0,
                    21292910.0,
                    134365911.0,
                ],
            )
        }
        2 => {
            1.0 / 4.0
                * poly(
                    6,
                    1,
                    &[
                        3.0, 70.0, 285.0, 1276.0, 6160.0, 27128.0, 117019.0, 498860.0, 2103891.0,
                        8784123.0,
                    ],
                )
        }
        3 => {
            1.0 / 6.0
                * poly(
                    5,
                    1,
                    &[
                        42.0,
                        201.0,
                        1492.0,
                        10469.0,
                        62935.0,
                        379644.0,
                        2253373.0,
                        13073811.0,
                        75152755.0,
                        428005675.0,
                    ],
                )
        }
        _ => {
            1.0 / 10.0
                * poly(
                    4,
                    1,
                    &[
                        92.0,
                        528.0,
                        8694.0,
                        79453.0,
                        792114.0,
                        7375573.0,
                        67884974.0,
                        610875423.0,
                        5427275376.0,
                        47664215639.0,
                    ],
                )
        }
    };
    Some(pe)
}

/// Frame success of ns-3's `NistErrorRateModel` (`GetFec*Ber` / `DoGetChunkSuccessRate`).
///
/// # Formula
/// `p = nist_ber(modulation, SINR)`; 1 if `p = 0`; `Pe = min(nist_pe(p, CR), 1)`;
/// `P_succ = (1 - Pe)^nbits` with `nbits` the frame's information bits. ns-3 feeds the SINR
/// (linear, noise over the channel bandwidth) directly, not Es/N0. Evaluated as
/// `exp(nbits · ln(1 - Pe))` (`ln_1p`), equal to ns-3's `pow` up to rounding. Returns 0 for a
/// code rate the model has no spectrum for (rejected by [`validate_amc_table_for_decoder`]).
pub fn nist_frame_success(mcs: &Mcs, sinr: Db, frame_bits: u64) -> f64 {
    let p = nist_ber(mcs.modulation, sinr.to_linear());
    if p == 0.0 {
        return 1.0;
    }
    match nist_pe(p, mcs.code_rate) {
        Some(pe) => (frame_bits as f64 * (-pe.min(1.0)).ln_1p()).exp(),
        None => 0.0,
    }
}

/// Probability that a frame of `frame_bits` information bits sent with `mcs` is decoded.
///
/// - [`Decoder::Paper`]: eq. 12 on `BER = ber_gray(modulation, Es/N0)`
///   ([`paper_frame_success`]; `k = frame_bits`, `n = floor(k/CR)`).
/// - [`Decoder::Nist`]: ns-3's NIST model on the SINR itself, as ns-3 does
///   ([`nist_frame_success`]); `es_n0` is not used.
pub fn frame_success(decoder: Decoder, mcs: &Mcs, es_n0: Db, sinr: Db, frame_bits: u64) -> f64 {
    match decoder {
        Decoder::Paper => paper_frame_success(
            ber_gray(mcs.modulation, es_n0.to_linear()),
            mcs.code_rate,
            frame_bits,
        ),
        Decoder::Nist => nist_frame_success(mcs, sinr, frame_bits),
    }
}

/// Link parameters of the frame-loss model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkParams {
    /// Channel bandwidth `B`, Hz.
    pub bandwidth_hz: f64,
    /// Symbol rate `R`, symbols/s (subcarrier symbols for OFDM).
    pub symbol_rate_hz: f64,
    /// Frame size `k = D`, information bits.
    pub frame_bits: u64,
    /// Frame decoder.
    pub decoder: Decoder,
}

impl Default for LinkParams {
    /// `B` = 20 MHz; `R` = 13e6 symbols/s (802.11n 20 MHz: 52 data subcarriers × 250 000 OFDM
    /// symbols/s with the 800 ns guard interval, 4 µs per OFDM symbol), so `B/R` = +1.87 dB;
    /// `D` = 200 bytes = 1600 bits; the paper's decoder.
    fn default() -> Self {
        LinkParams {
            bandwidth_hz: 20e6,
            symbol_rate_hz: 13e6,
            frame_bits: 1600,
            decoder: Decoder::Paper,
        }
    }
}

impl LinkParams {
    /// Checks `bandwidth_hz`, `symbol_rate_hz` (finite, > 0) and `frame_bits` (> 0).
    ///
    /// # Errors
    /// [`RadioError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), RadioError> {
        for (field, value) in [
            ("bandwidth_hz", self.bandwidth_hz),
            ("symbol_rate_hz", self.symbol_rate_hz),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(RadioError::InvalidParameter {
                    field,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        if self.frame_bits == 0 {
            return Err(RadioError::InvalidParameter {
                field: "frame_bits",
                value: 0.0,
                reason: "must be > 0",
            });
        }
        Ok(())
    }
}

/// The outcome of the link model in one Area Unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkOutcome {
    /// Index of the selected MCS in the table, `None` when the SINR is below every threshold.
    pub mcs: Option<usize>,
    /// `Es/N0`, dB (`None` without MCS).
    pub es_n0_db: Option<f64>,
    /// Uncoded bit error rate the decoder used (paper: eq. 10-11 at Es/N0; NIST: ns-3's at the
    /// SINR). Without MCS it is 0.5: nothing is decoded, as with random guessing.
    pub ber: f64,
    /// Frame success probability `P_succ` (0 without MCS).
    pub frame_success: f64,
    /// Frame loss probability `P_i = 1 - P_succ` (1 without MCS).
    pub p_loss: f64,
}

/// Runs the link model (eq. 9-12) for one SINR: AMC selection, Es/N0, BER, frame success.
///
/// # Formula
/// `i = select_mcs(table, SINR)`; `Es/N0 = SINR·B/R`; `P_succ = frame_success(...)`;
/// `P_i = 1 - P_succ`. Without MCS: `ber` 0.5, `frame_success` 0, `p_loss` 1.
pub fn evaluate_link(sinr: Db, table: &[Mcs], params: &LinkParams) -> LinkOutcome {
    let Some(i) = select_mcs(table, sinr) else {
        return LinkOutcome {
            mcs: None,
            es_n0_db: None,
            ber: 0.5,
            frame_success: 0.0,
            p_loss: 1.0,
        };
    };
    let mcs = &table[i];
    let esn0 = es_n0(sinr, params.bandwidth_hz, params.symbol_rate_hz);
    let ber = match params.decoder {
        Decoder::Paper => ber_gray(mcs.modulation, esn0.to_linear()),
        Decoder::Nist => nist_ber(mcs.modulation, sinr.to_linear()),
    };
    let ps = frame_success(params.decoder, mcs, esn0, sinr, params.frame_bits);
    LinkOutcome {
        mcs: Some(i),
        es_n0_db: Some(esn0.0),
        ber,
        frame_success: ps,
        p_loss: 1.0 - ps,
    }
}

/// Maximum number of frames sent while crossing an Area Unit, paper eq. 15.
///
/// # Formula
/// `N_max,i = PckRate · dist(AU_i) / S`, `PckRate` in frames/s (Hz), `dist` in m, `S` in m/s.
pub fn n_max(pck_rate_hz: f64, dist_m: f64, speed_m_per_s: f64) -> f64 {
    pck_rate_hz * dist_m / speed_m_per_s
}

/// Expected number of frames delivered out of `n_max` sent with loss probability `p_loss`,
/// paper eq. 13 (the mean of a binomial); eq. 14 sums it over the two AUs of a move.
///
/// # Formula
/// `E[N_t] = Σ_{t=0..N_max} t C(N_max, t) (1-P)ᵗ P^(N_max-t) = N_max (1 - P)`.
pub fn expected_delivered_frames(n_max: f64, p_loss: f64) -> f64 {
    n_max * (1.0 - p_loss)
}

/// Loss probability of the move `AU_i → AU_j`, paper eq. 16.
///
/// # Formula
/// `P_ij = (N_max,i P_i + N_max,j P_j) / (N_max,i + N_max,j)`; on the uniform grid
/// (`N_max,i = N_max,j`) it is `(P_i + P_j)/2`, which is also returned when both `N_max` are 0.
pub fn move_loss(n_max_i: f64, p_i: f64, n_max_j: f64, p_j: f64) -> f64 {
    let n = n_max_i + n_max_j;
    if n == 0.0 {
        return 0.5 * (p_i + p_j);
    }
    (n_max_i * p_i + n_max_j * p_j) / n
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Log-space sum of the binomial pmf with the ratio recurrence (independent of beta_reg).
    fn binomial_cdf_sum(k: u64, n: u64, p: f64) -> f64 {
        let q = 1.0 - p;
        // Start at the mode to avoid underflow, then sum terms via ratios.
        let ln_pmf = |b: u64| {
            statrs::function::gamma::ln_gamma(n as f64 + 1.0)
                - statrs::function::gamma::ln_gamma(b as f64 + 1.0)
                - statrs::function::gamma::ln_gamma((n - b) as f64 + 1.0)
                + b as f64 * p.ln()
                + (n - b) as f64 * q.ln()
        };
        (0..=k).map(|b| ln_pmf(b).exp()).sum()
    }

    #[test]
    fn binomial_cdf_matches_direct_sum() {
        for &(k, n, p) in &[
            (45u64, 3000u64, 0.01),
            (800, 3200, 0.25),
            (266, 2133, 0.1),
            (160, 1920, 0.08),
            (3, 10, 0.3),
        ] {
            let a = binomial_cdf(k, n, p);
            let b = binomial_cdf_sum(k, n, p);
            assert!(
                (a - b).abs() <= 1e-10 * b.max(1e-300),
                "{k} {n} {p}: {a} vs {b}"
            );
        }
        assert_eq!(binomial_cdf(5, 5, 0.3), 1.0);
        assert_eq!(binomial_cdf(4, 5, 0.0), 1.0);
        assert_eq!(binomial_cdf(4, 5, 1.0), 0.0);
        assert!(binomial_cdf(4, 5, f64::NAN).is_nan());
        // (1-p)^n for k = 0.
        assert!((binomial_cdf(0, 10, 0.1) - 0.9f64.powi(10)).abs() < 1e-14);
    }

    #[test]
    fn default_table_is_valid_and_ordered() {
        let t = default_amc_table();
        assert_eq!(t.len(), 8);
        validate_amc_table(&t).unwrap();
        validate_amc_table_for_decoder(&t, Decoder::Nist).unwrap();
        assert_eq!(t[0].rate_mbps, 6.5);
        assert_eq!(t[7].rate_mbps, 65.0);
        assert_eq!(t[7].modulation, Modulation::Qam64);
        let th: Vec<f64> = t.iter().map(|m| m.min_sinr_db).collect();
        assert_eq!(th, vec![4.0, 7.0, 9.0, 12.0, 16.0, 20.0, 21.0, 22.0]);
    }

    #[test]
    fn validation_names_entry_and_field() {
        let mut t = default_amc_table();
        t[2].code_rate = 1.5;
        let e = validate_amc_table(&t).unwrap_err().to_string();
        assert!(
            e.contains("entry 2") && e.contains("MCS2") && e.contains("code_rate"),
            "{e}"
        );
        let mut t = default_amc_table();
        t[5].min_sinr_db = 3.0;
        let e = validate_amc_table(&t).unwrap_err().to_string();
        assert!(e.contains("entry 5") && e.contains("min_sinr_db"), "{e}");
        let mut t = default_amc_table();
        t[1].rate_mbps = f64::NAN;
        assert!(validate_amc_table(&t)
            .unwrap_err()
            .to_string()
            .contains("rate_mbps"));
        assert!(matches!(
            validate_amc_table(&[]),
            Err(RadioError::EmptyAmcTable)
        ));
        let mut t = default_amc_table();
        t[0].code_rate = 0.4;
        validate_amc_table(&t).unwrap();
        let e = validate_amc_table_for_decoder(&t, Decoder::Nist)
            .unwrap_err()
            .to_string();
        assert!(e.contains("code_rate") && e.contains("nist"), "{e}");
    }

    #[test]
    fn mcs_selection_policy() {
        let t = default_amc_table();
        assert_eq!(select_mcs(&t, Db(3.99)), None);
        assert_eq!(select_mcs(&t, Db(4.0)), Some(0));
        assert_eq!(select_mcs(&t, Db(11.9)), Some(2));
        assert_eq!(select_mcs(&t, Db(21.5)), Some(6));
        assert_eq!(select_mcs(&t, Db(40.0)), Some(7));
        assert_eq!(select_mcs(&t, Db(f64::NAN)), None);
    }

    #[test]
    fn serde_names() {
        let names: Vec<String> = [
            Modulation::Bpsk,
            Modulation::Qpsk,
            Modulation::Qam16,
            Modulation::Qam64,
            Modulation::Qam256,
        ]
        .iter()
        .map(|m| serde_json::to_string(m).unwrap())
        .collect();
        assert_eq!(
            names,
            [
                "\"bpsk\"",
                "\"qpsk\"",
                "\"qam16\"",
                "\"qam64\"",
                "\"qam256\""
            ]
        );
        let m: Mcs = serde_json::from_str(
            r#"{"name":"X","modulation":"qam256","code_rate":0.75,"rate_mbps":78,"min_sinr_db":25}"#,
        )
        .unwrap();
        assert_eq!(m.modulation, Modulation::Qam256);
        let e = serde_json::from_str::<Mcs>(
            r#"{"name":"X","modulation":"qam256","code_rate":0.75,"rate_mbps":78,"min_sinr_db":25,"extra":1}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("extra"), "{e}");
        let d: Decoder = serde_json::from_str("\"nist\"").unwrap();
        assert_eq!(d, Decoder::Nist);
        assert_eq!(Decoder::default(), Decoder::Paper);
        assert_eq!(Modulation::Qam256.order(), 256);
        assert_eq!(Modulation::Qam16.bits_per_symbol(), 4);
    }

    #[test]
    fn es_n0_adds_bandwidth_ratio() {
        let p = LinkParams::default();
        let e = es_n0(Db(10.0), p.bandwidth_hz, p.symbol_rate_hz);
        assert!((e.0 - (10.0 + 10.0 * (20.0f64 / 13.0).log10())).abs() < 1e-12);
        assert!((e.0 - 11.870_866_433_571_443).abs() < 1e-9);
    }

    #[test]
    fn qpsk_ser_equals_two_bpsk_rails() {
        // QPSK is two BPSK rails at half the symbol energy: SER = 1-(1-Pb)^2, Pb = BPSK(Es/2N0).
        for &x in &[0.5, 1.0, 3.0, 10.0, 30.0] {
            let pb = bpsk_ser(x / 2.0);
            let want = 1.0 - (1.0 - pb) * (1.0 - pb);
            assert!((mqam_ser(4, x) - want).abs() < 1e-15 + 1e-12 * want);
        }
        assert!(mqam_ser(1, 1.0).is_nan());
        // Tiny values keep their precision (no 1 - (1-q)^2 cancellation).
        let tiny = mqam_ser(4, 100.0);
        assert!(tiny > 0.0 && tiny < 1e-20);
    }

    #[test]
    fn nist_matches_ns3_formulas() {
        // Hand-evaluated ns-3 values: BPSK 1/2 at SNR 1 (0 dB).
        let p = 0.5 * erfc(1.0);
        assert!((nist_ber(Modulation::Bpsk, 1.0) - p).abs() < 1e-16);
        let d = (4.0 * p * (1.0 - p)).sqrt();
        let pe = nist_pe(p, 0.5).unwrap();
        let direct = 0.5
            * (36.0 * d.powi(10)
                + 211.0 * d.powi(12)
                + 1404.0 * d.powi(14)
                + 11633.0 * d.powi(16)
                + 77433.0 * d.powi(18)
                + 502690.0 * d.powi(20)
                + 3322763.0 * d.powi(22)
                + 21292910.0 * d.powi(24)
                + 134365911.0 * d.powi(26));
        assert!((pe - direct).abs() < 1e-12 * direct);
        // 64-QAM: (8-1)/(8*3) erfc(sqrt(snr/42)).
        let x = 300.0;
        assert!(
            (nist_ber(Modulation::Qam64, x) - 7.0 / 24.0 * erfc((x / 42.0).sqrt())).abs() < 1e-16
        );
        assert!(
            (nist_ber(Modulation::Qam16, x) - 3.0 / 8.0 * erfc((x / 10.0).sqrt())).abs() < 1e-16
        );
        assert!(nist_pe(0.01, 0.4).is_none());
        // Monotone in SINR, within [0, 1], and 1 at very high SINR.
        let t = default_amc_table();
        for m in &t {
            let mut last = 0.0;
            for s in 0..60 {
                let ps = nist_frame_success(m, Db(s as f64), 1600);
                assert!((0.0..=1.0).contains(&ps));
                assert!(ps + 1e-15 >= last, "{} at {s} dB", m.name);
                last = ps;
            }
            assert!(last > 0.999_999, "{} {last}", m.name);
        }
        // The NIST decoder is far more pessimistic than the paper's at the MCS0 threshold.
        let paper = frame_success(Decoder::Paper, &t[0], Db(1.0), Db(1.0), 1600);
        let nist = frame_success(Decoder::Nist, &t[0], Db(1.0), Db(1.0), 1600);
        assert!(nist < paper, "{nist} {paper}");
    }

    #[test]
    fn evaluate_link_outcomes() {
        let t = default_amc_table();
        let p = LinkParams::default();
        p.validate().unwrap();
        let none = evaluate_link(Db(2.0), &t, &p);
        assert_eq!(none.mcs, None);
        assert_eq!((none.ber, none.frame_success, none.p_loss), (0.5, 0.0, 1.0));
        let good = evaluate_link(Db(30.0), &t, &p);
        assert_eq!(good.mcs, Some(7));
        assert!(good.p_loss < 1e-12);
        let mid = evaluate_link(Db(4.0), &t, &p);
        assert_eq!(mid.mcs, Some(0));
        let esn0 = mid.es_n0_db.unwrap();
        assert!((mid.ber - bpsk_ser(Db(esn0).to_linear())).abs() < 1e-18);
        assert!((mid.p_loss + mid.frame_success - 1.0).abs() < 1e-15);
        let nist = evaluate_link(
            Db(4.0),
            &t,
            &LinkParams {
                decoder: Decoder::Nist,
                ..p
            },
        );
        assert!(nist.p_loss > mid.p_loss);
        let bad = LinkParams {
            symbol_rate_hz: 0.0,
            ..p
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("symbol_rate_hz"));
    }

    #[test]
    fn eq13_is_the_binomial_mean() {
        let (n, p) = (7u64, 0.3f64);
        let direct: f64 = (0..=n)
            .map(|t| {
                let c = (0..t).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64);
                t as f64 * c * (1.0 - p).powi(t as i32) * p.powi((n - t) as i32)
            })
            .sum();
        assert!((expected_delivered_frames(n as f64, p) - direct).abs() < 1e-12);
    }

    #[test]
    fn eq15_eq16() {
        assert!((n_max(1.0, 8.660_254, 10.0) - 0.866_025_4).abs() < 1e-15);
        assert!((n_max(2.0, 10.0, 5.0) - 4.0).abs() < 1e-15);
        assert_eq!(move_loss(1.0, 0.2, 1.0, 0.4), 0.30000000000000004);
        assert!((move_loss(1.0, 0.0, 3.0, 1.0) - 0.75).abs() < 1e-15);
        assert_eq!(move_loss(0.0, 0.2, 0.0, 0.4), 0.30000000000000004);
    }

    #[test]
    fn coded_bits_as_reference_vectors() {
        assert_eq!(coded_bits(1600, 0.5), 3200);
        assert_eq!(coded_bits(1600, 2.0 / 3.0), 2400);
        assert_eq!(coded_bits(1600, 0.75), 2133);
        assert_eq!(coded_bits(1600, 5.0 / 6.0), 1920);
        assert_eq!(coded_bits(1600, 1.0), 1600);
        assert!(paper_frame_success(0.1, 0.0, 1600).is_nan());
    }
}
