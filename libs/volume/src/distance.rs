//! Exact Euclidean distance transforms with anisotropic spacing.
//!
//! Method: Felzenszwalb & Huttenlocher (2012), "Distance transforms of sampled
//! functions". The squared distance is separable: a 1D lower envelope of
//! parabolas `f(p) + (s·(q−p))²` per axis gives the exact squared distance after
//! the three passes. Each pass is O(n) per line and parallel over lines.

use crate::lines::map_lines;
use crate::{BinaryVolume, Volume, VolumeError};

/// For each voxel, the distance in mm from its centre to the nearest voxel centre
/// with `mask != 0` (0 on the mask).
///
/// An empty mask has no nearest voxel: `VolumeError::Invalid("empty mask")`.
pub fn distance_transform(mask: &BinaryVolume) -> Result<Volume<f64>, VolumeError> {
    if mask.data().iter().all(|&v| v == 0) {
        return Err(VolumeError::Invalid("empty mask".into()));
    }
    let squared = squared_distance_to(mask, |v| v != 0);
    Volume::from_vec(mask.geometry().clone(), squared.into_iter().map(f64::sqrt).collect())
}

/// Signed distance in mm: positive outside the mask (distance to the nearest mask
/// voxel centre), negative inside (minus the distance to the nearest non-mask voxel
/// centre). Never zero.
///
/// Half-voxel convention: distances are measured between voxel centres, so the
/// voxels on either side of the boundary have |value| = one spacing along the
/// axis that crosses it; the boundary of the voxelised region itself lies half
/// way, i.e. at about `value ∓ spacing/2`. Callers who want the zero level on the
/// voxel faces shift by half a spacing along the relevant axis.
///
/// Errors when the mask is empty or fills the whole grid (no other class).
pub fn signed_distance(mask: &BinaryVolume) -> Result<Volume<f64>, VolumeError> {
    let inside = mask.data().iter().filter(|&&v| v != 0).count();
    if inside == 0 {
        return Err(VolumeError::Invalid("empty mask".into()));
    }
    if inside == mask.data().len() {
        return Err(VolumeError::Invalid("mask fills the whole grid; no outside voxel".into()));
    }
    let to_inside = squared_distance_to(mask, |v| v != 0);
    let to_outside = squared_distance_to(mask, |v| v == 0);
    let data = mask
        .data()
        .iter()
        .zip(to_inside.iter().zip(&to_outside))
        .map(|(&m, (&di, &dout))| if m != 0 { -dout.sqrt() } else { di.sqrt() })
        .collect();
    Volume::from_vec(mask.geometry().clone(), data)
}

/// Squared distance (mm²) to the nearest voxel whose value satisfies `is_target`.
fn squared_distance_to(mask: &BinaryVolume, is_target: impl Fn(u8) -> bool) -> Vec<f64> {
    let geometry = mask.geometry();
    let dims = geometry.dims;
    let mut f: Vec<f64> = mask.data().iter().map(|&v| if is_target(v) { 0.0 } else { f64::INFINITY }).collect();
    for axis in 0..3 {
        let w = geometry.spacing[axis] * geometry.spacing[axis];
        f = map_lines(&f, dims, axis, |input, output| lower_envelope(input, output, w));
    }
    f
}

