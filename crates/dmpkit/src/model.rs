//! Model files: versioned JSON holding everything needed to run a learned DMP
//! (kind, constants, kernels, weights, `y0`, `g`, `τ`, DOF names). Loading validates
//! every field and says what is wrong.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::string::String;
use alloc::vec::Vec;
use serde::{Deserialize, Serialize};

use crate::canonical::{ExponentialDecay, HopfOscillator, PhaseOscillator, SecondOrderDecay};
use crate::dmp::{
    DiscreteDmp, Dmp, DmpParts, ForcingScale, FourierDmp, HopfDmp, RhythmicDmp, SecondOrderDmp,
};
use crate::error::{positive, Error, Result};
use crate::frame::LocalFrameDmp;
use crate::integrate::Integrator;
use crate::kernels::{Basis, FourierBasis, GaussianBasis, KernelSpec, VonMisesBasis};
use crate::pose::{CartesianDmp, Orientation, PoseDmp, RhythmicCartesianDmp};
use crate::quaternion::Quaternion;
use crate::transformation::Transformation;

/// Value of the `format` field.
pub const FORMAT: &str = "dmpkit-model";
/// Version written by this release (2: the exponential integrator and the start
/// velocity); versions 1 and 2 are read.
pub const VERSION: u32 = 2;
/// Version of Cartesian pose model files ([`Kind::Cartesian`], [`Kind::CartesianRhythmic`],
/// with the `orientation` field); other kinds are still written as [`VERSION`].
pub const POSE_VERSION: u32 = 3;

/// Which system a model file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Point attractor, eqs. 2.1–2.4.
    Discrete,
    /// Limit cycle, eqs. 2.1, 2.5–2.7.
    Rhythmic,
    /// Point attractor with the second-order canonical system, eqs. 2.16–2.17.
    DiscreteSecondOrder,
    /// Limit cycle driven by a Hopf oscillator.
    RhythmicHopf,
    /// Point attractor learned in a start-to-goal frame (section 3.4).
    DiscreteLocalFrame,
    /// Limit cycle with the 2-D Fourier input of eqs. 2.21–2.22.
    RhythmicFourier,
    /// Cartesian pose, point attractor: position and orientation (docs/MODEL.md §14;
    /// [`PoseModel`], version 3).
    Cartesian,
    /// Cartesian pose, limit cycle (docs/MODEL.md §14; [`PoseModel`], version 3).
    CartesianRhythmic,
}

impl Kind {
    /// Whether the kind is a Cartesian pose kind ([`PoseModel`]).
    pub fn is_pose(self) -> bool {
        matches!(self, Kind::Cartesian | Kind::CartesianRhythmic)
    }
}

/// Constants of the differential equations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constants {
    /// `α_z`.
    pub alpha_z: f64,
    /// `β_z`.
    pub beta_z: f64,
    /// `α_x` (discrete only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_x: Option<f64>,
    /// `α_v`, `β_v` (second-order canonical system only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_v: Option<f64>,
    /// See `alpha_v`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta_v: Option<f64>,
    /// Hopf amplitude rate `γ` and initial amplitude (Hopf only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// See `gamma`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho0: Option<f64>,
}

/// The on-disk form of a model (version 2; version 1 files load too).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// Discrete or rhythmic.
    pub kind: Kind,
    /// DOF names.
    pub dofs: Vec<String>,
    /// Equation constants.
    pub constants: Constants,
    /// Default integrator.
    pub integrator: Integrator,
    /// Integration step used in learning, s.
    pub dt: f64,
    /// τ, s.
    pub tau: f64,
    /// Start per DOF.
    pub y0: Vec<f64>,
    /// Goal (discrete) or anchor (rhythmic) per DOF.
    pub goal: Vec<f64>,
    /// Kernel centres and widths.
    pub kernels: KernelSpec,
    /// Weights, one row per DOF.
    pub weights: Vec<Vec<f64>>,
    /// Forcing-term scaling (absent: the kind's default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaling: Option<ForcingScale>,
    /// Default amplitude per DOF (`Amplitude` scaling, or the `amplitude_dofs`; absent:
    /// ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<Vec<f64>>,
    /// Under `goal_offset` scaling: the DOFs (0-based, increasing) scaled by their
    /// amplitude instead (eq. 2.19), whose demonstration ends where it starts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_dofs: Option<Vec<usize>>,
    /// `|g_fit − y0_fit| + ε` per DOF (`NormalizedGoalOffset` scaling).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_norm: Option<Vec<f64>>,
    /// Start-to-goal distance `L` of the learned movement (local-frame models).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_length: Option<f64>,
    /// Velocity per DOF at the start of the learned movement (absent: at rest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_velocity: Option<Vec<f64>>,
    /// The last kernel is the rest kernel: its weights are 0 and not in `weights`, whose
    /// rows then have one value less than `kernels` ([`crate::Dmp::rest_kernel`]).
    #[serde(default, skip_serializing_if = "core::ops::Not::not")]
    pub rest_kernel: bool,
    /// The orientation of a Cartesian pose model (kinds `cartesian`, `cartesian_rhythmic`,
    /// version 3): its DOFs are the three position DOFs and the orientation coordinates
    /// `rot_x`, `rot_y`, `rot_z` (docs/MODEL.md §14).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationFile>,
    /// Final velocity `ġ` per DOF of a discrete DMP that ends in motion (kind `discrete`;
    /// eq. 12.1, docs/MODEL.md §12; [`crate::FinalVelocityDmp`]). The other fields are those
    /// of the drift-free movement `y − ġ t`: the goal reached at `t = τ` is `goal + ġ τ`, the
    /// start velocity `start_velocity + ġ`. Absent: the ordinary DMP.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_velocity: Option<Vec<f64>>,
}

