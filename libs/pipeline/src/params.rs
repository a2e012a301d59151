//! Every parameter of a pipeline run in one serde struct, with the paper's settings as
//! `Default` (DESIGN §1). Its canonical JSON is hashed into the report's `parameters_hash`,
//! so two reports with the same hash were made with the same settings.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use vt_registration::{AffineParams, DeformableParams, Dof};

use crate::PipelineError;

/// One registration: an affine stage, then a deformable stage initialised by it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegistrationSettings {
    pub affine: AffineParams,
    pub deformable: DeformableParams,
}

impl Default for RegistrationSettings {
    /// Grayscale images: NCC 2x2x2, image centres, 100x50x10, SV with Lie bracket.
    fn default() -> Self {
        RegistrationSettings { affine: AffineParams::default(), deformable: DeformableParams::default() }
    }
}

impl RegistrationSettings {
    /// Binary images (the FE frames): SSD, and a rigid (not the paper's affine) first stage.
    ///
    /// Why rigid: the binary frames hold only the leaflets, and between the open and the
    /// half-closed frame they move inward all round the valve. The affine that best fits
    /// that is a radial shrink, which the prior then applies to the whole volume: on the
    /// small adult TAV CT phantom φ1's affine scaled by 2.3 × 1.9 × 2.1, the synthetic image's
    /// root was distorted beyond recognition, φ3 collapsed (z scale 0.07) and the tracking was
    /// rejected. A rigid stage can only follow what the frames share (the annulus moving with
    /// the root); the leaflets' closing is left to the deformable stage, which is local.
    /// Greedy, as the paper ran it, hardly moves on such pairs anyway: its affine stops after
    /// one L-BFGS iteration per level (the SSD gradient of two masks is below vnl's
    /// tolerance; README, registration benchmark), so the paper's prior was in effect
    /// deformable only.
    /// Small cohort (12 phantoms): 10/12 tracked, 0.90 → 0.55 mm (38 %), one case 9.5× worse
    /// with affine; 12/12 tracked, 0.91 → 0.25 mm (72 %), every case better with rigid (both
    /// before NCC modelled Greedy's noise; with it 12/12, 0.87 → 0.31 mm, README).
    pub fn for_binary() -> Self {
        let affine = AffineParams { dof: Dof::Rigid6, ..AffineParams::for_binary() };
        RegistrationSettings { affine, deformable: DeformableParams::for_binary() }
    }

    /// The same iteration counts per level in both stages (e.g. `[30, 15]` for quick runs).
    pub fn with_iterations(mut self, iterations: &[usize]) -> Self {
        self.affine.iterations = iterations.to_vec();
        self.deformable.iterations = iterations.to_vec();
        self
    }
}

/// Medial surface extraction and meshing (DESIGN §1 step 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MedialSettings {
    /// Target edge length (mm); the paper meshes at 0.4 mm.
    pub edge_mm: f64,
    /// Thin-plate weight of the radius fit.
    pub smoothing: f64,
    /// Split/collapse/flip/relax rounds of the remesher.
    pub remesh_iterations: usize,
}

impl Default for MedialSettings {
    fn default() -> Self {
        let m = vt_medial::MedialParams::default();
        MedialSettings { edge_mm: m.edge_mm, smoothing: m.smoothing, remesh_iterations: m.remesh_iterations }
    }
}

impl MedialSettings {
    pub fn to_medial_params(&self) -> vt_medial::MedialParams {
        vt_medial::MedialParams {
            edge_mm: self.edge_mm,
            smoothing: self.smoothing,
            remesh_iterations: self.remesh_iterations,
            ..vt_medial::MedialParams::default()
        }
    }
}

