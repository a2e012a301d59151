//! A medial surface made elsewhere (VTK, VTP, PLY, STL; e.g. 3D Slicer's skeleton tool):
//! cleaned, oriented, remeshed to the target edge and tagged like an extracted one.
//!
//! Cleaning merges duplicate vertices (STL has no shared vertices), drops degenerate
//! triangles, rejects non-manifold input, makes each connected piece consistently
//! oriented and then turns it so its normals face the aorta (n · (e_r + axis) > 0 on
//! average, the side of the sinus and the aorta in the open state). Boundary vertices are
//! classified by geometry: of the boundary points at about the same angle about the
//! valve axis, the lower ones (toward the ventricle) are the hinge, the upper ones the
//! free edge; where the class changes along a loop lies a commissure. Leaflet ids come
//! from the nearest leaflet voxel of the segmentation.

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::path::Path;

use nalgebra::Point3;
use vt_mesh::{BoundaryTag, TriMesh, TriangleLocator};
use vt_observe::{Observer, Stage};
use vt_volume::LabelVolume;

use crate::axis::{estimate_axis, ValveAxis};
use crate::extract::{assemble, check_thickness, MedialSurface, Patch};
use crate::remesh::{Projector, Remesher};
use crate::{MedialError, MedialParams};

const HINGE: u8 = 1;
const FREE: u8 = 2;

/// Reads, cleans, remeshes and tags the surface in `path` (see the module docs).
pub fn import_medial_surface(
    path: &Path,
    seg: &LabelVolume,
    labels: &[u16],
    thickness_mm: f64,
    params: &MedialParams,
    observer: &dyn Observer,
) -> Result<MedialSurface, MedialError> {
    params.validate()?;
    check_thickness(thickness_mm)?;
    let err = |reason: String| MedialError::Import { path: path.display().to_string(), reason };
    let stage = Stage::start(observer, "medial import", 3);
    let input = vt_mesh::read_mesh(path).map_err(|e| err(e.to_string()))?;
    let axis = match params.axis {
        Some(a) => a,
        None => estimate_axis(seg, labels)?,
    };
    let (pos, tris) = clean(&input, params.edge_mm).map_err(err)?;
    let components = oriented_components(&pos, &tris).map_err(err)?;
    stage.progress(1);
    let mut parts = Vec::new();
    for comp in components {
        let mut comp = comp;
        orient_to_aorta(&pos, &mut comp, &axis);
        parts.push(remesh_component(&pos, &comp, &axis, seg, labels, params).map_err(err)?);
    }
    stage.progress(2);
    let mesh = assemble(parts, thickness_mm)?;
    stage.progress(3);
    Ok(MedialSurface { mesh, axis })
}

/// Merged vertices (tolerance 10⁻⁶ of the bounding-box diagonal) and the non-degenerate
/// triangles, with a manifold check.
/// Vertices and triangles of a surface.
type Soup = (Vec<Point3<f64>>, Vec<[u32; 3]>);

fn clean(input: &TriMesh, edge: f64) -> Result<Soup, String> {
    let (lo, hi) = input.bounding_box().ok_or("the surface has no vertex")?;
    let tol = ((hi - lo).norm() * 1e-6).max(1e-9);
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut pos = Vec::new();
    let remap: Vec<u32> = input
        .vertices
        .iter()
        .map(|p| {
            let key = [p.x, p.y, p.z].map(|c| (c / tol).round() as i64);
            *index.entry(key).or_insert_with(|| {
                pos.push(*p);
                (pos.len() - 1) as u32
            })
        })
        .collect();
    let min_area = 1e-8 * edge * edge;
    let mut seen = std::collections::HashSet::new();
    let tris: Vec<[u32; 3]> = input
        .triangles
        .iter()
        .map(|t| t.map(|v| remap[v as usize]))
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .filter(|t| {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            (b - a).cross(&(c - a)).norm() / 2.0 > min_area
        })
        .filter(|t| {
            let mut k = *t;
            k.sort_unstable();
            seen.insert(k)
        })
        .collect();
    if tris.is_empty() {
        return Err("no non-degenerate triangle".into());
    }
    let mut edge_count: BTreeMap<[u32; 2], usize> = BTreeMap::new();
    for t in &tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edge_count.entry([a.min(b), a.max(b)]).or_default() += 1;
        }
    }
    if let Some((e, n)) = edge_count.iter().find(|(_, &n)| n > 2) {
        return Err(format!(
            "non-manifold edge between vertices {} and {} is shared by {n} triangles; expected a manifold surface \
             (each edge in at most 2 triangles)",
            e[0], e[1]
        ));
    }
    Ok((pos, tris))
}

