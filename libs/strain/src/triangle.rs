//! Per-triangle kinematics of a mesh between a reference and a current configuration.

use nalgebra::{Matrix2, Matrix3x2, Point3, Vector2, Vector3};

use crate::{StrainError, StrainMeasures};

/// Below this ratio of twice the area to the squared longest edge a triangle counts as degenerate.
const DEGENERATE_SHAPE: f64 = 1e-10;
/// Below this sine between the circumferential direction and the triangle plane, e1 is undefined.
const DEGENERATE_DIRECTION: f64 = 1e-8;

/// The strain of one triangle, reference (open) → current (closed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleStrain {
    pub measures: StrainMeasures,
    /// Reference frame (e1, e2, e3): e1 circumferential in the plane, e3 the normal
    /// (corner order 0→1→2, right-handed), e2 = e3 × e1.
    pub frame: [Vector3<f64>; 3],
    /// F: reference local 2D coordinates (e1, e2) → current 3D displacement of the edges.
    pub deformation_gradient: Matrix3x2<f64>,
    /// Reference and current areas (mm²).
    pub reference_area: f64,
    pub current_area: f64,
}

/// Orthonormal frame of a triangle per DESIGN §3, or None if the triangle is
/// degenerate or `circumferential` is (nearly) along its normal.
pub fn reference_frame(corners: &[Point3<f64>; 3], circumferential: &Vector3<f64>) -> Option<[Vector3<f64>; 3]> {
    let (a, b) = (corners[1] - corners[0], corners[2] - corners[0]);
    let cross = a.cross(&b);
    let longest = a.norm_squared().max(b.norm_squared()).max((corners[2] - corners[1]).norm_squared());
    if !(cross.norm() > DEGENERATE_SHAPE * longest) {
        return None;
    }
    let e3 = cross.normalize();
    let in_plane = circumferential - e3 * e3.dot(circumferential);
    let c_norm = circumferential.norm();
    if !(c_norm > 0.0) || !(in_plane.norm() > DEGENERATE_DIRECTION * c_norm) {
        return None;
    }
    let e1 = in_plane.normalize();
    let e2 = e3.cross(&e1);
    Some([e1, e2, e3])
}

/// Strain of one triangle; `index` names it in errors.
pub fn triangle_strain(
    reference: &[Point3<f64>; 3],
    current: &[Point3<f64>; 3],
    circumferential: &Vector3<f64>,
    index: usize,
) -> Result<TriangleStrain, StrainError> {
    if !reference.iter().chain(current.iter()).all(|p| p.coords.iter().all(|x| x.is_finite()))
        || !circumferential.iter().all(|x| x.is_finite())
    {
        return Err(StrainError::NonFinite { what: "triangle corners or circumferential direction" });
    }
    let reference_area = area(reference);
    let frame = reference_frame(reference, circumferential).ok_or_else(|| {
        if degenerate(reference) {
            StrainError::DegenerateReference { triangle: index, area: reference_area }
        } else {
            StrainError::DegenerateDirection {
                triangle: index,
                direction: [circumferential.x, circumferential.y, circumferential.z],
            }
        }
    })?;
    let [e1, e2, _] = frame;
    let local = |v: Vector3<f64>| Vector2::new(v.dot(&e1), v.dot(&e2));
    let reference_edges =
        Matrix2::from_columns(&[local(reference[1] - reference[0]), local(reference[2] - reference[0])]);
    let current_edges = Matrix3x2::from_columns(&[current[1] - current[0], current[2] - current[0]]);
    let inverse = reference_edges
        .try_inverse()
        .ok_or(StrainError::DegenerateReference { triangle: index, area: reference_area })?;
    let f = current_edges * inverse;
    let c = f.transpose() * f;
    let current_area = area(current);
    let ratio = current_area / reference_area;
    if !(ratio > 1e-12) {
        return Err(StrainError::CollapsedCurrent { triangle: index, ratio });
    }
    Ok(TriangleStrain {
        measures: StrainMeasures::from_cauchy_green(c),
        frame,
        deformation_gradient: f,
        reference_area,
        current_area,
    })
}

/// Strain of every triangle of a mesh given in two configurations with the same
/// vertex order; `circumferential[t]` is the circumferential direction of triangle t
/// (any length; it is projected into the reference triangle's plane).
pub fn triangle_strains(
    reference_vertices: &[Point3<f64>],
    current_vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    circumferential: &[Vector3<f64>],
) -> Result<Vec<TriangleStrain>, StrainError> {
    if reference_vertices.len() != current_vertices.len() {
        return Err(StrainError::Length {
            what: "current vertices (same count as reference)",
            expected: reference_vertices.len(),
            got: current_vertices.len(),
        });
    }
    if circumferential.len() != triangles.len() {
        return Err(StrainError::Length {
            what: "circumferential directions (one per triangle)",
            expected: triangles.len(),
            got: circumferential.len(),
        });
    }
    triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let reference = corners(reference_vertices, tri, t, "the reference")?;
            let current = corners(current_vertices, tri, t, "the current configuration")?;
            triangle_strain(&reference, &current, &circumferential[t], t)
        })
        .collect()
}

/// Areas of the triangles of a mesh (mm²), e.g. the reference areas used as weights.
pub fn triangle_areas(vertices: &[Point3<f64>], triangles: &[[u32; 3]]) -> Result<Vec<f64>, StrainError> {
    triangles.iter().enumerate().map(|(t, tri)| corners(vertices, tri, t, "the mesh").map(|c| area(&c))).collect()
}

fn corners(
    vertices: &[Point3<f64>],
    tri: &[u32; 3],
    t: usize,
    which: &'static str,
) -> Result<[Point3<f64>; 3], StrainError> {
    let get = |v: u32| {
        vertices.get(v as usize).copied().ok_or(StrainError::VertexIndex {
            triangle: t,
            vertex: v,
            which,
            count: vertices.len(),
        })
    };
    Ok([get(tri[0])?, get(tri[1])?, get(tri[2])?])
}

fn area(c: &[Point3<f64>; 3]) -> f64 {
    0.5 * (c[1] - c[0]).cross(&(c[2] - c[0])).norm()
}

fn degenerate(c: &[Point3<f64>; 3]) -> bool {
    let (a, b) = (c[1] - c[0], c[2] - c[0]);
    let longest = a.norm_squared().max(b.norm_squared()).max((c[2] - c[1]).norm_squared());
    !(a.cross(&b).norm() > DEGENERATE_SHAPE * longest)
}