/// The orientation part of a pose model file: quaternions `[w, x, y, z]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationFile {
    /// Start orientation of the learned movement.
    pub start: [f64; 4],
    /// Goal (discrete) or anchor (rhythmic) orientation.
    pub goal: [f64; 4],
    /// The learned start error `ε0 = 2 log(ḡ ∗ q0)`, rad.
    pub start_error: [f64; 3],
}

/// A learned model of either kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Model {
    /// Discrete DMP.
    Discrete(DiscreteDmp),
    /// Rhythmic DMP.
    Rhythmic(RhythmicDmp),
    /// Discrete DMP with the second-order canonical system.
    SecondOrder(SecondOrderDmp),
    /// Rhythmic DMP driven by a Hopf oscillator.
    Hopf(HopfDmp),
    /// Discrete DMP in a start-to-goal frame.
    LocalFrame(LocalFrameDmp),
    /// Rhythmic DMP with the 2-D Fourier input.
    Fourier(FourierDmp),
}

fn to_file<C, B: Basis>(dmp: &Dmp<C, B>, kind: Kind, constants: Constants) -> ModelFile {
    ModelFile {
        format: FORMAT.into(),
        version: VERSION,
        kind,
        dofs: dmp.names.clone(),
        constants,
        integrator: dmp.integrator,
        dt: dmp.dt,
        tau: dmp.tau,
        y0: dmp.y0.clone(),
        goal: dmp.goal.clone(),
        kernels: KernelSpec {
            centers: dmp.basis.centers().to_vec(),
            widths: dmp.basis.widths().to_vec(),
        },
        weights: dmp
            .weights
            .chunks(dmp.basis.len().max(1))
            .map(|c| c.get(..dmp.basis.len() - dmp.rest).unwrap_or(&[]).to_vec())
            .collect(),
        scaling: Some(dmp.scale),
        amplitude: (dmp.scale == ForcingScale::Amplitude || dmp.amp_dofs.contains(&true))
            .then(|| dmp.amplitude.clone()),
        amplitude_dofs: dmp.amp_dofs.contains(&true).then(|| {
            (dmp.amp_dofs.iter().enumerate())
                .filter_map(|(j, &a)| a.then_some(j))
                .collect()
        }),
        offset_norm: (dmp.scale == ForcingScale::NormalizedGoalOffset)
            .then(|| dmp.offset_norm.clone()),
        frame_length: None,
        start_velocity: dmp.yd0.iter().any(|&v| v != 0.0).then(|| dmp.yd0.clone()),
        rest_kernel: dmp.rest > 0,
        orientation: None,
        goal_velocity: None,
    }
}

fn constants<C, B>(dmp: &Dmp<C, B>) -> Constants {
    Constants {
        alpha_z: dmp.transformation.alpha_z,
        beta_z: dmp.transformation.beta_z,
        alpha_x: None,
        alpha_v: None,
        beta_v: None,
        gamma: None,
        rho0: None,
    }
}

impl From<&DiscreteDmp> for ModelFile {
    fn from(d: &DiscreteDmp) -> Self {
        let c = Constants {
            alpha_x: Some(d.canonical.alpha_x),
            ..constants(d)
        };
        to_file(d, Kind::Discrete, c)
    }
}
impl From<&RhythmicDmp> for ModelFile {
    fn from(d: &RhythmicDmp) -> Self {
        to_file(d, Kind::Rhythmic, constants(d))
    }
}
impl From<&SecondOrderDmp> for ModelFile {
    fn from(d: &SecondOrderDmp) -> Self {
        let c = Constants {
            alpha_v: Some(d.canonical.alpha_v),
            beta_v: Some(d.canonical.beta_v),
            ..constants(d)
        };
        to_file(d, Kind::DiscreteSecondOrder, c)
    }
}
impl From<&LocalFrameDmp> for ModelFile {
    fn from(d: &LocalFrameDmp) -> Self {
        let mut f = ModelFile::from(d.local());
        f.kind = Kind::DiscreteLocalFrame;
        f.frame_length = Some(d.length());
        f
    }
}
impl From<&FourierDmp> for ModelFile {
    fn from(d: &FourierDmp) -> Self {
        let mut f = to_file(d, Kind::RhythmicFourier, constants(d));
        f.kernels = d.basis.kernels().clone().into();
        f
    }
}
impl From<&HopfDmp> for ModelFile {
    fn from(d: &HopfDmp) -> Self {
        let c = Constants {
            gamma: Some(d.canonical.gamma),
            rho0: Some(d.canonical.rho0),
            ..constants(d)
        };
        to_file(d, Kind::RhythmicHopf, c)
    }
}

fn pose_to_file<C: crate::CanonicalSystem, B: Basis>(
    p: &PoseDmp<C, B>,
    mut f: ModelFile,
    kind: Kind,
) -> ModelFile {
    let o = p.orientation();
    f.kind = kind;
    f.version = POSE_VERSION;
    f.orientation = Some(OrientationFile {
        start: o.start.to_array(),
        goal: o.goal.to_array(),
        start_error: o.start_error,
    });
    f
}

