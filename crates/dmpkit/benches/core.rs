//! Core benchmarks of dmpkit (see BENCHMARKS.md for the workloads and results).
//!
//! Run with `scripts/bench` or `cargo bench -p dmpkit --bench core`.
//!
//! Workloads (all at dt = 1 ms, default learning options apart from the kernel count):
//! - W1: discrete fit / rollout, 1 DOF, 1 s (1001 samples), 50 kernels
//! - W2: discrete fit / rollout, 7 DOF, 1 s (1001 samples), 50 kernels
//! - W3: discrete fit / rollout, 7 DOF, 10 s (10001 samples), 100 kernels
//! - W4: rhythmic fit / rollout, 1 DOF, 2 s (2001 samples, two periods), 20 kernels
//! - W5: one `step` of the W2 model (Euler, RK4 and exponential), cycling over the whole movement
//! - W6: one `step` of a discrete pose DMP (`CartesianDmp`, 50 kernels, 1 s demo), with a
//!   plain 6-DOF `DiscreteDmp` of 50 kernels as the anchor, and one `step` of a rhythmic pose
//!   DMP (`RhythmicCartesianDmp`, 50 kernels, two periods of 1 s)
//!
//! Discrete demo: minimum jerk 0 → 1 plus a Gaussian dip `−0.3·exp(−(s−0.5)²/(2·0.08²))`
//! in normalized time `s = t / T`; DOF i of D is scaled by `linspace(0.5, 2.0, D)[i]`.
//! Rhythmic demo: `sin(2πt) + 0.25 cos(4πt + 0.77) + 0.1 sin(6πt + 3)`.
//! Pose demo (W6): `dmpkit::demos::pose_reach`, a minimum-jerk reach with a sideways bump and
//! the orientation `R0 ∗ exp(r(s)/2)` with the non-planar rotation vector
//! `r = (0.9 m + 0.25 b, −0.5 m + 0.3 b, 1.3 m − 0.1 b)`, `m` minimum jerk, `b = sin(π s)`.
//! Wipe demo: `dmpkit::demos::wipe`, a circle of radius 0.1 and a periodic rotation vector
//! of 0.1–0.3 rad.

use divan::{black_box, Bencher};
use dmpkit::{
    CartesianDmp, Coupling, DiscreteDmp, Integrator, LearnOptions, PoseState, RhythmicCartesianDmp,
    RhythmicDmp, RolloutOptions, Trajectory,
};

fn main() {
    divan::main();
}

const DT: f64 = 0.001;

/// `linspace(0.5, 2.0, d)[i]` (0.5 for a single DOF).
fn dof_scale(i: usize, d: usize) -> f64 {
    if d == 1 {
        0.5
    } else {
        0.5 + 1.5 * i as f64 / (d - 1) as f64
    }
}

/// Minimum-jerk reach 0 → 1 with a dip (Figure 1), in normalized time `s ∈ [0, 1]`.
fn reach(s: f64) -> f64 {
    dmpkit::demos::figure1(s).0
}

/// The discrete demonstration: `d` DOFs, `duration` seconds at 1 kHz.
fn discrete_demo(d: usize, duration: f64) -> Trajectory {
    Trajectory::from_fn(d, DT, duration, |t, y| {
        let r = reach(t / duration);
        for (i, v) in y.iter_mut().enumerate() {
            *v = dof_scale(i, d) * r;
        }
    })
    .expect("valid discrete demo")
}

/// The rhythmic demonstration: 1 DOF, two periods of 1 s at 1 kHz.
fn rhythmic_demo() -> Trajectory {
    dmpkit::demos::figure3_demo(DT, 2.0).expect("valid rhythmic demo")
}

fn options(n_basis: usize) -> LearnOptions {
    LearnOptions {
        n_basis,
        ..Default::default()
    }
}

/// (DOFs, duration in s, kernels) of the discrete workloads.
const W1: (usize, f64, usize) = (1, 1.0, 50);
const W2: (usize, f64, usize) = (7, 1.0, 50);
const W3: (usize, f64, usize) = (7, 10.0, 100);

