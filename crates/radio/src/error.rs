//! Error type of the radio crate: every variant names the offending field.

/// Errors from validating radio configuration (AMC tables, propagation and link parameters).
#[derive(Debug, thiserror::Error)]
pub enum RadioError {
    /// The AMC table has no entry.
    #[error("AMC table is empty: at least one MCS is required")]
    EmptyAmcTable,
    /// One field of one AMC table entry is invalid.
    #[error("AMC table entry {index} ({name:?}): field `{field}` = {value} is invalid: {reason}")]
    InvalidMcsField {
        /// Zero-based position of the entry in the table.
        index: usize,
        /// The entry's `name`.
        name: String,
        /// Name of the invalid field.
        field: &'static str,
        /// The rejected value (NaN for non-numeric fields).
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// The thresholds of the AMC table decrease.
    #[error(
        "AMC table entry {index} ({name:?}): field `min_sinr_db` = {value} dB is below the previous entry's {previous} dB; thresholds must be non-decreasing"
    )]
    UnsortedThresholds {
        /// Zero-based position of the offending entry.
        index: usize,
        /// The entry's `name`.
        name: String,
        /// Its threshold, dB.
        value: f64,
        /// The previous entry's threshold, dB.
        previous: f64,
    },
    /// A scalar parameter is invalid.
    #[error("parameter `{field}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Name of the parameter.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// A model input lies outside the range the model's source document gives for it.
    #[error(
        "{model}: `{field}` = {value} {unit} is outside the model's validity range [{min}, {max}] {unit}"
    )]
    OutOfRange {
        /// The model, e.g. `"UMa-AV (TR 36.777 Table B-2)"`.
        model: &'static str,
        /// Name of the input.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// Lower end of the validity range.
        min: f64,
        /// Upper end of the validity range.
        max: f64,
        /// Unit of the value and the range (e.g. `"m"`, `"GHz"`).
        unit: &'static str,
    },
}
