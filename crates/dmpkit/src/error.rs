//! Errors of the numeric core. Every fallible entry point returns [`Error`];
//! nothing in the library panics on user data.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::string::String;
use core::fmt;

/// What went wrong, in words a user can act on.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A scalar parameter is out of its valid range (non-finite, non-positive, …).
    Parameter {
        /// Parameter name as the user knows it (`tau`, `dt`, `alpha_z`, …).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// Two sizes that must agree do not.
    Dimension {
        /// What was being sized.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A demonstration cannot be learned from.
    Demo {
        /// Index of the demonstration (0-based) in the list given to `learn`.
        index: usize,
        /// The problem.
        reason: String,
    },
    /// A model (or model file) is inconsistent.
    Model(String),
    /// A trajectory is malformed (too short, non-increasing time, non-finite values, …).
    Data(String),
}

impl Error {
    pub(crate) fn param(name: &'static str, value: f64, reason: &'static str) -> Self {
        Error::Parameter {
            name,
            value,
            reason,
        }
    }
    pub(crate) fn dim(what: &'static str, expected: usize, got: usize) -> Self {
        Error::Dimension {
            what,
            expected,
            got,
        }
    }
    pub(crate) fn demo(index: usize, reason: impl Into<String>) -> Self {
        Error::Demo {
            index,
            reason: reason.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Parameter {
                name,
                value,
                reason,
            } => write!(
                f,
                "invalid {name} = {}: {reason}",
                crate::trajectory::short(*value)
            ),
            Error::Dimension {
                what,
                expected,
                got,
            } => write!(f, "{what}: expected {expected}, got {got}"),
            Error::Demo { index, reason } => write!(f, "demonstration {}: {reason}", index + 1),
            Error::Model(m) => write!(f, "invalid model: {m}"),
            Error::Data(m) => write!(f, "{m}"),
        }
    }
}

impl core::error::Error for Error {}

/// Result alias of the crate.
pub type Result<T, E = Error> = core::result::Result<T, E>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::param(name, value, "must be finite and > 0"))
    }
}

/// Checks that every entry of `values` is finite.
pub(crate) fn finite_all(name: &'static str, values: &[f64]) -> Result<()> {
    if crate::simd::all_finite(values) {
        return Ok(());
    }
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(Error::param(name, *v, "must be finite")),
        None => Ok(()),
    }
}
