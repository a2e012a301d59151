//! Physical geometry of a voxel grid: where each voxel centre lies in RAS world space (mm).

use nalgebra::{Matrix3, Matrix4, Point3, Vector3};

use crate::VolumeError;

/// The grid of a volume: `world = origin + direction · diag(spacing) · ijk`, RAS mm,
/// voxel centres at integer `ijk`, x fastest (NIfTI order).
///
/// Invariants: every dim ≥ 1, every spacing finite and > 0, `direction` orthonormal
/// (columns are the unit world directions of the i, j, k axes; det ±1).
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    pub dims: [usize; 3],
    pub spacing: Vector3<f64>,
    pub origin: Vector3<f64>,
    pub direction: Matrix3<f64>,
}

impl Geometry {
    /// An axis-aligned grid (identity direction).
    pub fn new(dims: [usize; 3], spacing: [f64; 3], origin: [f64; 3]) -> Result<Self, VolumeError> {
        Self::with_direction(dims, spacing, origin, Matrix3::identity())
    }

    pub fn with_direction(
        dims: [usize; 3],
        spacing: [f64; 3],
        origin: [f64; 3],
        direction: Matrix3<f64>,
    ) -> Result<Self, VolumeError> {
        let g = Geometry { dims, spacing: Vector3::from(spacing), origin: Vector3::from(origin), direction };
        g.validate()?;
        Ok(g)
    }

    /// Checks the invariants; used by every constructor and by file readers.
    pub fn validate(&self) -> Result<(), VolumeError> {
        if self.dims.contains(&0) {
            return Err(VolumeError::Geometry(format!("dimension is zero: {:?}", self.dims)));
        }
        for (axis, s) in self.spacing.iter().enumerate() {
            if !s.is_finite() || *s <= 0.0 {
                return Err(VolumeError::Geometry(format!(
                    "spacing of axis {axis} is {s}, expected a finite positive number of mm"
                )));
            }
        }
        if self.origin.iter().any(|o| !o.is_finite()) {
            return Err(VolumeError::Geometry(format!("origin is not finite: {:?}", self.origin)));
        }
        let dtd = self.direction.transpose() * self.direction;
        if (dtd - Matrix3::identity()).abs().max() > 1e-4 {
            return Err(VolumeError::Geometry(format!("direction matrix is not orthonormal: {}", self.direction)));
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Linear index of voxel (i, j, k), x fastest.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Voxel (i, j, k) of a linear index.
    #[inline]
    pub fn ijk(&self, index: usize) -> [usize; 3] {
        let i = index % self.dims[0];
        let r = index / self.dims[0];
        [i, r % self.dims[1], r / self.dims[1]]
    }

    /// direction · diag(spacing): the linear part of voxel → world.
    pub fn linear(&self) -> Matrix3<f64> {
        self.direction * Matrix3::from_diagonal(&self.spacing)
    }

    /// The 4x4 voxel → RAS world affine (what NIfTI stores as sform/qform).
    pub fn affine(&self) -> Matrix4<f64> {
        let mut a = Matrix4::identity();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.linear());
        a.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.origin);
        a
    }

    /// Geometry from a voxel → world affine. The linear part is factored into an
    /// orthonormal direction and spacings (column norms); a shear is rejected
    /// because no volume type here can represent it.
    pub fn from_affine(dims: [usize; 3], affine: &Matrix4<f64>) -> Result<Self, VolumeError> {
        let lin: Matrix3<f64> = affine.fixed_view::<3, 3>(0, 0).into_owned();
        let mut spacing = [0.0; 3];
        let mut direction = Matrix3::zeros();
        for (c, spacing_c) in spacing.iter_mut().enumerate() {
            let col = lin.column(c);
            let n = col.norm();
            if !n.is_finite() || n <= 0.0 {
                return Err(VolumeError::Geometry(format!(
                    "voxel-to-world affine has a zero or non-finite column {c} (spacing {n})"
                )));
            }
            *spacing_c = n;
            direction.set_column(c, &(col / n));
        }
        let dtd = direction.transpose() * direction;
        if (dtd - Matrix3::identity()).abs().max() > 1e-3 {
            return Err(VolumeError::Geometry(
                "voxel-to-world affine has a shear; only rotations and spacings are supported".into(),
            ));
        }
        // Re-orthonormalise the small rounding left by float32 header storage.
        let svd = direction.svd(true, true);
        if let (Some(u), Some(vt)) = (svd.u, svd.v_t) {
            direction = u * vt;
        }
        let origin = [affine[(0, 3)], affine[(1, 3)], affine[(2, 3)]];
        Self::with_direction(dims, spacing, origin, direction)
    }

    /// World position (RAS mm) of continuous voxel coordinates.
    #[inline]
    pub fn voxel_to_world(&self, ijk: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.origin + self.linear() * ijk.coords)
    }

    /// Continuous voxel coordinates of a world point.
    #[inline]
    /// World (RAS mm) position of the voxel centre with linear index `index`.
    pub fn index_to_world(&self, index: usize) -> Point3<f64> {
        let [i, j, k] = self.ijk(index);
        self.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64))
    }

    pub fn world_to_voxel(&self, world: &Point3<f64>) -> Point3<f64> {
        let d = world.coords - self.origin;
        let local = self.direction.transpose() * d;
        Point3::new(local.x / self.spacing.x, local.y / self.spacing.y, local.z / self.spacing.z)
    }

    /// Same grid, up to `tol_mm` in any voxel-corner position.
    pub fn same_grid(&self, other: &Geometry, tol_mm: f64) -> bool {
        if self.dims != other.dims {
            return false;
        }
        let corners = [0.0, 1.0];
        for &a in &corners {
            for &b in &corners {
                for &c in &corners {
                    let ijk = Point3::new(
                        a * (self.dims[0] - 1) as f64,
                        b * (self.dims[1] - 1) as f64,
                        c * (self.dims[2] - 1) as f64,
                    );
                    if (self.voxel_to_world(&ijk) - other.voxel_to_world(&ijk)).norm() > tol_mm {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Physical centre of the grid (world position of the middle voxel coordinate).
    pub fn center(&self) -> Point3<f64> {
        let c = Point3::new(
            (self.dims[0] - 1) as f64 / 2.0,
            (self.dims[1] - 1) as f64 / 2.0,
            (self.dims[2] - 1) as f64 / 2.0,
        );
        self.voxel_to_world(&c)
    }

    /// Volume of one voxel in mm³.
    pub fn voxel_volume(&self) -> f64 {
        self.spacing.x * self.spacing.y * self.spacing.z
    }
}

/// A grid is compared with a tolerance well below any clinical voxel (0.3 mm):
/// headers store float32, so identical grids from two tools differ by ~1e-5 mm.
pub const GRID_TOLERANCE_MM: f64 = 1e-3;
