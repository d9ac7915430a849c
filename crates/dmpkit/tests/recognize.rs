//! Movement recognition (docs/MODEL.md §8): the pipeline on synthetic 2-D strokes (no external
//! data needed), the invariance of the recognition feature, leave-one-out mechanics,
//! DTW, loading a data folder — and, when `data/lasa` has been fetched
//! (`scripts/fetch-lasa`), the LASA results.

use std::path::{Path, PathBuf};

use dmpkit::recognize::synthetic::{stroke, strokes as synthetic, CLASSES};
use dmpkit::recognize::{
    correlation, dmp_feature, dtw, dtw_matrix, evaluate, features, fit, is_multi_pattern,
    leave_one_out, recognition_options, scale_axes, similarity_matrix, time_stretch, Dataset,
    DtwOptions, Feature, Matrix, Method, Transform,
};
use dmpkit::{DiscreteDmp, LearnOptions, Trajectory};

#[test]
fn synthetic_pipeline_recognizes_shapes() {
    let ds = synthetic(5, 7);
    assert_eq!(ds.len(), 30);
    assert_eq!(ds.classes.len(), CLASSES);
    for feature in [Feature::Forcing, Feature::Gated] {
        let e = evaluate(&ds, &Method::dmp(20, feature), Transform::None, true).unwrap();
        assert_eq!(e.n, 30);
        assert_eq!(e.feature, feature.name());
        assert!(e.accuracy >= 0.95, "{feature}: {}", e.accuracy);
        // The similarity matrix is a correlation matrix: symmetric, unit diagonal.
        let m = e.matrix.as_ref().unwrap();
        for i in 0..m.n {
            assert!((m.get(i, i) - 1.0).abs() < 1e-12);
            for j in 0..m.n {
                assert_eq!(m.get(i, j), m.get(j, i));
                assert!(m.get(i, j).abs() <= 1.0 + 1e-12);
            }
        }
    }
    let d = evaluate(
        &ds,
        &Method::Dtw(DtwOptions::default()),
        Transform::None,
        false,
    )
    .unwrap();
    assert_eq!(d.feature, "dtw");
    assert!(d.accuracy >= 0.9, "dtw: {}", d.accuracy);
}

#[test]
fn recognition_feature_is_invariant_to_scale_and_speed() {
    let ds = synthetic(5, 11);
    let o = recognition_options(20);
    let base = features(&ds.demos, &o, Feature::Forcing).unwrap();
    for t in [Transform::Rescale, Transform::RescaleAxes] {
        let g = features(&ds.transformed(t).unwrap().demos, &o, Feature::Forcing).unwrap();
        for (a, b) in base.iter().zip(&g) {
            // Exact up to rounding: f_target is linear in the positions.
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()), "{t}: {x} vs {y}");
            }
        }
    }
    for t in [Transform::TimeStretch, Transform::All] {
        let g = features(&ds.transformed(t).unwrap().demos, &o, Feature::Forcing).unwrap();
        for (i, (a, b)) in base.iter().zip(&g).enumerate() {
            let c = correlation(a, b);
            assert!(c > 0.999, "{t}, instance {i}: correlation {c}");
        }
    }
    // Hence the classification does not change at all.
    let plain = evaluate(
        &ds,
        &Method::dmp(20, Feature::Forcing),
        Transform::None,
        false,
    )
    .unwrap()
    .predicted;
    for t in Transform::ALL {
        let e = evaluate(&ds, &Method::dmp(20, Feature::Forcing), t, false).unwrap();
        assert_eq!(e.predicted, plain, "{t}");
    }
}

#[test]
fn paper_weights_are_invariant_to_scale_per_axis() {
    // docs/MODEL.md §5: weights are unchanged when g − y0 is scaled (here: the whole DOF is).
    let demo = stroke(2, 3);
    let o = LearnOptions::default();
    let a = fit(&demo, &o).unwrap();
    let b = fit(&scale_axes(&demo, &[1.75, 0.5]), &o).unwrap();
    for (x, y) in a.weights_flat().iter().zip(b.weights_flat()) {
        assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()));
    }
}

