//! Velocity and acceleration limits by temporal coupling (docs/MODEL.md §11): the limits
//! hold, the path is the unlimited one, the goal is reached; naive clipping leaves the path.
use dmpkit::coupling::{Obstacle, ObstacleAvoidance};
use dmpkit::{DiscreteDmp, Error, LearnOptions, Limits, RhythmicDmp, RolloutOptions, Trajectory};
use proptest::prelude::*;

mod common;

const DT: f64 = 0.002;

/// A 2-DOF reach with a bump in each DOF: `amp` and `bump` per DOF, bump centre `c`.
fn demo(amp: [f64; 2], bump: [f64; 2], c: f64) -> Trajectory {
    dmpkit::demos::bumped_reach(amp, bump, c, DT).unwrap()
}

fn learn(tr: &Trajectory) -> DiscreteDmp {
    DiscreteDmp::learn(std::slice::from_ref(tr), &LearnOptions::with_basis(20)).unwrap()
}

fn opts(duration: f64) -> RolloutOptions {
    RolloutOptions {
        dt: Some(DT),
        duration: Some(duration),
        ..Default::default()
    }
}

/// Peak |value| per DOF of rows of `d`.
fn peaks(v: &[f64], d: usize) -> Vec<f64> {
    let mut p = vec![0.0_f64; d];
    for row in v.chunks_exact(d) {
        for (p, x) in p.iter_mut().zip(row) {
            *p = p.max(x.abs());
        }
    }
    p
}

/// Largest one-step acceleration `|ẏ_{k+1} − ẏ_k| / dt` relative to the limit (the robot
/// starts from rest: `ẏ_0 = 0`), and largest |ẏ| relative to its limit.
fn worst_ratios(tr: &Trajectory, v: &[f64], a: &[f64]) -> (f64, f64) {
    let d = tr.dims();
    let yd = tr.yd.as_ref().unwrap();
    let (mut wv, mut wa) = (0.0_f64, 0.0_f64);
    for (k, row) in yd.chunks_exact(d).enumerate() {
        for j in 0..d {
            if let Some(v) = v.get(j) {
                wv = wv.max(row[j].abs() / v);
            }
            if let (Some(a), true) = (a.get(j), k > 0) {
                wa = wa.max((row[j] - yd[(k - 1) * d + j]).abs() / DT / a);
            }
        }
    }
    (wv, wa)
}

/// Largest distance between the limited sample `k` and the unlimited rollout at the
/// sample's nominal time (linear interpolation between the unlimited samples).
fn same_points(free: &Trajectory, lim: &dmpkit::LimitedRollout) -> f64 {
    let d = free.dims();
    let mut worst = 0.0_f64;
    for (k, &p) in lim.nominal_time.iter().enumerate() {
        let i = ((p / DT).floor() as usize).min(free.len() - 2);
        let w = p / DT - i as f64;
        let mut dist2 = 0.0;
        for j in 0..d {
            let q = (1.0 - w) * free.y[i * d + j] + w * free.y[(i + 1) * d + j];
            dist2 += (lim.trajectory.y[k * d + j] - q).powi(2);
        }
        worst = worst.max(dist2.sqrt());
    }
    worst
}

