//! Validity ranges of empirical models: refuse an input outside the range its source gives, or
//! (when the caller asks for it) clamp it into the range and say so.

use crate::error::RadioError;
use serde::{Deserialize, Serialize};

/// What a model does with an input outside its validity range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RangePolicy {
    /// Refuse it with [`RadioError::OutOfRange`] (the default).
    #[default]
    Strict,
    /// Evaluate the model at the nearest value inside the range and report the substitution in a
    /// [`Clamped`] note, so that the caller can warn. NaN is refused under both policies.
    Clamp,
}

/// One input that was clamped into its validity range.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Clamped {
    /// Name of the input.
    pub field: &'static str,
    /// The value the caller gave.
    pub given: f64,
    /// The value the model used (an end of the range).
    pub used: f64,
}

/// A closed validity range of one input of one model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Model name, for messages.
    pub model: &'static str,
    /// Input name, for messages.
    pub field: &'static str,
    /// Lower end (inclusive).
    pub min: f64,
    /// Upper end (inclusive).
    pub max: f64,
    /// Unit, for messages.
    pub unit: &'static str,
}

impl Range {
    /// Applies `policy` to `value`: the value to use and, if it was clamped, the note.
    ///
    /// # Errors
    /// [`RadioError::OutOfRange`] (with the range in the message) when `value` is NaN, or outside
    /// `[min, max]` under [`RangePolicy::Strict`].
    pub fn apply(
        &self,
        value: f64,
        policy: RangePolicy,
    ) -> Result<(f64, Option<Clamped>), RadioError> {
        if value >= self.min && value <= self.max {
            return Ok((value, None));
        }
        if value.is_nan() || policy == RangePolicy::Strict {
            return Err(RadioError::OutOfRange {
                model: self.model,
                field: self.field,
                value,
                min: self.min,
                max: self.max,
                unit: self.unit,
            });
        }
        let used = value.clamp(self.min, self.max);
        Ok((
            used,
            Some(Clamped {
                field: self.field,
                given: value,
                used,
            }),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: Range = Range {
        model: "test model",
        field: "h_ut_m",
        min: 1.5,
        max: 300.0,
        unit: "m",
    };

    #[test]
    fn strict_refuses_with_the_range_in_the_message() {
        assert_eq!(R.apply(10.0, RangePolicy::Strict).unwrap(), (10.0, None));
        let e = R.apply(400.0, RangePolicy::Strict).unwrap_err().to_string();
        assert!(
            e.contains("test model") && e.contains("h_ut_m") && e.contains("[1.5, 300] m"),
            "{e}"
        );
        assert!(R.apply(f64::NAN, RangePolicy::Clamp).is_err());
    }

    #[test]
    fn clamp_reports_the_substitution() {
        let (v, note) = R.apply(400.0, RangePolicy::Clamp).unwrap();
        assert_eq!(v, 300.0);
        assert_eq!(
            note,
            Some(Clamped {
                field: "h_ut_m",
                given: 400.0,
                used: 300.0
            })
        );
        assert_eq!(R.apply(1.0, RangePolicy::Clamp).unwrap().0, 1.5);
        assert_eq!(RangePolicy::default(), RangePolicy::Strict);
    }
}
