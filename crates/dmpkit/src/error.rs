//! Errors of the numeric core. Every fallible entry point returns [`Error`];
//! nothing in the library panics on user data.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::string::String;
use core::fmt;

/// What went wrong, in words a user can act on: one variant per cause a program may want
/// to handle (match on the variant, never on the message); the rest carry their message.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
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
    /// A DOF of a demonstration ends where it starts (but moves): the goal-offset scaling
    /// of eq. 2.3 cannot represent it; the amplitude scaling of eq. 2.19 can.
    StartEqualsGoal {
        /// Index of the demonstration (0-based).
        demo: usize,
        /// Index of the DOF and its name.
        dof: usize,
        /// The DOF's name.
        name: String,
        /// `g − y0` as learned.
        offset: f64,
    },
    /// A learning option that does not apply to the kind of DMP being learned.
    NotApplicable {
        /// The option as the user knows it (`trim`, `alpha_x`, …).
        option: &'static str,
        /// What it was given to and what to use instead.
        reason: &'static str,
    },
    /// The least-squares system is singular (too few samples for the kernels).
    Singular,
    /// A state that does not belong to the model it is stepped with (other DOF or kernel
    /// counts, resized vectors).
    ForeignState,
    /// A movement left double precision: a value of a rollout or a step is not finite
    /// (weights, goal or amplitude too large to integrate, or coupling terms that blow up).
    Overflow {
        /// What overflowed (`rollout`, `pose rollout`, `sequence`, …).
        what: &'static str,
        /// Time of the first sample with a value that is not finite, s.
        t: f64,
    },
    /// A model (or model file) is inconsistent.
    Model(String),
    /// A trajectory is malformed (too short, non-increasing time, non-finite values, …).
    Data(String),
}

impl Error {
    /// For an error about one demonstration: its index and the problem (without the
    /// "demonstration N:" prefix), so that a caller can name the file instead.
    pub fn demo_reason(&self) -> Option<String> {
        match self {
            Error::Demo { reason, .. } => Some(reason.clone()),
            Error::StartEqualsGoal { name, offset, .. } => Some(alloc::format!(
                "DOF '{name}' ends where it starts (g − y0 = {offset:e}): eq. 2.3 scales the \
                 forcing term by g − y0 and cannot represent it; use the amplitude scaling of \
                 eq. 2.19"
            )),
            _ => None,
        }
    }
    /// The index of the demonstration an error is about, if any.
    pub fn demo_index(&self) -> Option<usize> {
        match self {
            Error::Demo { index, .. } => Some(*index),
            Error::StartEqualsGoal { demo, .. } => Some(*demo),
            _ => None,
        }
    }
    /// The same error about demonstration `i` instead.
    pub(crate) fn for_demo(self, i: usize) -> Self {
        match self {
            Error::Demo { reason, .. } => Error::Demo { index: i, reason },
            Error::StartEqualsGoal {
                dof, name, offset, ..
            } => Error::StartEqualsGoal {
                demo: i,
                dof,
                name,
                offset,
            },
            other => other,
        }
    }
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
            } => write!(f, "invalid {name} = {}: {reason}", short(*value)),
            Error::Dimension {
                what,
                expected,
                got,
            } => write!(f, "{what}: expected {expected}, got {got}"),
            Error::Demo { index, reason } => write!(f, "demonstration {}: {reason}", index + 1),
            Error::StartEqualsGoal { demo, .. } => {
                write!(
                    f,
                    "demonstration {}: {}",
                    demo + 1,
                    self.demo_reason().unwrap_or_default()
                )
            }
            Error::NotApplicable { option, reason } => write!(f, "option {option}: {reason}"),
            Error::Singular => write!(
                f,
                "invalid model: the least-squares system is singular (the kernels saw too few \
                 samples; use fewer kernels or a larger ridge)"
            ),
            Error::ForeignState => write!(
                f,
                "invalid model: state vectors must have one entry per DOF (do not resize them)"
            ),
            Error::Overflow { what, t } => write!(
                f,
                "the {what} overflows double precision at t = {} s: the model's weights or the \
                 goal and amplitude are too large",
                short(*t)
            ),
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

/// `v` for a message: plain when moderate, in exponent notation when tiny or huge (the
/// plain form of 10⁻³⁰⁰ has 300 zeros).
pub(crate) fn short(v: f64) -> String {
    let a = libm::fabs(v);
    if a == 0.0 || (1e-4..1e15).contains(&a) || !a.is_finite() {
        alloc::format!("{v}")
    } else {
        alloc::format!("{v:e}")
    }
}
