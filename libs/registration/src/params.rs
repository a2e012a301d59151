//! Registration parameters, mirroring Greedy's options (GREEDY_NOTES §1.2–1.6), with the
//! paper's settings as `Default` (DESIGN §1) and Greedy's own defaults as `greedy()`.

use nalgebra::Matrix4;
use serde::{Deserialize, Serialize};

use crate::{Metric, RegistrationError};

/// Degrees of freedom of the affine registration (`-dof`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dof {
    /// General affine (12).
    Affine12,
    /// Rotation, translation and uniform scale (7).
    Similarity7,
    /// Rotation and translation (6).
    Rigid6,
}

/// Initial affine transform (`-ia-identity`, `-ia-image-centers`, `-ia file`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AffineInit {
    /// The identity in RAS (trusts the image headers).
    Identity,
    /// Identity matrix with the translation `centre(moving) − centre(fixed)` (Greedy's
    /// centre: the world position of continuous voxel index `size/2`).
    ImageCenters,
    /// A given RAS matrix (fixed RAS point → moving RAS point), rows of the 4x4.
    Matrix([[f64; 4]; 4]),
}

impl AffineInit {
    /// The `Matrix` variant of a nalgebra matrix.
    pub fn from_matrix(m: &Matrix4<f64>) -> AffineInit {
        AffineInit::Matrix(std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])))
    }
}

/// Affine registration settings (`greedy -a`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AffineParams {
    pub dof: Dof,
    pub init: AffineInit,
    /// Per level, coarsest first: the cap on metric + gradient evaluations (`-n`).
    pub iterations: Vec<usize>,
    pub metric: Metric,
    /// L-BFGS history length (`-lbfgs-memory`, vnl default 5).
    pub lbfgs_memory: usize,
    /// Stop when the gradient norm (scaled parameters) falls below this (`-lbfgs-gtol`).
    pub gradient_tolerance: f64,
    /// Stop when an iteration lowers the cost by less than this, relative (`-lbfgs-ftol`).
    pub cost_tolerance: f64,
    /// NCC: Greedy's `-noise` (sd of its image noise, relative to the 1–99 % intensity
    /// range), taken as its expected effect on the window variances, so that near-flat
    /// windows are damped as in Greedy but without randomness; 0 turns it off.
    pub ncc_noise: f64,
}

impl Default for AffineParams {
    /// The paper's settings: 12 DOF, image centres, `-n 100x50x10`, NCC 2x2x2.
    fn default() -> Self {
        AffineParams {
            dof: Dof::Affine12,
            init: AffineInit::ImageCenters,
            iterations: vec![100, 50, 10],
            metric: Metric::Ncc { radius: [2; 3] },
            lbfgs_memory: 5,
            gradient_tolerance: 1e-5,
            cost_tolerance: 2.220446e-9,
            ncc_noise: GREEDY_NCC_NOISE,
        }
    }
}

impl AffineParams {
    /// Settings for binary images: SSD instead of NCC (DESIGN §1).
    pub fn for_binary() -> Self {
        AffineParams { metric: Metric::Ssd, ..Self::default() }
    }

    /// Checks every field; the error names the parameter.
    pub fn validate(&self) -> Result<(), RegistrationError> {
        check_iterations(&self.iterations)?;
        check_metric(&self.metric)?;
        if self.lbfgs_memory == 0 || self.lbfgs_memory > 100 {
            return Err(param("lbfgs_memory", format!("{} is not in 1..=100", self.lbfgs_memory)));
        }
        for (name, v) in [("gradient_tolerance", self.gradient_tolerance), ("cost_tolerance", self.cost_tolerance)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(param(name, format!("{v} is not a finite number ≥ 0")));
            }
        }
        check_noise(self.ncc_noise)?;
        if let AffineInit::Matrix(m) = &self.init {
            if m.iter().flatten().any(|v| !v.is_finite()) || m[3] != [0.0, 0.0, 0.0, 1.0] {
                return Err(param("init", "the matrix must be finite with last row 0 0 0 1".into()));
            }
        }
        Ok(())
    }
}

/// A Gaussian width for the deformable smoothing (`-s 1.732vox 0.707vox` or `… mm`).
/// Either way it is given at full resolution and scales with the pyramid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SmoothingSigma {
    Voxels(f64),
    Mm(f64),
}

impl SmoothingSigma {
    fn value(&self) -> f64 {
        match self {
            SmoothingSigma::Voxels(v) | SmoothingSigma::Mm(v) => *v,
        }
    }

