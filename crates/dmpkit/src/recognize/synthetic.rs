//! Synthetic 2-D strokes for recognition without external data: six shapes, each instance
//! with a random per-axis gain and offset, a smooth wobble, a monotone time warp and a
//! random duration, sampled every 5 ms. Deterministic for a seed.

use alloc::format;

use super::Dataset;
use crate::Trajectory;

/// xorshift64*: a tiny deterministic generator, so the synthetic set is always the same.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `[lo, hi)`.
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Number of synthetic classes.
pub const CLASSES: usize = 6;

/// Shape `c` at path parameter `s ∈ [0, 1]`. Start and goal differ on both axes except
/// for class 4, whose y ends where it starts (it exercises the amplitude fallback).
fn shape(c: usize, s: f64) -> [f64; 2] {
    use core::f64::consts::PI;
    match c {
        0 => [s, s + 0.4 * (PI * s).sin()],
        1 => [(PI * s).cos(), (PI * s).sin() + 0.5 * s],
        2 => [s, s + 0.5 * (2.0 * PI * s).sin()],
        3 => [
            s + 0.3 * (2.0 * PI * s).sin(),
            0.4 * (1.0 - (2.0 * PI * s).cos()) + 0.5 * s,
        ],
        4 => [
            (1.0 - s) * (3.0 * PI * s).cos(),
            (1.0 - s) * (3.0 * PI * s).sin(),
        ],
        _ => [s, 0.25 * (4.0 * PI * s).sin() + 0.8 * s],
    }
}

/// One perturbed instance of class `c`: random per-axis gain and offset, a smooth random
/// wobble, a random monotone time warp and duration, sampled every 5 ms.
fn instance(c: usize, rng: &mut Rng) -> Trajectory {
    use core::f64::consts::PI;
    let gain = [rng.range(0.9, 1.1), rng.range(0.9, 1.1)];
    let offset = [rng.range(-0.05, 0.05), rng.range(-0.05, 0.05)];
    let (wa, wf, wp) = (
        rng.range(0.0, 0.03),
        rng.range(1.0, 3.0),
        rng.range(0.0, 6.3),
    );
    let warp = rng.range(-0.4, 0.4); // |warp| < 1 keeps the time warp monotone
    let duration = rng.range(0.8, 1.6);
    Trajectory::from_fn(2, 0.005, duration, |t, y| {
        let u = t / duration;
        let s = u - warp / (2.0 * PI) * (2.0 * PI * u).sin();
        let p = shape(c, s);
        let wobble = wa * (wf * PI * s + wp).sin() * (PI * s).sin();
        if let [x, z] = y {
            *x = offset[0] + gain[0] * (p[0] + wobble);
            *z = offset[1] + gain[1] * (p[1] - wobble);
        }
    })
    .unwrap_or_default()
}

/// One instance of class `class` (below [`CLASSES`]) drawn from `seed` alone.
pub fn stroke(class: usize, seed: u64) -> Trajectory {
    instance(class, &mut Rng(seed))
}

/// `per` instances of each of the synthetic classes, drawn from `seed` (the tests and
/// Figure 13 without LASA use `strokes(5, 7)`).
pub fn strokes(per: usize, seed: u64) -> Dataset {
    let mut rng = Rng(seed);
    let mut ds = Dataset::default();
    for c in 0..CLASSES {
        for k in 0..per {
            ds.push(
                &format!("shape{c}"),
                format!("shape{c}/{k}"),
                instance(c, &mut rng),
            );
        }
    }
    ds
}
