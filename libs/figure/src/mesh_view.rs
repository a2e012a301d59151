//! Orthographic views of a triangle mesh: z-buffered rasterisation at pixel centres,
//! flat shading by the triangle normal (two-sided: a leaflet is seen from either side)
//! times a per-triangle colour.
//!
//! Camera: looking along `direction`; screen right = direction × up, screen up =
//! right × direction (so `up` only needs to be roughly up). The mesh's projected bounding
//! box is fitted into the image minus `margin`, keeping the aspect ratio. A pixel
//! belongs to a triangle when its centre is inside or on an edge; the nearest triangle
//! wins, and of two at the same depth the first in the mesh.

use nalgebra::Vector3;
use vt_mesh::TriMesh;

use crate::{ColourScale, FigureError, RgbImage};

/// Brightness of a triangle seen edge-on; face-on triangles get the full colour.
pub const AMBIENT: f64 = 0.35;

/// Where the camera looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Direction the camera looks along (need not be unit).
    pub direction: [f64; 3],
    /// Rough screen-up direction (must not be parallel to `direction`).
    pub up: [f64; 3],
}

impl View {
    /// Looking down the valve axis from the aorta: along minus the area-weighted mean
    /// normal (leaflet normals point to the aortic side). Screen up is the world axis
    /// least aligned with the view, anterior (+y) first. A mesh without a mean normal
    /// (e.g. a closed sphere) is viewed from +z (superior) looking down.
    pub fn from_aortic_side(mesh: &TriMesh) -> Self {
        let mut mean = Vector3::zeros();
        for t in 0..mesh.triangles.len() {
            mean += mesh.triangle_normal(t) * mesh.triangle_area(t);
        }
        let d = if mean.norm() > 0.0 && mean.iter().all(|v| v.is_finite()) { -mean.normalize() } else { -Vector3::z() };
        let axes = [Vector3::y(), Vector3::z(), Vector3::x()];
        let mut up = axes[0];
        for a in axes {
            if a.dot(&d).abs() < up.dot(&d).abs() - 1e-12 {
                up = a;
            }
        }
        View { direction: [d.x, d.y, d.z], up: [up.x, up.y, up.z] }
    }
}

/// Image size and look of a mesh view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshView {
    pub width: usize,
    pub height: usize,
    pub margin: usize,
    pub view: View,
    pub background: [u8; 3],
}

/// The colour of each triangle's value on `scale` (NaN values get the map's no-value grey).
pub fn triangle_colours(values: &[f64], scale: &ColourScale) -> Vec<[u8; 3]> {
    values.iter().map(|&v| scale.colour(v)).collect()
}

struct Camera {
    right: Vector3<f64>,
    up: Vector3<f64>,
    dir: Vector3<f64>,
}

impl Camera {
    fn new(view: &View) -> Result<Self, FigureError> {
        let d = Vector3::from(view.direction);
        let up = Vector3::from(view.up);
        let bad = |name, v: [f64; 3], expected| FigureError::Parameter { name, value: format!("{v:?}"), expected };
        if !(d.iter().all(|v| v.is_finite()) && d.norm() > 0.0) {
            return Err(bad("view direction", view.direction, "a finite non-zero vector"));
        }
        let dir = d.normalize();
        let right = dir.cross(&up);
        if !(right.iter().all(|v| v.is_finite()) && right.norm() > 1e-9 * up.norm().max(1.0)) {
            return Err(bad("view up", view.up, "a finite vector not parallel to the view direction"));
        }
        let right = right.normalize();
        Ok(Camera { up: right.cross(&dir), right, dir })
    }
}

