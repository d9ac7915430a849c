//! A 1 kHz control loop: a DMP stepped from the measured state of a simulated robot.
//!
//! Each tick the robot's joint positions and velocities are measured (with sensor noise),
//! handed to the DMP (`State::set_measured`), the DMP takes one step (eqs. 2.1–2.3) and its
//! `y`, `ẏ`, `ÿ` become the command of a PD law with acceleration feed-forward. The plant is
//! a double integrator per joint. In every episode the robot is pushed for 50 ms (an
//! external acceleration); the DMP restarts its attractor from wherever the push left the
//! robot and still reaches the goal (section 2.1.3 of the paper).
//!
//! Reported: the latency of `set_measured` + `step` per tick as percentiles over 10⁶ ticks
//! (500 episodes of 2 s), the largest deviation from the unpushed movement, the time to
//! come back within 1 % of the range, and the final error.
//!
//! `cargo run --release -p dmpkit --example control_loop [-- TICKS]`

use std::time::Instant;

use dmpkit::{Coupling, DiscreteDmp, LearnOptions, RolloutOptions, Trajectory};

const DT: f64 = 0.001;
const EPISODE: usize = 2000;
const DOFS: usize = 3;
/// PD gains of the joint controller (critically damped, ω = 20 rad/s).
const KP: f64 = 400.0;
const KD: f64 = 40.0;
/// Sensor noise (standard deviations) of the measured position and velocity.
const NOISE_Y: f64 = 1e-4;
const NOISE_YD: f64 = 1e-3;
/// The push on joint 0: first tick, end tick (50 ms from 0.3 s), external acceleration.
const PUSH: (usize, usize, f64) = (300, 350, 40.0);

/// xorshift64* with Box–Muller: reproducible noise without a dependency.
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn demo() -> Trajectory {
    Trajectory::from_fn(DOFS, DT, 1.0, |t, y| {
        let s = dmpkit::demos::min_jerk(t);
        let bump = (-(t - 0.5) * (t - 0.5) / (2.0 * 0.1 * 0.1)).exp();
        y[0] = 0.8 * s + 0.2 * bump;
        y[1] = -0.5 * s;
        y[2] = 0.3 * s - 0.15 * bump;
    })
    .expect("a valid demonstration")
}

fn percentile(sorted: &[u32], p: f64) -> u32 {
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted.get(i).copied().unwrap_or(0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ticks: usize = match std::env::args().nth(1) {
        Some(a) => a
            .parse()
            .map_err(|_| format!("TICKS must be a count, got {a:?}"))?,
        None => 1_000_000,
    };
    let episodes = ticks.div_ceil(EPISODE).max(1);
    let dmp = DiscreteDmp::learn(&[demo()], &LearnOptions::default())?;
    // the unpushed movement, for the deviation
    let nominal = dmp.rollout(&RolloutOptions {
        duration: Some(EPISODE as f64 * DT),
        ..RolloutOptions::default()
    })?;
    let range = dmp
        .y0()
        .iter()
        .zip(dmp.goal())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);

    let mut st = dmp.start();
    let c = Coupling::default();
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let (mut q, mut qd) = (vec![0.0; DOFS], vec![0.0; DOFS]);
    let (mut qm, mut qdm) = (vec![0.0; DOFS], vec![0.0; DOFS]);
    let mut latency = Vec::with_capacity(episodes * EPISODE);
    let (mut worst_dev, mut worst_final, mut worst_recover) = (0.0f64, 0.0f64, 0usize);

    for _ in 0..episodes {
        dmp.restart(&mut st);
        q.copy_from_slice(dmp.y0());
        qd.fill(0.0);
        let mut last_far = 0;
        for k in 0..EPISODE {
            for j in 0..DOFS {
                qm[j] = q[j] + NOISE_Y * noise.gauss();
                qdm[j] = qd[j] + NOISE_YD * noise.gauss();
            }
            let t0 = Instant::now();
            st.set_measured(&qm, &qdm)?;
            dmp.step(&mut st, DT, &c)?;
            let ns = t0.elapsed().as_nanos();
            latency.push(u32::try_from(ns).unwrap_or(u32::MAX));
            // PD + feed-forward on the plant (semi-implicit Euler)
            for j in 0..DOFS {
                let ext = if j == 0 && (PUSH.0..PUSH.1).contains(&k) {
                    PUSH.2
                } else {
                    0.0
                };
                let u = st.ydd[j] + KP * (st.y[j] - q[j]) + KD * (st.yd[j] - qd[j]);
                qd[j] += DT * (u + ext);
                q[j] += DT * qd[j];
            }
            let dev = (0..DOFS)
                .map(|j| (q[j] - nominal.y[(k + 1) * DOFS + j]).abs())
                .fold(0.0, f64::max);
            worst_dev = worst_dev.max(dev);
            if dev > 0.01 * range {
                last_far = k;
            }
        }
        worst_recover = worst_recover.max(last_far.saturating_sub(PUSH.1));
        let fin = (0..DOFS)
            .map(|j| (q[j] - dmp.goal()[j]).abs())
            .fold(0.0, f64::max);
        worst_final = worst_final.max(fin);
    }

    let n = latency.len();
    let mean = latency.iter().map(|&v| f64::from(v)).sum::<f64>() / n as f64;
    latency.sort_unstable();
    println!(
        "{n} ticks at 1 kHz ({episodes} episodes of {:.1} s, {DOFS} DOFs, {} kernels)",
        EPISODE as f64 * DT,
        dmp.n_basis()
    );
    println!(
        "set_measured + step latency: p50 {} ns, p99 {} ns, p99.9 {} ns, max {} ns, mean {mean:.0} ns (includes one Instant::now pair)",
        percentile(&latency, 0.5),
        percentile(&latency, 0.99),
        percentile(&latency, 0.999),
        latency.last().copied().unwrap_or(0)
    );
    println!(
        "push of {} m/s² for {} ms on joint 0: largest deviation from the unpushed movement {:.4} ({:.1} % of the range {range:.2}), back within 1 % of the range {} ms after the push, final error {:.2e} (worst episode)",
        PUSH.2,
        PUSH.1 - PUSH.0,
        worst_dev,
        100.0 * worst_dev / range,
        worst_recover,
        worst_final
    );
    Ok(())
}