#[test]
fn dtw_is_not_scale_invariant() {
    let demo = stroke(0, 5);
    let big = scale_axes(&demo, &[2.0, 2.0]);
    let o = DtwOptions::default();
    let m = dtw_matrix(&[demo.clone(), big, demo], &o).unwrap();
    assert_eq!(m.get(0, 2), 0.0);
    assert!(m.get(0, 1) > 1.0);
    assert_eq!(m.get(0, 1), m.get(1, 0));
    // The matrix holds the pairwise distances (stride 1: all samples), at every position.
    let demos: Vec<Trajectory> = (0..7).map(|c| stroke(c % CLASSES, c as u64 + 1)).collect();
    let all = DtwOptions {
        stride: 1,
        band: None,
    };
    let m = dtw_matrix(&demos, &all).unwrap();
    for i in 0..7 {
        assert_eq!(m.get(i, i), 0.0);
        for j in 0..7 {
            if i != j {
                assert_eq!(
                    m.get(i, j),
                    dtw(&demos[i].y, &demos[j].y, 2, None),
                    "({i}, {j})"
                );
            }
        }
    }
}

#[test]
fn dtw_hand_case_through_the_public_api() {
    // [0, 1, 2] against [0, 2]: see the unit test in src/recognize.rs for the table.
    assert_eq!(dtw(&[0.0, 1.0, 2.0], &[0.0, 2.0], 1, None), 1.0);
    // 2-D, Euclidean: (0,0),(3,4),(6,8) against (0,0),(6,8) costs 5 (the middle point).
    assert_eq!(
        dtw(
            &[0.0, 0.0, 3.0, 4.0, 6.0, 8.0],
            &[0.0, 0.0, 6.0, 8.0],
            2,
            None
        ),
        5.0
    );
}

#[test]
fn leave_one_out_mechanics() {
    // Four instances, classes 0 0 1 1. Row i's best other entry is marked *.
    //        0     1     2     3
    //  0    1.0   0.9*  0.2   0.1
    //  1    0.9   1.0   0.95* 0.0     (wrong: class 1)
    //  2    0.2   0.95  1.0   0.5     (0.95 → instance 1: wrong)
    //  3    0.1   0.0   0.5*  1.0
    #[rustfmt::skip]
    let values = vec![
        1.0, 0.9, 0.2, 0.1,
        0.9, 1.0, 0.95, 0.0,
        0.2, 0.95, 1.0, 0.5,
        0.1, 0.0, 0.5, 1.0,
    ];
    let m = Matrix { n: 4, values };
    let labels = [0, 0, 1, 1];
    let r = leave_one_out(&m, &labels, true).unwrap();
    assert_eq!(r.neighbours, vec![1, 2, 1, 2]);
    assert_eq!(r.predicted, vec![0, 1, 0, 1]);
    assert_eq!((r.correct, r.n), (2, 4));
    assert_eq!(r.accuracy, 0.5);
    // The diagonal never counts, even when it is the best score.
    let r = leave_one_out(&m, &labels, false).unwrap();
    assert_eq!(r.neighbours, vec![3, 3, 0, 1]);
    // Ties go to the lower index.
    let tie = Matrix {
        n: 3,
        values: vec![0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0],
    };
    assert_eq!(
        leave_one_out(&tie, &[0, 1, 1], false).unwrap().neighbours,
        vec![1, 0, 0]
    );
    // Mis-sized input and a single instance are errors, not panics.
    assert!(leave_one_out(&m, &[0, 1], true).is_err());
    let one = Matrix {
        n: 1,
        values: vec![1.0],
    };
    assert!(leave_one_out(&one, &[0], true).is_err());
}

#[test]
fn correlation_and_similarity_matrix() {
    assert!((correlation(&[1.0, 2.0], &[2.0, 4.0]) - 1.0).abs() < 1e-15);
    assert!((correlation(&[1.0, 2.0], &[-1.0, -2.0]) + 1.0).abs() < 1e-15);
    assert_eq!(correlation(&[1.0, 0.0], &[0.0, 1.0]), 0.0);
    assert_eq!(correlation(&[0.0, 0.0], &[1.0, 1.0]), 0.0);
    let m = similarity_matrix(&[vec![1.0, 0.0], vec![1.0, 1.0], vec![0.0, 0.0]]);
    assert!((m.get(0, 1) - 0.5f64.sqrt()).abs() < 1e-15);
    assert_eq!(m.get(2, 2), 0.0);
}

