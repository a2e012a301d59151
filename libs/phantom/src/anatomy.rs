//! The seam between phantom geometry and image appearance.
//!
//! The geometry side (leaflets, root wall, motion) answers "what tissue is at this
//! world point"; the appearance side (TEE, CT) turns that into intensities. Neither
//! knows how the other works, so each can be tested alone.

use nalgebra::{Point3, Vector3};

/// Tissue fractions at a point (each in [0, 1]; they need not sum to 1 —
/// whatever is left is blood), plus what the echo model needs for dropout.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tissue {
    /// Leaflet tissue (partial-volume fraction).
    pub leaflet: f32,
    /// Aortic root wall, LVOT and ascending aorta wall.
    pub wall: f32,
    /// Myocardium / surrounding soft tissue outside the root.
    pub myocardium: f32,
    /// Periaortic fat beyond the myocardium layer (fills the rest of the field of
    /// view: without it the outside would read as contrast blood in CT).
    pub fat: f32,
    /// Unit normal of the nearest leaflet mid-surface (either sign), when `leaflet > 0`:
    /// echo from a leaflet depends on the angle between this normal and the beam.
    pub leaflet_normal: Option<Vector3<f64>>,
    /// Label of the nearest leaflet (segmentation value), 0 if none.
    pub leaflet_label: u16,
}

/// One cardiac state of a phantom in world space (RAS mm).
pub trait Anatomy: Sync {
    /// Tissue at a world point. `blur_mm` widens the leaflet/wall boundaries
    /// (partial volume over a voxel of that size).
    fn tissue_at(&self, world: &Point3<f64>, voxel_mm: f64) -> Tissue;

    /// The valve axis in world space (from the nadir-plane centre toward the aorta),
    /// e.g. to place an echo probe: (centre of the nadir plane, unit axis).
    fn valve_axis(&self) -> (Point3<f64>, Vector3<f64>);
}
