//! From a label map to the tagged, meshed mid-surface of every leaflet.

use nalgebra::Point3;
use vt_mesh::{BoundaryTag, DataArray, TriMesh};
use vt_observe::{Observer, Stage};
use vt_volume::LabelVolume;

use crate::axis::{estimate_axis, ValveAxis};
use crate::remesh::Remesher;
use crate::sheet::sample_sheet;
use crate::surface::{LeafletSurface, SurfaceSettings, LEFT, LOWER, RIGHT, UPPER};
use crate::{MedialError, MedialParams};

/// A tagged mid-surface mesh and the valve axis it was built about.
#[derive(Debug, Clone)]
pub struct MedialSurface {
    /// All leaflets: per-triangle leaflet id (= label), per-vertex boundary tag, point
    /// array `commissure` (1 on the commissure ends), cell array `thickness` (mm).
    pub mesh: TriMesh,
    pub axis: ValveAxis,
}

/// Extracts, meshes and tags the mid-surface of each leaflet `labels` of `seg`.
pub fn extract_medial_surface(
    seg: &LabelVolume,
    labels: &[u16],
    thickness_mm: f64,
    params: &MedialParams,
    observer: &dyn Observer,
) -> Result<MedialSurface, MedialError> {
    params.validate()?;
    check_thickness(thickness_mm)?;
    let stage = Stage::start(observer, "medial", 1 + labels.len() as u64);
    let axis = match params.axis {
        Some(a) => a,
        None => estimate_axis(seg, labels)?,
    };
    stage.progress(1);
    let cell = params.cell_mm.unwrap_or_else(|| (0.5 * seg.geometry().spacing.min()).min(0.3));
    let settings = SurfaceSettings {
        smoothing: params.smoothing,
        edge_inset_mm: params.edge_inset_fraction * thickness_mm,
        min_width_mm: params.edge_mm,
        max_hole_mm: params.max_hole_mm,
    };
    let mut parts = Vec::new();
    for (k, &label) in labels.iter().enumerate() {
        let samples = sample_sheet(seg, label, &axis, cell)?;
        let surface = LeafletSurface::build(axis, &samples, &settings)?;
        parts.push(mesh_leaflet(&surface, params)?);
        stage.progress(2 + k as u64);
    }
    let mesh = assemble(parts, thickness_mm)?;
    Ok(MedialSurface { mesh, axis })
}

pub(crate) fn check_thickness(t: f64) -> Result<(), MedialError> {
    if t.is_finite() && t > 0.0 && t < 10.0 {
        Ok(())
    } else {
        Err(MedialError::Parameter { name: "thickness_mm", value: t, expected: "a leaflet thickness in (0, 10) mm" })
    }
}

/// One leaflet's remeshed patch: positions, triangles, curve bits, label.
pub(crate) struct Patch {
    pub pos: Vec<Point3<f64>>,
    pub tris: Vec<[u32; 3]>,
    /// Leaflet id per triangle.
    pub labels: Vec<u16>,
    pub tags: Vec<BoundaryTag>,
    pub commissure: Vec<bool>,
}

