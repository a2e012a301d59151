//! [`Anatomy`] of one phantom state: what tissue is at a world point.
//!
//! A world point is mapped back to the state's valve frame (inverse pose, inverse warp).
//! Leaflet: partial volume of a shell of thickness t around the triangulated mid-surface
//! (nearest triangle via `vt_mesh::TriangleLocator`); wall: a slab of `wall_thickness`
//! outside the inner radius R_w(φ, z) (first-order normal distance through ∂R_w/∂z);
//! myocardium / periaortic tissue: a slab of `myocardium_thickness` outside the wall.
//! Each boundary is box-filtered over `voxel_mm` (exact for planar boundaries).

use nalgebra::{Point3, Vector3};
use vt_mesh::{TriMesh, TriangleLocator};

use crate::anatomy::{Anatomy, Tissue};
use crate::cusp::Cusp;
use crate::leaflet::{RadialDilation, ValveState};
use crate::motion::StateMotion;
use crate::params::ValveParams;
use crate::phantom::PhantomError;
use crate::wall::{slab, wall_radius};

/// Widest voxel the locator is tuned for; larger blurs still work, only slower.
const TYPICAL_VOXEL_MM: f64 = 1.0;

pub struct StateAnatomy {
    pub state: ValveState,
    params: ValveParams,
    cusps: Vec<Cusp>,
    dilation: RadialDilation,
    motion: StateMotion,
    locator: TriangleLocator,
    /// Unit triangle normals in the valve frame (toward the aortic side).
    normals: Vec<Vector3<f64>>,
    labels: Vec<u16>,
    leaflet_box: (Point3<f64>, Point3<f64>),
}

impl StateAnatomy {
    /// `valve_mesh` is the state's leaflet mesh in its valve frame.
    pub fn new(
        state: ValveState,
        params: &ValveParams,
        cusps: &[Cusp],
        dilation: RadialDilation,
        motion: &StateMotion,
        valve_mesh: &TriMesh,
    ) -> Result<Self, PhantomError> {
        let reach = 0.5 * params.thickness + TYPICAL_VOXEL_MM;
        let locator = TriangleLocator::new(valve_mesh, reach)?;
        let normals = valve_mesh.triangle_normals();
        let leaflet_box = valve_mesh
            .bounding_box()
            .ok_or_else(|| PhantomError::Geometry("the leaflet mesh has no vertices".to_string()))?;
        Ok(StateAnatomy {
            state,
            params: params.clone(),
            cusps: cusps.to_vec(),
            dilation,
            motion: motion.clone(),
            locator,
            normals,
            labels: valve_mesh.leaflet.clone(),
            leaflet_box,
        })
    }

    /// Leaflet fraction, normal (valve frame) and label at a valve-frame point.
    fn leaflet_at(&self, q: &Point3<f64>, blur: f64) -> Option<(f32, Vector3<f64>, u16)> {
        let half = 0.5 * self.params.thickness;
        let reach = half + 0.5 * blur;
        let (lo, hi) = &self.leaflet_box;
        let outside = (0..3).any(|a| q[a] < lo[a] - reach || q[a] > hi[a] + reach);
        if outside {
            return None;
        }
        let (t, d, _) = self.locator.nearest(q, reach)?;
        let fraction = slab(d, -half, half, blur);
        (fraction > 0.0).then(|| (fraction as f32, self.normals[t], self.labels[t]))
    }

    /// Signed normal distance from the inner wall surface (positive into the wall).
    fn wall_distance(&self, q: &Point3<f64>) -> f64 {
        let r = q.x.hypot(q.y);
        let phi = q.y.atan2(q.x);
        let f = self.dilation.factor(q.z, self.params.sinus_height);
        let (radius, slope) = wall_radius(&self.params, &self.cusps, phi, q.z);
        (r - f * radius) / (1.0 + (f * slope).powi(2)).sqrt()
    }
}

impl Anatomy for StateAnatomy {
    fn tissue_at(&self, world: &Point3<f64>, voxel_mm: f64) -> Tissue {
        let blur = if voxel_mm.is_finite() { voxel_mm.max(0.0) } else { 0.0 };
        let q = self.motion.world_to_valve(world);
        let mut tissue = Tissue::default();
        if let Some((fraction, normal, label)) = self.leaflet_at(&q, blur) {
            tissue.leaflet = fraction;
            tissue.leaflet_normal = Some(self.motion.direction_to_world(&normal));
            tissue.leaflet_label = label;
        }
        let d = self.wall_distance(&q);
        let wall = self.params.wall_thickness;
        tissue.wall = slab(d, 0.0, wall, blur) as f32;
        let myocardium_end = wall + self.params.myocardium_thickness;
        tissue.myocardium = slab(d, wall, myocardium_end, blur) as f32;
        tissue.fat = slab(d, myocardium_end, f64::INFINITY, blur) as f32;
        tissue
    }

    fn valve_axis(&self) -> (Point3<f64>, Vector3<f64>) {
        (self.motion.valve_to_world(&Point3::origin()), self.motion.direction_to_world(&Vector3::z()))
    }
}