impl From<&CartesianDmp> for ModelFile {
    fn from(p: &CartesianDmp) -> Self {
        pose_to_file(p, ModelFile::from(p.dmp()), Kind::Cartesian)
    }
}
impl From<&RhythmicCartesianDmp> for ModelFile {
    fn from(p: &RhythmicCartesianDmp) -> Self {
        pose_to_file(p, ModelFile::from(p.dmp()), Kind::CartesianRhythmic)
    }
}

/// A learned Cartesian pose model of either kind (docs/MODEL.md §14).
#[derive(Debug, Clone, PartialEq)]
pub enum PoseModel {
    /// Point-to-point pose DMP.
    Discrete(CartesianDmp),
    /// Periodic pose DMP.
    Rhythmic(RhythmicCartesianDmp),
}

impl PoseModel {
    /// The on-disk form (version 3).
    pub fn to_file(&self) -> ModelFile {
        match self {
            PoseModel::Discrete(p) => p.into(),
            PoseModel::Rhythmic(p) => p.into(),
        }
    }
    /// Kind of the model.
    pub fn kind(&self) -> Kind {
        match self {
            PoseModel::Discrete(_) => Kind::Cartesian,
            PoseModel::Rhythmic(_) => Kind::CartesianRhythmic,
        }
    }
    /// Short human-readable kind.
    pub fn kind_name(&self) -> &'static str {
        match self {
            PoseModel::Discrete(_) => "cartesian pose",
            PoseModel::Rhythmic(_) => "cartesian pose (rhythmic)",
        }
    }
    /// Learned τ, s.
    pub fn tau(&self) -> f64 {
        match self {
            PoseModel::Discrete(p) => p.tau(),
            PoseModel::Rhythmic(p) => p.tau(),
        }
    }
    /// Learning (default rollout) step, s.
    pub fn dt(&self) -> f64 {
        match self {
            PoseModel::Discrete(p) => p.dt(),
            PoseModel::Rhythmic(p) => p.dt(),
        }
    }
    /// Kernels per DOF.
    pub fn n_basis(&self) -> usize {
        match self {
            PoseModel::Discrete(p) => p.n_basis(),
            PoseModel::Rhythmic(p) => p.n_basis(),
        }
    }
    /// Names of the three position DOFs.
    pub fn position_names(&self) -> &[String] {
        match self {
            PoseModel::Discrete(p) => p.position_names(),
            PoseModel::Rhythmic(p) => p.position_names(),
        }
    }
    /// The columns of its rollout table ([`crate::pose::PoseTrajectory::columns`]).
    pub fn columns(&self) -> Vec<String> {
        crate::pose::PoseTrajectory {
            names: self.position_names().to_vec(),
            ..Default::default()
        }
        .columns()
    }
    /// Period `2πτ` of a rhythmic model.
    pub fn period(&self) -> Option<f64> {
        matches!(self, PoseModel::Rhythmic(_)).then(|| core::f64::consts::TAU * self.tau())
    }
    /// Duration of a rollout when none is given, at `tau` (default: the learned τ): τ
    /// for the discrete model, two periods for the rhythmic one.
    pub fn default_duration(&self, tau: Option<f64>) -> f64 {
        use crate::canonical::CanonicalSystem;
        match self {
            PoseModel::Discrete(p) => p.dmp().canonical().default_duration(tau.unwrap_or(p.tau())),
            PoseModel::Rhythmic(p) => p.dmp().canonical().default_duration(tau.unwrap_or(p.tau())),
        }
    }
    /// The whole movement (see [`PoseDmp::rollout`]).
    pub fn rollout(
        &self,
        o: &crate::pose::PoseRolloutOptions,
    ) -> Result<crate::pose::PoseTrajectory> {
        match self {
            PoseModel::Discrete(p) => p.rollout(o),
            PoseModel::Rhythmic(p) => p.rollout(o),
        }
    }
    /// A stepped rollout with coupling terms on the position (see [`PoseDmp::rollout_with`]).
    pub fn rollout_with(
        &self,
        o: &crate::pose::PoseRolloutOptions,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
        before_step: impl FnMut(usize, &mut crate::pose::PoseState),
    ) -> Result<crate::pose::PoseTrajectory> {
        match self {
            PoseModel::Discrete(p) => p.rollout_with(o, terms, before_step),
            PoseModel::Rhythmic(p) => p.rollout_with(o, terms, before_step),
        }
    }
    /// Errors of the default rollout against a demonstration (see
    /// [`PoseDmp::reproduction_error`]).
    pub fn reproduction_error(&self, demo: &crate::Trajectory) -> Result<crate::pose::PoseError> {
        match self {
            PoseModel::Discrete(p) => p.reproduction_error(demo),
            PoseModel::Rhythmic(p) => p.reproduction_error(demo),
        }
    }
    /// The learned start and goal (anchor) poses.
    pub fn poses(&self) -> (crate::pose::Pose, crate::pose::Pose) {
        match self {
            PoseModel::Discrete(p) => (p.start_pose(), p.goal_pose()),
            PoseModel::Rhythmic(p) => (p.start_pose(), p.goal_pose()),
        }
    }
}