/// A column-by-column starting mesh of the domain (strips zipped by the shorter
/// diagonal, counter-clockwise in (ψ, h), i.e. normals toward the aorta), then remeshed.
fn mesh_leaflet(s: &LeafletSurface, params: &MedialParams) -> Result<Patch, MedialError> {
    let l = params.edge_mm;
    let (a, b) = s.psi_range();
    let mid_h = |psi: f64| 0.5 * (s.curve_height(false, psi) + s.curve_height(true, psi));
    let probe = 200;
    let arc: f64 = (0..probe)
        .map(|k| {
            let (p0, p1) = (a + (b - a) * k as f64 / probe as f64, a + (b - a) * (k + 1) as f64 / probe as f64);
            (s.point(p1, mid_h(p1)) - s.point(p0, mid_h(p0))).norm()
        })
        .sum();
    let ncols = ((arc / l).round() as usize).max(2);
    let mut pos = Vec::new();
    let mut mask = Vec::new();
    let mut columns: Vec<Vec<u32>> = Vec::new();
    for c in 0..=ncols {
        let psi = a + (b - a) * c as f64 / ncols as f64;
        let (lo, hi) = (s.curve_height(false, psi), s.curve_height(true, psi));
        let len = (s.point(psi, hi) - s.point(psi, lo)).norm();
        let n = ((len / l).round() as usize).max(1);
        let end = if c == 0 {
            LEFT
        } else if c == ncols {
            RIGHT
        } else {
            0
        };
        let mut col = Vec::new();
        for j in 0..=n {
            let h = lo + (hi - lo) * j as f64 / n as f64;
            let side = if j == 0 {
                LOWER
            } else if j == n {
                UPPER
            } else {
                0
            };
            col.push(pos.len() as u32);
            pos.push(s.point(psi, h));
            mask.push(if end != 0 && side != 0 {
                end | side
            } else if end != 0 {
                end
            } else {
                side
            });
        }
        columns.push(col);
    }
    let mut tris = Vec::new();
    for w in columns.windows(2) {
        zip_strip(&w[0], &w[1], &pos, &mut tris);
    }
    let mut remesher = Remesher::new(pos, mask, tris, s, l);
    remesher.run(params.remesh_iterations);
    let (pos, tris, mask) = remesher.finish();
    if tris.is_empty() {
        return Err(MedialError::Meshing { label: s.label, reason: "no triangle left after remeshing".into() });
    }
    Ok(Patch {
        labels: vec![s.label; tris.len()],
        tags: mask.iter().map(|&m| tag_of(m)).collect(),
        commissure: mask.iter().map(|&m| m & (LEFT | RIGHT) != 0).collect(),
        pos,
        tris,
    })
}

/// Triangulates the strip between column `left` and column `right` (both bottom → top).
fn zip_strip(left: &[u32], right: &[u32], pos: &[Point3<f64>], tris: &mut Vec<[u32; 3]>) {
    let (mut i, mut j) = (0, 0);
    let d = |x: u32, y: u32| (pos[x as usize] - pos[y as usize]).norm();
    while i + 1 < left.len() || j + 1 < right.len() {
        let advance_left = if i + 1 == left.len() {
            false
        } else if j + 1 == right.len() {
            true
        } else {
            d(left[i + 1], right[j]) < d(left[i], right[j + 1])
        };
        if advance_left {
            tris.push([left[i], right[j], left[i + 1]]);
            i += 1;
        } else {
            tris.push([left[i], right[j], right[j + 1]]);
            j += 1;
        }
    }
}

/// The boundary tag of curve bits: the hinge and the commissure ends are attached, the
/// free edge free.
fn tag_of(mask: u8) -> BoundaryTag {
    match mask {
        0 => BoundaryTag::Interior,
        UPPER => BoundaryTag::FreeEdge,
        _ => BoundaryTag::Attached,
    }
}

/// Joins the leaflet patches into one mesh with its tags and arrays.
pub(crate) fn assemble(parts: Vec<Patch>, thickness_mm: f64) -> Result<TriMesh, MedialError> {
    let mut mesh = TriMesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
        leaflet: Vec::new(),
        boundary: Vec::new(),
        point_data: Vec::new(),
        cell_data: Vec::new(),
    };
    let mut commissure = Vec::new();
    for part in parts {
        let base = mesh.vertices.len() as u32;
        mesh.vertices.extend(part.pos);
        mesh.boundary.extend(part.tags);
        commissure.extend(part.commissure.iter().map(|&c| f64::from(u8::from(c))));
        mesh.triangles.extend(part.tris.iter().map(|t| t.map(|v| v + base)));
        mesh.leaflet.extend(part.labels);
    }
    let n_tris = mesh.triangles.len();
    mesh.set_point_array(DataArray::new("commissure", 1, commissure))?;
    mesh.set_cell_array(DataArray::new("thickness", 1, vec![thickness_mm; n_tris]))?;
    mesh.validate()?;
    Ok(mesh)
}
