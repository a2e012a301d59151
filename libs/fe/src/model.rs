//! The shell model of a leaflet mesh: topology (edge neighbours of every face), reference
//! data per face and the evaluation of all element terms at a current configuration.

use std::collections::HashMap;

use nalgebra::{Matrix3x2, SMatrix, SVector, Vector3};
use rayon::prelude::*;
use vt_mesh::{BoundaryTag, TriMesh};

use crate::bending::{BendingReference, EdgeKind};
use crate::contact::{contact_terms, ContactSettings};
use crate::contact_search::{close_pairs, step_limit, ContactGeometry};
use crate::material::LeeSacks;
use crate::membrane::MembraneReference;
use crate::pressure::{pressure_force, pressure_stiffness};
use crate::system::{Assembled, System};
use crate::FeError;

/// Rotational support of boundary edges whose two vertices are both `Attached`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AnnulusSupport {
    /// Moment free (FEBio `zero displacement` on shells without `zero shell displacement`).
    #[default]
    Hinged,
    /// Rotation about the edge held at the reference (ghost neighbour with the reference normal).
    Clamped,
}

/// A plane of mirror symmetry of the model: boundary edges lying in it get a mirrored ghost
/// neighbour (zero slope across the plane), as needed for symmetric sub-models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymmetryPlane {
    pub point: Vector3<f64>,
    pub normal: Vector3<f64>,
}

/// Physical settings of the shell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShellSettings {
    /// Uniform thickness h [mm].
    pub thickness: f64,
    pub material: LeeSacks,
    /// Kirchhoff–Love bending on (true) or a pure membrane (false).
    pub bending: bool,
    pub annulus: AnnulusSupport,
    /// Mid-surface contact (between leaflets and within a leaflet away from its neighbourhood);
    /// `None` (the default) turns it off.
    pub contact: Option<ContactSettings>,
}

impl Default for ShellSettings {
    /// Adult defaults of the paper (h = 1.2 mm, Lee–Sacks), bending on, hinged annulus, no contact.
    fn default() -> Self {
        ShellSettings {
            thickness: 1.2,
            material: LeeSacks::default(),
            bending: true,
            annulus: AnnulusSupport::Hinged,
            contact: None,
        }
    }
}

#[derive(Debug, Clone)]
pub(crate) struct Face {
    /// Stencil: face vertices (0..3) and the vertices across edges 0..3 (`None` on boundaries).
    pub stencil: [Option<usize>; 6],
    pub membrane: MembraneReference,
    pub bending: Option<BendingReference>,
}

/// Per-face contribution: internal minus external force over the 6-slot stencil (slots
/// without a vertex are zero). The 18×18 tangents (exact: not symmetric under pressure) are
/// written into a separate buffer that is reused between evaluations (they are large: no
/// copies, no allocation).
#[derive(Debug, Clone)]
pub(crate) struct FaceTerms {
    pub energy: f64,
    pub force: SVector<f64, 18>,
    /// Sum of the magnitudes of the force parts (internal, pressure, bending) per DOF: the
    /// scale of the forces that cancel in the residual.
    pub magnitude: SVector<f64, 18>,
}

/// Output quantities of one face in the current configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceState {
    /// 3D deformation gradient in world axes, F = F₂D Eᵀ + λ3 n N̄ᵀ (thickness stretch included).
    pub deformation_gradient: nalgebra::Matrix3<f64>,
    /// Green–Lagrange strain in world axes of the reference (thickness component along N̄).
    pub green_lagrange: nalgebra::Matrix3<f64>,
    /// Current area / reference area.
    pub areal_stretch: f64,
}

impl FaceState {
    /// Effective strain √(E′:E′), E′ = E − tr(E)/3 I, of the 3D Green–Lagrange tensor (the
    /// paper's definition, thickness component included, no ⅔ factor).
    pub fn effective_strain(&self) -> f64 {
        let e = &self.green_lagrange;
        (e - nalgebra::Matrix3::identity() * (e.trace() / 3.0)).norm()
    }
}

/// A leaflet mesh prepared for the solver.
#[derive(Debug, Clone)]
pub struct ShellModel {
    pub(crate) reference: Vec<Vector3<f64>>,
    pub(crate) faces: Vec<Face>,
    pub(crate) settings: ShellSettings,
    pub(crate) boundary: Vec<BoundaryTag>,
    pub(crate) contact: Option<(ContactSettings, ContactGeometry)>,
}

impl ShellModel {
    /// Builds topology and reference data. The mesh must be an edge-manifold, consistently
    /// oriented triangle mesh (each interior edge used once in each direction).
    pub fn new(mesh: &TriMesh, settings: ShellSettings) -> Result<Self, FeError> {
        Self::with_symmetry(mesh, settings, &[])
    }