impl ModelFile {
    /// Checks the header, then builds and validates a Cartesian pose model (kinds
    /// `cartesian`, `cartesian_rhythmic`, version 3).
    pub fn into_pose_model(self) -> Result<PoseModel> {
        if self.format != FORMAT {
            return Err(Error::Model(alloc::format!(
                "format is '{}', expected '{FORMAT}'",
                self.format
            )));
        }
        let periodic = match self.kind {
            Kind::Cartesian => false,
            Kind::CartesianRhythmic => true,
            k => {
                return Err(Error::Model(alloc::format!(
                    "a {k:?} model is not a Cartesian pose model (load it with Model::from_json)"
                )))
            }
        };
        if self.version != POSE_VERSION {
            return Err(Error::Model(alloc::format!(
                "pose model file version {} is not supported (pose models are version {POSE_VERSION})",
                self.version
            )));
        }
        if self.goal_velocity.is_some() {
            return Err(Error::Model(
                "goal_velocity belongs to discrete models only".into(),
            ));
        }
        let o = self
            .orientation
            .ok_or_else(|| Error::Model("a pose model file needs the orientation field".into()))?;
        let inner = ModelFile {
            kind: if periodic {
                Kind::Rhythmic
            } else {
                Kind::Discrete
            },
            version: VERSION,
            orientation: None,
            ..self
        };
        if inner.goal.len() != 6 {
            return Err(Error::dim(
                "pose model DOFs (3 position + rot_x, rot_y, rot_z)",
                6,
                inner.goal.len(),
            ));
        }
        let names_ok = inner.dofs.get(3..6).is_some_and(|n| {
            n.iter()
                .zip(crate::pose::ORIENTATION_DOFS)
                .all(|(a, b)| a == b)
        });
        if !names_ok {
            return Err(Error::Model(
                "a pose model's DOFs 4–6 are rot_x, rot_y, rot_z".into(),
            ));
        }
        let orientation = Orientation::new(
            Quaternion::from_array(o.start),
            Quaternion::from_array(o.goal),
            o.start_error,
            !periodic
                && inner.scaling.unwrap_or(ForcingScale::GoalOffset) == ForcingScale::GoalOffset,
        )?;
        match inner.into_model()? {
            Model::Discrete(d) => Ok(PoseModel::Discrete(PoseDmp::from_parts(
                d,
                orientation,
                false,
            )?)),
            Model::Rhythmic(r) => Ok(PoseModel::Rhythmic(PoseDmp::from_parts(
                r,
                orientation,
                true,
            )?)),
            _ => Err(Error::Model("not a pose model".into())),
        }
    }