/// Largest distance from a point of `path` to the polyline `free` (geometric, timing-free).
fn off_path(free: &Trajectory, path: &[f64]) -> f64 {
    let d = free.dims();
    let pts: Vec<&[f64]> = free.y.chunks_exact(d).collect();
    let mut worst = 0.0_f64;
    for q in path.chunks_exact(d) {
        let mut best = f64::INFINITY;
        for s in pts.windows(2) {
            let (a, b) = (s[0], s[1]);
            let ab: f64 = (0..d).map(|j| (b[j] - a[j]).powi(2)).sum();
            let t = if ab > 0.0 {
                ((0..d).map(|j| (q[j] - a[j]) * (b[j] - a[j])).sum::<f64>() / ab).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dist: f64 = (0..d)
                .map(|j| (q[j] - a[j] - t * (b[j] - a[j])).powi(2))
                .sum();
            best = best.min(dist.sqrt());
        }
        worst = worst.max(best);
    }
    worst
}

/// Velocity limits `fv`·peak and acceleration limits `fa`·peak of the unlimited rollout.
fn limits_for(free: &Trajectory, fv: [f64; 2], fa: [f64; 2]) -> (Vec<f64>, Vec<f64>) {
    let pv = peaks(free.yd.as_ref().unwrap(), 2);
    let pa = peaks(free.ydd.as_ref().unwrap(), 2);
    (
        vec![fv[0] * pv[0], fv[1] * pv[1]],
        vec![fa[0] * pa[0], fa[1] * pa[1]],
    )
}

/// Overshoot tolerance of the velocity limits: 1 % (the end-of-step velocity is predicted
/// to second order in `dt`; measured: below 0.01 %).
const VEL_TOL: f64 = 0.01;
/// Overshoot tolerance of the acceleration limits: 5 % (the one-step prediction of `q̈` is
/// first order in `dt`; measured over 3000 random cases: at most 3.8 %, typically < 0.5 %).
const ACC_TOL: f64 = 0.05;

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]
    #[test]
    fn limits_hold_and_path_is_kept(
        amp0 in 0.3f64..2.0, amp1 in -2.0f64..-0.3, b0 in -0.5f64..0.5, b1 in -0.5f64..0.5,
        c in 0.3f64..0.7, fv0 in 0.2f64..1.2, fv1 in 0.2f64..1.2, fa0 in 0.1f64..1.2,
        fa1 in 0.1f64..1.2, which in 0usize..3,
    ) {
        let dmp = learn(&demo([amp0, amp1], [b0, b1], c));
        let o = opts(1.5);
        let free = dmp.rollout(&o).unwrap();
        let (mut v, mut a) = limits_for(&free, [fv0, fv1], [fa0, fa1]);
        match which {
            0 => v.clear(),
            1 => a.clear(),
            _ => {}
        }
        let mut lim = Limits::new(2, v.clone(), a.clone(), DT).unwrap();
        let run = dmp.rollout_limited(&o, &mut lim, &mut []).unwrap();
        let (wv, wa) = worst_ratios(&run.trajectory, &v, &a);
        prop_assert!(wv <= 1.0 + VEL_TOL, "velocity {wv} × limit");
        prop_assert!(wa <= 1.0 + ACC_TOL, "acceleration {wa} × limit");
        // the same points: Euler steps of dt·r instead of dt along the same path differ by
        // the integration error, first order in the step: below 1 % of the extent
        let extent = amp0.abs().max(amp1.abs());
        let dev = same_points(&free, &run);
        prop_assert!(dev < 0.01 * extent, "path deviation {dev}");
        // the goal is reached where the unlimited rollout reaches it
        let n = run.trajectory.len() - 1;
        for j in 0..2 {
            let end = run.trajectory.y[n * 2 + j];
            prop_assert!((end - free.y[(free.len() - 1) * 2 + j]).abs() < 0.01 * extent);
            prop_assert!((end - dmp.goal()[j]).abs() < 0.02 * extent, "end {end}");
        }
        // later, never earlier
        prop_assert!(run.trajectory.duration() >= free.duration() - 1e-9);
    }
}