fn bench_fit(bencher: Bencher, (d, duration, n): (usize, f64, usize)) {
    let demos = [discrete_demo(d, duration)];
    let o = options(n);
    bencher.bench(|| DiscreteDmp::learn(black_box(&demos), black_box(&o)).expect("fit"));
}

fn bench_rollout(bencher: Bencher, (d, duration, n): (usize, f64, usize)) {
    let dmp = DiscreteDmp::learn(&[discrete_demo(d, duration)], &options(n)).expect("fit");
    let o = RolloutOptions::default();
    bencher.bench(|| black_box(&dmp).rollout(black_box(&o)).expect("rollout"));
}

mod fit {
    use super::*;

    #[divan::bench(sample_count = 200)]
    fn w1_1dof_1s_50k(bencher: Bencher) {
        bench_fit(bencher, W1);
    }

    #[divan::bench(sample_count = 200)]
    fn w2_7dof_1s_50k(bencher: Bencher) {
        bench_fit(bencher, W2);
    }

    #[divan::bench(sample_count = 50)]
    fn w3_7dof_10s_100k(bencher: Bencher) {
        bench_fit(bencher, W3);
    }

    /// The W2 demonstration and a learner without the per-kernel statistics.
    fn w2_learner() -> (Trajectory, dmpkit::learn::DiscreteLearner) {
        let (d, duration, n) = W2;
        let o = LearnOptions {
            stats: false,
            ..options(n)
        };
        let learner = dmpkit::learn::DiscreteLearner::new(&o).expect("options");
        (discrete_demo(d, duration), learner)
    }

    /// W2 refitted by a kept `DiscreteLearner` from borrowed arrays without the per-kernel
    /// statistics.
    #[divan::bench(sample_count = 200)]
    fn w2_learner_no_stats(bencher: Bencher) {
        let (demo, mut learner) = w2_learner();
        bencher.bench_local(|| {
            learner
                .learn_arrays(black_box(&demo.t), black_box(&demo.y), &demo.names)
                .expect("fit")
        });
    }

    /// [`w2_learner_no_stats`] into the previous model's memory: what Python's `imitate`
    /// runs.
    #[divan::bench(sample_count = 200)]
    fn w2_refit_into(bencher: Bencher) {
        let (demo, mut learner) = w2_learner();
        let mut model = learner
            .learn_arrays(&demo.t, &demo.y, &demo.names)
            .expect("fit");
        bencher.bench_local(|| {
            learner
                .learn_arrays_into(
                    black_box(&demo.t),
                    black_box(&demo.y),
                    &demo.names,
                    &mut model,
                )
                .expect("fit")
        });
    }

    #[divan::bench(sample_count = 100)]
    fn w4_rhythmic_1dof_2s_20k(bencher: Bencher) {
        let demos = [rhythmic_demo()];
        let o = options(20);
        bencher.bench(|| RhythmicDmp::learn(black_box(&demos), black_box(&o)).expect("fit"));
    }
}

mod rollout {
    use super::*;

    #[divan::bench(sample_count = 200)]
    fn w1_1dof_1s_50k(bencher: Bencher) {
        bench_rollout(bencher, W1);
    }

    #[divan::bench(sample_count = 200)]
    fn w2_7dof_1s_50k(bencher: Bencher) {
        bench_rollout(bencher, W2);
    }

    #[divan::bench(sample_count = 50)]
    fn w3_7dof_10s_100k(bencher: Bencher) {
        bench_rollout(bencher, W3);
    }

    /// W3 into one kept trajectory (`rollout_into`): the outputs' memory reused.
    #[divan::bench(sample_count = 50)]
    fn w3_into(bencher: Bencher) {
        let (d, duration, n) = W3;
        let dmp = DiscreteDmp::learn(&[discrete_demo(d, duration)], &options(n)).expect("fit");
        let o = RolloutOptions::default();
        let mut out = dmp.rollout(&o).expect("rollout");
        bencher.bench_local(|| {
            black_box(&dmp)
                .rollout_into(black_box(&o), &mut out)
                .expect("rollout")
        });
    }