    /// Checks the header, then builds and validates the model.
    pub fn into_model(self) -> Result<Model> {
        if matches!(self.kind, Kind::Cartesian | Kind::CartesianRhythmic) {
            return Err(Error::Model(
                "the file holds a Cartesian pose model: load it with PoseModel::from_json".into(),
            ));
        }
        if self.orientation.is_some() {
            return Err(Error::Model(
                "orientation belongs to Cartesian pose models only".into(),
            ));
        }
        if self.goal_velocity.is_some() {
            return Err(Error::Model(
                "the file holds a discrete DMP that ends in motion (goal_velocity, \
                 docs/MODEL.md §12): load it with FinalVelocityDmp::from_json"
                    .into(),
            ));
        }
        if self.format != FORMAT {
            return Err(Error::Model(alloc::format!(
                "format is '{}', expected '{FORMAT}'",
                self.format
            )));
        }
        if !(1..=VERSION).contains(&self.version) {
            return Err(Error::Model(alloc::format!(
                "model file version {} is not supported (this dmpkit reads versions 1 to \
                 {VERSION})",
                self.version
            )));
        }
        if self.version < 2 {
            if self.integrator == Integrator::Exponential {
                return Err(Error::Model(
                    "the exponential integrator needs model file version 2".into(),
                ));
            }
            if self.start_velocity.is_some() {
                return Err(Error::Model(
                    "start_velocity needs model file version 2".into(),
                ));
            }
            if self.rest_kernel {
                return Err(Error::Model(
                    "rest_kernel needs model file version 2".into(),
                ));
            }
            if self.amplitude_dofs.is_some() {
                return Err(Error::Model(
                    "amplitude_dofs needs model file version 2".into(),
                ));
            }
        }
        if self.rest_kernel && !discrete_kind_of(self.kind) {
            return Err(Error::Model(
                "rest_kernel belongs to discrete models only".into(),
            ));
        }
        // the rest kernel's weights (0) are not in the file: append them
        let mut weights = self.weights;
        if self.rest_kernel {
            if self.kernels.centers.len() < 3 {
                return Err(Error::Model(
                    "a rest kernel needs at least 2 other kernels".into(),
                ));
            }
            for row in &mut weights {
                row.push(0.0);
            }
        }
        let tr = Transformation {
            alpha_z: positive("alpha_z", self.constants.alpha_z)?,
            beta_z: positive("beta_z", self.constants.beta_z)?,
        };
        let dt = positive("dt", self.dt)?;
        let d = self.goal.len();
        if self.dofs.len() != d {
            return Err(Error::dim("DOF names", d, self.dofs.len()));
        }
        crate::dmp::check_names(&self.dofs)?;
        let discrete_kind = matches!(
            self.kind,
            Kind::Discrete | Kind::DiscreteSecondOrder | Kind::DiscreteLocalFrame
        );
        check_kernel_range(&self.kernels, discrete_kind)?;
        let per_dof = |what: &'static str, v: Option<Vec<f64>>| -> Result<Option<Vec<f64>>> {
            match v {
                Some(v) if v.len() != d => Err(Error::dim(what, d, v.len())),
                Some(v) => {
                    crate::error::finite_all(what, &v)?;
                    Ok(Some(v))
                }
                None => Ok(None),
            }
        };
        let amplitude = per_dof("amplitude", self.amplitude)?;
        let start_velocity = per_dof("start_velocity", self.start_velocity)?;
        let offset_norm = per_dof("offset_norm", self.offset_norm)?;
        if let Some(v) = &offset_norm {
            for &x in v {
                positive("offset_norm", x)?;
            }
        }
        let scaling = self.scaling;
        let c = self.constants;
        check_stable(&c, dt, self.tau)?;
        let need = |name: &'static str, v: Option<f64>| -> Result<f64> {
            let v = v.ok_or_else(|| Error::Model(alloc::format!("missing constants.{name}")))?;
            positive(name, v)
        };
        let forbid = |name: &'static str, v: Option<f64>| -> Result<()> {
            match v {
                Some(_) => Err(Error::Model(alloc::format!(
                    "constants.{name} does not belong to a {:?} model",
                    self.kind
                ))),
                None => Ok(()),
            }
        };
        let discrete = matches!(
            self.kind,
            Kind::Discrete | Kind::DiscreteSecondOrder | Kind::DiscreteLocalFrame
        );
        if self.kind != Kind::DiscreteLocalFrame && self.frame_length.is_some() {
            return Err(Error::Model(
                "frame_length belongs to local-frame models only".into(),
            ));
        }
        let scale = if discrete {
            let scale = scaling.unwrap_or(ForcingScale::GoalOffset);
            if scale == ForcingScale::NormalizedGoalOffset && offset_norm.is_none() {
                return Err(Error::Model(
                    "normalized_goal_offset scaling needs offset_norm".into(),
                ));
            }
            scale
        } else {
            if !matches!(scaling, None | Some(ForcingScale::Amplitude)) {
                return Err(Error::Model(
                    "a rhythmic model must use amplitude scaling".into(),
                ));
            }
            ForcingScale::Amplitude
        };
        // a file keeps these only for the scaling that uses them (`to_file`): a model
        // loaded with them under another scaling would not save to itself
        if scale != ForcingScale::NormalizedGoalOffset && offset_norm.is_some() {
            return Err(Error::Model(
                "offset_norm belongs to normalized_goal_offset scaling only".into(),
            ));
        }
        let amp_dofs = match self.amplitude_dofs {
            Some(_) if scale != ForcingScale::GoalOffset || !discrete => {
                return Err(Error::Model(
                    "amplitude_dofs belongs to discrete goal_offset scaling only".into(),
                ));
            }
            Some(v) if v.is_empty() || amplitude.is_none() => {
                return Err(Error::Model(
                    "amplitude_dofs needs at least one DOF and their amplitude".into(),
                ));
            }
            Some(v) => {
                let mut mask = alloc::vec![false; d];
                let mut last = None;
                for &j in &v {
                    if j >= d || last.is_some_and(|l| j <= l) {
                        return Err(Error::Model(alloc::format!(
                            "amplitude_dofs must be increasing DOF indices below {d}, got {j}"
                        )));
                    }
                    if let Some(m) = mask.get_mut(j) {
                        *m = true;
                    }
                    last = Some(j);
                }
                mask
            }
            None => Vec::new(),
        };
        if scale != ForcingScale::Amplitude && amp_dofs.is_empty() && amplitude.is_some() {
            return Err(Error::Model(
                "amplitude belongs to amplitude scaling (or amplitude_dofs) only".into(),
            ));
        }
        macro_rules! build {
            ($canonical:expr, $basis:ty) => {{
                let basis = <$basis>::try_from(self.kernels)?;
                let flat = crate::dmp::flat_weights(&weights, &self.y0, &self.goal, basis.len())?;
                Dmp::from_dmp_parts(DmpParts {
                    names: self.dofs,
                    integrator: self.integrator,
                    dt,
                    amplitude: amplitude.unwrap_or_default(),
                    offset_norm: offset_norm.unwrap_or_default(),
                    start_velocity: start_velocity.unwrap_or_default(),
                    amplitude_dofs: amp_dofs,
                    rest: usize::from(self.rest_kernel),
                    stats: None,
                    ..DmpParts::new(
                        $canonical,
                        basis,
                        tr,
                        scale,
                        flat,
                        (self.y0, self.goal, self.tau),
                    )
                })?
            }};
        }
        match self.kind {
            Kind::Discrete => {
                forbid("alpha_v", c.alpha_v)?;
                forbid("gamma", c.gamma)?;
                let canonical = ExponentialDecay {
                    alpha_x: need("alpha_x", c.alpha_x)?,
                };
                Ok(Model::Discrete(build!(canonical, GaussianBasis)))
            }
            Kind::DiscreteLocalFrame => {
                forbid("alpha_v", c.alpha_v)?;
                forbid("gamma", c.gamma)?;
                let length = need("frame_length", self.frame_length)?;
                if !matches!(self.goal.len(), 2 | 3) {
                    return Err(Error::dim("local-frame DOFs (2 or 3)", 3, self.goal.len()));
                }
                if scale != ForcingScale::Amplitude {
                    return Err(Error::Model(
                        "a local-frame model uses amplitude scaling".into(),
                    ));
                }
                let canonical = ExponentialDecay {
                    alpha_x: need("alpha_x", c.alpha_x)?,
                };
                let dmp = build!(canonical, GaussianBasis);
                Ok(Model::LocalFrame(LocalFrameDmp::from_parts(dmp, length)?))
            }
            Kind::DiscreteSecondOrder => {
                forbid("alpha_x", c.alpha_x)?;
                forbid("gamma", c.gamma)?;
                let canonical = SecondOrderDecay {
                    alpha_v: need("alpha_v", c.alpha_v)?,
                    beta_v: need("beta_v", c.beta_v)?,
                };
                Ok(Model::SecondOrder(build!(canonical, GaussianBasis)))
            }
            Kind::Rhythmic => {
                forbid("alpha_x", c.alpha_x)?;
                forbid("alpha_v", c.alpha_v)?;
                forbid("gamma", c.gamma)?;
                Ok(Model::Rhythmic(build!(PhaseOscillator, VonMisesBasis)))
            }
            Kind::RhythmicFourier => {
                forbid("alpha_x", c.alpha_x)?;
                forbid("alpha_v", c.alpha_v)?;
                forbid("gamma", c.gamma)?;
                Ok(Model::Fourier(build!(PhaseOscillator, FourierBasis)))
            }
            Kind::Cartesian | Kind::CartesianRhythmic => Err(Error::Model(
                "the file holds a Cartesian pose model: load it with PoseModel::from_json".into(),
            )),
            Kind::RhythmicHopf => {
                forbid("alpha_x", c.alpha_x)?;
                forbid("alpha_v", c.alpha_v)?;
                let rho0 = need("rho0", c.rho0)?;
                if rho0 > 1.0 {
                    return Err(Error::param("rho0", rho0, "must be in (0, 1]"));
                }
                let canonical = HopfOscillator {
                    gamma: need("gamma", c.gamma)?,
                    rho0,
                };
                Ok(Model::Hopf(build!(canonical, VonMisesBasis)))
            }
        }
    }
}

