//! # dmpkit — Dynamical Movement Primitives
//!
//! An implementation of Ijspeert, Nakanishi, Hoffmann, Pastor & Schaal, *Dynamical
//! Movement Primitives: Learning Attractor Models for Motor Behaviors* (Neural
//! Computation 25, 2013). The modules follow the paper's design principle (section 2.1.7):
//!
//! | idea | module |
//! |---|---|
//! | canonical system (eqs. 2.2, 2.5) | [`canonical`] |
//! | function approximator (eqs. 2.3, 2.4, 2.6, 2.7) | [`kernels`] |
//! | transformation system (eqs. 2.1, 2.12) | [`transformation`] |
//! | the composed discrete and rhythmic DMPs, `step` and rollout | [`dmp`] |
//! | coupling terms (eqs. 3.1–3.11) | [`coupling`] |
//! | discrete DMPs that end in motion (moving goal, eq. 12.1) | [`final_velocity`] |
//! | velocity and acceleration limits by temporal coupling (eq. 3.11) | [`limits`] |
//! | sequences of primitives without stops | [`sequence`] |
//! | numerical integration | [`integrate`] |
//! | learning: options, high-level parameters, the learners | [`learn`] |
//! | incremental learning: recursive least squares with forgetting | [`rls`] |
//! | demonstrations and rollouts, preprocessing | [`trajectory`] |
//! | demonstrations for examples, tests and figures: minimum jerk, Figures 1 and 3 | [`demos`] |
//! | local coordinate frames (section 3.4) | [`frame`] |
//! | Cartesian pose DMPs: position and unit-quaternion orientation on one phase | [`pose`], [`quaternion`] |
//! | model files; [`Primitive`], the one type any of them loads into | [`model`], [`primitive`] |
//! | the equations in plain code, which the fast paths are tested against | [`reference`](mod@reference) |
//! | CSV files (`std`) | [`io`] |
//!
//! The numeric core builds without `std` (`default-features = false`, needs `alloc`).
//!
//! ```
//! use dmpkit::{DiscreteDmp, LearnOptions, RolloutOptions};
//! // A minimum-jerk reach with a dip, 1 s at 1 kHz (the paper's Figure 1).
//! let demo = dmpkit::demos::figure1_demo(0.001)?;
//! let dmp = DiscreteDmp::learn(&[demo.clone()], &LearnOptions::with_basis(30))?;
//! let replay = dmp.rollout(&RolloutOptions::default())?;
//! let rmse = (demo.y.iter().zip(&replay.y).map(|(a, b)| (a - b).powi(2)).sum::<f64>()
//!     / demo.y.len() as f64).sqrt();
//! assert!(rmse < 0.01);
//! # Ok::<(), dmpkit::Error>(())
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]
// Numeric kernels index several arrays in lock-step; ranges read clearer than zips there.
#![allow(clippy::needless_range_loop)]
// No unwrap/expect/panic and no indexing that could panic on any path of the library
// (tests may use them); the few hot loops that index carry an `allow` with the reason
// every index is in bounds (HARDENING.md, "Audit").
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

extern crate alloc;

pub mod canonical;
pub mod coupling;
pub mod demos;
pub mod dmp;
pub mod error;
pub mod final_velocity;
pub mod frame;
pub mod integrate;
#[cfg(feature = "std")]
pub mod io;
pub mod kernels;
pub mod learn;
pub mod limits;
mod lsq;
mod lwr;
pub mod model;
pub mod motion;
pub mod pose;
pub mod primitive;
pub mod quaternion;
#[cfg(feature = "std")]
pub mod recognize;
pub mod reference;
pub mod report;
pub mod rls;
pub mod sequence;
pub mod simd;
mod target;
pub mod trajectory;
pub mod transformation;

/// The README's Rust quick start, compiled and run as a doctest so it stays true.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctest;

pub use canonical::{
    CanonicalSystem, ExponentialDecay, HopfOscillator, PhaseOscillator, SecondOrderDecay,
};
pub use dmp::{
    Coupling, DiscreteDmp, Dmp, DmpParts, ForcingScale, FourierDmp, HopfDmp, RhythmicDmp,
    RolloutOptions, SecondOrderDmp, State,
};
pub use error::{Error, Result};
pub use final_velocity::{FinalVelocityDmp, MovingGoalState};
pub use frame::{LocalFrameDmp, LocalFrameState};
pub use integrate::Integrator;
pub use kernels::{Basis, FourierBasis, GaussianBasis, VonMisesBasis};
pub use learn::{DiscreteLearner, FitStats, LearnOptions, Regression};
pub use limits::{LimitedPoseRollout, LimitedRollout, Limits};
pub use model::{Kind, Model, ModelFile};
pub use motion::Motion;
pub use pose::{CartesianDmp, Pose, PoseDmp, PoseState, PoseTrajectory, RhythmicCartesianDmp};
pub use primitive::Primitive;
pub use quaternion::Quaternion;
pub use rls::Rls;
pub use sequence::{Sequence, SequenceState};
pub use trajectory::{Recording, Trajectory};
pub use transformation::Transformation;