    #[divan::bench(sample_count = 100)]
    fn w4_rhythmic_1dof_2s_20k(bencher: Bencher) {
        let dmp = RhythmicDmp::learn(&[rhythmic_demo()], &options(20)).expect("fit");
        let o = RolloutOptions::default();
        bencher.bench(|| black_box(&dmp).rollout(black_box(&o)).expect("rollout"));
    }

    /// Anchor measured in the same run: the W2 rollout one `Dmp::step` per sample (what
    /// `rollout` did before it was batched; `rollout_with` without coupling still does).
    #[divan::bench(sample_count = 200)]
    fn w2_stepped_anchor(bencher: Bencher) {
        let (d, duration, n) = W2;
        let dmp = DiscreteDmp::learn(&[discrete_demo(d, duration)], &options(n)).expect("fit");
        let o = RolloutOptions::default();
        bencher.bench(|| {
            black_box(&dmp)
                .rollout_with(black_box(&o), &mut [], |_, _| {})
                .expect("rollout")
        });
    }

    /// The W2 rollout with RK4.
    #[divan::bench(sample_count = 200)]
    fn w2_rk4(bencher: Bencher) {
        let (d, duration, n) = W2;
        let dmp = DiscreteDmp::learn(&[discrete_demo(d, duration)], &options(n)).expect("fit");
        let o = RolloutOptions {
            integrator: Some(Integrator::Rk4),
            ..Default::default()
        };
        bencher.bench(|| black_box(&dmp).rollout(black_box(&o)).expect("rollout"));
    }
}

/// W5: one step of the 7-DOF, 50-kernel model. The state starts at `x = 1` and is put
/// back to the start once `t > τ`, so successive iterations sweep the whole movement
/// (all phases, not just the first step).
mod step {
    use super::*;

    fn bench_step(bencher: Bencher, integrator: Integrator) {
        let (d, duration, n) = W2;
        let mut dmp = DiscreteDmp::learn(&[discrete_demo(d, duration)], &options(n)).expect("fit");
        dmp.set_integrator(integrator);
        let start = dmp.start();
        let mut st = dmp.start();
        let tau = dmp.tau();
        let c = Coupling::default();
        bencher.bench_local(|| {
            dmp.step(black_box(&mut st), black_box(DT), &c)
                .expect("step");
            if st.t > tau {
                st.t = start.t;
                st.phase = start.phase;
                st.y.copy_from_slice(&start.y);
                st.z.copy_from_slice(&start.z);
            }
        });
    }

    #[divan::bench(sample_count = 200, sample_size = 1000)]
    fn w5_7dof_50k_euler(bencher: Bencher) {
        bench_step(bencher, Integrator::Euler);
    }

    #[divan::bench(sample_count = 200, sample_size = 1000)]
    fn w5_7dof_50k_rk4(bencher: Bencher) {
        bench_step(bencher, Integrator::Rk4);
    }

    /// The default integrator (the exact step of the spring-damper).
    #[divan::bench(sample_count = 200, sample_size = 1000)]
    fn w5_7dof_50k_exponential(bencher: Bencher) {
        bench_step(bencher, Integrator::Exponential);
    }

    /// The default step with the velocity and acceleration limits term (docs/MODEL.md §11).
    #[divan::bench(sample_count = 200, sample_size = 1000)]
    fn w5_7dof_50k_limits(bencher: Bencher) {
        let (d, duration, n) = W2;
        let dmp = DiscreteDmp::learn(&[discrete_demo(d, duration)], &options(n)).expect("fit");
        let mut limits = dmpkit::Limits::new(d, vec![0.5; d], vec![5.0; d], DT).expect("limits");
        let start = dmp.start();
        let mut st = dmp.start();
        let tau = dmp.tau();
        bencher.bench_local(|| {
            dmp.step_coupled(black_box(&mut st), black_box(DT), &mut [&mut limits])
                .expect("step");
            if st.t > 4.0 * tau {
                st.clone_from(&start);
                limits.reset();
            }
        });
    }
}

