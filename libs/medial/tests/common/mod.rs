//! Shared helpers of the phantom tests: case generation and comparison with the truth.
#![allow(dead_code)]

use std::path::PathBuf;

use nalgebra::Point3;
use vt_mesh::{BoundaryTag, TriMesh, TriangleLocator};
use vt_phantom::{Age, CaseSpec, ImageSize, ValveType};
use vt_volume::LabelVolume;

/// A written phantom case: its segmentation, labels, thickness and true open mid-surface.
pub struct PhantomCase {
    pub name: String,
    pub dir: tempfile::TempDir,
    pub manifest: PathBuf,
    pub seg: LabelVolume,
    pub labels: Vec<u16>,
    pub thickness: f64,
    pub truth: TriMesh,
}

pub fn make_case(valve: ValveType, age: Age, modality: vt_case::Modality) -> PhantomCase {
    let dir = tempfile::tempdir().unwrap();
    let spec = CaseSpec { valve, age, modality, seed: 3, size: ImageSize::Small };
    let written = vt_phantom::write_case(&spec, dir.path(), &vt_observe::Silent).unwrap();
    let (case, _) = vt_case::Case::load(&written.manifest).unwrap();
    let seg = case.read_open_segmentation().unwrap();
    let labels: Vec<u16> = case.manifest.leaflet_labels.values().copied().collect();
    let thickness = vt_case::effective_thickness_mm(&case.manifest);
    let truth = vt_mesh::read_mesh(dir.path().join("truth/open_midsurface.vtk")).unwrap();
    PhantomCase { name: spec.case_id(), manifest: written.manifest, dir, seg, labels, thickness, truth }
}

fn centroid(m: &TriMesh, t: usize) -> Point3<f64> {
    let [a, b, c] = m.corners(t);
    Point3::from((a.coords + b.coords + c.coords) / 3.0)
}

/// Area-weighted samples (the centroids of each triangle's 4 midpoint sub-triangles).
fn samples(m: &TriMesh) -> Vec<(Point3<f64>, f64)> {
    let mut out = Vec::new();
    for t in 0..m.triangles.len() {
        let [a, b, c] = m.corners(t);
        let (ab, bc, ca) = (nalgebra::center(&a, &b), nalgebra::center(&b, &c), nalgebra::center(&c, &a));
        let area = m.triangle_area(t) / 4.0;
        for [p, q, r] in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]] {
            out.push((Point3::from((p.coords + q.coords + r.coords) / 3.0), area));
        }
    }
    out
}

fn directed(from: &TriMesh, to: &TriMesh) -> Vec<(f64, f64)> {
    let loc = TriangleLocator::new(to, 1.0).unwrap();
    samples(from).into_iter().map(|(p, w)| (nearest(&loc, &p).map_or(50.0, |x| x.1), w)).collect()
}

/// Nearest triangle, trying a short reach first (long reaches scan many cells).
fn nearest(loc: &TriangleLocator, p: &Point3<f64>) -> Option<(usize, f64, Point3<f64>)> {
    loc.nearest(p, 1.0).or_else(|| loc.nearest(p, 50.0))
}

fn weighted_percentile(mut v: Vec<(f64, f64)>, q: f64) -> f64 {
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = v.iter().map(|x| x.1).sum();
    let mut acc = 0.0;
    for (d, w) in &v {
        acc += w;
        if acc >= q * total {
            return *d;
        }
    }
    v.last().map_or(0.0, |x| x.0)
}

/// Symmetric, area-weighted mean distance and HD95 (max of the two directed 95th percentiles).
pub fn surface_distance(a: &TriMesh, b: &TriMesh) -> (f64, f64) {
    let (ab, ba) = (directed(a, b), directed(b, a));
    let sum = |v: &[(f64, f64)]| v.iter().map(|x| x.0 * x.1).sum::<f64>();
    let wsum = |v: &[(f64, f64)]| v.iter().map(|x| x.1).sum::<f64>();
    let mean = (sum(&ab) + sum(&ba)) / (wsum(&ab) + wsum(&ba));
    (mean, weighted_percentile(ab, 0.95).max(weighted_percentile(ba, 0.95)))
}

