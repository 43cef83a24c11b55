//! Errors for bad configuration values and malformed inputs, each naming the field at fault.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ValidationError {
    #[error("{field}: expected length {expected}, got {actual}")]
    Length {
        field: String,
        expected: usize,
        actual: usize,
    },
    #[error("{field}: {message}")]
    Invalid { field: String, message: String },
}

impl ValidationError {
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        ValidationError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Checks that a slice has the expected length.
pub fn check_len(field: &str, expected: usize, actual: usize) -> Result<(), ValidationError> {
    if expected == actual {
        Ok(())
    } else {
        Err(ValidationError::Length {
            field: field.to_string(),
            expected,
            actual,
        })
    }
}

pub fn check_finite(field: &str, value: f64) -> Result<(), ValidationError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ValidationError::invalid(field, format!("{value} is not finite")))
    }
}

pub fn check_non_negative(field: &str, value: f64) -> Result<(), ValidationError> {
    check_finite(field, value)?;
    if value < 0.0 {
        return Err(ValidationError::invalid(field, format!("{value} must not be negative")));
    }
    Ok(())
}

pub fn check_positive(field: &str, value: f64) -> Result<(), ValidationError> {
    check_finite(field, value)?;
    if value <= 0.0 {
        return Err(ValidationError::invalid(field, format!("{value} must be positive")));
    }
    Ok(())
}

pub fn check_probability(field: &str, value: f64) -> Result<(), ValidationError> {
    check_finite(field, value)?;
    if !(0.0..=1.0).contains(&value) {
        return Err(ValidationError::invalid(
            field,
            format!("{value} is not a probability in [0, 1]"),
        ));
    }
    Ok(())
}

/// Whether every value is finite, by a fold without an early exit, which vectorises.
pub fn all_finite_f64(values: &[f64]) -> bool {
    values.iter().fold(true, |finite, v| finite & v.is_finite())
}

/// Errors on the first non-finite value, naming `field[index]`.
pub fn check_all_finite(field: &str, values: &[f64]) -> Result<(), ValidationError> {
    // The position is looked for only on failure.
    if all_finite_f64(values) {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(ValidationError::invalid(
            format!("{field}[{i}]"),
            format!("{} is not finite", values[i]),
        )),
    }
}

/// A closed interval `[low, high]`, written `[low, high]` in TOML.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 2]", into = "[f64; 2]")]
pub struct Interval {
    pub low: f64,
    pub high: f64,
}

impl Interval {
    pub const fn new(low: f64, high: f64) -> Interval {
        Interval { low, high }
    }

    /// Both ends finite and `low <= high`.
    pub fn validate(&self, field: &str) -> Result<(), ValidationError> {
        check_finite(&format!("{field}[0]"), self.low)?;
        check_finite(&format!("{field}[1]"), self.high)?;
        if self.low > self.high {
            return Err(ValidationError::invalid(
                field,
                format!("low {} is above high {}", self.low, self.high),
            ));
        }
        Ok(())
    }

    pub fn contains(&self, value: f64) -> bool {
        (self.low..=self.high).contains(&value)
    }

    /// A uniform sample; the low end itself when the interval is a point.
    pub fn sample<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        if self.high > self.low {
            rng.random_range(self.low..=self.high)
        } else {
            self.low
        }
    }
}

impl From<[f64; 2]> for Interval {
    fn from([low, high]: [f64; 2]) -> Self {
        Interval { low, high }
    }
}

impl From<Interval> for [f64; 2] {
    fn from(i: Interval) -> Self {
        [i.low, i.high]
    }
}