/// The FE closure (DESIGN §1 step 4): implicit dynamics, generalised-α.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeSettings {
    /// Pressure and annulus motion are ramped in linearly over this time (s).
    pub ramp_s: f64,
    /// Simulated time (s); the valve settles after the ramp.
    pub end_s: f64,
    pub initial_step_s: f64,
    pub max_step_s: f64,
    /// Spectral radius at infinite frequency: 0 damps the ringing of the impact at coaptation.
    pub rho_inf: f64,
    /// Newton iterations per step before a cut-back.
    pub max_iterations: usize,
    /// Successive cut-backs before the run is declared divergent.
    pub max_retries: usize,
    /// Leaflet–leaflet contact (the paper's model has it).
    pub contact: bool,
    /// Overrides the case's (or the group's) pressure, mmHg.
    pub pressure_mmhg: Option<f64>,
    /// Overrides the case's (or the group's) thickness, mm.
    pub thickness_mm: Option<f64>,
    /// Jacobi smoothing steps of the annulus targets along the hinge (0: the registration's
    /// targets as they are; see `smooth_along_annulus`).
    pub annulus_smoothing_iterations: usize,
    /// Frames kept for the FE prior, evenly spaced in time from the open state (frame 0)
    /// to the end (paper: 3 — initial, middle, final).
    pub frames: usize,
}

impl Default for FeSettings {
    fn default() -> Self {
        FeSettings {
            ramp_s: 0.05,
            end_s: 0.1,
            initial_step_s: 1e-3,
            max_step_s: 5e-3,
            rho_inf: 0.0,
            max_iterations: 25,
            max_retries: 8,
            contact: true,
            pressure_mmhg: None,
            thickness_mm: None,
            annulus_smoothing_iterations: 20,
            frames: 3,
        }
    }
}

/// How the FE closure becomes a dense map from the synthetic closed state to the open state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FePrior {
    /// The paper: binary FE frames registered pairwise (φ1, φ2, … with SSD), composed.
    Registration,
    /// The FE mesh displacement extended smoothly into the volume: Gaussian-weighted
    /// average of the vertex displacements (width `sigma_mm`), fading to zero far from the
    /// leaflets.
    Extension { sigma_mm: f64 },
}

/// Every setting of a run (DESIGN §1 defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipelineParams {
    /// Step 1: open (moving) → closed (fixed), grayscale.
    pub direct: RegistrationSettings,
    pub medial: MedialSettings,
    pub fe: FeSettings,
    pub prior: FePrior,
    /// Step 6: φ1, φ2 between consecutive binary FE frames (SSD).
    pub binary: RegistrationSettings,
    /// Step 8: φ3, synthetic closed → real closed (NCC).
    pub synthetic: RegistrationSettings,
    /// Label interpolation smoothing (voxels) for propagated segmentations.
    pub label_sigma_vox: f64,
    /// Smoothing length (mm) of the φ3 correction (tracked − FE last frame) over the mesh
    /// before strain is measured; 0 keeps the paper's tracked mesh as it is (see
    /// `smooth_displacement`, which turns the length into (L / mean edge)² Jacobi steps, so the
    /// result does not depend on the mesh resolution). Default 4.5 mm: on the small TAV TEE
    /// phantom (1.5 mm edges) the mean areal error against the truth falls from +19 to +5
    /// points and the effective from +16 to −3 points, while the tracked surface stays as
    /// close to the true one (0.83 → 0.84 mm).
    pub tracked_smoothing_mm: f64,
}

impl Default for PipelineParams {
    fn default() -> Self {
        PipelineParams {
            direct: RegistrationSettings::default(),
            medial: MedialSettings::default(),
            fe: FeSettings::default(),
            prior: FePrior::Registration,
            binary: RegistrationSettings::for_binary(),
            synthetic: RegistrationSettings::default(),
            label_sigma_vox: 0.2,
            tracked_smoothing_mm: 4.5,
        }
    }
}

impl PipelineParams {
    /// The canonical JSON: struct fields in declaration order, no whitespace.
    pub fn canonical_json(&self) -> Result<String, PipelineError> {
        serde_json::to_string(self).map_err(|e| PipelineError::Parameter { name: "params", message: e.to_string() })
    }

    /// SHA-256 (lower-case hex) of [`PipelineParams::canonical_json`].
    pub fn hash(&self) -> Result<String, PipelineError> {
        let digest = Sha256::digest(self.canonical_json()?.as_bytes());
        Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
    }