/// Connected pieces (by shared edges), each made consistently oriented by flipping
/// triangles against their first-reached neighbour; a non-orientable piece is an error.
fn oriented_components(pos: &[Point3<f64>], tris: &[[u32; 3]]) -> Result<Vec<Vec<[u32; 3]>>, String> {
    let mut by_edge: HashMap<[u32; 2], Vec<usize>> = HashMap::new();
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            by_edge.entry([a.min(b), a.max(b)]).or_default().push(t);
        }
    }
    let has_directed = |tri: &[u32; 3], a: u32, b: u32| (0..3).any(|k| tri[k] == a && tri[(k + 1) % 3] == b);
    let mut oriented: Vec<Option<[u32; 3]>> = vec![None; tris.len()];
    let mut comps = Vec::new();
    for seed in 0..tris.len() {
        if oriented[seed].is_some() {
            continue;
        }
        oriented[seed] = Some(tris[seed]);
        let mut comp = vec![seed];
        let mut queue = VecDeque::from([seed]);
        while let Some(t) = queue.pop_front() {
            let tri = oriented[t].ok_or("orientation walk lost a triangle")?;
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                for &n in &by_edge[&[a.min(b), a.max(b)]] {
                    if n == t {
                        continue;
                    }
                    // A consistent neighbour runs the shared edge b → a.
                    let want =
                        if has_directed(&tris[n], b, a) { tris[n] } else { [tris[n][0], tris[n][2], tris[n][1]] };
                    match oriented[n] {
                        None => {
                            oriented[n] = Some(want);
                            comp.push(n);
                            queue.push_back(n);
                        }
                        Some(o) if !has_directed(&o, b, a) => {
                            return Err(format!("the surface is not orientable near vertex {a} (a Möbius-like strip)"));
                        }
                        Some(_) => {}
                    }
                }
            }
        }
        comp.sort_unstable();
        comps.push(comp.iter().map(|&t| oriented[t].unwrap_or(tris[t])).collect());
    }
    let _ = pos;
    Ok(comps)
}

/// Flips a piece whose area-weighted normals face the orifice and the ventricle.
fn orient_to_aorta(pos: &[Point3<f64>], comp: &mut [[u32; 3]], axis: &ValveAxis) {
    let facing: f64 = comp
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            let centre = Point3::from((a.coords + b.coords + c.coords) / 3.0);
            let out = axis.radial(axis.to_cylindrical(&centre).angle) + axis.direction.into_inner();
            (b - a).cross(&(c - a)).dot(&out)
        })
        .sum();
    if facing < 0.0 {
        for t in comp.iter_mut() {
            t.swap(1, 2);
        }
    }
}

/// A piece's own vertices and triangles (renumbered).
fn compact(pos: &[Point3<f64>], comp: &[[u32; 3]]) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let mut map: HashMap<u32, u32> = HashMap::new();
    let mut out = Vec::new();
    let tris = comp
        .iter()
        .map(|t| {
            t.map(|v| {
                *map.entry(v).or_insert_with(|| {
                    out.push(pos[v as usize]);
                    (out.len() - 1) as u32
                })
            })
        })
        .collect();
    (out, tris)
}

/// Boundary loops of a manifold piece, each as a vertex cycle.
fn boundary_loops(n: usize, tris: &[[u32; 3]]) -> Result<Vec<Vec<u32>>, String> {
    let mesh = TriMesh::new(vec![Point3::origin(); n], tris.to_vec(), 0).map_err(|e| e.to_string())?;
    mesh.boundary_loops().map_err(|e| e.to_string())
}

/// Curve bits per vertex: hinge, free edge, or both at a commissure (see the module docs).
fn classify_boundary(pos: &[Point3<f64>], loops: &[Vec<u32>], axis: &ValveAxis) -> Vec<u8> {
    let mut mask = vec![0u8; pos.len()];
    for lp in loops {
        let cyl: Vec<_> = lp.iter().map(|&v| axis.to_cylindrical(&pos[v as usize])).collect();
        let window = 3f64.to_radians();
        let raw: Vec<u8> = (0..lp.len())
            .map(|i| {
                let near = cyl.iter().filter(|c| {
                    let d = (c.angle - cyl[i].angle).rem_euclid(std::f64::consts::TAU);
                    d.min(std::f64::consts::TAU - d) <= window
                });
                let (lo, hi) =
                    near.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| (l.min(c.height), h.max(c.height)));
                if cyl[i].height <= 0.5 * (lo + hi) {
                    HINGE
                } else {
                    FREE
                }
            })
            .collect();
        let n = lp.len();
        // Majority of 5 along the loop removes single-vertex flicker.
        let smooth: Vec<u8> = (0..n)
            .map(|i| {
                let hinge = (0..5).filter(|k| raw[(i + n + k - 2) % n] == HINGE).count();
                if hinge >= 3 {
                    HINGE
                } else {
                    FREE
                }
            })
            .collect();
        for i in 0..n {
            let prev = smooth[(i + n - 1) % n];
            mask[lp[i] as usize] = if prev != smooth[i] { HINGE | FREE } else { smooth[i] };
        }
    }
    mask
}

