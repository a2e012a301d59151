//! Leaflet medial (mid-) surfaces from the open-frame segmentation, and their preparation
//! for the FE model: meshing to a target edge length and tagging (DESIGN §1 step 2).
//!
//! Route: the valve axis and centre from the leaflet voxels ([`estimate_axis`], or given);
//! per leaflet, thickness midpoints along radial rays about the axis on a grid over
//! (angle, height); a thin-plate-regularised, outlier-robust fit of the radius over that
//! grid; the domain between the hinge (attachment) and the free edge, moved in by the
//! shell's edge overhang; an isotropic remesh of the domain on the fitted surface. The
//! patch of each leaflet is one consistently oriented manifold with normals toward the
//! aortic side (the triangles run counter-clockwise in (angle, height), so
//! x_angle × x_height points out toward the sinus and up toward the aorta).

mod axis;
mod error;
mod extract;
mod fit;
mod import;
mod remesh;
mod sheet;
mod surface;

pub use axis::{estimate_axis, Cylindrical, ValveAxis};
pub use error::MedialError;
pub use extract::{extract_medial_surface, MedialSurface};
pub use import::import_medial_surface;

/// Settings of extraction and meshing. `Default` gives the paper's 0.4 mm edges.
#[derive(Debug, Clone, PartialEq)]
pub struct MedialParams {
    /// Target edge length (mm).
    pub edge_mm: f64,
    /// The valve axis, overriding the estimate from the segmentation.
    pub axis: Option<ValveAxis>,
    /// Thin-plate weight of the radius fit (per grid cell; larger is smoother).
    pub smoothing: f64,
    /// Grid step of the midpoint sampling (mm); default min(half the smallest voxel, 0.3).
    pub cell_mm: Option<f64>,
    /// How far the label reaches past the mid-surface's edges, as a fraction of the
    /// thickness (a shell has rounded edges of radius t/2; the ray threshold of half the
    /// typical chord stops ≈ 0.43 t past the edge).
    pub edge_inset_fraction: f64,
    /// Gaps along a ray column up to this length (mm) are holes to bridge.
    pub max_hole_mm: f64,
    /// Split/collapse/flip/relax rounds of the remesher.
    pub remesh_iterations: usize,
}

impl Default for MedialParams {
    fn default() -> Self {
        MedialParams {
            edge_mm: 0.4,
            axis: None,
            smoothing: 30.0,
            cell_mm: None,
            edge_inset_fraction: 0.43,
            max_hole_mm: 3.0,
            remesh_iterations: 8,
        }
    }
}

impl MedialParams {
    pub fn validate(&self) -> Result<(), MedialError> {
        let check = |name: &'static str, value: f64, ok: bool, expected: &'static str| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(MedialError::Parameter { name, value, expected })
            }
        };
        check("edge_mm", self.edge_mm, (0.05..=5.0).contains(&self.edge_mm), "a target edge in [0.05, 5] mm")?;
        check("smoothing", self.smoothing, self.smoothing >= 0.0, "a weight ≥ 0")?;
        if let Some(c) = self.cell_mm {
            check("cell_mm", c, (0.02..=2.0).contains(&c), "a sampling step in [0.02, 2] mm")?;
        }
        check(
            "edge_inset_fraction",
            self.edge_inset_fraction,
            (0.0..=1.0).contains(&self.edge_inset_fraction),
            "a fraction in [0, 1]",
        )?;
        check("max_hole_mm", self.max_hole_mm, self.max_hole_mm >= 0.0, "a length ≥ 0")?;
        Ok(())
    }
}
