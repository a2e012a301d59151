//! Contact between mid-surfaces (FE_NOTES §3): a smooth penalty on vertex–triangle distances
//! with a thickness offset, so that leaflets coapt one thickness apart instead of passing
//! through each other.
//!
//! Energy of a vertex p (reference lumped area A_p) and a triangle T at distance d(p, T):
//! E = A_p κ/2 (d̂ − d)² for d < d̂ = ξ + band, zero beyond: C¹ in the positions, so Newton sees
//! a continuous force; κ [MPa/mm] is the contact pressure per unit of penetration into the band.
//! The distance is the exact point–triangle distance: the closest-point region (face, edge or
//! vertex) is chosen at the current positions and d² of that region (point–plane, point–line,
//! point–point) is differentiated twice with hyper-dual numbers, so gradient and Hessian are
//! exact (the region switch is C¹ in d).
//!
//! The contact energy is a function of the positions alone: every evaluation finds all pairs
//! closer than d̂ with a spatial hash (exact, not a cached list), so line searches and the
//! tangent are consistent. Excluded pairs: the vertex belongs to the triangle; the pair lies on
//! the same leaflet within `self_exclusion` in the reference (its own neighbourhood); the pair
//! lies on different leaflets closer than d̂ in the reference (shared commissure regions).
//! Vertex–triangle pairs only: edge–edge crossings of coarse meshes are not penalised.

use nalgebra::{SMatrix, SVector, Vector3};
use rayon::prelude::*;

use crate::contact_search::{close_pairs, ContactGeometry};
use crate::hyperdual::{dot, HyperDual};
use crate::FeError;

/// Contact settings (all lengths in mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSettings {
    /// Penalty κ [MPa/mm]: contact pressure per mm of penetration into the activation band.
    pub stiffness: f64,
    /// Minimum mid-surface distance ξ (the thickness for two leaflets touching face to face).
    pub offset: f64,
    /// Width of the activation band beyond ξ: the penalty acts for d < ξ + band.
    pub band: f64,
    /// Same-leaflet pairs closer than this in the reference are never in contact.
    pub self_exclusion: f64,
    /// A Newton step may shrink any vertex–triangle distance by at most this fraction.
    pub step_fraction: f64,
    /// Dynamics: a converged step whose end positions bring a pair closer than
    /// (1 − penetration_tolerance) ξ is rejected and retried with a smaller time step (the
    /// contact acts at the generalised-α mid-point, so the end of a fast step can overshoot).
    pub penetration_tolerance: f64,
}

impl ContactSettings {
    /// Defaults for a shell of thickness h: ξ = h, band 0.1 h, self exclusion 2 h, step
    /// fraction ½, penetration tolerance 5 % (the limit), κ = 1 MPa/mm (a 75 mmHg contact pressure penetrates 0.01 mm into the band;
    /// the band is used up, d = ξ, at 0.1 h · κ ≈ 900 mmHg for h = 1.2 mm).
    pub fn for_thickness(h: f64) -> Self {
        ContactSettings {
            stiffness: 1.0,
            offset: h,
            band: 0.1 * h,
            self_exclusion: 2.0 * h,
            step_fraction: 0.5,
            penetration_tolerance: 0.05,
        }
    }

    pub(crate) fn validate(&self) -> Result<(), FeError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !(positive(self.stiffness) && positive(self.offset) && positive(self.band)) {
            return Err(FeError::Settings(format!(
                "contact stiffness, offset and band must be > 0, got {}, {}, {}",
                self.stiffness, self.offset, self.band
            )));
        }
        if !(self.self_exclusion.is_finite() && self.self_exclusion >= 0.0) {
            return Err(FeError::Settings(format!("contact self_exclusion must be ≥ 0, got {}", self.self_exclusion)));
        }
        if !(self.penetration_tolerance > 0.0 && self.penetration_tolerance < 1.0) {
            return Err(FeError::Settings(format!(
                "contact penetration_tolerance must be in (0, 1), got {}",
                self.penetration_tolerance
            )));
        }
        if !(self.step_fraction > 0.0 && self.step_fraction < 1.0) {
            return Err(FeError::Settings(format!(
                "contact step_fraction must be in (0, 1), got {}",
                self.step_fraction
            )));
        }
        Ok(())
    }

    /// Activation distance d̂ = ξ + band.
    pub fn activation(&self) -> f64 {
        self.offset + self.band
    }
}

/// Closest-point region of a triangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Region {
    Face,
    /// Edge between triangle corners i and j.
    Edge(usize, usize),
    Vertex(usize),
}

/// Closest-point region and distance of p to triangle (a, b, c) (Ericson's classification).
pub(crate) fn closest_region(p: &Vector3<f64>, t: &[Vector3<f64>; 3]) -> (Region, f64) {
    let [a, b, c] = t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    let region = if d1 <= 0.0 && d2 <= 0.0 {
        Region::Vertex(0)
    } else {
        let bp = p - b;
        let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
        let cp = p - c;
        let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
        let vc = d1 * d4 - d3 * d2;
        let vb = d5 * d2 - d1 * d6;
        let va = d3 * d6 - d5 * d4;
        if d3 >= 0.0 && d4 <= d3 {
            Region::Vertex(1)
        } else if d6 >= 0.0 && d5 <= d6 {
            Region::Vertex(2)
        } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            Region::Edge(0, 1)
        } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            Region::Edge(0, 2)
        } else if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
            Region::Edge(1, 2)
        } else {
            Region::Face
        }
    };
    let q: [[Hd<0, false>; 3]; 4] = [*p, *a, *b, *c].map(|v| [0, 1, 2].map(|k| Hd::constant(v[k])));
    let d2 = squared_distance(region, &q).v;
    (region, d2.max(0.0).sqrt())
}

