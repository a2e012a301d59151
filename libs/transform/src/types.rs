//! The two primitive transforms and how a displacement field is sampled.

use nalgebra::{Matrix3, Matrix4, Point3, Vector3};
use rayon::prelude::*;
use vt_volume::Geometry;

use crate::TransformError;

/// An affine map of RAS points, `x ↦ A x + b` as a homogeneous 4x4 matrix.
/// For a registration result it maps a fixed RAS point to the moving RAS point,
/// exactly like Greedy's `.mat` files.
#[derive(Debug, Clone, PartialEq)]
pub struct Affine {
    pub matrix: Matrix4<f64>,
}

impl Affine {
    pub fn identity() -> Self {
        Affine { matrix: Matrix4::identity() }
    }

    /// `x ↦ linear · x + translation`.
    pub fn from_parts(linear: &Matrix3<f64>, translation: &Vector3<f64>) -> Self {
        let mut matrix = Matrix4::identity();
        matrix.fixed_view_mut::<3, 3>(0, 0).copy_from(linear);
        matrix.fixed_view_mut::<3, 1>(0, 3).copy_from(translation);
        Affine { matrix }
    }

    /// The 3x3 linear part A.
    pub fn linear(&self) -> Matrix3<f64> {
        self.matrix.fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// The translation b.
    pub fn translation(&self) -> Vector3<f64> {
        self.matrix.fixed_view::<3, 1>(0, 3).into_owned()
    }

    pub fn apply(&self, p: &Point3<f64>) -> Point3<f64> {
        self.matrix.transform_point(p)
    }

    pub fn inverse(&self) -> Result<Affine, TransformError> {
        self.matrix
            .try_inverse()
            .map(|matrix| Affine { matrix })
            .ok_or_else(|| TransformError::Invalid("affine matrix is singular".into()))
    }
}

/// What a field gives at points outside the hull of its voxel centres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Outside {
    /// The displacement of the nearest border point (voxel coordinates clamped to
    /// `[0, dim − 1]`): the field is continued constantly outwards. Default: a
    /// smooth warp stays smooth past the border and a chain never jumps there.
    #[default]
    Clamp,
    /// Zero displacement, as Greedy does for mesh vertices outside a warp's grid
    /// (`-rs`) and in its SV exponentiation.
    Zero,
}

/// A dense displacement field on a grid: φ(x) = x + u(x) for x at voxel centres,
/// u in RAS mm, trilinear (in the voxel coordinates of the field's grid) in between.
/// `data.len() == geometry.len()`, x fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplacementField {
    geometry: Geometry,
    data: Vec<Vector3<f64>>,
}

impl DisplacementField {
    pub fn zeros(geometry: Geometry) -> Self {
        let n = geometry.len();
        DisplacementField { geometry, data: vec![Vector3::zeros(); n] }
    }

    pub fn from_vec(geometry: Geometry, data: Vec<Vector3<f64>>) -> Result<Self, TransformError> {
        if data.len() != geometry.len() {
            return Err(TransformError::Invalid(format!(
                "{} displacements for a grid of {} voxels",
                data.len(),
                geometry.len()
            )));
        }
        Ok(DisplacementField { geometry, data })
    }

    /// `u(x) = f(x)` at every voxel centre x (RAS mm), computed in parallel.
    pub fn from_fn(geometry: Geometry, f: impl Fn(&Point3<f64>) -> Vector3<f64> + Sync) -> Self {
        let data = (0..geometry.len()).into_par_iter().map(|n| f(&voxel_centre(&geometry, n))).collect();
        DisplacementField { geometry, data }
    }

    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    pub fn data(&self) -> &[Vector3<f64>] {
        &self.data
    }

    pub fn data_mut(&mut self) -> &mut [Vector3<f64>] {
        &mut self.data
    }

    pub fn into_data(self) -> Vec<Vector3<f64>> {
        self.data
    }