/// W6: one step of a pose DMP (50 kernels) and, as the anchor in the same run, of a plain
/// 6-DOF discrete DMP (50 kernels); both put back to the start once `t > τ` (rhythmic: after
/// two periods), so the iterations sweep the whole movement.
mod pose {
    use super::*;
    use dmpkit::CanonicalSystem;

    /// The discrete pose demonstration (1 s at 1 kHz).
    fn pose_demo() -> Trajectory {
        dmpkit::demos::pose_reach(DT, 1.0).expect("valid pose demo")
    }

    /// The rhythmic pose demonstration (two periods of 1 s at 1 kHz).
    fn wipe_demo() -> Trajectory {
        dmpkit::demos::wipe(DT, 2.0).expect("valid wipe demo")
    }

    fn bench_pose_step<C, B>(bencher: Bencher, dmp: &dmpkit::PoseDmp<C, B>, until: f64)
    where
        C: CanonicalSystem,
        B: dmpkit::Basis,
    {
        let start: PoseState = dmp.start();
        let mut st = dmp.start();
        bencher.bench_local(|| {
            dmp.step(black_box(&mut st), black_box(DT)).expect("step");
            if st.state.t > until {
                st.clone_from(&start);
            }
        });
    }

    #[divan::bench(sample_count = 200, sample_size = 1000)]
    fn w6_pose_50k(bencher: Bencher) {
        let dmp = CartesianDmp::learn(&[pose_demo()], &options(50)).expect("fit");
        let until = dmp.dmp().canonical().default_duration(dmp.tau());
        bench_pose_step(bencher, &dmp, until);
    }

    /// One uncoupled `Dmp::step` per iteration, back to the start after `until` seconds.
    fn bench_dmp_step<C, B>(bencher: Bencher, dmp: &dmpkit::Dmp<C, B>, until: f64)
    where
        C: CanonicalSystem,
        B: dmpkit::Basis,
    {
        let start = dmp.start();
        let mut st = dmp.start();
        let c = Coupling::default();
        bencher.bench_local(|| {
            dmp.step(black_box(&mut st), black_box(DT), &c)
                .expect("step");
            if st.t > until {
                st.clone_from(&start);
            }
        });
    }

    /// Anchor: a plain 6-DOF discrete DMP of 50 kernels (the W2 demo's first six DOFs).
    #[divan::bench(sample_count = 200, sample_size = 1000)]
    fn w6_anchor_6dof_50k(bencher: Bencher) {
        let dmp = DiscreteDmp::learn(&[discrete_demo(6, 1.0)], &options(50)).expect("fit");
        bench_dmp_step(bencher, &dmp, dmp.tau());
    }

    /// Anchor of the rhythmic one: a plain 6-DOF rhythmic DMP of 50 kernels (the rhythmic
    /// demo on six DOFs, scaled as the discrete ones).
    #[divan::bench(sample_count = 200, sample_size = 1000)]
    fn w6_anchor_rhythmic_6dof_50k(bencher: Bencher) {
        let demo = Trajectory::from_fn(6, DT, 2.0, |t, y| {
            let r = dmpkit::demos::figure3(t).0;
            for (i, v) in y.iter_mut().enumerate() {
                *v = dof_scale(i, 6) * r;
            }
        })
        .expect("valid rhythmic demo");
        let dmp = RhythmicDmp::learn(&[demo], &options(50)).expect("fit");
        bench_dmp_step(bencher, &dmp, dmp.canonical().default_duration(dmp.tau()));
    }

    #[divan::bench(sample_count = 200, sample_size = 1000)]
    fn w6_rhythmic_pose_50k(bencher: Bencher) {
        let dmp = RhythmicCartesianDmp::learn(&[wipe_demo()], &options(50)).expect("fit");
        let until = dmp.dmp().canonical().default_duration(dmp.tau());
        bench_pose_step(bencher, &dmp, until);
    }
}