/// The input piece as a projection target: nearest surface point, nearest point on the
/// boundary segments of a class.
struct ImportSurface {
    locator: TriangleLocator,
    segments: Vec<(Point3<f64>, Point3<f64>, u8)>,
}

impl Projector for ImportSurface {
    fn surface(&self, p: &Point3<f64>) -> Point3<f64> {
        self.locator.nearest(p, 1.0).or_else(|| self.locator.nearest(p, 1e3)).map_or(*p, |x| x.2)
    }

    fn curve(&self, p: &Point3<f64>, curve: u8) -> Point3<f64> {
        let mut best = (f64::INFINITY, *p);
        for (a, b, class) in &self.segments {
            if class & curve == 0 {
                continue;
            }
            let ab = b - a;
            let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-300)).clamp(0.0, 1.0);
            let q = a + ab * t;
            let d = (p - q).norm_squared();
            if d < best.0 {
                best = (d, q);
            }
        }
        best.1
    }
}

fn remesh_component(
    all: &[Point3<f64>],
    comp: &[[u32; 3]],
    axis: &ValveAxis,
    seg: &LabelVolume,
    labels: &[u16],
    params: &MedialParams,
) -> Result<Patch, String> {
    let (pos, tris) = compact(all, comp);
    let loops = boundary_loops(pos.len(), &tris)?;
    if loops.is_empty() {
        return Err("a closed piece has no hinge or free edge; expected open leaflet surfaces".into());
    }
    let mask = classify_boundary(&pos, &loops, axis);
    let piece = TriMesh::new(pos.clone(), tris.clone(), 0).map_err(|e| e.to_string())?;
    let segments = loops
        .iter()
        .flat_map(|lp| (0..lp.len()).map(move |i| (lp[i], lp[(i + 1) % lp.len()])))
        .map(|(a, b)| {
            let (ma, mb) = (mask[a as usize], mask[b as usize]);
            let class = if ma & mb != 0 { ma & mb } else { ma | mb };
            (pos[a as usize], pos[b as usize], class)
        })
        .collect();
    let target =
        ImportSurface { locator: TriangleLocator::new(&piece, params.edge_mm).map_err(|e| e.to_string())?, segments };
    let mut remesher = Remesher::new(pos, mask, tris, &target, params.edge_mm);
    remesher.run(params.remesh_iterations + 4);
    let (pos, tris, mask) = remesher.finish();
    let tri_labels = tris
        .iter()
        .map(|t| {
            let c = Point3::from(t.iter().fold(nalgebra::Vector3::zeros(), |s, &v| s + pos[v as usize].coords) / 3.0);
            nearest_label(seg, labels, &c)
        })
        .collect::<Result<Vec<u16>, String>>()?;
    Ok(Patch {
        labels: tri_labels,
        tags: mask
            .iter()
            .map(|&m| match m {
                0 => BoundaryTag::Interior,
                FREE => BoundaryTag::FreeEdge,
                _ => BoundaryTag::Attached,
            })
            .collect(),
        commissure: mask.iter().map(|&m| m == HINGE | FREE).collect(),
        pos,
        tris,
    })
}

/// The label of the nearest leaflet voxel within 5 mm of `p`.
fn nearest_label(seg: &LabelVolume, labels: &[u16], p: &Point3<f64>) -> Result<u16, String> {
    let g = seg.geometry();
    let v = g.world_to_voxel(p);
    let reach = 5.0;
    let half = [0, 1, 2].map(|a| (reach / g.spacing[a]).ceil() as i64);
    let centre = [v.x.round() as i64, v.y.round() as i64, v.z.round() as i64];
    let mut best: Option<(f64, u16)> = None;
    for k in (centre[2] - half[2]).max(0)..=(centre[2] + half[2]).min(g.dims[2] as i64 - 1) {
        for j in (centre[1] - half[1]).max(0)..=(centre[1] + half[1]).min(g.dims[1] as i64 - 1) {
            for i in (centre[0] - half[0]).max(0)..=(centre[0] + half[0]).min(g.dims[0] as i64 - 1) {
                let l = *seg.get(i as usize, j as usize, k as usize);
                if l == 0 || !labels.contains(&l) {
                    continue;
                }
                let w = g.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64));
                let d = (w - p).norm_squared();
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, l));
                }
            }
        }
    }
    best.map(|b| b.1).ok_or_else(|| format!("no leaflet voxel within {reach} mm of surface point {p:?}"))
}
