//! Steps 5–9 from a finished FE closure: the prior, the synthetic closed image, φ3, the
//! proposed closed segmentation and the tracked closed mesh (DESIGN §1 step 9):
//! synthetic = I_open ∘ prior; proposed = S_open ∘ prior ∘ φ3 (one resampling of the composed
//! chain); tracked vertices = φ3⁻¹(x) for x on the FE's last frame.

use std::sync::Arc;

use vt_mesh::TriMesh;
use vt_observe::Observer;
use vt_transform::{Chain, Transform};
use vt_volume::{GrayVolume, LabelVolume};

use crate::prior::{extension_field, rasterise_frames, register_frames, synthetic_image, PriorMap};
use crate::{propagate_labels, FeClosure, FePrior, PipelineError, PipelineParams, Registration, Timings};

/// The images and labels the tracking works on.
#[derive(Debug, Clone, Copy)]
pub struct TrackingInputs<'a> {
    pub open: &'a GrayVolume,
    pub closed: &'a GrayVolume,
    pub open_segmentation: &'a LabelVolume,
    /// The open mid-surface (the FE's reference configuration).
    pub open_mesh: &'a TriMesh,
    pub thickness_mm: f64,
}

/// Everything the FE-augmented tracking made.
#[derive(Debug, Clone)]
pub struct Tracking {
    pub prior: PriorMap,
    /// The open image through the prior, on the closed grid.
    pub synthetic: GrayVolume,
    /// φ3: closed (fixed) → synthetic (moving).
    pub phi3: Registration,
    /// The open segmentation through prior ∘ φ3, on the closed grid.
    pub proposed: LabelVolume,
    /// The FE's last frame moved through φ3⁻¹ (same vertex order as the open mesh).
    pub tracked: TriMesh,
}

impl Tracking {
    /// The whole pull-back closed → open: `[φ3, prior]` in application order.
    pub fn pull_back(&self) -> Vec<Transform> {
        let mut chain = self.phi3.pull_back();
        chain.extend(self.prior.pull_back());
        chain
    }
}

/// Steps 5–7 and the prior: the binary frames and their registrations, or the extension.
pub fn fe_prior(
    inputs: &TrackingInputs,
    fe: &FeClosure,
    params: &PipelineParams,
    observer: &dyn Observer,
) -> Result<PriorMap, PipelineError> {
    let grid = inputs.closed.geometry();
    match params.prior {
        FePrior::Registration => {
            let binaries = rasterise_frames(fe, inputs.thickness_mm, grid)?;
            let steps = register_frames(&binaries, &params.binary, observer)?;
            Ok(PriorMap::Registration { binaries, steps })
        }
        FePrior::Extension { sigma_mm } => {
            Ok(PriorMap::Extension(Arc::new(extension_field(inputs.open_mesh, fe.last(), grid, sigma_mm)?)))
        }
    }
}

