//! [`Primitive`]: the one type any model file loads into, a joint-space [`Model`] or a
//! Cartesian [`PoseModel`] (docs/MODEL.md §1, "One notion of a primitive").

use alloc::string::String;
use alloc::vec::Vec;

use crate::error::Result;
use crate::model::{Kind, Model, ModelFile, PoseModel};

/// A learned movement primitive of any kind: the six joint-space kinds of [`Model`]
/// (eqs. 2.1–2.7, 2.16–2.22, section 3.4) or the two pose kinds of [`PoseModel`]
/// (docs/MODEL.md §14). Every method delegates to the arm's own method.
///
/// An enum, not a trait: the set of kinds is closed and serializable (a file names its
/// kind), and a trait object could not be deserialized from a model file.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    /// A joint-space DMP: one value per DOF.
    Joint(Model),
    /// A Cartesian pose DMP: position and unit-quaternion orientation on one phase.
    Pose(PoseModel),
}

impl From<Model> for Primitive {
    fn from(m: Model) -> Self {
        Primitive::Joint(m)
    }
}

impl From<PoseModel> for Primitive {
    fn from(m: PoseModel) -> Self {
        Primitive::Pose(m)
    }
}

impl Primitive {
    /// Learns a primitive of `kind` from demonstrations: [`Model::learn`] for the
    /// joint-space kinds, [`PoseModel::learn`] for [`Kind::Cartesian`] and
    /// [`Kind::CartesianRhythmic`] (demonstrations with the columns `p0, p1, p2, qw, qx,
    /// qy, qz`).
    pub fn learn(kind: Kind, demos: &[crate::Trajectory], o: &crate::LearnOptions) -> Result<Self> {
        match kind {
            Kind::Cartesian => PoseModel::learn(false, demos, o).map(Primitive::Pose),
            Kind::CartesianRhythmic => PoseModel::learn(true, demos, o).map(Primitive::Pose),
            k => Model::learn(k, demos, o).map(Primitive::Joint),
        }
    }
    /// Whether this is a Cartesian pose primitive.
    pub fn is_pose(&self) -> bool {
        matches!(self, Primitive::Pose(_))
    }
    /// The joint-space model, if it is one.
    pub fn as_joint(&self) -> Option<&Model> {
        match self {
            Primitive::Joint(m) => Some(m),
            Primitive::Pose(_) => None,
        }
    }
    /// The pose model, if it is one.
    pub fn as_pose(&self) -> Option<&PoseModel> {
        match self {
            Primitive::Pose(m) => Some(m),
            Primitive::Joint(_) => None,
        }
    }
    /// The on-disk form (version 2 for joint-space kinds, 3 for pose kinds).
    pub fn to_file(&self) -> ModelFile {
        match self {
            Primitive::Joint(m) => m.to_file(),
            Primitive::Pose(m) => m.to_file(),
        }
    }
    /// Kind of the model file.
    pub fn kind(&self) -> Kind {
        match self {
            Primitive::Joint(m) => m.kind(),
            Primitive::Pose(m) => m.kind(),
        }
    }
    /// Short human-readable kind.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Primitive::Joint(m) => m.kind_name(),
            Primitive::Pose(m) => m.kind_name(),
        }
    }
    /// Learned τ, s.
    pub fn tau(&self) -> f64 {
        match self {
            Primitive::Joint(m) => m.tau(),
            Primitive::Pose(m) => m.tau(),
        }
    }
    /// Integration step the model was learned with (its default rollout step), s.
    pub fn dt(&self) -> f64 {
        match self {
            Primitive::Joint(m) => m.dt(),
            Primitive::Pose(m) => m.dt(),
        }
    }
    /// Kernels per DOF.
    pub fn n_basis(&self) -> usize {
        match self {
            Primitive::Joint(m) => m.n_basis(),
            Primitive::Pose(m) => m.n_basis(),
        }
    }
    /// Period `2πτ` of a rhythmic primitive (eq. 2.5).
    pub fn period(&self) -> Option<f64> {
        match self {
            Primitive::Joint(m) => m.period(),
            Primitive::Pose(m) => m.period(),
        }
    }
    /// Duration of a rollout when none is given, at `tau` (default: the learned τ): τ for
    /// point attractors, two periods for limit cycles.
    pub fn default_duration(&self, tau: Option<f64>) -> f64 {
        match self {
            Primitive::Joint(m) => m.default_duration(tau),
            Primitive::Pose(m) => m.default_duration(tau),
        }
    }
    /// The position columns of a rollout: the DOF names of a joint-space model (its
    /// rollout adds `<name>_d`, `<name>_dd`); all columns of a pose rollout
    /// ([`PoseModel::columns`]: position, `qw … qz`, linear velocity and
    /// acceleration, `wx … wz`, `wx_d … wz_d`).
    pub fn names(&self) -> Vec<String> {
        match self {
            Primitive::Joint(m) => m.names().to_vec(),
            Primitive::Pose(m) => m.columns(),
        }
    }
}

#[cfg(feature = "std")]
impl Primitive {
    /// Pretty JSON of the model file.
    pub fn to_json(&self) -> String {
        match self {
            Primitive::Joint(m) => m.to_json(),
            Primitive::Pose(m) => m.to_json(),
        }
    }
    /// Parses and validates a model file of any kind: the file's `kind` chooses
    /// [`PoseModel::from_json`] or [`Model::from_json`]; text that is not a model file
    /// gets the joint-space loader's message. Errors name the JSON line/column or the
    /// field.
    pub fn from_json(text: &str) -> Result<Self> {
        if crate::model::is_pose_file(text) {
            PoseModel::from_json(text).map(Primitive::Pose)
        } else {
            Model::from_json(text).map(Primitive::Joint)
        }
    }
}
