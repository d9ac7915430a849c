//! The synthetic 2-D strokes of `crates/dmpkit/tests/recognize.rs` (six shapes, random
//! per-axis gain and offset, wobble, time warp and duration), so Figure 13 can be drawn
//! without external data. Kept identical to the test's generator.

use dmpkit::recognize::Dataset;
use dmpkit::Trajectory;

/// xorshift64*: a tiny deterministic generator, so the synthetic set is always the same.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Number of synthetic classes.
pub const CLASSES: usize = 6;

fn shape(c: usize, s: f64) -> [f64; 2] {
    use std::f64::consts::PI;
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

fn instance(c: usize, rng: &mut Rng) -> Trajectory {
    use std::f64::consts::PI;
    let gain = [rng.range(0.9, 1.1), rng.range(0.9, 1.1)];
    let offset = [rng.range(-0.05, 0.05), rng.range(-0.05, 0.05)];
    let (wa, wf, wp) = (
        rng.range(0.0, 0.03),
        rng.range(1.0, 3.0),
        rng.range(0.0, 6.3),
    );
    let warp = rng.range(-0.4, 0.4);
    let duration = rng.range(0.8, 1.6);
    Trajectory::from_fn(2, 0.005, duration, |t, y| {
        let u = t / duration;
        let s = u - warp / (2.0 * PI) * (2.0 * PI * u).sin();
        let p = shape(c, s);
        let wobble = wa * (wf * PI * s + wp).sin() * (PI * s).sin();
        y[0] = offset[0] + gain[0] * (p[0] + wobble);
        y[1] = offset[1] + gain[1] * (p[1] - wobble);
    })
    .expect("synthetic stroke")
}

/// `per` instances of each synthetic class (the test uses `synthetic(5, 7)`).
pub fn synthetic(per: usize, seed: u64) -> Dataset {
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