/// Fraction of the extracted boundary vertices whose tag equals the nearest true boundary vertex's.
pub fn boundary_agreement(mesh: &TriMesh, truth: &TriMesh) -> f64 {
    let truth_b: Vec<usize> =
        (0..truth.vertices.len()).filter(|&v| truth.boundary[v] != BoundaryTag::Interior).collect();
    let mine: Vec<usize> = (0..mesh.vertices.len()).filter(|&v| mesh.boundary[v] != BoundaryTag::Interior).collect();
    let ok = mine
        .iter()
        .filter(|&&v| {
            let p = mesh.vertices[v];
            let nearest = truth_b
                .iter()
                .min_by(|&&a, &&b| (truth.vertices[a] - p).norm().total_cmp(&(truth.vertices[b] - p).norm()))
                .unwrap();
            truth.boundary[*nearest] == mesh.boundary[v]
        })
        .count();
    ok as f64 / mine.len() as f64
}

/// Area fraction of the extracted mesh whose leaflet id equals the nearest true triangle's;
/// and the area-weighted mean cosine between the normals.
pub fn leaflet_and_normal_agreement(mesh: &TriMesh, truth: &TriMesh) -> (f64, f64) {
    let loc = TriangleLocator::new(truth, 1.0).unwrap();
    let (mut same, mut cos, mut total) = (0.0, 0.0, 0.0);
    for t in 0..mesh.triangles.len() {
        let a = mesh.triangle_area(t);
        let (nt, _, _) = nearest(&loc, &centroid(mesh, t)).unwrap();
        if truth.leaflet[nt] == mesh.leaflet[t] {
            same += a;
        }
        cos += a * mesh.triangle_normal(t).dot(&loc.normal(nt));
        total += a;
    }
    (same / total, cos / total)
}

/// Fraction of edges within ±25 % of the target.
pub fn edges_within(mesh: &TriMesh, target: f64) -> f64 {
    let e = mesh.edge_lengths();
    e.iter().filter(|&&l| (l - target).abs() <= 0.25 * target).count() as f64 / e.len() as f64
}

/// Dice of the leaflet (non-zero) voxels of two label maps on one grid.
pub fn dice(a: &LabelVolume, b: &LabelVolume) -> f64 {
    let (mut both, mut na, mut nb) = (0usize, 0usize, 0usize);
    for (&x, &y) in a.data().iter().zip(b.data()) {
        na += (x != 0) as usize;
        nb += (y != 0) as usize;
        both += (x != 0 && x == y) as usize;
    }
    2.0 * both as f64 / (na + nb) as f64
}

/// The quality and agreement numbers of one extracted mesh against the truth.
#[derive(Debug)]
pub struct Report {
    pub mean: f64,
    pub hd95: f64,
    pub tags: f64,
    pub ids: f64,
    pub normals: f64,
    pub min_angle: f64,
    pub within: f64,
    pub dice: f64,
    pub loops: usize,
    pub oriented: bool,
}

pub fn evaluate(mesh: &TriMesh, truth: &TriMesh, seg: &LabelVolume, thickness: f64, edge: f64) -> Report {
    let (mean, hd95) = surface_distance(mesh, truth);
    let (ids, normals) = leaflet_and_normal_agreement(mesh, truth);
    let stats = mesh.stats().unwrap();
    let raster = vt_mesh::rasterise_shell_labels(mesh, thickness, seg.geometry()).unwrap();
    Report {
        mean,
        hd95,
        tags: boundary_agreement(mesh, truth),
        ids,
        normals,
        min_angle: stats.min_angle_deg,
        within: edges_within(mesh, edge),
        dice: dice(&raster, seg),
        loops: stats.boundary_loops,
        oriented: mesh.is_consistently_oriented().unwrap(),
    }
}

impl Report {
    /// The names of the thresholds this report misses (`leaflets` patches expected).
    pub fn failures(&self, leaflets: usize) -> Vec<&'static str> {
        [
            ("mean < 0.25 mm", self.mean < 0.25),
            ("HD95 < 0.6 mm", self.hd95 < 0.6),
            ("boundary tags ≥ 95 %", self.tags >= 0.95),
            ("leaflet ids ≥ 99 %", self.ids >= 0.99),
            ("normals toward the aorta", self.normals > 0.9),
            ("min angle ≥ 20°", self.min_angle >= 20.0),
            ("95 % of edges within ±25 %", self.within >= 0.95),
            ("Dice ≥ 0.8", self.dice >= 0.8),
            ("one boundary loop per leaflet", self.loops == leaflets),
            ("consistently oriented", self.oriented),
        ]
        .into_iter()
        .filter(|c| !c.1)
        .map(|c| c.0)
        .collect()
    }
}