    /// As [`ShellModel::new`], with boundary edges on the given symmetry planes mirrored.
    pub fn with_symmetry(mesh: &TriMesh, settings: ShellSettings, planes: &[SymmetryPlane]) -> Result<Self, FeError> {
        mesh.validate().map_err(|e| FeError::Mesh(e.to_string()))?;
        settings.material.validate()?;
        if !(settings.thickness.is_finite() && settings.thickness > 0.0) {
            return Err(FeError::Settings(format!("thickness must be > 0 mm, got {}", settings.thickness)));
        }
        let reference: Vec<Vector3<f64>> = mesh.vertices.iter().map(|p| p.coords).collect();
        let tris: Vec<[usize; 3]> = mesh.triangles.iter().map(|t| t.map(|v| v as usize)).collect();
        let mut directed: HashMap<(usize, usize), usize> = HashMap::with_capacity(3 * tris.len());
        for (f, t) in tris.iter().enumerate() {
            for i in 0..3 {
                let edge = (t[(i + 1) % 3], t[(i + 2) % 3]);
                if directed.insert(edge, f).is_some() {
                    return Err(FeError::Mesh(format!(
                        "edge {edge:?} is used twice in the same direction (triangle {f}): the mesh is \
                         non-manifold or inconsistently oriented"
                    )));
                }
            }
        }
        let (alpha, beta) = settings.material.plane_stress_lame()?;
        let extent = reference.iter().fold(0.0f64, |m, p| m.max(p.amax())).max(1e-300);
        for plane in planes {
            if plane.normal.norm().is_nan() || plane.normal.norm() == 0.0 {
                return Err(FeError::Settings(format!("symmetry plane normal {:?} is zero", plane.normal)));
            }
        }
        let on_plane = |v: usize| {
            planes.iter().find(|pl| ((reference[v] - pl.point).dot(&pl.normal.normalize())).abs() <= 1e-9 * extent)
        };
        let mut faces = Vec::with_capacity(tris.len());
        for (f, t) in tris.iter().enumerate() {
            let x = t.map(|v| reference[v]);
            let membrane = MembraneReference::new(x).ok_or(FeError::DegenerateTriangle { triangle: f })?;
            let mut stencil = [Some(t[0]), Some(t[1]), Some(t[2]), None, None, None];
            let mut kinds = [EdgeKind::Free; 3];
            let normal = (x[1] - x[0]).cross(&(x[2] - x[0])).normalize();
            for i in 0..3 {
                let (a, b) = (t[(i + 1) % 3], t[(i + 2) % 3]);
                if let Some(&g) = directed.get(&(b, a)) {
                    let opposite = tris[g].iter().copied().find(|&v| v != a && v != b);
                    stencil[3 + i] = opposite;
                    kinds[i] = EdgeKind::Interior;
                } else if let Some(plane) = on_plane(a).filter(|pl| on_plane(b) == Some(*pl)) {
                    kinds[i] = EdgeKind::Mirror { plane_normal: plane.normal.normalize() };
                } else if settings.annulus == AnnulusSupport::Clamped
                    && mesh.boundary[a] == BoundaryTag::Attached
                    && mesh.boundary[b] == BoundaryTag::Attached
                {
                    kinds[i] = EdgeKind::Clamped { ghost: normal };
                }
            }
            let bending = if settings.bending {
                let xs: [Vector3<f64>; 6] = std::array::from_fn(|s| reference[stencil[s].unwrap_or(t[s % 3])]);
                Some(
                    BendingReference::new(&xs, kinds, settings.thickness, alpha, beta)
                        .ok_or(FeError::DegenerateTriangle { triangle: f })?,
                )
            } else {
                None
            };
            if !settings.bending {
                stencil[3..].fill(None);
            }
            faces.push(Face { stencil, membrane, bending });
        }
        let contact = match settings.contact {
            Some(c) => {
                c.validate()?;
                Some((c, ContactGeometry::new(&reference, tris, mesh.leaflet.clone(), &c)))
            }
            None => None,
        };
        Ok(ShellModel { reference, faces, settings, boundary: mesh.boundary.clone(), contact })
    }

    pub fn vertex_count(&self) -> usize {
        self.reference.len()
    }

    pub fn reference_positions(&self) -> &[Vector3<f64>] {
        &self.reference
    }

    pub fn boundary(&self) -> &[BoundaryTag] {
        &self.boundary
    }

    pub fn settings(&self) -> &ShellSettings {
        &self.settings
    }

