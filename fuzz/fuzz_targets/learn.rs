//! Arbitrary finite trajectories (built from the bytes) and learning options into the
//! discrete and rhythmic learners.
#![no_main]
use dmpkit::{ForcingScale, Integrator, LearnOptions, Regression, Trajectory};
use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| {
    if data.len() < 8 {
        return;
    }
    let (head, rest) = data.split_at(8);
    let d = 1 + head[0] as usize % 3;
    let o = LearnOptions {
        n_basis: 1 + head[1] as usize % 60,
        dt: [0.001, 0.002, 0.0005, 0.01][head[2] as usize % 4],
        scaling: [
            None,
            Some(ForcingScale::Amplitude),
            Some(ForcingScale::NormalizedGoalOffset),
        ][head[3] as usize % 3],
        integrator: if head[4] & 1 == 0 {
            Integrator::Euler
        } else {
            Integrator::Rk4
        },
        regression: if head[4] & 2 == 0 {
            Regression::Lwr
        } else {
            Regression::LeastSquares { ridge: 1e-9 }
        },
        trim: head[4] & 4 != 0,
        ..Default::default()
    };
    let uniform = head[5] & 1 == 0;
    // each sample: a u16 time increment and d f64 values (non-finite ones become 0)
    let width = 2 + 8 * d;
    let mut t = Vec::new();
    let mut y = Vec::new();
    let mut now = 0.0;
    for chunk in rest.chunks_exact(width) {
        t.push(now);
        let step = u16::from_le_bytes([chunk[0], chunk[1]]) as f64;
        now += if uniform { o.dt } else { (1.0 + step) * 1e-5 };
        for v in chunk[2..].chunks_exact(8) {
            let x = f64::from_le_bytes(v.try_into().unwrap_or([0; 8]));
            y.push(if x.is_finite() { x } else { 0.0 });
        }
    }
    if let Ok(tr) = Trajectory::new(t, y, d) {
        common::learn_both(&tr, &o);
    }
});
