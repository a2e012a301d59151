//! An analytic anatomy for the imaging tests: a flat slab "leaflet" of given
//! thickness and normal, inside a cylindrical root wall, with myocardium outside.
//! Partial volume is the exact 1D box overlap with a voxel of the given size.

use nalgebra::{Point3, Vector3};

use crate::anatomy::{Anatomy, Tissue};

#[derive(Debug, Clone)]
pub(crate) struct SlabInCylinder {
    pub centre: Point3<f64>,
    /// Cylinder (valve) axis, unit.
    pub axis: Vector3<f64>,
    /// Slab normal, unit.
    pub normal: Vector3<f64>,
    /// Slab mid-plane offset from `centre` along `normal`, mm (for motion).
    pub offset: f64,
    pub thickness: f64,
    /// Inner wall radius, mm; the slab exists only inside it.
    pub radius: f64,
    pub wall_thickness: f64,
    pub label: u16,
}

impl SlabInCylinder {
    /// A 1.2 mm leaflet through `centre` with the given normal, in a 12 mm root with a 2 mm wall.
    pub fn new(centre: Point3<f64>, normal: Vector3<f64>) -> Self {
        SlabInCylinder {
            centre,
            axis: Vector3::z(),
            normal: normal.normalize(),
            offset: 0.0,
            thickness: 1.2,
            radius: 12.0,
            wall_thickness: 2.0,
            label: 1,
        }
    }

    pub fn shifted(&self, offset: f64) -> Self {
        SlabInCylinder { offset, ..self.clone() }
    }
}

/// Length of [x − h/2, x + h/2] ∩ [lo, hi], divided by h.
pub(crate) fn box_overlap(x: f64, h: f64, lo: f64, hi: f64) -> f64 {
    let a = (x - h / 2.0).max(lo);
    let b = (x + h / 2.0).min(hi);
    ((b - a) / h).clamp(0.0, 1.0)
}

impl Anatomy for SlabInCylinder {
    fn tissue_at(&self, world: &Point3<f64>, voxel_mm: f64) -> Tissue {
        let d = world - self.centre;
        let radial = (d - self.axis * d.dot(&self.axis)).norm();
        let h = voxel_mm.max(1e-6);
        let s = d.dot(&self.normal) - self.offset;
        let inside = box_overlap(radial, h, 0.0, self.radius);
        let leaflet = (box_overlap(s, h, -self.thickness / 2.0, self.thickness / 2.0) * inside) as f32;
        let wall = box_overlap(radial, h, self.radius, self.radius + self.wall_thickness) as f32;
        let myocardium = box_overlap(radial, h, self.radius + self.wall_thickness, f64::INFINITY) as f32;
        Tissue {
            leaflet,
            wall,
            myocardium,
            fat: 0.0,
            leaflet_normal: (leaflet > 0.0).then_some(self.normal),
            leaflet_label: if leaflet > 0.0 { self.label } else { 0 },
        }
    }

    fn valve_axis(&self) -> (Point3<f64>, Vector3<f64>) {
        (self.centre, self.axis)
    }
}
