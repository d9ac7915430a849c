//! The via-point task shared by the tests: a 2-DOF minimum-jerk reach (0, 0) → (1, 1) in
//! 1 s, learned with 10 kernels per DOF, that should pass the via-point (0.5, 0.9) at
//! t = 0.5 s (the demonstration passes (0.5, 0.5), 0.4 away), with a small acceleration
//! cost: J = |y(0.5) − v|² + 10⁻⁶ · mean over samples of |ÿ|².
#![allow(dead_code)]

use dmpkit::{DiscreteDmp, LearnOptions, Trajectory};
use dmpkit_opt::Candidate;

pub const VIA: [f64; 2] = [0.5, 0.9];
pub const VIA_SAMPLE: usize = 500;
pub const ACC_WEIGHT: f64 = 1e-6;

pub fn reach() -> DiscreteDmp {
    let demo = dmpkit::demos::reach(&[0.0; 2], &[1.0; 2], 0.001, 1.0).unwrap();
    DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(10)).unwrap()
}

/// (squared via-point distance, acceleration term) of a rollout.
pub fn parts(tr: &Trajectory) -> (f64, f64) {
    let d2: f64 = (0..2)
        .map(|j| (tr.y[2 * VIA_SAMPLE + j] - VIA[j]).powi(2))
        .sum();
    let acc = tr.ydd.as_ref().unwrap();
    let a2 = acc.iter().map(|a| a * a).sum::<f64>() / tr.len() as f64;
    (d2, ACC_WEIGHT * a2)
}

pub fn cost(c: &Candidate) -> f64 {
    match c.rollout() {
        Ok(tr) => {
            let (d, a) = parts(&tr);
            d + a
        }
        Err(_) => f64::INFINITY,
    }
}