    /// σ in voxels of a pyramid level, per axis, given the full-resolution spacing.
    pub(crate) fn level_voxels(&self, full_spacing: [f64; 3]) -> [f64; 3] {
        match self {
            SmoothingSigma::Voxels(v) => [*v; 3],
            SmoothingSigma::Mm(mm) => full_spacing.map(|s| mm / s),
        }
    }
}

/// The deformable update scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeformableMode {
    /// Greedy's default: compositive update of a displacement field.
    Greedy,
    /// Stationary velocity field, additive update of the root (`-sv`).
    Svf,
    /// Stationary velocity field with the Lie bracket term (`-svlb`).
    SvfLieBracket,
}

/// Early stop of a level (off by default, so results compare with Greedy): the level
/// ends when the cost improved by less than `tolerance` × |cost| over the last `window`
/// iterations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Convergence {
    pub window: usize,
    pub tolerance: f64,
}

/// Deformable registration settings (`greedy` without `-a`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeformableParams {
    /// Iterations per level, coarsest first (`-n`).
    pub iterations: Vec<usize>,
    pub metric: Metric,
    /// Smoothing of the update (`-s` first value).
    pub sigma_update: SmoothingSigma,
    /// Smoothing of the field (`-s` second value).
    pub sigma_field: SmoothingSigma,
    /// Largest update vector in voxels of the level (`-e`), one value or one per level.
    pub epsilon: Vec<f64>,
    pub mode: DeformableMode,
    /// Scaling-and-squaring steps (`-exp`).
    pub exp_steps: u32,
    pub convergence: Option<Convergence>,
    /// NCC: Greedy's `-noise` as its expected effect (see [`AffineParams::ncc_noise`]).
    pub ncc_noise: f64,
}

impl Default for DeformableParams {
    /// The paper's settings: `-n 100x50x10`, NCC 2x2x2, `-s 1.732vox 0.707vox`, `-e 1`, `-svlb`, `-exp 6`.
    fn default() -> Self {
        DeformableParams {
            iterations: vec![100, 50, 10],
            metric: Metric::Ncc { radius: [2; 3] },
            sigma_update: SmoothingSigma::Voxels(3f64.sqrt()),
            sigma_field: SmoothingSigma::Voxels(0.5f64.sqrt()),
            epsilon: vec![1.0],
            mode: DeformableMode::SvfLieBracket,
            exp_steps: 6,
            convergence: None,
            ncc_noise: GREEDY_NCC_NOISE,
        }
    }
}

impl DeformableParams {
    /// Greedy's own defaults: `-n 100x100 -m SSD`, greedy mode.
    pub fn greedy() -> Self {
        DeformableParams {
            iterations: vec![100, 100],
            metric: Metric::Ssd,
            mode: DeformableMode::Greedy,
            ..Self::default()
        }
    }

    /// The paper's settings for binary images: SSD instead of NCC.
    pub fn for_binary() -> Self {
        DeformableParams { metric: Metric::Ssd, ..Self::default() }
    }

    /// ε of a level (one value for all, or one per level).
    pub(crate) fn epsilon_at(&self, level: usize) -> f64 {
        if self.epsilon.len() == 1 {
            self.epsilon[0]
        } else {
            self.epsilon[level]
        }
    }

    /// Checks every field; the error names the parameter.
    pub fn validate(&self) -> Result<(), RegistrationError> {
        check_iterations(&self.iterations)?;
        check_metric(&self.metric)?;
        for (name, s) in [("sigma_update", self.sigma_update), ("sigma_field", self.sigma_field)] {
            if !(s.value().is_finite() && s.value() >= 0.0) {
                return Err(param(name, format!("{} is not a finite number ≥ 0", s.value())));
            }
        }
        if self.epsilon.len() != 1 && self.epsilon.len() != self.iterations.len() {
            return Err(param(
                "epsilon",
                format!("{} values for {} levels (give 1 or one per level)", self.epsilon.len(), self.iterations.len()),
            ));
        }
        if let Some(e) = self.epsilon.iter().find(|e| !(e.is_finite() && **e > 0.0)) {
            return Err(param("epsilon", format!("{e} is not a finite number > 0 (voxels)")));
        }
        check_noise(self.ncc_noise)?;
        if self.exp_steps > 20 {
            return Err(param("exp_steps", format!("{} is more than 20", self.exp_steps)));
        }
        if let Some(c) = &self.convergence {
            if c.window == 0 {
                return Err(param("convergence.window", "must be at least 1 iteration".into()));
            }
            if !(c.tolerance.is_finite() && c.tolerance > 0.0) {
                return Err(param("convergence.tolerance", format!("{} is not a finite number > 0", c.tolerance)));
            }
        }
        Ok(())
    }
}

