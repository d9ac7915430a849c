//! Generalization in a local coordinate frame (docs/MODEL.md §9, paper section 3.4, Figure 14c).
//!
//! The movement is learned in a frame whose first axis points from start to goal; all
//! DOFs use the amplitude scaling of eq. 2.19, so the local goal is `(L, 0, …)` with
//! `L = |g − y0|`. A new start and goal rotate the frame onto the new direction and scale
//! goal and amplitudes by `L'/L`: the replay is the original movement rotated and zoomed
//! (exactly, by the linearity of eq. 2.1), however small the original displacement along
//! any world axis was.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::string::ToString;
use alloc::vec;
use alloc::vec::Vec;

use crate::dmp::{DiscreteDmp, ForcingScale, RolloutOptions};
use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::learn::LearnOptions;
use crate::trajectory::Trajectory;

/// A 2-D or 3-D discrete DMP learned in a start-to-goal frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalFrameDmp {
    dmp: DiscreteDmp,
    length: f64,
}

/// Rotation (row-major 3 × 3) taking unit vector `a` onto unit vector `b` (the smallest one).
fn rotation_between(a: [f64; 3], b: [f64; 3]) -> [[f64; 3]; 3] {
    let v = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if c < -1.0 + 1e-12 {
        // opposite: rotate by π about an axis perpendicular to a
        let p = if libm::fabs(a[0]) < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let mut u = [
            a[1] * p[2] - a[2] * p[1],
            a[2] * p[0] - a[0] * p[2],
            a[0] * p[1] - a[1] * p[0],
        ];
        let n = libm::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        u.iter_mut().for_each(|x| *x /= n);
        let mut r = id;
        for ((r_row, ui), id_row) in r.iter_mut().zip(&u).zip(&id) {
            for ((r_ij, uj), id_ij) in r_row.iter_mut().zip(&u).zip(id_row) {
                *r_ij = 2.0 * ui * uj - id_ij;
            }
        }
        return r;
    }
    let k = [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
    let k_cols = transpose(&k);
    let mut r = id;
    let f = 1.0 / (1.0 + c);
    for (r_row, k_row) in r.iter_mut().zip(&k) {
        for ((r_ij, k_ij), k_col) in r_row.iter_mut().zip(k_row).zip(&k_cols) {
            // (k·k)_ij, summed in the order m = 0, 1, 2 from 0
            let kk = k_row.iter().zip(k_col).fold(0.0, |acc, (a, b)| acc + a * b);
            *r_ij += k_ij + f * kk;
        }
    }
    r
}

fn transpose(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

/// World → local rotation for the direction `dir` (first local axis along it). In 2-D the
/// second axis is `dir` turned by +90°.
fn frame(dir: &[f64]) -> [[f64; 3]; 3] {
    // dir has 2 or 3 entries (one per DOF of a local-frame DMP)
    let mut u = [0.0; 3];
    u.iter_mut().zip(dir).for_each(|(a, b)| *a = *b);
    rotation_between(u, [1.0, 0.0, 0.0])
}

/// `out[..d] = M v` with `M` the leading `d × d` block of `r` (of `rᵀ` when `transposed`),
/// `d = v.len()` (2 or 3).
fn apply(r: &[[f64; 3]; 3], v: &[f64], out: &mut [f64], transposed: bool) {
    let m = if transposed { transpose(r) } else { *r };
    for (o, row) in out.iter_mut().zip(&m).take(v.len()) {
        *o = row.iter().zip(v).map(|(a, b)| a * b).sum();
    }
}

fn direction(start: &[f64], goal: &[f64]) -> Result<(Vec<f64>, f64)> {
    let diff: Vec<f64> = goal.iter().zip(start).map(|(g, s)| g - s).collect();
    let len = libm::sqrt(diff.iter().map(|x| x * x).sum());
    if !(len > 1e-12 && len.is_finite()) {
        return Err(Error::Data(
            "start and goal coincide: a local frame needs a start-to-goal direction".into(),
        ));
    }
    Ok((diff.iter().map(|x| x / len).collect(), len))
}

impl LocalFrameDmp {
    /// Learns from demonstrations (2 or 3 DOFs) expressed in the frame of the first one.
    pub fn learn(demos: &[Trajectory], o: &LearnOptions) -> Result<Self> {
        let first = demos
            .first()
            .ok_or_else(|| Error::Data("no demonstration given".into()))?;
        let d = first.dims();
        if d != 2 && d != 3 {
            return Err(Error::dim("local-frame DOFs (2 or 3)", 3, d));
        }
        let mut local = Vec::with_capacity(demos.len());
        let mut length = 0.0;
        for (i, demo) in demos.iter().enumerate() {
            demo.validate().map_err(|e| Error::demo(i, e.to_string()))?;
            let p = demo.len();
            let (s, g) = (demo.position(0).to_vec(), demo.position(p - 1).to_vec());
            let (dir, len) = direction(&s, &g).map_err(|e| Error::demo(i, e.to_string()))?;
            if i == 0 {
                length = len;
            }
            let r = frame(&dir);
            let mut y = vec![0.0; demo.y.len()];
            let mut rel = vec![0.0; d];
            // validated: demo.y holds p samples of d ∈ {2, 3} values
            for (yk, pos) in y.chunks_exact_mut(d).zip(demo.y.chunks_exact(d)) {
                for ((x, a), b) in rel.iter_mut().zip(pos).zip(&s) {
                    *x = a - b;
                }
                apply(&r, &rel, yk, false);
            }
            local.push(Trajectory {
                names: demo.names.clone(),
                t: demo.t.clone(),
                y,
                yd: None,
                ydd: None,
            });
        }
        let o = LearnOptions {
            scaling: Some(ForcingScale::Amplitude),
            ..o.clone()
        };
        // the learned world start and goal, through the checked constructor
        let dmp = DiscreteDmp::from_dmp_parts(crate::dmp::DmpParts {
            y0: first.position(0).to_vec(),
            goal: first.position(first.len() - 1).to_vec(),
            ..DiscreteDmp::learn(&local, &o)?.into_dmp_parts()
        })?;
        Ok(LocalFrameDmp { dmp, length })
    }

    /// The DMP in local coordinates (its `y0`/`goal` are the learned world start and goal).
    pub fn local(&self) -> &DiscreteDmp {
        &self.dmp
    }

    /// Start-to-goal distance `L` of the learned movement.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Reassembles a model (from a model file): `dmp` must use amplitude scaling and have
    /// 2 or 3 DOFs; `length` > 0.
    pub fn from_parts(dmp: DiscreteDmp, length: f64) -> Result<Self> {
        crate::error::positive("frame_length", length)?;
        if dmp.scale != ForcingScale::Amplitude || !matches!(dmp.dims(), 2 | 3) {
            return Err(Error::Model(
                "a local-frame model has 2 or 3 DOFs with amplitude scaling".into(),
            ));
        }
        Ok(LocalFrameDmp { dmp, length })
    }

    /// Replays from `start` to `goal` (world coordinates; `None` = the learned ones): the
    /// local movement is scaled by `|goal − start| / L` and rotated onto the new direction.
    pub fn rollout(
        &self,
        start: Option<&[f64]>,
        goal: Option<&[f64]>,
        o: &RolloutOptions,
    ) -> Result<Trajectory> {
        let d = self.dmp.dims();
        let p = self.place(start, goal, o)?;
        let local = self.dmp.rollout(&p.local)?;
        let mut out = local.clone();
        let mut tmp = vec![0.0; d];
        // the rollout's arrays hold local.len() samples of d ∈ {2, 3} values each
        for (o, l) in out.y.chunks_exact_mut(d).zip(local.y.chunks_exact(d)) {
            apply(&p.r, l, &mut tmp, true);
            for ((o, s), t) in o.iter_mut().zip(&p.start).zip(&tmp) {
                *o = s + t;
            }
        }
        for (src, dst) in [(&local.yd, &mut out.yd), (&local.ydd, &mut out.ydd)] {
            if let (Some(s), Some(dv)) = (src, dst) {
                for (o, l) in dv.chunks_exact_mut(d).zip(s.chunks_exact(d)) {
                    apply(&p.r, l, o, true);
                }
            }
        }
        crate::trajectory::finite(out, "rollout")
    }

    /// The state at the start of [`LocalFrameDmp::rollout`]`(start, goal, o)`, for stepping
    /// through [`crate::Motion`] (the only allocation of a run).
    pub fn start_at(
        &self,
        start: Option<&[f64]>,
        goal: Option<&[f64]>,
        o: &RolloutOptions,
    ) -> Result<LocalFrameState> {
        let p = self.place(start, goal, o)?;
        let mut local = self.dmp.start();
        self.dmp.start_at(&mut local, &p.local)?;
        let d = self.dmp.dims();
        let mut st = LocalFrameState {
            local,
            r: p.r,
            start: p.start,
            y: vec![0.0; d],
            yd: vec![0.0; d],
            ydd: vec![0.0; d],
        };
        st.sync_world();
        Ok(st)
    }

    /// One step of the local movement with `integrator` (`None`: the model's), mapped to
    /// world coordinates. Allocation-free; on error the state is unchanged.
    pub(crate) fn step_local(
        &self,
        st: &mut LocalFrameState,
        dt: f64,
        integrator: Option<Integrator>,
    ) -> Result<()> {
        let d = self.dmp.dims();
        if [&st.y, &st.yd, &st.ydd, &st.start]
            .iter()
            .any(|v| v.len() != d)
        {
            return Err(Error::ForeignState);
        }
        let integrator = integrator.unwrap_or(self.dmp.integrator());
        let none = crate::dmp::Coupling::default();
        self.dmp.step_with(&mut st.local, dt, &none, integrator)?;
        st.sync_world();
        Ok(())
    }

    /// The local options, the rotation and the world start of a replay from `start` to
    /// `goal`.
    fn place(
        &self,
        start: Option<&[f64]>,
        goal: Option<&[f64]>,
        o: &RolloutOptions,
    ) -> Result<Placement> {
        let d = self.dmp.dims();
        let start = start.unwrap_or(&self.dmp.y0).to_vec();
        let goal = goal.unwrap_or(&self.dmp.goal).to_vec();
        if start.len() != d || goal.len() != d {
            return Err(Error::dim(
                "start/goal (one value per DOF)",
                d,
                start.len().min(goal.len()),
            ));
        }
        let (dir, len) = direction(&start, &goal)?;
        let k = len / self.length;
        let mut lg = vec![0.0; d];
        if let Some(l) = lg.first_mut() {
            *l = len; // d ≥ 2
        }
        let base = o.amplitude.as_deref().unwrap_or(&self.dmp.amplitude);
        if base.len() != d {
            return Err(Error::dim("amplitude (one value per DOF)", d, base.len()));
        }
        let amp: Vec<f64> = base.iter().map(|a| a * k).collect();
        let r = frame(&dir);
        // a start velocity given in the world frame, in the local one
        let start_velocity = match o.start_velocity.as_deref() {
            Some(v) if v.len() != d => {
                return Err(Error::dim("start velocity (one value per DOF)", d, v.len()))
            }
            Some(v) => {
                let mut l = vec![0.0; d];
                apply(&r, v, &mut l, false);
                Some(l)
            }
            None => None,
        };
        let local = RolloutOptions {
            start: Some(vec![0.0; d]),
            goal: Some(lg),
            amplitude: Some(amp),
            start_velocity,
            ..o.clone()
        };
        Ok(Placement { local, r, start })
    }
}

/// Where a local-frame movement runs in the world.
struct Placement {
    /// The options of the local movement.
    local: RolloutOptions,
    /// The rotation from world to local coordinates.
    r: [[f64; 3]; 3],
    /// The world start.
    start: Vec<f64>,
}

/// The running state of a [`LocalFrameDmp`]: the local movement's state and its world
/// coordinates `y = start + Rᵀ y_local`, `ẏ = Rᵀ ẏ_local`, `ÿ = Rᵀ ÿ_local`.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalFrameState {
    /// The state of the local movement.
    pub local: crate::dmp::State,
    r: [[f64; 3]; 3],
    start: Vec<f64>,
    y: Vec<f64>,
    yd: Vec<f64>,
    ydd: Vec<f64>,
}

impl LocalFrameState {
    /// World position.
    pub fn position(&self) -> &[f64] {
        &self.y
    }
    /// World velocity.
    pub fn velocity(&self) -> &[f64] {
        &self.yd
    }
    /// World acceleration.
    pub fn acceleration(&self) -> &[f64] {
        &self.ydd
    }
    /// The world outputs of the local state.
    fn sync_world(&mut self) {
        apply(&self.r, &self.local.y, &mut self.y, true);
        for (y, s) in self.y.iter_mut().zip(&self.start) {
            *y += s;
        }
        apply(&self.r, &self.local.yd, &mut self.yd, true);
        apply(&self.r, &self.local.ydd, &mut self.ydd, true);
    }
}

impl crate::Motion for LocalFrameDmp {
    type State = LocalFrameState;
    type Trajectory = Trajectory;
    /// The learned movement, from the learned start to the learned goal.
    fn start(&self) -> crate::error::Result<LocalFrameState> {
        self.start_at(None, None, &RolloutOptions::default())
    }
    /// One step of the local movement, mapped to world coordinates. Coupling terms are
    /// refused: they would act in the local frame, not in the world.
    fn step_with(
        &self,
        st: &mut LocalFrameState,
        dt: f64,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
        integrator: Option<crate::integrate::Integrator>,
    ) -> crate::error::Result<()> {
        crate::motion::no_terms(terms, "coupling terms of a local-frame step")?;
        self.step_local(st, dt, integrator)
    }
    crate::motion::joint_accessors!(
        LocalFrameState,
        |m| m.local().names(),
        |st| st.local.t,
        st.position(),
        st.velocity(),
        st.acceleration()
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn rotation_maps_a_onto_b() {
        for a in [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.6, 0.0, 0.8],
            [0.0, 0.0, -1.0],
        ] {
            let r = rotation_between(a, [1.0, 0.0, 0.0]);
            let mut out = [0.0; 3];
            apply(&r, &a, &mut out, false);
            assert!(
                (out[0] - 1.0).abs() < 1e-12 && out[1].abs() < 1e-12 && out[2].abs() < 1e-12,
                "{a:?} -> {out:?}"
            );
        }
    }
}