/// 1D pass: `output[q] = min_p input[p] + w·(q−p)²` with `w` = spacing² (exact;
/// infinite inputs are no sources; all-infinite input stays infinite).
fn lower_envelope(input: &[f64], output: &mut [f64], w: f64) {
    let mut sources: Vec<usize> = Vec::with_capacity(input.len());
    // starts[k]: from where (voxel coordinate) parabola sources[k] is the lowest.
    let mut starts: Vec<f64> = Vec::with_capacity(input.len());
    for (q, &fq) in input.iter().enumerate() {
        if !fq.is_finite() {
            continue;
        }
        let qf = q as f64;
        while let Some(&p) = sources.last() {
            let pf = p as f64;
            let cross = ((fq + w * qf * qf) - (input[p] + w * pf * pf)) / (2.0 * w * (qf - pf));
            if cross <= *starts.last().unwrap_or(&f64::NEG_INFINITY) {
                sources.pop();
                starts.pop();
            } else {
                starts.push(cross);
                sources.push(q);
                break;
            }
        }
        if sources.is_empty() {
            sources.push(q);
            starts.push(f64::NEG_INFINITY);
        }
    }
    if sources.is_empty() {
        output.fill(f64::INFINITY);
        return;
    }
    let mut k = 0;
    for (q, out) in output.iter_mut().enumerate() {
        let qf = q as f64;
        while k + 1 < sources.len() && starts[k + 1] < qf {
            k += 1;
        }
        let d = qf - sources[k] as f64;
        *out = input[sources[k]] + w * d * d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{random_mask, run_in_pools};
    use crate::Geometry;

    fn brute_force(mask: &BinaryVolume, target: u8) -> Vec<f64> {
        let g = mask.geometry();
        let s = g.spacing;
        let targets: Vec<[usize; 3]> =
            (0..g.len()).filter(|&n| (mask.data()[n] != 0) == (target != 0)).map(|n| g.ijk(n)).collect();
        (0..g.len())
            .map(|n| {
                let a = g.ijk(n);
                targets
                    .iter()
                    .map(|b| {
                        let dx = s.x * (a[0] as f64 - b[0] as f64);
                        let dy = s.y * (a[1] as f64 - b[1] as f64);
                        let dz = s.z * (a[2] as f64 - b[2] as f64);
                        (dx * dx + dy * dy + dz * dz).sqrt()
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }

    #[test]
    fn matches_brute_force_on_random_anisotropic_masks() {
        let cases = [
            ([9, 7, 5], [0.7, 1.3, 2.1], 0.05),
            ([6, 11, 8], [1.0, 0.4, 0.9], 0.01),
            ([12, 5, 7], [0.33, 0.33, 1.7], 0.3),
            ([1, 9, 13], [0.5, 2.0, 0.25], 0.1),
        ];
        for (seed, (dims, spacing, density)) in cases.into_iter().enumerate() {
            let g = Geometry::new(dims, spacing, [1.0, -2.0, 3.0]).unwrap();
            let mask = random_mask(g, density, seed as u64 + 1);
            let dt = distance_transform(&mask).unwrap();
            let expect = brute_force(&mask, 1);
            let worst = dt.data().iter().zip(&expect).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-9, "case {seed}: max deviation {worst}");
            assert!(dt.data().iter().zip(mask.data()).all(|(d, &m)| (m != 0) == (*d == 0.0)));

            let sd = signed_distance(&mask).unwrap();
            let to_outside = brute_force(&mask, 0);
            for n in 0..g_len(&mask) {
                let e = if mask.data()[n] != 0 { -to_outside[n] } else { expect[n] };
                assert!((sd.data()[n] - e).abs() < 1e-9, "signed case {seed} voxel {n}");
            }
        }
    }

    fn g_len(v: &BinaryVolume) -> usize {
        v.geometry().len()
    }

    #[test]
    fn single_voxel_gives_closed_form_distances() {
        let g = Geometry::new([5, 4, 3], [0.5, 1.5, 2.5], [0.0; 3]).unwrap();
        let mut mask = BinaryVolume::filled(g, 0);
        *mask.get_mut(1, 2, 0) = 1;
        let dt = distance_transform(&mask).unwrap();
        let d = *dt.get(4, 0, 2);
        let expect = ((3.0f64 * 0.5).powi(2) + (2.0f64 * 1.5).powi(2) + (2.0f64 * 2.5).powi(2)).sqrt();
        assert!((d - expect).abs() < 1e-12);
    }

    #[test]
    fn empty_and_full_masks_are_errors() {
        let g = Geometry::new([4, 4, 4], [1.0; 3], [0.0; 3]).unwrap();
        let empty = BinaryVolume::filled(g.clone(), 0);
        assert!(matches!(distance_transform(&empty), Err(VolumeError::Invalid(m)) if m == "empty mask"));
        assert!(signed_distance(&empty).is_err());
        let full = BinaryVolume::filled(g, 1);
        assert!(distance_transform(&full).unwrap().data().iter().all(|&d| d == 0.0));
        assert!(signed_distance(&full).is_err());
    }

    #[test]
    fn same_bits_with_one_and_four_threads() {
        let g = Geometry::new([23, 17, 19], [0.6, 0.9, 1.1], [0.0; 3]).unwrap();
        let mask = random_mask(g, 0.02, 99);
        let (a, b) = run_in_pools(|| signed_distance(&mask).unwrap());
        let bits = |v: &Volume<f64>| v.data().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
    }
}