    /// Element terms of all faces, computed in parallel and returned in face order; with
    /// `tangents`, each face's tangent is written to its slot of that buffer.
    pub(crate) fn face_terms(
        &self,
        x: &[Vector3<f64>],
        pressure: f64,
        tangents: Option<&mut Vec<SMatrix<f64, 18, 18>>>,
    ) -> Result<Vec<FaceTerms>, FeError> {
        match tangents {
            Some(buffer) => {
                buffer.resize(self.faces.len(), SMatrix::zeros());
                self.faces
                    .par_iter()
                    .zip(buffer.par_iter_mut())
                    .enumerate()
                    .map(|(f, (face, k))| self.one_face(f, face, x, pressure, Some(k)))
                    .collect()
            }
            None => {
                self.faces.par_iter().enumerate().map(|(f, face)| self.one_face(f, face, x, pressure, None)).collect()
            }
        }
    }

    /// Face terms and contact terms assembled into the free residual (and tangent values). The
    /// sparse pattern grows when contact couples new vertices (hence `&mut System`).
    pub(crate) fn assemble(
        &self,
        system: &mut System,
        x: &[Vector3<f64>],
        pressure: f64,
        with_tangent: bool,
    ) -> Result<Assembled, FeError> {
        let mut tangents = std::mem::take(&mut system.tangents);
        let terms = self.face_terms(x, pressure, with_tangent.then_some(&mut tangents))?;
        let pairs = match &self.contact {
            Some((settings, geometry)) => contact_terms(geometry, settings, x, with_tangent)?,
            None => Vec::new(),
        };
        if let (true, Some((settings, geometry))) = (with_tangent, &self.contact) {
            if !system.has_couplings(&pairs) {
                let wide = close_pairs(geometry, x, 1.25 * settings.activation());
                let quads = wide.iter().map(|&(v, t, _)| {
                    let tri = geometry.triangles[t];
                    [v, tri[0], tri[1], tri[2]]
                });
                system.grow_pattern(self, quads.chain(pairs.iter().map(|p| p.vertices)));
            }
        }
        let mut assembled = system.assemble(self, &terms, with_tangent.then_some(&tangents[..]));
        system.tangents = tangents;
        system.add_contact(&mut assembled, &pairs)?;
        Ok(assembled)
    }

    /// Largest factor α ≤ 1 of the free-DOF step `d` (scaled by `scale` into the positions x
    /// where contact is evaluated) that keeps every contact distance from closing by more than
    /// the step fraction; 1 without contact.
    pub(crate) fn contact_step_limit(&self, system: &System, x: &[Vector3<f64>], d: &[f64], scale: f64) -> f64 {
        let Some((settings, geometry)) = &self.contact else { return 1.0 };
        let mut step = vec![Vector3::zeros(); x.len()];
        system.add_free(&mut step, d, scale);
        step_limit(geometry, settings, x, &step)
    }

    /// Minimum distance over admissible vertex–triangle pairs closer than `radius` at x
    /// (`None` without contact or without such pairs): the contact gap measure of the tests.
    pub fn min_contact_distance(&self, x: &[Vector3<f64>], radius: f64) -> Option<f64> {
        let (_, geometry) = self.contact.as_ref()?;
        let pairs = close_pairs(geometry, x, radius);
        pairs.iter().map(|p| p.2).reduce(f64::min)
    }

    /// The smallest pair distance below `limit` at x (None: none, or no contact). Pairs whose
    /// four vertices are all prescribed do not count: the boundary condition moves them
    /// together (e.g. neighbouring commissure vertices of a contracting annulus), contact
    /// cannot act on them and no time step removes them.
    pub(crate) fn contact_violation(&self, x: &[Vector3<f64>], dof_to_free: &[u32], limit: f64) -> Option<f64> {
        let (_, geometry) = self.contact.as_ref()?;
        let free = |v: usize| (0..3).any(|c| dof_to_free[3 * v + c] != u32::MAX);
        let pairs = close_pairs(geometry, x, limit);
        pairs
            .iter()
            .filter(|&&(v, t, _)| free(v) || geometry.triangles[t].iter().any(|&w| free(w)))
            .map(|p| p.2)
            .reduce(f64::min)
    }

    /// The contact's penetration tolerance and the distance (1 − tolerance) ξ below which a
    /// dynamic step is rejected.
    pub(crate) fn penetration_limit(&self) -> Option<(f64, f64)> {
        let (settings, _) = self.contact.as_ref()?;
        Some((settings.penetration_tolerance, (1.0 - settings.penetration_tolerance) * settings.offset))
    }