type Hd<const N: usize, const H: bool> = HyperDual<N, H>;

fn sub<const N: usize, const H: bool>(a: &[Hd<N, H>; 3], b: &[Hd<N, H>; 3]) -> [Hd<N, H>; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross<const N: usize, const H: bool>(a: &[Hd<N, H>; 3], b: &[Hd<N, H>; 3]) -> [Hd<N, H>; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// d² of point q[0] to the feature `region` of triangle (q[1], q[2], q[3]).
fn squared_distance<const N: usize, const H: bool>(region: Region, q: &[[Hd<N, H>; 3]; 4]) -> Hd<N, H> {
    let p = &q[0];
    match region {
        Region::Face => {
            let n = cross(&sub(&q[2], &q[1]), &sub(&q[3], &q[1]));
            let s = dot(&sub(p, &q[1]), &n);
            s * s / dot(&n, &n)
        }
        Region::Edge(i, j) => {
            let e = sub(&q[1 + j], &q[1 + i]);
            let c = cross(&sub(p, &q[1 + i]), &e);
            dot(&c, &c) / dot(&e, &e)
        }
        Region::Vertex(i) => {
            let r = sub(p, &q[1 + i]);
            dot(&r, &r)
        }
    }
}

/// Penalty terms of one vertex–triangle pair over the 12 DOFs (p, a, b, c).
#[derive(Debug, Clone)]
pub(crate) struct PairTerms {
    /// Vertex, then the triangle's three vertices.
    pub vertices: [usize; 4],
    pub energy: f64,
    pub gradient: SVector<f64, 12>,
    pub hessian: Option<SMatrix<f64, 12, 12>>,
}

/// Energy, distance, gradient and Hessian (if asked) of one pair's penalty.
pub(crate) type Penalty = (f64, f64, SVector<f64, 12>, Option<SMatrix<f64, 12, 12>>);

/// Energy, gradient and (optionally) Hessian of the penalty A κ/2 (d̂ − d)² of one pair, or
/// `None` when the pair is beyond d̂. Errors when the vertex lies on the triangle (passed through).
pub(crate) fn pair_terms(
    settings: &ContactSettings,
    weight: f64,
    x: &[Vector3<f64>; 4],
    with_hessian: bool,
) -> Result<Option<Penalty>, FeError> {
    let (region, d) = closest_region(&x[0], &[x[1], x[2], x[3]]);
    let d_hat = settings.activation();
    if d >= d_hat {
        return Ok(None);
    }
    if d <= 1e-9 * settings.offset {
        return Err(FeError::Settings(format!(
            "contact: a vertex reached a triangle (distance {d:.3e} mm): the surfaces interpenetrate"
        )));
    }
    let scale = weight * settings.stiffness;
    let energy = 0.5 * scale * (d_hat - d).powi(2);
    let (gradient, hessian) = if with_hessian {
        let (g, h) = distance_derivatives::<true>(region, x);
        let hess = (g * g.transpose() - h * (d_hat - d)) * scale;
        (-(d_hat - d) * scale * g, Some(hess))
    } else {
        let (g, _) = distance_derivatives::<false>(region, x);
        (-(d_hat - d) * scale * g, None)
    };
    Ok(Some((energy, d, gradient, hessian)))
}

/// ∇d and ∇²d of the distance of the region over the 12 DOFs.
fn distance_derivatives<const H: bool>(
    region: Region,
    x: &[Vector3<f64>; 4],
) -> (SVector<f64, 12>, SMatrix<f64, 12, 12>) {
    let q: [[Hd<12, H>; 3]; 4] = std::array::from_fn(|v| std::array::from_fn(|c| Hd::variable(3 * v + c, x[v][c])));
    let d = squared_distance(region, &q).sqrt();
    let g = SVector::<f64, 12>::from_fn(|i, _| d.g[i]);
    let h = if H { SMatrix::<f64, 12, 12>::from_fn(|i, j| d.h[i][j]) } else { SMatrix::zeros() };
    (g, h)
}

/// Penalty terms of all pairs closer than d̂ at the positions x, in (vertex, triangle) order.
pub(crate) fn contact_terms(
    geometry: &ContactGeometry,
    settings: &ContactSettings,
    x: &[Vector3<f64>],
    with_hessian: bool,
) -> Result<Vec<PairTerms>, FeError> {
    let pairs = close_pairs(geometry, x, settings.activation());
    let terms: Vec<Option<PairTerms>> = pairs
        .par_iter()
        .map(|&(v, t, _)| {
            let tri = geometry.triangles[t];
            let vertices = [v, tri[0], tri[1], tri[2]];
            let xs = vertices.map(|i| x[i]);
            Ok(pair_terms(settings, geometry.vertex_area[v], &xs, with_hessian)?
                .map(|(energy, _, gradient, hessian)| PairTerms { vertices, energy, gradient, hessian }))
        })
        .collect::<Result<_, FeError>>()?;
    Ok(terms.into_iter().flatten().collect())
}