/// Whether a kind is a point attractor (the kinds a rest kernel belongs to).
fn discrete_kind_of(k: Kind) -> bool {
    matches!(
        k,
        Kind::Discrete | Kind::DiscreteSecondOrder | Kind::DiscreteLocalFrame
    )
}

/// The model must run at its own step `dt` and `τ` (for either integrator; the bounds are
/// Euler's): `dt ≤ 2τ/α_z` and `dt ≤ τ/β_z` for the transformation system (the second
/// bites for an underdamped `β_z > α_z/4`), `dt ≤ 2τ/α_x`, `dt ≤ 2τ/α_v`, `dt ≤ τ/β_v` for
/// the discrete canonical systems and `dt ≤ τ/γ` for the Hopf oscillator. Anything else
/// makes the model's own default rollout diverge to infinity.
fn check_stable(c: &Constants, dt: f64, tau: f64) -> Result<()> {
    if !(tau.is_finite() && tau > 0.0) {
        return Ok(()); // reported with its own message when the model is built
    }
    let rates = [
        ("alpha_z", Some(c.alpha_z), 2.0),
        ("beta_z", Some(c.beta_z), 1.0),
        ("alpha_x", c.alpha_x, 2.0),
        ("alpha_v", c.alpha_v, 2.0),
        ("beta_v", c.beta_v, 1.0),
        ("gamma", c.gamma, 1.0),
    ];
    for (name, rate, k) in rates {
        if let Some(r) = rate {
            if dt * r > k * tau {
                return Err(Error::Model(alloc::format!(
                    "constants.{name} = {} with dt = {} s and tau = {} s: the model cannot \
                     run at its own step (stable integration needs dt·{name} ≤ {k}·tau)",
                    crate::error::short(r),
                    crate::error::short(dt),
                    crate::error::short(tau)
                )));
            }
        }
    }
    Ok(())
}

/// Kernel count and widths a model can run with: at most [`crate::kernels::MAX_KERNELS`]
/// kernels, and widths small enough that every log-activation in the phase range stays
/// finite (Gaussian: `h (1 + |c|)²` for `x ∈ [0, 1]`; von Mises: `2h`) — an infinite one
/// would turn the normalized kernels into NaN.
fn check_kernel_range(k: &KernelSpec, gaussian: bool) -> Result<()> {
    let n = k.centers.len().max(k.widths.len());
    if n > crate::kernels::MAX_KERNELS {
        return Err(Error::Model(alloc::format!(
            "{n} kernels; at most {}",
            crate::kernels::MAX_KERNELS
        )));
    }
    for (c, h) in k.centers.iter().zip(&k.widths) {
        let reach = if gaussian {
            let r = 1.0 + libm::fabs(*c);
            h * r * r
        } else {
            2.0 * h
        };
        if !reach.is_finite() && c.is_finite() && h.is_finite() {
            return Err(Error::param(
                "kernel width",
                *h,
                "too large: its log-activation overflows in the phase range",
            ));
        }
    }
    Ok(())
}

macro_rules! each {
    ($m:expr, $d:ident => $e:expr) => {
        match $m {
            Model::Discrete($d) => $e,
            Model::Rhythmic($d) => $e,
            Model::SecondOrder($d) => $e,
            Model::Hopf($d) => $e,
            Model::Fourier($d) => $e,
            Model::LocalFrame(l) => {
                let $d = l.local();
                $e
            }
        }
    };
}

