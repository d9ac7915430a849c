//! Model files: versioned JSON holding everything needed to run a learned DMP
//! (kind, constants, kernels, weights, `y0`, `g`, `τ`, DOF names). Loading validates
//! every field and says what is wrong.

use alloc::string::String;
use alloc::vec::Vec;
use serde::{Deserialize, Serialize};

use crate::canonical::{ExponentialDecay, PhaseOscillator};
use crate::dmp::{DiscreteDmp, Dmp, ForcingScale, RhythmicDmp};
use crate::error::{positive, Error, Result};
use crate::integrate::Integrator;
use crate::kernels::{Basis, GaussianBasis, KernelSpec, VonMisesBasis};
use crate::transformation::Transformation;

/// Value of the `format` field.
pub const FORMAT: &str = "dmpkit-model";
/// Version written and read by this release.
pub const VERSION: u32 = 1;

/// Which system a model file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Point attractor, eqs. 2.1–2.4.
    Discrete,
    /// Limit cycle, eqs. 2.1, 2.5–2.7.
    Rhythmic,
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
}

/// The on-disk form of a model (version 1).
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
    /// Default amplitude per DOF (`Amplitude` scaling; absent: ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<Vec<f64>>,
    /// `|g_fit − y0_fit| + ε` per DOF (`NormalizedGoalOffset` scaling).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_norm: Option<Vec<f64>>,
}

/// A learned model of either kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Model {
    /// Discrete DMP.
    Discrete(DiscreteDmp),
    /// Rhythmic DMP.
    Rhythmic(RhythmicDmp),
}

fn to_file<C, B: Basis>(dmp: &Dmp<C, B>, kind: Kind, alpha_x: Option<f64>) -> ModelFile {
    ModelFile {
        format: FORMAT.into(),
        version: VERSION,
        kind,
        dofs: dmp.names.clone(),
        constants: Constants {
            alpha_z: dmp.transformation.alpha_z,
            beta_z: dmp.transformation.beta_z,
            alpha_x,
        },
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
            .map(|c| c.to_vec())
            .collect(),
        scaling: Some(dmp.scale),
        amplitude: (dmp.scale == ForcingScale::Amplitude).then(|| dmp.amplitude.clone()),
        offset_norm: (dmp.scale == ForcingScale::NormalizedGoalOffset)
            .then(|| dmp.offset_norm.clone()),
    }
}

impl From<&DiscreteDmp> for ModelFile {
    fn from(d: &DiscreteDmp) -> Self {
        to_file(d, Kind::Discrete, Some(d.canonical.alpha_x))
    }
}
impl From<&RhythmicDmp> for ModelFile {
    fn from(d: &RhythmicDmp) -> Self {
        to_file(d, Kind::Rhythmic, None)
    }
}

impl ModelFile {
    /// Checks the header, then builds and validates the model.
    pub fn into_model(self) -> Result<Model> {
        if self.format != FORMAT {
            return Err(Error::Model(alloc::format!(
                "format is '{}', expected '{FORMAT}'",
                self.format
            )));
        }
        if self.version != VERSION {
            return Err(Error::Model(alloc::format!(
                "model file version {} is not supported (this dmpkit reads version {VERSION})",
                self.version
            )));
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
        let offset_norm = per_dof("offset_norm", self.offset_norm)?;
        if let Some(v) = &offset_norm {
            for &x in v {
                positive("offset_norm", x)?;
            }
        }
        let scaling = self.scaling;
        macro_rules! finish {
            ($dmp:expr) => {{
                let mut m = $dmp;
                m.names = self.dofs;
                m.integrator = self.integrator;
                m.dt = dt;
                if let Some(a) = amplitude {
                    m.amplitude = a;
                }
                if let Some(o) = offset_norm {
                    m.offset_norm = o;
                }
                m
            }};
        }
        match self.kind {
            Kind::Discrete => {
                let ax = self.constants.alpha_x.ok_or_else(|| {
                    Error::Model("discrete model without constants.alpha_x".into())
                })?;
                let canonical = ExponentialDecay {
                    alpha_x: positive("alpha_x", ax)?,
                };
                let basis = GaussianBasis::try_from(self.kernels)?;
                if scaling == Some(ForcingScale::NormalizedGoalOffset) && offset_norm.is_none() {
                    return Err(Error::Model(
                        "normalized_goal_offset scaling needs offset_norm".into(),
                    ));
                }
                let dmp = Dmp::from_parts(
                    canonical,
                    basis,
                    tr,
                    scaling.unwrap_or(ForcingScale::GoalOffset),
                    self.weights,
                    self.y0,
                    self.goal,
                    self.tau,
                )?;
                Ok(Model::Discrete(finish!(dmp)))
            }
            Kind::Rhythmic => {
                if self.constants.alpha_x.is_some() {
                    return Err(Error::Model("rhythmic model with constants.alpha_x".into()));
                }
                if !matches!(scaling, None | Some(ForcingScale::Amplitude)) {
                    return Err(Error::Model(
                        "a rhythmic model must use amplitude scaling".into(),
                    ));
                }
                let basis = VonMisesBasis::try_from(self.kernels)?;
                let dmp = Dmp::from_parts(
                    PhaseOscillator,
                    basis,
                    tr,
                    ForcingScale::Amplitude,
                    self.weights,
                    self.y0,
                    self.goal,
                    self.tau,
                )?;
                Ok(Model::Rhythmic(finish!(dmp)))
            }
        }
    }
}

impl Model {
    /// The on-disk form.
    pub fn to_file(&self) -> ModelFile {
        match self {
            Model::Discrete(d) => d.into(),
            Model::Rhythmic(r) => r.into(),
        }
    }
    /// Kind of the model.
    pub fn kind(&self) -> Kind {
        match self {
            Model::Discrete(_) => Kind::Discrete,
            Model::Rhythmic(_) => Kind::Rhythmic,
        }
    }
    /// DOF names.
    pub fn names(&self) -> &[String] {
        match self {
            Model::Discrete(d) => d.names(),
            Model::Rhythmic(r) => r.names(),
        }
    }
    /// Rollout of either kind.
    pub fn rollout(&self, o: &crate::RolloutOptions) -> Result<crate::Trajectory> {
        match self {
            Model::Discrete(d) => d.rollout(o),
            Model::Rhythmic(r) => r.rollout(o),
        }
    }
}

#[cfg(feature = "std")]
impl Model {
    /// Pretty JSON of the model file.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.to_file()).unwrap_or_default()
    }

    /// Parses and validates a model file. Errors name the JSON line/column or the field.
    pub fn from_json(text: &str) -> Result<Self> {
        #[derive(Deserialize)]
        struct Header {
            format: Option<String>,
            version: Option<serde_json::Value>,
        }
        let head: Header = serde_json::from_str(text)
            .map_err(|e| Error::Model(alloc::format!("not a model file: {e}")))?;
        if head.format.as_deref() != Some(FORMAT) {
            return Err(Error::Model(alloc::format!(
                "no \"format\": \"{FORMAT}\" field: not a dmpkit model file"
            )));
        }
        match head.version.as_ref().and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(VERSION) => {}
            Some(v) => {
                return Err(Error::Model(alloc::format!(
                    "model file version {v} is not supported (this dmpkit reads version {VERSION})"
                )))
            }
            None => return Err(Error::Model("missing or non-integer \"version\"".into())),
        }
        let file: ModelFile =
            serde_json::from_str(text).map_err(|e| Error::Model(alloc::format!("{e}")))?;
        file.into_model()
    }
}
