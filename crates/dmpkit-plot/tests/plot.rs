//! `dmp plot` through the library: CSV in, PNG or SVG out, one-line errors.

use std::path::PathBuf;

use dmpkit::demos::{min_jerk, reach};
use dmpkit::{DiscreteDmp, LearnOptions, RolloutOptions, Trajectory};
use dmpkit_plot::plot::{plot_files, plot_trajectories, with_derivatives};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dmpkit-plot-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A demo on a non-uniform grid without derivative columns, and the rollout of its DMP.
fn files(dims: usize, dir: &std::path::Path) -> (PathBuf, PathBuf) {
    let mut t = vec![0.0];
    let mut k = 0u32;
    while *t.last().unwrap() < 1.0 {
        k += 1;
        t.push((t.last().unwrap() + 0.004 + 0.002 * f64::from(k * 7919 % 11) / 11.0).min(1.0));
    }
    let y: Vec<f64> = t
        .iter()
        .flat_map(|&t| {
            let s = min_jerk(t);
            (0..dims).map(move |j| (j + 1) as f64 * s + 0.2 * (j as f64) * (3.0 * s).sin())
        })
        .collect();
    let demo = Trajectory::new(t, y, dims).unwrap();
    let dmp = DiscreteDmp::learn(std::slice::from_ref(&demo), &LearnOptions::default()).unwrap();
    let r = dmp.rollout(&RolloutOptions::default()).unwrap();
    let (dp, rp) = (dir.join("demo.csv"), dir.join("rollout.csv"));
    dmpkit::io::write_csv(&dp, &demo).unwrap();
    dmpkit::io::write_csv(&rp, &r).unwrap();
    (dp, rp)
}

#[test]
fn plots_png_and_svg_for_one_two_and_three_dofs() {
    for dims in [1, 2, 3] {
        let dir = temp_dir(&format!("plot{dims}"));
        let (demo, rollout) = files(dims, &dir);
        for ext in ["png", "PNG", "svg"] {
            let out = dir.join(format!("fig.{ext}"));
            plot_files(&rollout, Some(&demo), &out).unwrap();
            let bytes = std::fs::read(&out).unwrap();
            assert!(
                bytes.len() > 10_000,
                "{dims} DOFs, {ext}: {} bytes",
                bytes.len()
            );
            if ext == "svg" {
                let s = String::from_utf8(bytes).unwrap();
                assert!(s.starts_with("<svg") && s.contains("velocity"));
                // one position/velocity/acceleration row per DOF, plus the path panels
                let paths = s.matches("path in the").count();
                assert_eq!(paths, [0, 1, 2][dims - 1], "{dims} DOFs");
            } else {
                assert_eq!(&bytes[..4], b"\x89PNG");
            }
        }
        // without a demonstration too
        plot_files(&rollout, None, &dir.join("alone.png")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn figure_layout_follows_the_dofs() {
    let tr = reach(&[0.0; 3], &[1.0; 3], 0.01, 1.0).unwrap();
    let f = plot_trajectories(&tr, None, "c").unwrap();
    assert_eq!(f.rows.len(), 4);
    assert!(f.rows[..3].iter().all(|r| r.panels.len() == 3));
    assert_eq!(f.rows[3].panels.len(), 2);
    assert!(f.rows[0].panels[1].y_label.contains("(1/s)"));
    assert!(f.rows[0].panels[2].y_label.contains("(1/s²)"));
    assert!(f.rows[3].panels.iter().all(|p| p.equal_aspect));
}

#[test]
fn derivatives_are_estimated_on_non_uniform_grids() {
    // y = t²: ẏ = 2t, ÿ = 2, on a jittered grid
    let t: Vec<f64> = (0..=200)
        .map(|k| {
            let base = k as f64 * 0.005;
            if k % 200 == 0 {
                base
            } else {
                base + 0.001 * ((k * 37 % 7) as f64 / 7.0 - 0.5)
            }
        })
        .collect();
    let y: Vec<f64> = t.iter().map(|t| t * t).collect();
    let tr = Trajectory::new(t, y, 1).unwrap();
    let d = with_derivatives(&tr).unwrap();
    let (v, a) = (d.yd.unwrap(), d.ydd.unwrap());
    for (k, &t) in d.t.iter().enumerate() {
        assert!((v[k] - 2.0 * t).abs() < 1e-6, "ẏ({t}) = {}", v[k]);
        assert!((a[k] - 2.0).abs() < 1e-4, "ÿ({t}) = {}", a[k]);
    }
    // given derivatives are kept
    let mut g = Trajectory::from_fn(1, 0.1, 1.0, |t, y| y[0] = t).unwrap();
    g.yd = Some(vec![7.0; g.len()]);
    g.ydd = Some(vec![8.0; g.len()]);
    assert_eq!(with_derivatives(&g).unwrap(), g);
}

#[test]
fn errors_are_one_line_and_name_the_file() {
    let dir = temp_dir("errors");
    let (demo, rollout) = files(2, &dir);
    let one = dir.join("one.csv");
    std::fs::write(&one, "t,q\n0,0\n0.5,1\n1,2\n").unwrap();
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,x\n0,1\n0.5,oops\n1,2\n").unwrap();
    let png = dir.join("f.png");
    let cases: Vec<(Option<&std::path::Path>, PathBuf, PathBuf, String)> = vec![
        (
            None,
            rollout.clone(),
            dir.join("f.jpg"),
            "unsupported image format '.jpg'".into(),
        ),
        (
            None,
            rollout.clone(),
            dir.join("f"),
            "no file extension".into(),
        ),
        (
            None,
            dir.join("missing.csv"),
            png.clone(),
            "missing.csv: cannot read".into(),
        ),
        (
            None,
            bad.clone(),
            png.clone(),
            "row 3, column 2 ('x'): 'oops' is not a number".into(),
        ),
        (
            Some(one.as_path()),
            rollout.clone(),
            png.clone(),
            "one.csv: the demonstration has 1 DOF(s) (q) but the rollout has 2".into(),
        ),
        (
            Some(demo.as_path()),
            rollout.clone(),
            dir.join("no/such/dir/f.svg"),
            "f.svg: cannot write".into(),
        ),
    ];
    for (demo, rollout, out, want) in cases {
        let e = plot_files(&rollout, demo, &out).unwrap_err();
        assert!(e.contains(&want), "got {e:?}, want {want:?}");
        assert!(!e.contains('\n'), "{e:?}");
    }
    assert!(!png.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