impl Model {
    /// Learns a model of `kind` from demonstrations: the one place that maps a model-file
    /// kind to its primitive type. Pose kinds are learned by [`PoseModel::learn`].
    pub fn learn(kind: Kind, demos: &[crate::Trajectory], o: &crate::LearnOptions) -> Result<Self> {
        Ok(match kind {
            Kind::Discrete => Model::Discrete(DiscreteDmp::learn(demos, o)?),
            Kind::Rhythmic => Model::Rhythmic(RhythmicDmp::learn(demos, o)?),
            Kind::DiscreteSecondOrder => Model::SecondOrder(SecondOrderDmp::learn(demos, o)?),
            Kind::RhythmicHopf => Model::Hopf(HopfDmp::learn(demos, o)?),
            Kind::DiscreteLocalFrame => Model::LocalFrame(LocalFrameDmp::learn(demos, o)?),
            Kind::RhythmicFourier => Model::Fourier(FourierDmp::learn(demos, o)?),
            Kind::Cartesian | Kind::CartesianRhythmic => {
                return Err(Error::Model(
                    "a Cartesian pose model is learned with PoseModel::learn".into(),
                ))
            }
        })
    }
    /// The learned start `y0` (of the local-frame movement for local-frame models).
    pub fn y0(&self) -> &[f64] {
        each!(self, d => d.y0())
    }
    /// The learned goal, or the anchor of rhythmic models (local-frame models: in the
    /// local frame).
    pub fn goal(&self) -> &[f64] {
        each!(self, d => d.goal())
    }
    /// Duration of a rollout when none is given, at `tau` (default: the learned τ): τ
    /// for discrete models, two periods for rhythmic ones.
    pub fn default_duration(&self, tau: Option<f64>) -> f64 {
        use crate::canonical::CanonicalSystem;
        each!(self, d => d.canonical().default_duration(tau.unwrap_or(d.tau())))
    }
}

impl PoseModel {
    /// Learns a pose model (`periodic`: the rhythmic kind) from demonstrations.
    pub fn learn(
        periodic: bool,
        demos: &[crate::Trajectory],
        o: &crate::LearnOptions,
    ) -> Result<Self> {
        Ok(if periodic {
            PoseModel::Rhythmic(RhythmicCartesianDmp::learn(demos, o)?)
        } else {
            PoseModel::Discrete(CartesianDmp::learn(demos, o)?)
        })
    }
}

impl Model {
    /// Number of kernels per DOF.
    pub fn n_basis(&self) -> usize {
        each!(self, d => d.n_basis())
    }
    /// Learned τ, s.
    pub fn tau(&self) -> f64 {
        each!(self, d => d.tau())
    }
    /// Integration step the model was learned with (its default rollout step), s.
    pub fn dt(&self) -> f64 {
        each!(self, d => d.dt())
    }
    /// Period `2πτ` of rhythmic models.
    pub fn period(&self) -> Option<f64> {
        (!self.is_discrete()).then(|| core::f64::consts::TAU * self.tau())
    }
    /// Whether the model is a point attractor.
    pub fn is_discrete(&self) -> bool {
        matches!(
            self,
            Model::Discrete(_) | Model::SecondOrder(_) | Model::LocalFrame(_)
        )
    }
    /// Short human-readable kind.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Model::Discrete(_) => "discrete",
            Model::Rhythmic(_) => "rhythmic",
            Model::SecondOrder(_) => "discrete (second-order canonical system)",
            Model::Hopf(_) => "rhythmic (Hopf oscillator)",
            Model::Fourier(_) => "rhythmic (2-D Fourier input)",
            Model::LocalFrame(_) => "discrete (local frame)",
        }
    }
    /// Rollout with coupling terms (see [`Dmp::rollout_with`]); local-frame models take no
    /// coupling terms. A rollout that overflows to a non-finite value is an error
    /// ([`Error::Overflow`]).
    pub fn rollout_with(
        &self,
        o: &crate::RolloutOptions,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
        before_step: impl FnMut(usize, &mut crate::State),
    ) -> Result<crate::Trajectory> {
        match self {
            Model::Discrete(d) => d.rollout_with(o, terms, before_step),
            Model::Rhythmic(d) => d.rollout_with(o, terms, before_step),
            Model::SecondOrder(d) => d.rollout_with(o, terms, before_step),
            Model::Hopf(d) => d.rollout_with(o, terms, before_step),
            Model::Fourier(d) => d.rollout_with(o, terms, before_step),
            Model::LocalFrame(l) => {
                if !terms.is_empty() {
                    return Err(Error::Model(
                        "coupling terms need a model in world coordinates, not a local frame"
                            .into(),
                    ));
                }
                l.rollout(o.start.as_deref(), o.goal.as_deref(), o)
            }
        }
    }

    /// The on-disk form.
    pub fn to_file(&self) -> ModelFile {
        match self {
            Model::Discrete(d) => d.into(),
            Model::Rhythmic(r) => r.into(),
            Model::SecondOrder(d) => d.into(),
            Model::Hopf(r) => r.into(),
            Model::LocalFrame(l) => l.into(),
            Model::Fourier(d) => d.into(),
        }
    }
    /// Kind of the model.
    pub fn kind(&self) -> Kind {
        match self {
            Model::Discrete(_) => Kind::Discrete,
            Model::Rhythmic(_) => Kind::Rhythmic,
            Model::SecondOrder(_) => Kind::DiscreteSecondOrder,
            Model::Hopf(_) => Kind::RhythmicHopf,
            Model::LocalFrame(_) => Kind::DiscreteLocalFrame,
            Model::Fourier(_) => Kind::RhythmicFourier,
        }
    }
    /// DOF names.
    pub fn names(&self) -> &[String] {
        each!(self, d => d.names())
    }
    /// Whether DOF `dof`'s forcing term is scaled by an amplitude (eqs. 2.6, 2.19) rather
    /// than by `g − y0` (eqs. 2.3, 2.18): every DOF of rhythmic and local-frame models, the
    /// DOFs of discrete models learned with amplitude scaling or given it automatically.
    pub fn amplitude_scaled(&self, dof: usize) -> bool {
        match self {
            Model::Discrete(d) => d.amplitude_scaled(dof),
            Model::SecondOrder(d) => d.amplitude_scaled(dof),
            Model::LocalFrame(_) | Model::Rhythmic(_) | Model::Hopf(_) | Model::Fourier(_) => true,
        }
    }
    /// Rollout of any kind (the batched [`Dmp::rollout`]); a rollout that overflows to a
    /// non-finite value is an error ([`Error::Overflow`]).
    pub fn rollout(&self, o: &crate::RolloutOptions) -> Result<crate::Trajectory> {
        match self {
            Model::Discrete(d) => d.rollout(o),
            Model::Rhythmic(d) => d.rollout(o),
            Model::SecondOrder(d) => d.rollout(o),
            Model::Hopf(d) => d.rollout(o),
            Model::Fourier(d) => d.rollout(o),
            Model::LocalFrame(l) => l.rollout(o.start.as_deref(), o.goal.as_deref(), o),
        }
    }
}