    /// Number of vertex–triangle pairs of *different* leaflets inside the activation distance
    /// at x (0 without contact): leaflets coapt when this is > 0.
    pub fn coapting_pairs(&self, x: &[Vector3<f64>]) -> usize {
        let Some((settings, geometry)) = &self.contact else { return 0 };
        let pairs = close_pairs(geometry, x, settings.activation());
        pairs.iter().filter(|&&(v, t, _)| geometry.vertex_leaflet[v].is_some_and(|l| l != geometry.leaflet[t])).count()
    }

    /// Reference area [mm²] of the vertices in contact with another leaflet at x: the lumped
    /// area (⅓ of the adjacent triangles) of every vertex that has a pair with a triangle of a
    /// different leaflet inside the activation distance (0 without contact).
    pub fn coaptation_area(&self, x: &[Vector3<f64>]) -> f64 {
        let Some((settings, geometry)) = &self.contact else { return 0.0 };
        let mut coapting = vec![false; x.len()];
        for (v, t, _) in close_pairs(geometry, x, settings.activation()) {
            coapting[v] |= geometry.vertex_leaflet[v].is_some_and(|l| l != geometry.leaflet[t]);
        }
        coapting.iter().zip(&geometry.vertex_area).filter(|(c, _)| **c).map(|(_, a)| a).sum()
    }

    fn one_face(
        &self,
        f: usize,
        face: &Face,
        x: &[Vector3<f64>],
        pressure: f64,
        tangent: Option<&mut SMatrix<f64, 18, 18>>,
    ) -> Result<FaceTerms, FeError> {
        let with_tangent = tangent.is_some();
        let tri: [Vector3<f64>; 3] = std::array::from_fn(|s| x[face.stencil[s].unwrap_or(0)]);
        let h = self.settings.thickness;
        let mem = face
            .membrane
            .evaluate(&self.settings.material, h, &tri, with_tangent)
            .map_err(|source| FeError::Material { triangle: f, source })?;
        let mut force = SVector::<f64, 18>::zeros();
        let mut magnitude = SVector::<f64, 18>::zeros();
        let external = pressure_force(pressure, &tri);
        force.fixed_rows_mut::<9>(0).copy_from(&(mem.gradient - external));
        magnitude.fixed_rows_mut::<9>(0).copy_from(&(mem.gradient.abs() + external.abs()));
        let mut energy = mem.energy;
        let mut tangent = tangent;
        if let Some(k) = tangent.as_mut() {
            k.fill(0.0);
            // The exact (non-symmetric) load stiffness: see `System::factorize` for how it is solved.
            let exact = mem.hessian.unwrap_or_default() - pressure_stiffness(pressure, &tri);
            k.fixed_view_mut::<9, 9>(0, 0).copy_from(&exact);
        }
        if let Some(bending) = &face.bending {
            let xs: [Vector3<f64>; 6] = std::array::from_fn(|s| x[face.stencil[s].unwrap_or(0)]);
            let b = bending.evaluate(&xs, with_tangent);
            energy += b.energy;
            force += b.gradient;
            magnitude += b.gradient.abs();
            if let (Some(k), Some(kb)) = (tangent.as_mut(), b.hessian) {
                **k += kb;
            }
        }
        Ok(FaceTerms { energy, force, magnitude })
    }

    /// Deformation gradient, Green–Lagrange strain and areal stretch of every face.
    pub fn face_states(&self, x: &[Vector3<f64>]) -> Result<Vec<FaceState>, FeError> {
        self.faces
            .par_iter()
            .enumerate()
            .map(|(f, face)| {
                let tri: [Vector3<f64>; 3] = std::array::from_fn(|s| x[face.stencil[s].unwrap_or(0)]);
                let f2: Matrix3x2<f64> = face.membrane.deformation_gradient(&tri);
                let c = f2.transpose() * f2;
                let r = self
                    .settings
                    .material
                    .membrane_response(&c, None)
                    .map_err(|source| FeError::Material { triangle: f, source })?;
                let [e1, e2] = face.membrane.frame;
                let n_ref = e1.cross(&e2);
                let g1: Vector3<f64> = f2.column(0).into();
                let g2: Vector3<f64> = f2.column(1).into();
                let n_cur = g1.cross(&g2);
                let areal = n_cur.norm();
                let f3 = g1 * e1.transpose() + g2 * e2.transpose() + n_cur / areal * r.c33.sqrt() * n_ref.transpose();
                let green = (f3.transpose() * f3 - nalgebra::Matrix3::identity()) * 0.5;
                Ok(FaceState { deformation_gradient: f3, green_lagrange: green, areal_stretch: areal })
            })
            .collect()
    }
}