#[test]
fn fit_falls_back_to_the_amplitude_when_start_equals_goal() {
    // y returns to its start exactly: goal-offset scaling refuses it (eq. 2.3 scales by
    // g − y0 = 0); fit, like learn by default, scales that DOF by its amplitude (eq. 2.19).
    let demo = Trajectory::from_fn(2, 0.002, 1.0, |t, y| {
        y[0] = t * t * (3.0 - 2.0 * t);
        y[1] = (std::f64::consts::PI * t).sin().powi(2);
    })
    .unwrap();
    let o = LearnOptions::default();
    let forced = LearnOptions {
        scaling: Some(dmpkit::dmp::ForcingScale::GoalOffset),
        ..o.clone()
    };
    assert!(DiscreteDmp::learn(std::slice::from_ref(&demo), &forced).is_err());
    let dmp = fit(&demo, &forced).unwrap();
    assert_eq!(
        dmp,
        DiscreteDmp::learn(std::slice::from_ref(&demo), &o).unwrap()
    );
    assert!(!dmp.amplitude_scaled(0) && dmp.amplitude_scaled(1));
    // The x DOF is fitted exactly as learn fits it alone.
    let x = Trajectory::new(demo.t.clone(), Trajectory::column(&demo.y, 2, 0), 1).unwrap();
    let alone = DiscreteDmp::learn(&[x], &o).unwrap();
    let n = o.n_basis;
    for (a, b) in dmp
        .weights(0)
        .unwrap()
        .iter()
        .zip(alone.weights(0).unwrap())
    {
        assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
    }
    // The y DOF is scaled by its amplitude (1) and is not degenerate.
    let wy = dmp.weights(1).unwrap();
    assert_eq!(wy.len(), n);
    assert!(wy.iter().all(|w| w.is_finite()) && wy.iter().any(|w| w.abs() > 1.0));
    let f = dmp_feature(&dmp, &demo, Feature::Forcing);
    assert_eq!(f.len(), 2 * (n - 1));
    assert!(f.iter().all(|v| v.is_finite()));
    // A demonstration that learn accepts is fitted by learn itself.
    let ok = stroke(0, 9);
    let a = fit(&ok, &o).unwrap();
    let b = DiscreteDmp::learn(std::slice::from_ref(&ok), &o).unwrap();
    assert_eq!(a.weights_flat(), b.weights_flat());
}

#[test]
fn feature_sizes_and_names() {
    let demo = stroke(1, 1);
    let dmp = fit(&demo, &LearnOptions::with_basis(12)).unwrap();
    assert_eq!(dmp_feature(&dmp, &demo, Feature::Weights).len(), 24);
    assert_eq!(dmp_feature(&dmp, &demo, Feature::Gated).len(), 24);
    assert_eq!(dmp_feature(&dmp, &demo, Feature::Forcing).len(), 22);
    for f in Feature::ALL {
        assert_eq!(f.name().parse::<Feature>().unwrap(), f);
    }
    for t in Transform::ALL {
        assert_eq!(t.name().parse::<Transform>().unwrap(), t);
    }
    assert!("nope".parse::<Feature>().is_err());
    assert!("nope".parse::<Transform>().is_err());
}

#[test]
fn transforms_do_what_they_say() {
    let demo = stroke(3, 2);
    // Paper rescaling: instance k of a class by 1.0, 1.25, …, 2.0 (cycling).
    let r = Transform::Rescale.apply(&demo, 6).unwrap();
    assert_eq!(r.y[0], 1.25 * demo.y[0]);
    assert_eq!(r.y[1], 1.25 * demo.y[1]);
    // Per axis: DOF j by factor k + 2j.
    let r = Transform::RescaleAxes.apply(&demo, 1).unwrap();
    assert_eq!(r.y[0], 1.25 * demo.y[0]);
    assert_eq!(r.y[1], 1.75 * demo.y[1]);
    // Time stretch: twice as long, same step, same path.
    let s = time_stretch(&demo, 2.0).unwrap();
    assert!((s.duration() - 2.0 * demo.duration()).abs() < 1e-9);
    assert_eq!(s.len(), 2 * demo.len() - 1);
    for (k, q) in [(0, 0), (s.len() - 1, demo.len() - 1), (2 * 7, 7)] {
        let (a, b) = (s.position(k), demo.position(q));
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
    }
    assert!(time_stretch(&demo, 0.0).is_err());
    assert_eq!(Transform::None.apply(&demo, 3).unwrap(), demo);
}