    /// Checks the settings the libraries do not check themselves; names the parameter.
    pub fn validate(&self) -> Result<(), PipelineError> {
        let fe = &self.fe;
        let bad = |name: &'static str, message: String| Err(PipelineError::Parameter { name, message });
        if !(fe.ramp_s > 0.0 && fe.end_s >= fe.ramp_s && fe.end_s.is_finite()) {
            return bad("fe.ramp_s", format!("{} s and end_s {} s: expected 0 < ramp_s ≤ end_s", fe.ramp_s, fe.end_s));
        }
        if !(fe.initial_step_s > 0.0 && fe.max_step_s >= fe.initial_step_s) {
            return bad(
                "fe.initial_step_s",
                format!("{} s with max_step_s {} s: expected 0 < initial ≤ max", fe.initial_step_s, fe.max_step_s),
            );
        }
        if !(0.0..=1.0).contains(&fe.rho_inf) {
            return bad("fe.rho_inf", format!("{}: expected a value in [0, 1]", fe.rho_inf));
        }
        if fe.max_iterations == 0 {
            return bad("fe.max_iterations", "0: expected at least 1".into());
        }
        if fe.frames < 2 || fe.frames > 20 {
            return bad("fe.frames", format!("{}: expected 2 to 20 frames (paper: 3)", fe.frames));
        }
        for (name, v) in [("fe.pressure_mmhg", fe.pressure_mmhg), ("fe.thickness_mm", fe.thickness_mm)] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return bad(name, format!("{v}: expected a finite positive value"));
                }
            }
        }
        if let FePrior::Extension { sigma_mm } = self.prior {
            if !(sigma_mm.is_finite() && sigma_mm > 0.0) {
                return bad("prior.sigma_mm", format!("{sigma_mm}: expected a finite positive width (mm)"));
            }
        }
        if !(self.tracked_smoothing_mm.is_finite() && self.tracked_smoothing_mm >= 0.0) {
            return bad(
                "tracked_smoothing_mm",
                format!("{}: expected a finite length ≥ 0 (mm)", self.tracked_smoothing_mm),
            );
        }
        if !(self.label_sigma_vox.is_finite() && self.label_sigma_vox >= 0.0) {
            return bad("label_sigma_vox", format!("{}: expected a finite value ≥ 0", self.label_sigma_vox));
        }
        for (stage, r) in [("direct", &self.direct), ("binary", &self.binary), ("synthetic", &self.synthetic)] {
            r.affine
                .validate()
                .and_then(|_| r.deformable.validate())
                .map_err(|source| PipelineError::Registration { step: stage, source })?;
        }
        self.medial.to_medial_params().validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_the_hash_follows_the_values() {
        let p = PipelineParams::default();
        assert_eq!(p.direct.deformable.iterations, vec![100, 50, 10]);
        assert_eq!(p.binary.deformable.metric, vt_registration::Metric::Ssd);
        assert_eq!(p.binary.affine.dof, Dof::Rigid6);
        assert_eq!(p.synthetic.affine.metric, vt_registration::Metric::Ncc { radius: [2; 3] });
        assert_eq!(p.fe.frames, 3);
        assert_eq!(p.medial.edge_mm, 0.4);
        assert!(p.validate().is_ok());
        let h = p.hash().unwrap();
        assert_eq!(h.len(), 64);
        assert_eq!(h, PipelineParams::default().hash().unwrap());
        let mut q = p.clone();
        q.medial.edge_mm = 1.5;
        assert_ne!(q.hash().unwrap(), h);
        let back: PipelineParams = serde_json::from_str(&q.canonical_json().unwrap()).unwrap();
        assert_eq!(back, q);
        let partial: PipelineParams = serde_json::from_str(r#"{"fe":{"frames":4}}"#).unwrap();
        assert_eq!(partial.fe.frames, 4);
        assert_eq!(partial.fe.end_s, 0.1);
    }

    #[test]
    fn bad_values_name_the_parameter() {
        let name = |p: &PipelineParams| match p.validate() {
            Err(PipelineError::Parameter { name, .. }) => name.to_string(),
            Err(PipelineError::Registration { step, .. }) => step.to_string(),
            other => panic!("expected a parameter error, got {other:?}"),
        };
        let mut p = PipelineParams::default();
        p.fe.frames = 1;
        assert_eq!(name(&p), "fe.frames");
        let p = PipelineParams { prior: FePrior::Extension { sigma_mm: -1.0 }, ..Default::default() };
        assert_eq!(name(&p), "prior.sigma_mm");
        let mut p = PipelineParams::default();
        p.binary.deformable.iterations.clear();
        assert_eq!(name(&p), "binary");
        let mut p = PipelineParams::default();
        p.fe.end_s = 0.01;
        assert_eq!(name(&p), "fe.ramp_s");
    }
}