/// Renders `mesh` with one colour per triangle.
pub fn render_mesh(mesh: &TriMesh, colours: &[[u8; 3]], look: &MeshView) -> Result<RgbImage, FigureError> {
    if colours.len() != mesh.triangles.len() {
        return Err(FigureError::Parameter {
            name: "triangle colours",
            value: colours.len().to_string(),
            expected: "one colour per triangle",
        });
    }
    if look.width == 0 || look.height == 0 || 2 * look.margin >= look.width.min(look.height) {
        return Err(FigureError::Parameter {
            name: "mesh view size",
            value: format!("{}×{} with margin {}", look.width, look.height, look.margin),
            expected: "a non-empty image larger than twice the margin",
        });
    }
    let n = mesh.vertices.len();
    if let Some(t) = mesh.triangles.iter().position(|tri| tri.iter().any(|&v| v as usize >= n)) {
        return Err(FigureError::Parameter {
            name: "mesh triangles",
            value: format!("triangle {t} = {:?} with {n} vertices", mesh.triangles[t]),
            expected: "vertex indices below the vertex count",
        });
    }
    let cam = Camera::new(&look.view)?;
    // Screen coordinates (u right, v up) and depth along the view of every vertex.
    let projected: Vec<[f64; 3]> = mesh
        .vertices
        .iter()
        .map(|p| {
            let p = p.coords;
            [p.dot(&cam.right), p.dot(&cam.up), p.dot(&cam.dir)]
        })
        .collect();
    let mut img = RgbImage::filled(look.width, look.height, look.background);
    let Some(fit) = Fit::new(&projected, mesh, look) else { return Ok(img) };
    let mut depth = vec![f64::INFINITY; look.width * look.height];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let corners = tri.map(|v| fit.screen(projected[v as usize]));
        let shade = AMBIENT + (1.0 - AMBIENT) * mesh.triangle_normal(t).dot(&cam.dir).abs();
        let colour = colours[t].map(|c| (f64::from(c) * shade).round().clamp(0.0, 255.0) as u8);
        fill_triangle(&mut img, &mut depth, corners, colour);
    }
    Ok(img)
}

/// The screen mapping: mesh bounding box centred in the image, uniform scale.
struct Fit {
    centre: [f64; 2],
    scale: f64,
    size: [f64; 2],
}

impl Fit {
    fn new(projected: &[[f64; 3]], mesh: &TriMesh, look: &MeshView) -> Option<Fit> {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for v in mesh.triangles.iter().flatten() {
            let p = &projected[*v as usize];
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
            return None;
        }
        let avail = [(look.width - 2 * look.margin) as f64, (look.height - 2 * look.margin) as f64];
        let scale = (0..2).filter(|&a| hi[a] > lo[a]).map(|a| avail[a] / (hi[a] - lo[a])).fold(f64::INFINITY, f64::min);
        let scale = if scale.is_finite() { scale } else { 1.0 };
        Some(Fit {
            centre: [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])],
            scale,
            size: [look.width as f64, look.height as f64],
        })
    }

    /// (x, y) in pixels (y down) and depth.
    fn screen(&self, p: [f64; 3]) -> [f64; 3] {
        [
            0.5 * self.size[0] + (p[0] - self.centre[0]) * self.scale,
            0.5 * self.size[1] - (p[1] - self.centre[1]) * self.scale,
            p[2],
        ]
    }
}

fn edge(a: [f64; 3], b: [f64; 3], x: f64, y: f64) -> f64 {
    (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
}

fn fill_triangle(img: &mut RgbImage, depth: &mut [f64], c: [[f64; 3]; 3], colour: [u8; 3]) {
    let area = edge(c[0], c[1], c[2][0], c[2][1]);
    if !(area.is_finite() && area != 0.0) {
        return;
    }
    let (w, h) = (img.width as f64, img.height as f64);
    let min = |a: usize| c.iter().map(|p| p[a]).fold(f64::INFINITY, f64::min);
    let max = |a: usize| c.iter().map(|p| p[a]).fold(f64::NEG_INFINITY, f64::max);
    let x0 = (min(0) - 0.5).floor().clamp(0.0, w) as usize;
    let x1 = (max(0) - 0.5).ceil().clamp(0.0, w - 1.0) as usize;
    let y0 = (min(1) - 0.5).floor().clamp(0.0, h) as usize;
    let y1 = (max(1) - 0.5).ceil().clamp(0.0, h - 1.0) as usize;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            // Barycentric weights of corners 0, 1, 2 (signed areas opposite each corner).
            let b = [edge(c[1], c[2], px, py) / area, edge(c[2], c[0], px, py) / area, edge(c[0], c[1], px, py) / area];
            if b.iter().any(|&v| v < -1e-9) {
                continue;
            }
            let z = b[0] * c[0][2] + b[1] * c[1][2] + b[2] * c[2][2];
            let slot = &mut depth[y * img.width + x];
            if z < *slot {
                *slot = z;
                img.set(x as i64, y as i64, colour);
            }
        }
    }
}

#[cfg(test)]
#[path = "mesh_view_tests.rs"]
mod tests;