#[test]
fn data_set_selection() {
    let mut ds = synthetic(3, 1);
    ds.push("Multi_Models_1", "m/1", stroke(0, 4));
    ds.push("Multi_Models_1", "m/2", stroke(0, 8));
    assert!(is_multi_pattern("Multi_Models_3") && !is_multi_pattern("Sine"));
    let single = ds.filter_classes(|c| !is_multi_pattern(c));
    assert_eq!((single.len(), single.classes.len()), (18, 6));
    let two = single.first_per_class(2);
    assert_eq!(two.len(), 12);
    assert_eq!(
        two.instance_index(),
        vec![0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1]
    );
    assert_eq!(two.names[2], "shape1/0");
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dmpkit-recognize-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn loads_a_folder_of_classes() {
    let dir = temp_dir("load");
    let ds = synthetic(3, 5);
    for (i, demo) in ds.demos.iter().enumerate() {
        let class = &ds.classes[ds.labels[i]];
        let k = ds.instance_index()[i];
        std::fs::create_dir_all(dir.join(class)).unwrap();
        // 1.csv, 2.csv, 10.csv: natural order.
        let file = ["1.csv", "2.csv", "10.csv"][k];
        dmpkit::io::write_csv(&dir.join(class).join(file), demo).unwrap();
    }
    std::fs::write(dir.join("README.txt"), "not a class").unwrap();
    std::fs::write(dir.join("shape0").join("notes.txt"), "ignored").unwrap();
    let back = Dataset::load_dir(&dir).unwrap();
    assert_eq!(back.classes, ds.classes);
    assert_eq!(back.labels, ds.labels);
    assert_eq!(
        back.names[0..3],
        ["shape0/1.csv", "shape0/2.csv", "shape0/10.csv"]
    );
    for (a, b) in back.demos.iter().zip(&ds.demos) {
        assert_eq!(a.len(), b.len());
        assert!(a.y.iter().zip(&b.y).all(|(x, y)| (x - y).abs() < 1e-12));
    }
    // An empty class folder is an error naming it; so is a missing directory.
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    let e = Dataset::load_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("empty") && e.contains("no .csv"), "{e}");
    assert!(Dataset::load_dir(&dir.join("missing")).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn evaluation_json_has_the_fields() {
    let ds = synthetic(2, 3);
    let e = evaluate(
        &ds,
        &Method::dmp(10, Feature::Forcing),
        Transform::None,
        false,
    )
    .unwrap();
    let json = e.to_json();
    for key in [
        "\"accuracy\"",
        "\"n\"",
        "\"feature\": \"forcing\"",
        "\"predicted\"",
    ] {
        assert!(json.contains(key), "{key} missing in {json}");
    }
}

/// The LASA results of RECOGNITION.md, when the data set has been fetched.
#[test]
fn lasa_if_present() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/lasa");
    if !dir.is_dir() {
        println!(
            "note: {} not found; run scripts/fetch-lasa to test on LASA",
            dir.display()
        );
        return;
    }
    let all = Dataset::load_dir(&dir).unwrap();
    assert_eq!((all.classes.len(), all.len()), (30, 210));
    let set = all
        .filter_classes(|c| !is_multi_pattern(c))
        .first_per_class(5);
    assert_eq!((set.classes.len(), set.len()), (26, 130));
    let paper = evaluate(
        &set,
        &Method::dmp(20, Feature::Weights),
        Transform::None,
        false,
    )
    .unwrap();
    assert!(paper.accuracy < 0.6, "paper protocol: {}", paper.accuracy);
    for t in Transform::ALL {
        let e = evaluate(&set, &Method::dmp(20, Feature::Forcing), t, false).unwrap();
        assert!(e.accuracy >= 0.97, "forcing, {t}: {}", e.accuracy);
    }
    let dtw = DtwOptions {
        stride: 20,
        band: None,
    };
    let plain = evaluate(&set, &Method::Dtw(dtw), Transform::None, false).unwrap();
    let scaled = evaluate(&set, &Method::Dtw(dtw), Transform::Rescale, false).unwrap();
    assert!(plain.accuracy > 0.95, "dtw: {}", plain.accuracy);
    assert!(
        scaled.accuracy < plain.accuracy - 0.05,
        "dtw rescaled: {}",
        scaled.accuracy
    );
}
