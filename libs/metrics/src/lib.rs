//! Segmentation agreement between two label maps on one grid: symmetric mean surface
//! distance (MSD), robust Hausdorff (HD95), Hausdorff and Dice.
//!
//! Definitions (PHANTOM.md §4, fixed): exactly those of DeepMind's `surface-distance`
//! package. Surfaces are sampled at voxel corners and weighted by marching-cubes
//! surfel areas; `msd_mm` = ½ (mean_a d(a, S_b) + mean_b d(b, S_a)), each mean
//! area-weighted (`compute_average_surface_distance`, averaged); `hd95_mm` =
//! `compute_robust_hausdorff(…, 95)` (area-weighted 95th percentile per direction,
//! the larger of the two); Dice = 2|A∩B| / (|A| + |B|).
//!
//! Distances are in voxel-index space scaled by the spacing (the package uses spacing,
//! not direction), which equals world mm because every `Geometry` direction is
//! orthonormal. Empty masks are an error naming the label and the volume, where the
//! package would return infinity (distances) or NaN (Dice of two empty masks).

mod agreement;
mod surface;
mod surfel_table;

pub use agreement::{
    agreement, agreement_of_masks, agreement_report, dice, Agreement, AgreementReport, LabelSelection,
};
pub use surface::{surface_distances, SurfaceDistances, Surfel};
pub use surfel_table::surfel_area_table;

use vt_volume::{Geometry, VolumeError};

/// Which of the two compared volumes a statement is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    A,
    B,
    Both,
}

impl Side {
    /// The side(s) flagged, or `None` when neither is.
    pub fn from_flags(a: bool, b: bool) -> Option<Side> {
        match (a, b) {
            (true, true) => Some(Side::Both),
            (true, false) => Some(Side::A),
            (false, true) => Some(Side::B),
            (false, false) => None,
        }
    }
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Side::A => "volume a",
            Side::B => "volume b",
            Side::Both => "both volumes a and b",
        })
    }
}

#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    #[error(
        "volumes a and b are on different grids (a: {a}; b: {b}); \
         resample one onto the other's grid before comparing"
    )]
    GridMismatch { a: String, b: String },
    #[error("the mask is empty in {0}; surface distances need a non-empty mask in both volumes")]
    EmptyMask(Side),
    #[error("{labels} has no voxel in {side}; agreement needs the label in both volumes")]
    EmptyLabel { labels: String, side: Side },
    #[error("percentile {0} is outside [0, 100]")]
    InvalidPercent(f64),
    #[error("label selection is empty: name at least one label value")]
    NoLabels,
    #[error(transparent)]
    Volume(#[from] VolumeError),
}

/// A grid in one line, for error messages: dims, spacing, origin and (when not the
/// identity) the direction matrix.
pub(crate) fn describe_grid(g: &Geometry) -> String {
    let mut s = format!(
        "dims {:?}, spacing [{:.6}, {:.6}, {:.6}] mm, origin [{:.4}, {:.4}, {:.4}] mm",
        g.dims, g.spacing.x, g.spacing.y, g.spacing.z, g.origin.x, g.origin.y, g.origin.z
    );
    if (g.direction - nalgebra::Matrix3::identity()).abs().max() > 1e-9 {
        let d = &g.direction;
        s.push_str(&format!(
            ", direction [[{:.4}, {:.4}, {:.4}], [{:.4}, {:.4}, {:.4}], [{:.4}, {:.4}, {:.4}]]",
            d[(0, 0)],
            d[(0, 1)],
            d[(0, 2)],
            d[(1, 0)],
            d[(1, 1)],
            d[(1, 2)],
            d[(2, 0)],
            d[(2, 1)],
            d[(2, 2)]
        ));
    }
    s
}
