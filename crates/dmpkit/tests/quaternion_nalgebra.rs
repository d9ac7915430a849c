//! dmpkit's `Quaternion` against nalgebra's (docs/MODEL.md §14, "Quaternions"): the
//! conversions are exact, the product and the rotation agree to rounding, and the two
//! logarithms nalgebra offers are not the one the pose DMP's error needs — the reason the
//! library keeps its own type.

use dmpkit::Quaternion;
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;

fn unit(a: [f64; 4]) -> Option<Quaternion> {
    Quaternion::from_array(a).unit("q").ok()
}

fn components() -> impl Strategy<Value = [f64; 4]> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
}

proptest! {
    /// Both ways, bit for bit, scalar first on both sides.
    #[test]
    fn conversions_are_exact(a in components()) {
        let q = Quaternion::from_array(a);
        let n: nalgebra::Quaternion<f64> = q.into();
        prop_assert_eq!([n.w, n.i, n.j, n.k], a);
        prop_assert_eq!(Quaternion::from(n), q);
        let u: UnitQuaternion<f64> = q.into();
        prop_assert_eq!(Quaternion::from(u), q);
    }

    /// The Hamilton product and the rotation of a vector agree with nalgebra's to 4·10⁻¹⁶
    /// (unit quaternions, unit-sized vectors: rounding only).
    #[test]
    fn product_and_rotation_agree(a in components(), b in components(),
                                  v in [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]) {
        let (Some(p), Some(q)) = (unit(a), unit(b)) else { return Ok(()) };
        let (np, nq): (UnitQuaternion<f64>, UnitQuaternion<f64>) = (p.into(), q.into());
        let ours = (p * q).to_array();
        let theirs = Quaternion::from(np * nq).to_array();
        for (x, y) in ours.iter().zip(&theirs) {
            prop_assert!((x - y).abs() < 4e-16, "{ours:?} vs {theirs:?}");
        }
        let r = p.rotate(v);
        let nr = np * Vector3::from(v);
        for (x, y) in r.iter().zip(nr.iter()) {
            prop_assert!((x - y).abs() < 4e-16 * 4.0, "{r:?} vs {nr:?}");
        }
    }
}

/// The pose DMP's error `2 log(ḡ ∗ q)` turns continuously through rotation angles beyond π
/// (docs/MODEL.md §14: on S³, `q` and `−q` are apart). dmpkit's `log` is the inverse of
/// `exp` on the whole sphere; nalgebra's `UnitQuaternion::ln` returns the principal
/// rotation, so past π the error vector would jump by 2π along the axis.
#[test]
fn nalgebra_unit_log_folds_the_sphere() {
    let n = [0.48, -0.6, 0.64];
    let mut worst_ours: f64 = 0.0;
    let mut worst_theirs: f64 = 0.0;
    for k in 1..=300 {
        // |v| from 0.01 to 3.0 rad: rotation angles 2|v| up to 6.0 rad
        let t = 0.01 * f64::from(k);
        let v = n.map(|c| c * t);
        let q = Quaternion::exp(v);
        let ours = q.log();
        let u: UnitQuaternion<f64> = q.into();
        let theirs = u.ln().imag();
        let err = |w: [f64; 3]| (0..3).map(|i| (w[i] - v[i]).abs()).fold(0.0, f64::max);
        worst_ours = worst_ours.max(err(ours));
        worst_theirs = worst_theirs.max(err([theirs.x, theirs.y, theirs.z]));
    }
    assert!(worst_ours < 1e-14, "dmpkit log: {worst_ours}");
    // beyond |v| = π/2 nalgebra answers −(π − |v|) n: off by up to about π
    assert!(worst_theirs > 3.0, "nalgebra unit log: {worst_theirs}");
}

/// nalgebra's general `Quaternion::ln` takes the angle from `acos(w/|q|)`, which loses
/// small angles: relative errors of 3·10⁻⁴ at 10⁻⁷ rad and 0.8 at 10⁻⁹ rad; dmpkit's
/// `log` (an `atan2`) keeps them to rounding.
#[test]
fn nalgebra_general_log_loses_small_angles() {
    let n = [0.0, 0.6, 0.8];
    for t in [1e-9, 1e-7] {
        let v = n.map(|c| c * t);
        let q = Quaternion::exp(v);
        let ours = q.log();
        let theirs = nalgebra::Quaternion::from(q).ln().imag();
        let rel = |w: [f64; 3]| (0..3).map(|i| (w[i] - v[i]).abs()).fold(0.0, f64::max) / t;
        assert!(rel(ours) < 1e-15, "dmpkit at {t}: {}", rel(ours));
        let r = rel([theirs.x, theirs.y, theirs.z]);
        eprintln!("nalgebra Quaternion::ln at {t} rad: relative error {r:.1e}");
        assert!(r > 1e-4, "nalgebra at {t}: {r}");
    }
}
