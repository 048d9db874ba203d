//! The typed errors of the model crate: each names the field and the allowed range in one sentence.

use thiserror::Error;

use crate::numfmt::format_value;

/// Everything that can go wrong when building, analysing or simulating a model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A number is outside its allowed range (or is not finite).
    #[error("{field} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// The field's name as the user sees it (`k4`, `dt`, `input.amplitude_n` ...).
        field: String,
        /// The rejected value, as text (it may be NaN or infinite).
        value: String,
        /// The allowed range in words, with units.
        allowed: String,
    },
    /// A name that is not one of the known ones.
    #[error("unknown {kind} '{name}': expected one of {expected}")]
    UnknownName {
        /// What kind of name (`parameter`, `input kind` ...).
        kind: &'static str,
        /// The name given.
        name: String,
        /// The names allowed, comma separated.
        expected: String,
    },
    /// The system has no unique static solution (a mass is not tied to the ground).
    #[error("the system cannot be solved: {0}")]
    Unsolvable(String),
    /// A text (input spec, CSV, scenario, URL fragment) could not be parsed.
    #[error("{what}: {message}")]
    Parse {
        /// What was being read (`input spec`, `CSV line 3`, `scenario JSON` ...).
        what: String,
        /// What is wrong with it.
        message: String,
    },
    /// A numerical algorithm failed to converge.
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A request would need more memory or time than allowed.
    #[error("{what} = {requested} is too large: at most {limit}")]
    TooLarge {
        /// What was requested (`samples`, `frequency points` ...).
        what: String,
        /// How much was requested.
        requested: String,
        /// The largest allowed amount.
        limit: String,
    },
}

impl ModelError {
    /// A value outside its allowed range.
    pub fn out_of_range(field: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        Self::OutOfRange {
            field: field.into(),
            value: format_value(value),
            allowed: allowed.into(),
        }
    }

    /// A text that could not be parsed.
    pub fn parse(what: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Parse {
            what: what.into(),
            message: message.into(),
        }
    }
}

/// Checks that `value` is finite and within `[min, max]`.
pub fn check_range(
    field: &str,
    value: f64,
    min: f64,
    max: f64,
    unit: &str,
) -> Result<f64, ModelError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(value)
    } else {
        Err(ModelError::out_of_range(
            field,
            value,
            format!(
                "a finite number from {} to {} {unit}",
                format_value(min),
                format_value(max)
            ),
        ))
    }
}

/// Checks that `value` is finite and strictly positive, at most `max`.
pub fn check_positive(field: &str, value: f64, max: f64, unit: &str) -> Result<f64, ModelError> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(value)
    } else {
        Err(ModelError::out_of_range(
            field,
            value,
            format!(
                "a finite number greater than 0 and at most {} {unit}",
                format_value(max)
            ),
        ))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn very_large_and_very_small_values_print_in_scientific_notation() {
        // Regression: 1e300 used to print as a 301-digit number in the message the page shows.
        assert_eq!(format_value(1e300), "1e300");
        assert_eq!(format_value(-2.5e-9), "-2.5e-9");
        assert_eq!(format_value(1e13), "1e13");
        assert_eq!(format_value(99_999_999_999.0), "99999999999");
        assert_eq!(format_value(2.5e7), "25000000");
        assert_eq!(format_value(2.5e-7), "2.5e-7");
        assert_eq!(format_value(50_787.0), "50787");
        assert_eq!(format_value(0.5), "0.5");
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(f64::NAN), "NaN");
        let e = check_range("k4", 1e300, 0.0, 1e13, "N/m")
            .unwrap_err()
            .to_string();
        assert!(e.len() < 120, "{e}");
        assert!(e.contains("k4 = 1e300") && e.contains("to 1e13 N/m"), "{e}");
    }
}