#[test]
fn measured_numbers() {
    // one case in words: limits at half the peaks; the numbers docs/MODEL.md §11 quotes
    let dmp = learn(&demo([1.0, -1.0], [0.3, 0.3], 0.5));
    let o = opts(1.5);
    let free = dmp.rollout(&o).unwrap();
    let (v, a) = limits_for(&free, [0.5, 0.5], [0.5, 0.5]);
    let mut lim = Limits::new(2, v.clone(), a.clone(), DT).unwrap();
    let run = dmp.rollout_limited(&o, &mut lim, &mut []).unwrap();
    let (wv, wa) = worst_ratios(&run.trajectory, &v, &a);
    let dev = same_points(&free, &run);
    let geo = off_path(&free, &run.trajectory.y);
    // naive clipping: each DOF's velocity command clipped to its limit and integrated
    let yd = free.yd.as_ref().unwrap();
    let mut y = free.y[..2].to_vec();
    let mut clipped = y.clone();
    for row in yd.chunks_exact(2) {
        for j in 0..2 {
            y[j] += DT * row[j].clamp(-v[j], v[j]);
        }
        clipped.extend_from_slice(&y);
    }
    let clip_dev = off_path(&free, &clipped);
    eprintln!(
        "v {wv:.4} a {wa:.4} same-points {dev:.2e} off-path {geo:.2e} clipped off-path \
         {clip_dev:.3e}; {:.3} s instead of {:.3} s",
        run.trajectory.duration(),
        free.duration()
    );
    assert!(wv <= 1.0 + VEL_TOL && wa <= 1.0 + ACC_TOL);
    assert!(geo < 1e-3, "limited path {geo} off the free one");
    // clipping one DOF and not the other cuts corners: far more than the limiter
    assert!(
        clip_dev > 20.0 * geo && clip_dev > 0.02,
        "clipping deviates {clip_dev}"
    );
}

#[test]
fn works_with_other_terms_and_rhythmic() {
    // with obstacle avoidance: the limits still hold on the avoiding path
    let dmp = learn(&demo([1.0, 0.8], [0.0, 0.0], 0.5));
    let o = opts(1.5);
    let free = dmp.rollout(&o).unwrap();
    let (v, a) = limits_for(&free, [0.6, 0.6], [0.6, 0.6]);
    let mut lim = Limits::new(2, v.clone(), a.clone(), DT).unwrap();
    let obstacle = Obstacle {
        center: [0.5, 0.45, 0.0],
        radius: 0.0,
    };
    let mut avoid = ObstacleAvoidance::new(2, vec![obstacle]).unwrap();
    let run = dmp
        .rollout_limited(&o, &mut lim, &mut [&mut avoid])
        .unwrap();
    let (wv, wa) = worst_ratios(&run.trajectory, &v, &a);
    assert!(wv <= 1.0 + VEL_TOL && wa <= 1.0 + ACC_TOL, "{wv} {wa}");

    // rhythmic: two periods at lower speed, the same limit cycle
    let demo = common::fig3_demo(DT, 2.0);
    let r = RhythmicDmp::learn(&[demo], &LearnOptions::with_basis(30)).unwrap();
    let o = RolloutOptions {
        dt: Some(DT),
        ..Default::default()
    };
    let free = r.rollout(&o).unwrap();
    let pv = peaks(free.yd.as_ref().unwrap(), 1)[0];
    let pa = peaks(free.ydd.as_ref().unwrap(), 1)[0];
    let (v, a) = (vec![0.5 * pv], vec![0.4 * pa]);
    let mut lim = Limits::new(1, v.clone(), a.clone(), DT).unwrap();
    let run = r.rollout_limited(&o, &mut lim, &mut []).unwrap();
    let (wv, wa) = worst_ratios(&run.trajectory, &v, &a);
    assert!(wv <= 1.0 + VEL_TOL && wa <= 1.0 + ACC_TOL, "{wv} {wa}");
    let dev = same_points(&free, &run);
    assert!(
        dev < 0.01 * peaks(&free.y, 1)[0],
        "rhythmic deviation {dev}"
    );
    assert!(run.trajectory.duration() > 1.5 * free.duration());
}

