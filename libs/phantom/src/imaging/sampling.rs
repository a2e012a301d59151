//! Tissue fractions of an anatomy on a voxel grid, shared by both modalities.

use rayon::prelude::*;
use vt_volume::{Geometry, GrayVolume, LabelVolume};

use crate::anatomy::{Anatomy, Tissue};

/// Per-voxel tissue of an anatomy on one grid. Fractions are in [0, 1]; blood is
/// whatever is left (`1 − leaflet − wall − myocardium − fat`, at least 0).
#[derive(Debug, Clone)]
pub struct TissueVolumes {
    pub leaflet: GrayVolume,
    pub wall: GrayVolume,
    pub myocardium: GrayVolume,
    pub fat: GrayVolume,
    /// Unit leaflet normal per voxel (either sign); `[0, 0, 0]` where the anatomy gave none.
    pub leaflet_normal: Vec<[f32; 3]>,
    /// Nearest-leaflet label per voxel (0 where none).
    pub leaflet_label: LabelVolume,
}

impl TissueVolumes {
    pub fn geometry(&self) -> &Geometry {
        self.leaflet.geometry()
    }

    /// Blood fraction of voxel `index`: the part no tissue claims.
    pub fn blood(&self, index: usize) -> f32 {
        (1.0 - self.soft_tissue(index)).max(0.0)
    }

    /// Total non-blood fraction of voxel `index`, at most 1.
    pub fn soft_tissue(&self, index: usize) -> f32 {
        (self.leaflet.data()[index] + self.wall.data()[index] + self.myocardium.data()[index] + self.fat.data()[index])
            .min(1.0)
    }

    /// Leaflet segmentation: the leaflet label where the leaflet fraction is at least
    /// `min_fraction` (0.5 gives the voxels whose centre half lies in the leaflet), else 0.
    pub fn leaflet_label_map(&self, min_fraction: f32) -> LabelVolume {
        LabelVolume::from_index_fn(self.geometry().clone(), |i| {
            if self.leaflet.data()[i] >= min_fraction {
                self.leaflet_label.data()[i]
            } else {
                0
            }
        })
    }
}

/// The partial-volume size handed to `tissue_at`: the mean grid spacing, so an
/// anisotropic CT voxel (0.4 × 0.4 × 0.5 mm) blurs boundaries by about its own size.
pub(crate) fn voxel_size_mm(grid: &Geometry) -> f64 {
    (grid.spacing.x + grid.spacing.y + grid.spacing.z) / 3.0
}

/// Evaluates `anatomy.tissue_at` at every voxel centre of `grid`, in parallel.
/// Each voxel is computed by one task from the anatomy only, so the result does not
/// depend on the thread count.
pub fn sample_tissue(anatomy: &dyn Anatomy, grid: &Geometry) -> TissueVolumes {
    sample(&[anatomy], grid)
}

/// Tissue averaged over several sub-frames of a moving anatomy: the CT motion-blur
/// model (the gantry integrates the moving valve over its temporal window). Normals
/// and labels are those of the middle sub-frame, since an average has none.
/// Returns `None` when `anatomies` is empty.
pub fn sample_tissue_mean(anatomies: &[&dyn Anatomy], grid: &Geometry) -> Option<TissueVolumes> {
    (!anatomies.is_empty()).then(|| sample(anatomies, grid))
}

/// What one voxel keeps: 32 bytes instead of a full `Tissue`, for large CT grids.
#[derive(Clone, Copy)]
struct VoxelTissue {
    fractions: [f32; 4],
    normal: [f32; 3],
    label: u16,
}

fn sample(anatomies: &[&dyn Anatomy], grid: &Geometry) -> TissueVolumes {
    let voxel_mm = voxel_size_mm(grid);
    let middle = anatomies.len() / 2;
    let weight = 1.0 / anatomies.len().max(1) as f32;
    let voxels: Vec<VoxelTissue> = (0..grid.len())
        .into_par_iter()
        .map(|index| {
            let world = grid.index_to_world(index);
            let mut v = VoxelTissue { fractions: [0.0; 4], normal: [0.0; 3], label: 0 };
            // Sequential over sub-frames in a fixed order: same bits on any thread count.
            for (n, anatomy) in anatomies.iter().enumerate() {
                let t = anatomy.tissue_at(&world, voxel_mm);
                v.fractions[0] += t.leaflet;
                v.fractions[1] += t.wall;
                v.fractions[2] += t.myocardium;
                v.fractions[3] += t.fat;
                if n == middle {
                    v.normal = unit_normal(&t);
                    v.label = t.leaflet_label;
                }
            }
            v.fractions = v.fractions.map(|f| (f * weight).clamp(0.0, 1.0));
            v
        })
        .collect();
    // `voxels` has one entry per voxel of `grid` (made from its indices above).
    let field = |a: usize| GrayVolume::from_index_fn(grid.clone(), |i| voxels[i].fractions[a]);
    TissueVolumes {
        leaflet: field(0),
        wall: field(1),
        myocardium: field(2),
        fat: field(3),
        leaflet_normal: voxels.par_iter().map(|v| v.normal).collect(),
        leaflet_label: LabelVolume::from_index_fn(grid.clone(), |i| voxels[i].label),
    }
}

fn unit_normal(t: &Tissue) -> [f32; 3] {
    match t.leaflet_normal {
        Some(n) if t.leaflet > 0.0 && n.norm() > 0.0 => {
            let n = n.normalize();
            [n.x as f32, n.y as f32, n.z as f32]
        }
        _ => [0.0; 3],
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Vector3};
    use vt_volume::Geometry;

    use super::*;
    use crate::imaging::test_anatomy::SlabInCylinder;

    #[test]
    fn fractions_and_labels_of_an_analytic_slab() {
        // Voxel centres at y = ±0.3, ±0.9, …: a 1.2 mm slab at y = 0 covers exactly the
        // two layers |y| = 0.3 (fraction 1) and misses |y| = 0.9 (fraction 0).
        let g = Geometry::new([40, 40, 8], [0.6; 3], [-11.7, -11.7, -2.1]).unwrap();
        let a = SlabInCylinder::new(Point3::origin(), Vector3::y());
        let t = sample_tissue(&a, &g);
        let labels = t.leaflet_label_map(0.5);
        for idx in 0..g.len() {
            let x = g.index_to_world(idx);
            let radial = x.coords.xy().norm();
            if radial < a.radius - 0.3 {
                let expected = if (x.y.abs() - 0.3).abs() < 1e-9 { 1.0 } else { 0.0 };
                assert_eq!(t.leaflet.data()[idx], expected, "leaflet at {x}");
                assert_eq!(labels.data()[idx], expected as u16);
                if expected > 0.0 {
                    assert_eq!(t.leaflet_normal[idx], [0.0, 1.0, 0.0]);
                }
            }
            let tissue = t.soft_tissue(idx);
            assert!((t.blood(idx) + tissue - 1.0).abs() < 1e-6);
        }
        // The mean of one sub-frame is the frame itself; of two shifted frames, the average.
        let shifted = a.shifted(0.6);
        let one = sample_tissue_mean(&[&a], &g).unwrap();
        assert_eq!(one.leaflet, t.leaflet);
        let two = sample_tissue_mean(&[&a, &shifted], &g).unwrap();
        let at = g.index(20, 20, 4); // y = 0.3: in both slabs → 1; y = 0.9 (j = 21): only the shifted one → ½
        assert_eq!(two.leaflet.data()[at], 1.0);
        assert_eq!(two.leaflet.data()[g.index(20, 21, 4)], 0.5);
        assert!(sample_tissue_mean(&[], &g).is_none());
    }
}