fn param(name: &'static str, message: String) -> RegistrationError {
    RegistrationError::Parameter { name, message }
}

fn check_iterations(iterations: &[usize]) -> Result<(), RegistrationError> {
    if iterations.is_empty() || iterations.len() > 12 {
        return Err(param("iterations", format!("{} levels; expected 1 to 12 (e.g. 100x50x10)", iterations.len())));
    }
    Ok(())
}

/// Greedy's default `-noise` (the default `ncc_noise`).
pub const GREEDY_NCC_NOISE: f64 = 0.001;

fn check_noise(noise: f64) -> Result<(), RegistrationError> {
    if !(noise.is_finite() && (0.0..=1.0).contains(&noise)) {
        return Err(param("ncc_noise", format!("{noise} is not in 0..=1 (a fraction of the intensity range)")));
    }
    Ok(())
}

fn check_metric(metric: &Metric) -> Result<(), RegistrationError> {
    if let Metric::Ncc { radius } = metric {
        if radius.iter().all(|r| *r == 0) || radius.iter().any(|r| *r > 32) {
            return Err(param("metric.radius", format!("{radius:?}: expected 0..=32 per axis, not all 0")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_round_trip_through_json() {
        let d = DeformableParams::default();
        assert_eq!(d.iterations, vec![100, 50, 10]);
        assert_eq!(d.mode, DeformableMode::SvfLieBracket);
        assert_eq!(d.metric, Metric::Ncc { radius: [2; 3] });
        assert_eq!(DeformableParams::for_binary().metric, Metric::Ssd);
        let a = AffineParams::default();
        assert_eq!(a.init, AffineInit::ImageCenters);
        let json = serde_json::to_string(&d).unwrap();
        let back: DeformableParams = serde_json::from_str(&json).unwrap();
        assert_eq!(back, d);
        let partial: AffineParams = serde_json::from_str(r#"{"dof":"rigid6","iterations":[10]}"#).unwrap();
        assert_eq!(partial.dof, Dof::Rigid6);
        assert_eq!(partial.metric, a.metric);
        assert!(serde_json::from_str::<AffineParams>(r#"{"doff":"rigid6"}"#).is_err());
    }

    #[test]
    fn bad_values_name_the_parameter() {
        let name = |r: Result<(), RegistrationError>| match r {
            Err(RegistrationError::Parameter { name, .. }) => name,
            other => panic!("expected a parameter error, got {other:?}"),
        };
        let d = DeformableParams { epsilon: vec![1.0, 0.5], ..Default::default() };
        assert_eq!(name(d.validate()), "epsilon");
        let d = DeformableParams { epsilon: vec![-1.0], ..Default::default() };
        assert_eq!(name(d.validate()), "epsilon");
        let d = DeformableParams { iterations: vec![], ..Default::default() };
        assert_eq!(name(d.validate()), "iterations");
        let d = DeformableParams { sigma_field: SmoothingSigma::Mm(f64::NAN), ..Default::default() };
        assert_eq!(name(d.validate()), "sigma_field");
        let d = DeformableParams { metric: Metric::Ncc { radius: [0; 3] }, ..Default::default() };
        assert_eq!(name(d.validate()), "metric.radius");
        let d =
            DeformableParams { convergence: Some(Convergence { window: 0, tolerance: 1e-3 }), ..Default::default() };
        assert_eq!(name(d.validate()), "convergence.window");
        let a = AffineParams { lbfgs_memory: 0, ..Default::default() };
        assert_eq!(name(a.validate()), "lbfgs_memory");
        let a = AffineParams { init: AffineInit::Matrix([[1.0; 4]; 4]), ..Default::default() };
        assert_eq!(name(a.validate()), "init");
        let a = AffineParams { ncc_noise: -0.1, ..Default::default() };
        assert_eq!(name(a.validate()), "ncc_noise");
        let d = DeformableParams { ncc_noise: f64::NAN, ..Default::default() };
        assert_eq!(name(d.validate()), "ncc_noise");
        assert!(DeformableParams::default().validate().is_ok());
        assert!(AffineParams::default().validate().is_ok());
    }
}