#[test]
fn hostile_limits_are_errors() {
    for bad in [-1.0, 0.0, f64::NAN, f64::INFINITY] {
        let e = Limits::new(1, vec![bad], vec![], DT).unwrap_err();
        assert!(matches!(e, Error::Parameter { name, .. } if name.contains("max velocity")));
        let e = Limits::new(1, vec![], vec![bad], DT).unwrap_err();
        assert!(e.to_string().contains("max acceleration"), "{e}");
    }
    let e = Limits::new(2, vec![1.0], vec![], DT).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Dimension {
                expected: 2,
                got: 1,
                ..
            }
        ),
        "{e}"
    );
    // a limiter for another DOF count
    let dmp = learn(&demo([1.0, -1.0], [0.0, 0.0], 0.5));
    let mut lim = Limits::new(3, vec![1.0; 3], vec![], DT).unwrap();
    assert!(dmp.rollout_limited(&opts(1.0), &mut lim, &mut []).is_err());
    // so low that the movement cannot finish: an error before any memory is spent
    for (v, a) in [(vec![1e-9, 1.0], vec![]), (vec![1e-9; 2], vec![1e-12; 2])] {
        let mut lim = Limits::new(2, v, a, DT).unwrap();
        let e = dmp
            .rollout_limited(&opts(1.0), &mut lim, &mut [])
            .unwrap_err();
        assert!(e.to_string().contains("too low"), "{e}");
    }
    // limits below the rate resolution are raised to it (eq. 11.4): 1e-12 m/s² to
    // RESOLUTION · Y / dt² ≈ 2e-7 × the largest |y|, the movement ~10⁴× slower
    let mut lim = Limits::new(2, vec![], vec![1e-12; 2], DT).unwrap();
    dmp.start_limited(&opts(1.0), &mut lim).unwrap();
    let free = dmp.rollout(&opts(1.0)).unwrap();
    for (a, y) in lim.applied_acceleration().iter().zip(peaks(&free.y, 2)) {
        assert_eq!(*a, dmpkit::limits::RESOLUTION * y / (DT * DT));
    }
    assert_eq!(lim.max_acceleration(), [1e-12; 2]);
}

/// Stepping from [`dmpkit::Dmp::start_limited`] with `step_coupled` reproduces
/// `rollout_limited` bit for bit (discrete, with an obstacle, rhythmic), so the limits
/// hold on `step` to the same tolerances.
#[test]
fn stepping_is_the_limited_rollout() {
    fn stepped<C: dmpkit::CanonicalSystem, B: dmpkit::Basis>(
        dmp: &dmpkit::Dmp<C, B>,
        o: &RolloutOptions,
        lim: &mut Limits,
        avoid: Option<&mut ObstacleAvoidance>,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut st = dmp.start_limited(o, lim).unwrap();
        let (mut y, mut yd) = (st.y.clone(), st.yd.clone());
        let mut avoid = avoid;
        while !lim.finished() {
            match avoid.as_deref_mut() {
                Some(a) => dmp.step_coupled(&mut st, DT, &mut [&mut *lim, a]),
                None => dmp.step_coupled(&mut st, DT, &mut [&mut *lim]),
            }
            .unwrap();
            y.extend_from_slice(&st.y);
            yd.extend_from_slice(&st.yd);
        }
        (y, yd)
    }
    let dmp = learn(&demo([1.0, -1.0], [0.3, 0.3], 0.5));
    let o = opts(1.5);
    let free = dmp.rollout(&o).unwrap();
    let (v, a) = limits_for(&free, [0.5, 0.5], [0.5, 0.5]);
    let mut lim = Limits::new(2, v.clone(), a.clone(), DT).unwrap();
    let run = dmp.rollout_limited(&o, &mut lim, &mut []).unwrap();
    let (y, yd) = stepped(&dmp, &o, &mut lim, None);
    assert_eq!(y, run.trajectory.y, "bit for bit");
    assert_eq!(&yd, run.trajectory.yd.as_ref().unwrap());
    let mut tr = run.trajectory.clone();
    tr.yd = Some(yd);
    let (wv, wa) = worst_ratios(&tr, &v, &a);
    assert!(wv <= 1.0 + VEL_TOL && wa <= 1.0 + ACC_TOL, "{wv} {wa}");

    let obstacle = Obstacle {
        center: [0.5, -0.45, 0.0],
        radius: 0.0,
    };
    let mut avoid = ObstacleAvoidance::new(2, vec![obstacle]).unwrap();
    let run = dmp
        .rollout_limited(&o, &mut lim, &mut [&mut avoid])
        .unwrap();
    let mut avoid = ObstacleAvoidance::new(2, vec![obstacle]).unwrap();
    let (y, _) = stepped(&dmp, &o, &mut lim, Some(&mut avoid));
    assert_eq!(y, run.trajectory.y, "with an obstacle, bit for bit");

    let r =
        RhythmicDmp::learn(&[common::fig3_demo(DT, 2.0)], &LearnOptions::with_basis(30)).unwrap();
    let o = RolloutOptions {
        dt: Some(DT),
        ..Default::default()
    };
    let free = r.rollout(&o).unwrap();
    let pv = peaks(free.yd.as_ref().unwrap(), 1)[0];
    let mut lim = Limits::new(1, vec![0.5 * pv], vec![], DT).unwrap();
    let run = r.rollout_limited(&o, &mut lim, &mut []).unwrap();
    let (y, _) = stepped(&r, &o, &mut lim, None);
    assert_eq!(y, run.trajectory.y, "rhythmic, bit for bit");
}