/// serde's message for `e` as one short line: it quotes keys and values from the file
/// (an unknown field name may hold newlines or be megabytes long), so control characters
/// are escaped and the quote is cut at 200 characters; the position is kept.
#[cfg(feature = "std")]
fn json_error(e: &serde_json::Error) -> String {
    let full = e.to_string();
    let at = alloc::format!(" at line {} column {}", e.line(), e.column());
    let (body, suffix) = match full.strip_suffix(at.as_str()) {
        Some(b) => (b, at.as_str()),
        None => (full.as_str(), ""),
    };
    let mut out = String::new();
    for (i, c) in body.chars().enumerate() {
        if i == 200 {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out.push_str(suffix);
    out
}

#[cfg(feature = "std")]
impl Model {
    /// Pretty JSON of the model file.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.to_file()).unwrap_or_default()
    }

    /// Parses and validates a model file. Errors name the JSON line/column or the field.
    pub fn from_json(text: &str) -> Result<Self> {
        ModelFile::parse(text)?.into_model()
    }
}

#[cfg(feature = "std")]
impl ModelFile {
    /// Parses a (non-pose) model file of a supported version, not yet validated.
    pub(crate) fn parse(text: &str) -> Result<Self> {
        let head = Header::read(text)?;
        if head.is_pose() {
            return Err(Error::Model(
                "the file holds a Cartesian pose model: load it with PoseModel::from_json".into(),
            ));
        }
        match head.version.as_ref().and_then(|v| v.as_u64()) {
            Some(v) if (1..=u64::from(VERSION)).contains(&v) => {}
            Some(v) => {
                return Err(Error::Model(alloc::format!(
                    "model file version {v} is not supported (this dmpkit reads versions 1 to \
                     {VERSION})"
                )))
            }
            None => return Err(Error::Model("missing or non-integer \"version\"".into())),
        }
        serde_json::from_str(text).map_err(|e| Error::Model(json_error(&e)))
    }
}

/// The fields of a model file read before the whole file.
#[cfg(feature = "std")]
#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<serde_json::Value>,
    kind: Option<serde_json::Value>,
    goal_velocity: Option<serde_json::Value>,
}

#[cfg(feature = "std")]
impl Header {
    /// The header of `text`, which must carry the `format` field.
    fn read(text: &str) -> Result<Self> {
        let head: Header = serde_json::from_str(text)
            .map_err(|e| Error::Model(alloc::format!("not a model file: {}", json_error(&e))))?;
        if head.format.as_deref() != Some(FORMAT) {
            return Err(Error::Model(alloc::format!(
                "no \"format\": \"{FORMAT}\" field: not a dmpkit model file"
            )));
        }
        Ok(head)
    }

    fn is_pose(&self) -> bool {
        matches!(
            self.kind.as_ref().and_then(|k| k.as_str()),
            Some("cartesian" | "cartesian_rhythmic")
        )
    }
}

/// Whether `text` is a joint-space model file with a final velocity (the `goal_velocity`
/// field, [`crate::FinalVelocityDmp`]; read from its header only, `false` for anything
/// else, including a pose file, which [`PoseModel::from_json`] refuses with the field).
#[cfg(feature = "std")]
pub fn is_final_velocity_file(text: &str) -> bool {
    serde_json::from_str::<Header>(text).is_ok_and(|h| h.goal_velocity.is_some() && !h.is_pose())
}

/// Whether `text` is a model file of a Cartesian pose kind (read from its header only;
/// `false` for anything else, including text that is not a model file).
#[cfg(feature = "std")]
pub fn is_pose_file(text: &str) -> bool {
    serde_json::from_str::<Header>(text).is_ok_and(|h| h.is_pose())
}

#[cfg(feature = "std")]
impl PoseModel {
    /// Pretty JSON of the model file.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.to_file()).unwrap_or_default()
    }

    /// Parses and validates a pose model file (version 3, kind `cartesian` or
    /// `cartesian_rhythmic`). Errors name the JSON line/column or the field.
    pub fn from_json(text: &str) -> Result<Self> {
        let head = Header::read(text)?;
        if !head.is_pose() {
            return Err(Error::Model(
                "not a Cartesian pose model (kind cartesian or cartesian_rhythmic): load it \
                 with Model::from_json"
                    .into(),
            ));
        }
        match head.version.as_ref().and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(POSE_VERSION) => {}
            Some(v) => {
                return Err(Error::Model(alloc::format!(
                    "pose model file version {v} is not supported (pose models are version \
                     {POSE_VERSION})"
                )))
            }
            None => return Err(Error::Model("missing or non-integer \"version\"".into())),
        }
        let file: ModelFile =
            serde_json::from_str(text).map_err(|e| Error::Model(json_error(&e)))?;
        file.into_pose_model()
    }
}
