//! "Affine then deformable" as one value, and the direct registration (DESIGN §1 step 1).
//!
//! Registering moving M to fixed F gives the pull-back ψ: F → M, ψ(x) = A(x + u(x))
//! (Greedy's `-r warp.nii.gz affine.mat`, DESIGN §3). Images and labels are resampled
//! through ψ; points of M move to F through ψ⁻¹ = [A⁻¹, then x + u⁻¹(x)].

use std::sync::Arc;

use vt_observe::Observer;
use vt_registration::DeformableInputs;
use vt_transform::{Affine, Chain, DisplacementField, Transform};
use vt_volume::{Geometry, GrayVolume, LabelVolume, Sigma};

use crate::{PipelineError, RegistrationSettings};

/// The result of registering a moving image to a fixed one, on the fixed grid.
#[derive(Debug, Clone)]
pub struct Registration {
    /// Fixed RAS → moving RAS (Greedy's `.mat`).
    pub affine: Affine,
    /// u of φ(x) = x + u(x) on the fixed grid; the full pull-back is A(φ(x)).
    pub warp: Arc<DisplacementField>,
    /// φ⁻¹ on the fixed grid (exact exp(−v) in the velocity modes).
    pub inverse_warp: Arc<DisplacementField>,
}

impl Registration {
    /// The pull-back ψ: fixed → moving, in application order `[warp, affine]`.
    pub fn pull_back(&self) -> Vec<Transform> {
        vec![Transform::Field(self.warp.clone()), Transform::Affine(self.affine.clone())]
    }

    /// ψ⁻¹: moving → fixed (for points), `[affine⁻¹, inverse warp]`.
    pub fn push_forward(&self) -> Vec<Transform> {
        vec![Transform::InverseAffine(self.affine.clone()), Transform::Field(self.inverse_warp.clone())]
    }

    /// ψ as a chain.
    pub fn pull_back_chain(&self) -> Result<Chain, PipelineError> {
        Chain::new(self.pull_back()).map_err(PipelineError::transform("pull-back chain"))
    }

    /// ψ⁻¹ as a chain.
    pub fn push_forward_chain(&self) -> Result<Chain, PipelineError> {
        Chain::new(self.push_forward()).map_err(PipelineError::transform("push-forward chain"))
    }
}

/// Affine (from `settings.affine`), then deformable initialised by it; `step` names the
/// registration in errors.
pub fn register_pair(
    fixed: &GrayVolume,
    moving: &GrayVolume,
    settings: &RegistrationSettings,
    step: &'static str,
    observer: &dyn Observer,
) -> Result<Registration, PipelineError> {
    let affine = vt_registration::register_affine(fixed, moving, None, &settings.affine, observer)
        .map_err(PipelineError::registration(step))?
        .transform;
    let inputs = DeformableInputs { fixed, moving, affine: Some(&affine), fixed_mask: None, moving_mask: None };
    let result = vt_registration::register_deformable(&inputs, &settings.deformable, observer)
        .map_err(PipelineError::registration(step))?;
    let inverse = result.inverse_warp().map_err(PipelineError::registration(step))?;
    Ok(Registration { affine, warp: Arc::new(result.warp), inverse_warp: Arc::new(inverse) })
}

/// Labels resampled through `chain` onto `grid` by label interpolation (`sigma_vox` voxels).
pub fn propagate_labels(labels: &LabelVolume, chain: &Chain, grid: &Geometry, sigma_vox: f64) -> LabelVolume {
    vt_transform::reslice_labels(labels, chain, grid, Sigma::Voxels([sigma_vox; 3]))
}

/// Step 1: the direct registration and the direct closed segmentation.
#[derive(Debug, Clone)]
pub struct DirectResult {
    /// Open (moving) → closed (fixed).
    pub registration: Registration,
    /// The open segmentation on the closed grid.
    pub segmentation: LabelVolume,
}

/// Registers the open image to the closed one and propagates the open segmentation.
pub fn direct_registration(
    open: &GrayVolume,
    closed: &GrayVolume,
    open_segmentation: &LabelVolume,
    settings: &RegistrationSettings,
    label_sigma_vox: f64,
    observer: &dyn Observer,
) -> Result<DirectResult, PipelineError> {
    let registration = register_pair(closed, open, settings, "direct registration", observer)?;
    let chain = registration.pull_back_chain()?;
    let segmentation = propagate_labels(open_segmentation, &chain, closed.geometry(), label_sigma_vox);
    Ok(DirectResult { registration, segmentation })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Point3, Vector3};
    use vt_mesh::{BoundaryTag, TriMesh};

    #[test]
    fn annulus_targets_move_attached_points_with_the_inverse_of_the_pull_back() {
        // Pull-back closed → open: x ↦ x + t (an open-space point sits at closed point − t).
        let t = Vector3::new(2.0, -1.0, 0.5);
        let grid = Geometry::new([4, 4, 4], [1.0; 3], [0.0; 3]).unwrap();
        let registration = Registration {
            affine: Affine::from_parts(&Matrix3::identity(), &t),
            warp: Arc::new(DisplacementField::zeros(grid.clone())),
            inverse_warp: Arc::new(DisplacementField::zeros(grid)),
        };
        let vertices = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
        let mut mesh = TriMesh::new(vertices, vec![[0, 1, 2]], 1).unwrap();
        mesh.boundary[0] = BoundaryTag::Attached;
        mesh.boundary[1] = BoundaryTag::Attached;
        let targets = crate::annulus_targets(&mesh, &registration).unwrap();
        assert!((targets[0] + t).norm() < 1e-12 && (targets[1] + t).norm() < 1e-12);
        assert_eq!(targets[2], Vector3::zeros());
        let chain = registration.pull_back_chain().unwrap();
        assert!((chain.apply(&(Point3::origin() - t)) - Point3::origin()).norm() < 1e-12);
    }
}
