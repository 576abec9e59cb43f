//! Errors of the core crate. Each variant maps to its own Python exception class in the bindings.

use std::fmt;

/// Everything that can go wrong in the core, with enough context to name the culprit.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A parameter is out of its valid range (non-finite, non-positive, …).
    InvalidParameter {
        /// The parameter's name, as a user spells it (e.g. `"mass"`).
        field: String,
        /// The offending value, formatted.
        value: String,
        /// What would be valid (e.g. `"a finite number > 0"`).
        expected: String,
    },
    /// An array or list has the wrong length or shape.
    InvalidShape {
        /// The parameter's name.
        field: String,
        /// The shape that was given.
        got: String,
        /// The shape that is required.
        expected: String,
    },
    /// A name (task, controller, plant, …) is not one of the known choices.
    UnknownChoice {
        /// The parameter's name.
        field: String,
        /// The name that was given.
        got: String,
        /// The valid names.
        valid: Vec<String>,
    },
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// A float as an error writes it: in exponent form where it is far from 1 (1e-300, 1e300, as
/// Python's `repr` does; Rust's `Display` writes every digit), as `Display` otherwise. For
/// floats only: an integer keeps every digit.
pub fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl Error {
    /// An [`Error::InvalidParameter`] for `field` with `value` and what was `expected`.
    pub fn invalid(field: &str, value: impl fmt::Display, expected: &str) -> Self {
        Error::InvalidParameter {
            field: field.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    /// An [`Error::UnknownChoice`] for `field`.
    pub fn unknown(field: &str, got: &str, valid: &[&str]) -> Self {
        Error::UnknownChoice {
            field: field.to_string(),
            got: got.to_string(),
            valid: valid.iter().map(|s| s.to_string()).collect(),
        }
    }

    /// An [`Error::InvalidShape`] for `field`.
    pub fn shape(field: &str, got: impl fmt::Display, expected: impl fmt::Display) -> Self {
        Error::InvalidShape {
            field: field.to_string(),
            got: got.to_string(),
            expected: expected.to_string(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter {
                field,
                value,
                expected,
            } => {
                write!(f, "invalid {field} = {value}: expected {expected}")
            }
            Error::InvalidShape {
                field,
                got,
                expected,
            } => {
                write!(
                    f,
                    "invalid shape for {field}: got {got}, expected {expected}"
                )
            }
            Error::UnknownChoice { field, got, valid } => {
                write!(
                    f,
                    "unknown {field} {got:?}: valid choices are {}",
                    valid.join(", ")
                )
            }
        }
    }
}

impl std::error::Error for Error {}

/// `Ok(value)` when `value` is finite and `> 0`, else an error naming `field`.
pub fn positive(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(field, value, "a finite number > 0"))
    }
}

/// `Ok(value)` when `value` is finite and `>= 0`, else an error naming `field`.
pub fn non_negative(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(field, value, "a finite number >= 0"))
    }
}

/// `Ok(value)` when `value` is finite, else an error naming `field`.
pub fn finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(field, value, "a finite number"))
    }
}

/// `Ok(value)` when `lo <= value <= hi` (finite), else an error naming `field` and the range.
pub fn within(field: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    // Finite bounds, so that `Bounds::contains` rejects an infinite value as the doc says.
    debug_assert!(lo.is_finite() && hi.is_finite(), "{field}: [{lo}, {hi}]");
    crate::options::Bounds::closed(lo, hi).check(field, value)
}

/// `Ok(value)` when `0 < value <= hi`, else an error naming `field` and the range.
pub fn positive_at_most(field: &str, value: f64, hi: f64) -> Result<f64> {
    debug_assert!(hi.is_finite(), "{field}: (0, {hi}]");
    crate::options::Bounds::left_open(0.0, hi).check(field, value)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn expected(r: Result<f64>) -> String {
        match r {
            Err(Error::InvalidParameter { expected, .. }) => expected,
            other => panic!("expected an InvalidParameter, got {other:?}"),
        }
    }

    #[test]
    fn range_checks_keep_their_ends_and_reject_nan_and_infinities() {
        assert_eq!(within("k", 0.0, 0.0, 1e4), Ok(0.0));
        assert_eq!(within("k", 1e4, 0.0, 1e4), Ok(1e4));
        for bad in [
            -1e-12,
            1e4 + 1e-9,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(
                expected(within("k", bad, 0.0, 1e4)),
                "a number in [0, 1e4]",
                "{bad}"
            );
        }
        assert_eq!(positive_at_most("m", 100.0, 100.0), Ok(100.0));
        assert_eq!(positive_at_most("m", 1e-300, 100.0), Ok(1e-300));
        for bad in [0.0, -1.0, 100.5, f64::NAN, f64::INFINITY] {
            assert_eq!(
                expected(positive_at_most("m", bad, 100.0)),
                "a number in (0, 100]",
                "{bad}"
            );
        }
    }
}