    /// The field with every displacement component, in voxel units of its grid, rounded to
    /// the nearest multiple of `precision` voxels (Greedy's `-wp`, applied before writing a warp:
    /// the file compresses far better; the change is at most `precision / 2` voxel per
    /// component). A `precision` that is not positive and finite leaves the field as it is.
    pub fn rounded_in_voxels(&self, precision: f64) -> DisplacementField {
        if !(precision.is_finite() && precision > 0.0) {
            return self.clone();
        }
        let lin = self.geometry.linear();
        let Some(to_voxels) = lin.try_inverse() else { return self.clone() };
        // Greedy's rounding: floor(v / p + 0.5) · p.
        let round = |v: f64| (v / precision + 0.5).floor() * precision;
        let data = self.data.par_iter().map(|u| lin * (to_voxels * u).map(round)).collect();
        DisplacementField { geometry: self.geometry.clone(), data }
    }

    /// Largest |u| over the voxel centres (mm).
    pub fn max_norm(&self) -> f64 {
        self.data.iter().map(|u| u.norm()).fold(0.0, f64::max)
    }

    /// u at a world point with [`Outside::Clamp`].
    pub fn displacement(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.displacement_with(p, Outside::Clamp)
    }

    /// u at a world point (RAS mm), trilinear inside the voxel-centre hull.
    /// A non-finite point gives zero displacement.
    pub fn displacement_with(&self, p: &Point3<f64>, outside: Outside) -> Vector3<f64> {
        self.displacement_at_voxel(&self.geometry.world_to_voxel(p), outside)
    }

    /// u at continuous voxel coordinates of this field's grid.
    pub fn displacement_at_voxel(&self, v: &Point3<f64>, outside: Outside) -> Vector3<f64> {
        let dims = self.geometry.dims;
        let mut cell = [(0usize, 0usize, 0.0f64); 3];
        for axis in 0..3 {
            let x = v[axis];
            let last = (dims[axis] - 1) as f64;
            if !x.is_finite() {
                return Vector3::zeros();
            }
            if outside == Outside::Zero && !(-EDGE_SLACK..=last + EDGE_SLACK).contains(&x) {
                return Vector3::zeros();
            }
            let x = x.clamp(0.0, last);
            let i0 = if dims[axis] == 1 { 0 } else { (x.floor() as usize).min(dims[axis] - 2) };
            let i1 = (i0 + 1).min(dims[axis] - 1);
            cell[axis] = (i0, i1, x - i0 as f64);
        }
        let [(i0, i1, fx), (j0, j1, fy), (k0, k1, fz)] = cell;
        let g = &self.geometry;
        let at = |i, j, k| self.data[g.index(i, j, k)];
        let lerp = |a: Vector3<f64>, b: Vector3<f64>, t: f64| a + (b - a) * t;
        let y0 = lerp(lerp(at(i0, j0, k0), at(i1, j0, k0), fx), lerp(at(i0, j1, k0), at(i1, j1, k0), fx), fy);
        let y1 = lerp(lerp(at(i0, j0, k1), at(i1, j0, k1), fx), lerp(at(i0, j1, k1), at(i1, j1, k1), fx), fy);
        lerp(y0, y1, fz)
    }

    /// φ(p) = p + u(p), with [`Outside::Clamp`].
    pub fn apply(&self, p: &Point3<f64>) -> Point3<f64> {
        p + self.displacement(p)
    }

    /// φ(p) = p + u(p) with the given outside rule.
    pub fn apply_with(&self, p: &Point3<f64>, outside: Outside) -> Point3<f64> {
        p + self.displacement_with(p, outside)
    }
}

/// Slack (voxels) that keeps points on the outer voxel centres inside.
const EDGE_SLACK: f64 = 1e-6;

/// World position of voxel centre number `n` (x fastest).
pub(crate) fn voxel_centre(g: &Geometry, n: usize) -> Point3<f64> {
    let [i, j, k] = g.ijk(n);
    g.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64))
}