/// Worst velocity and acceleration ratios of a rhythmic 2-DOF rollout under limits at half
/// and 0.4 × the unlimited peaks: the Figure 3 signal and a DOF standing still at 0.2 (its
/// peaks rounding), the limits checked against the applied ones (eq. 11.4).
fn rhythmic_with_a_still_dof(demo: &Trajectory) -> (f64, f64) {
    let r = RhythmicDmp::learn(std::slice::from_ref(demo), &LearnOptions::with_basis(30)).unwrap();
    let o = RolloutOptions {
        dt: Some(DT),
        ..Default::default()
    };
    let free = r.rollout(&o).unwrap();
    let (v, a) = limits_for(&free, [0.5, 0.5], [0.4, 0.4]);
    let mut lim = Limits::new(2, v.clone(), a.clone(), DT).unwrap();
    let run = r.rollout_limited(&o, &mut lim, &mut []).unwrap();
    // the still DOF's limits are raised to RESOLUTION · Y / dt (and / dt²), the others kept
    let scale = peaks(&free.y, 2);
    let floor = |m: &[f64], per: f64| -> Vec<f64> {
        m.iter()
            .zip(&scale)
            .map(|(&m, &y)| m.max(dmpkit::limits::RESOLUTION * y / per))
            .collect()
    };
    let (v, a) = (floor(&v, DT), floor(&a, DT * DT));
    assert_eq!(lim.applied_velocity(), v);
    assert_eq!(lim.applied_acceleration(), a);
    assert_eq!(&v[..1], &lim.max_velocity()[..1]);
    assert!(run.trajectory.duration() > 1.5 * free.duration());
    worst_ratios(&run.trajectory, &v, &a)
}

#[test]
fn rhythmic_limits_hold_under_rounding() {
    // demonstrations that differ by rounding (16 draws at 1 ulp, 4 at 1e-14 and 4 at 1e-12
    // relative) keep the limits: the still DOF's rounding does not steer the speed ratio
    // (without the floor of eq. 11.4, 5 of the 16 at 1 ulp broke them, up to 9.6× the
    // acceleration and 1.11× the velocity limit)
    let base = Trajectory::from_fn(2, DT, 2.0, |t, y| {
        y[0] = dmpkit::demos::figure3(t).0;
        y[1] = 0.2;
    })
    .unwrap();
    let (mut wv, mut wa) = (0.0_f64, 0.0_f64);
    for (delta, draws) in [(f64::EPSILON, 16), (1e-14, 4), (1e-12, 4)] {
        for seed in 0..draws {
            let (v, a) = rhythmic_with_a_still_dof(&common::perturbed(&base, delta, seed));
            assert!(v <= 1.0 + VEL_TOL, "δ {delta:e}, seed {seed}: velocity {v}");
            assert!(
                a <= 1.0 + ACC_TOL,
                "δ {delta:e}, seed {seed}: acceleration {a}"
            );
            (wv, wa) = (wv.max(v), wa.max(a));
        }
    }
    eprintln!("24 perturbed rhythmic demos: worst |v| {wv:.4}, |a| {wa:.4} of the limits");
}