/// Steps 7–9 after the prior (timed as `synthetic_registration` and `propagation`).
pub fn track_with_prior(
    inputs: &TrackingInputs,
    fe: &FeClosure,
    prior: PriorMap,
    params: &PipelineParams,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> Result<Tracking, PipelineError> {
    let grid = inputs.closed.geometry();
    let (synthetic, phi3) = timings.step("synthetic_registration", "synthetic registration", observer, || {
        let synthetic = synthetic_image(inputs.open, &prior, grid)?;
        let phi3 = crate::register_pair(
            inputs.closed,
            &synthetic,
            &params.synthetic,
            "synthetic registration (φ3)",
            observer,
        )?;
        Ok::<_, PipelineError>((synthetic, phi3))
    })?;
    let (proposed, tracked) = timings.step("propagation", "propagation", observer, || {
        let mut whole = phi3.pull_back();
        whole.extend(prior.pull_back());
        let chain = Chain::new(whole).map_err(PipelineError::transform("propagation"))?;
        let proposed = propagate_labels(inputs.open_segmentation, &chain, grid, params.label_sigma_vox);
        let moved = vt_transform::move_mesh(fe.last(), &phi3.push_forward_chain()?);
        let iterations = smoothing_iterations(fe.last(), params.tracked_smoothing_mm);
        let tracked = smooth_displacement(fe.last(), &moved, iterations);
        Ok::<_, PipelineError>((proposed, tracked))
    })?;
    Ok(Tracking { prior, synthetic, phi3, proposed, tracked })
}

/// Steps 5–9 in one call (the prior timed as `fe_prior`).
pub fn track(
    inputs: &TrackingInputs,
    fe: &FeClosure,
    params: &PipelineParams,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> Result<Tracking, PipelineError> {
    let prior = timings.step("fe_prior", "FE prior", observer, || fe_prior(inputs, fe, params, observer))?;
    track_with_prior(inputs, fe, prior, params, timings, observer)
}

/// Jacobi steps that smooth over `length_mm` on `mesh`: a step spreads a vertex's value over
/// about one edge, and n steps over √n edges, so n = (length / mean edge)².
pub fn smoothing_iterations(mesh: &TriMesh, length_mm: f64) -> usize {
    let mut sum = 0.0;
    for t in &mesh.triangles {
        for k in 0..3 {
            sum += (mesh.vertices[t[k] as usize] - mesh.vertices[t[(k + 1) % 3] as usize]).norm();
        }
    }
    let edge = sum / (3 * mesh.triangles.len()).max(1) as f64;
    if edge > 0.0 {
        ((length_mm / edge).powi(2)).round() as usize
    } else {
        0
    }
}

/// `moved` with its displacement from `reference` (same vertex order) smoothed over the
/// mesh's edges: `iterations` Jacobi steps d ← ½ (d + mean of the neighbours' d).
///
/// Why: φ3 is smooth at the scale of its Gaussian (a few voxels), but it is sampled at the
/// vertices, and where the closed image shows no texture along the leaflet the correction
/// varies from vertex to vertex by a sizeable part of an edge; triangle strain, a derivative,
/// turns that into noise. The correction's long-wavelength part (the shape change the
/// image shows) survives a few steps; the triangle-scale part does not.
pub fn smooth_displacement(reference: &TriMesh, moved: &TriMesh, iterations: usize) -> TriMesh {
    if iterations == 0 {
        return moved.clone();
    }
    let n = reference.vertices.len();
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); n];
    for t in &reference.triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if !neighbours[a].contains(&b) {
                neighbours[a].push(b);
                neighbours[b].push(a);
            }
        }
    }
    let mut d: Vec<_> = moved.vertices.iter().zip(&reference.vertices).map(|(m, r)| m - r).collect();
    for _ in 0..iterations {
        let previous = d.clone();
        for (v, list) in neighbours.iter().enumerate() {
            if !list.is_empty() {
                let mean = list.iter().map(|&u| previous[u]).sum::<nalgebra::Vector3<f64>>() / list.len() as f64;
                d[v] = 0.5 * (previous[v] + mean);
            }
        }
    }
    let mut out = moved.clone();
    for (v, p) in out.vertices.iter_mut().enumerate() {
        *p = reference.vertices[v] + d[v];
    }
    out
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Vector3};

    use super::*;

    /// An n × n grid of unit squares split into triangles, in the z = 0 plane.
    fn grid(n: usize) -> TriMesh {
        let vertices = (0..=n).flat_map(|j| (0..=n).map(move |i| Point3::new(i as f64, j as f64, 0.0))).collect();
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let triangles = (0..n)
            .flat_map(|j| {
                (0..n).flat_map(move |i| {
                    [[id(i, j), id(i + 1, j), id(i + 1, j + 1)], [id(i, j), id(i + 1, j + 1), id(i, j + 1)]]
                })
            })
            .collect();
        TriMesh::new(vertices, triangles, 1).unwrap()
    }

    #[test]
    fn smoothing_iterations_follow_the_length_in_edges() {
        // Every triangle of the grid has two unit edges and a √2 diagonal: mean edge (2 + √2)/3.
        let edge = (2.0 + 2f64.sqrt()) / 3.0;
        assert_eq!(smoothing_iterations(&grid(8), 4.5), (4.5 / edge).powi(2).round() as usize);
        assert_eq!(smoothing_iterations(&grid(8), 4.5), 16);
        assert_eq!(smoothing_iterations(&grid(8), 0.0), 0);
    }

    #[test]
    fn smoothing_keeps_a_translation_and_damps_vertex_noise() {
        let reference = grid(8);
        let mut moved = reference.clone();
        let shift = Vector3::new(0.3, -0.2, 1.0);
        for p in &mut moved.vertices {
            *p += shift;
        }
        let smoothed = smooth_displacement(&reference, &moved, 10);
        for (s, m) in smoothed.vertices.iter().zip(&moved.vertices) {
            assert!((s - m).norm() < 1e-12, "a uniform displacement is a fixed point");
        }
        // Alternating ±0.2 mm normal noise (a vertex-scale checkerboard) on top of the shift.
        let noisy_z = |v: usize| 0.2 * if (v % 9 + v / 9).is_multiple_of(2) { 1.0 } else { -1.0 };
        for (v, p) in moved.vertices.iter_mut().enumerate() {
            p.z += noisy_z(v);
        }
        let smoothed = smooth_displacement(&reference, &moved, 10);
        let rms = |mesh: &TriMesh| {
            let s: f64 = mesh.vertices.iter().map(|p| (p.z - 1.0).powi(2)).sum();
            (s / mesh.vertices.len() as f64).sqrt()
        };
        assert!((rms(&moved) - 0.2).abs() < 1e-12);
        assert!(rms(&smoothed) < 0.05, "noise rms after smoothing {}", rms(&smoothed));
    }
}
