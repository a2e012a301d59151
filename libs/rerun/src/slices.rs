//! Orthogonal slices of a volume as 2D pixel grids, with no resampling: one pixel per voxel.
//!
//! Layout as vt-figure's previews: axial (k fixed; columns i, rows j with the highest j on
//! top), coronal (j fixed; columns i, rows k, highest k on top), sagittal (i fixed; columns j,
//! rows k, highest k on top). Label maps on another grid than the image are sampled by nearest
//! neighbour at each pixel's world position, so every overlay lies on its image's pixels.

use nalgebra::Point3;
use vt_volume::{Geometry, GrayVolume, LabelVolume, GRID_TOLERANCE_MM};

/// One of the three orthogonal planes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    Axial,
    Coronal,
    Sagittal,
}

impl Plane {
    pub const ALL: [Plane; 3] = [Plane::Axial, Plane::Coronal, Plane::Sagittal];

    pub fn name(self) -> &'static str {
        match self {
            Plane::Axial => "axial",
            Plane::Coronal => "coronal",
            Plane::Sagittal => "sagittal",
        }
    }

    /// (column axis, row axis, fixed axis) in voxel index space.
    fn axes(self) -> (usize, usize, usize) {
        match self {
            Plane::Axial => (0, 1, 2),
            Plane::Coronal => (0, 2, 1),
            Plane::Sagittal => (1, 2, 0),
        }
    }
}

/// A 2D grid, row-major, row 0 on top.
#[derive(Debug, Clone, PartialEq)]
pub struct Slice<T> {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<T>,
}

/// For each pixel of `plane` through voxel `centre` of a grid of `dims`, the voxel it shows.
pub fn slice_voxels(dims: [usize; 3], plane: Plane, centre: [usize; 3]) -> Slice<[usize; 3]> {
    let (col, row, fixed) = plane.axes();
    let (width, height) = (dims[col], dims[row]);
    let mut pixels = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let mut ijk = [0usize; 3];
            ijk[col] = x;
            ijk[row] = height - 1 - y;
            ijk[fixed] = centre[fixed].min(dims[fixed].saturating_sub(1));
            pixels.push(ijk);
        }
    }
    Slice { width, height, pixels }
}

/// The grey slice, windowed to u8 with vt-figure's `window_grey` (`window` = values shown black, white).
pub fn gray_slice(image: &GrayVolume, plane: Plane, centre: [usize; 3], window: (f32, f32)) -> Slice<u8> {
    let voxels = slice_voxels(image.dims(), plane, centre);
    let pixels = voxels
        .pixels
        .iter()
        .map(|&[i, j, k]| vt_figure::window_grey(*image.get(i, j, k), window.0, window.1))
        .collect();
    Slice { width: voxels.width, height: voxels.height, pixels }
}

/// The labels shown on the pixels of `image`'s slice (nearest neighbour where the grids
/// differ; 0 outside the label map).
pub fn label_slice(labels: &LabelVolume, image: &Geometry, plane: Plane, centre: [usize; 3]) -> Slice<u16> {
    let dims = [image.dims[0], image.dims[1], image.dims[2]];
    let voxels = slice_voxels(dims, plane, centre);
    let same = labels.geometry().same_grid(image, GRID_TOLERANCE_MM);
    let pixels = voxels
        .pixels
        .iter()
        .map(|&[i, j, k]| {
            if same {
                *labels.get(i, j, k)
            } else {
                let world = image.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64));
                voxel_at(labels.geometry(), &world).map_or(0, |[a, b, c]| *labels.get(a, b, c))
            }
        })
        .collect();
    Slice { width: voxels.width, height: voxels.height, pixels }
}

/// The voxel nearest to `world`, if it lies inside the grid.
fn voxel_at(g: &Geometry, world: &Point3<f64>) -> Option<[usize; 3]> {
    let v = g.world_to_voxel(world);
    let mut ijk = [0usize; 3];
    for a in 0..3 {
        let r = v[a].round();
        if !(r >= 0.0 && r < g.dims[a] as f64) {
            return None;
        }
        ijk[a] = r as usize;
    }
    Some(ijk)
}

/// The voxel of `g` nearest to `world`, clamped into the grid (where the slices cross).
pub fn centre_voxel(g: &Geometry, world: &Point3<f64>) -> [usize; 3] {
    let v = g.world_to_voxel(world);
    [0, 1, 2].map(|a| {
        let r = v[a].round();
        if r.is_finite() {
            r.clamp(0.0, (g.dims[a].saturating_sub(1)) as f64) as usize
        } else {
            (g.dims[a].saturating_sub(1)) / 2
        }
    })
}

/// The world position of the centroid of the non-zero labels (the valve's centre in a
/// leaflet segmentation); `None` without labels.
pub fn label_centroid(labels: &LabelVolume) -> Option<Point3<f64>> {
    let [i, j, k] = labels.labelled_centroid_ijk()?;
    Some(labels.geometry().voxel_to_world(&Point3::new(i, j, k)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_volume::Volume;

    /// A 4 × 3 × 2 volume whose value is 100 i + 10 j + k, spacing 1 mm, origin 0.
    fn known() -> GrayVolume {
        let g = Geometry::new([4, 3, 2], [1.0; 3], [0.0; 3]).unwrap();
        Volume::from_index_fn(g.clone(), |idx| {
            let [i, j, k] = g.ijk(idx);
            (100 * i + 10 * j + k) as f32
        })
    }

    #[test]
    fn slices_of_a_known_volume_have_the_expected_pixels() {
        let v = known();
        // Window 0..255: grey = value (all values ≤ 321 clamp at 255 only above 255).
        let axial = gray_slice(&v, Plane::Axial, [1, 1, 1], (0.0, 255.0));
        assert_eq!((axial.width, axial.height), (4, 3));
        // Row 0 is the highest j (2), column x is i; k = 1: 100 i + 20 + 1.
        assert_eq!(&axial.pixels[0..4], &[21, 121, 221, 255]);
        assert_eq!(&axial.pixels[8..12], &[1, 101, 201, 255]);
        let coronal = gray_slice(&v, Plane::Coronal, [0, 2, 0], (0.0, 255.0));
        assert_eq!((coronal.width, coronal.height), (4, 2));
        // Row 0 is k = 1, j = 2: 100 i + 21.
        assert_eq!(coronal.pixels, vec![21, 121, 221, 255, 20, 120, 220, 255]);
        let sagittal = gray_slice(&v, Plane::Sagittal, [3, 0, 0], (0.0, 1000.0));
        assert_eq!((sagittal.width, sagittal.height), (3, 2));
        // i = 3, columns j, row 0 k = 1: 300 + 10 j + 1 → 255·v/1000 rounded.
        let expect: Vec<u8> = [301.0, 311.0, 321.0, 300.0, 310.0, 320.0]
            .iter()
            .map(|v: &f64| (255.0 * v / 1000.0).round() as u8)
            .collect();
        assert_eq!(sagittal.pixels, expect);
    }

    #[test]
    fn labels_on_another_grid_land_on_the_image_pixels() {
        let image = Geometry::new([4, 3, 2], [1.0; 3], [0.0; 3]).unwrap();
        // Labels at half the resolution, shifted: voxel (a, b, c) covers world 2a + 0.5 …
        let lg = Geometry::new([2, 2, 1], [2.0; 3], [0.5, 0.5, 0.0]).unwrap();
        let labels = Volume::from_vec(lg, vec![1u16, 2, 3, 4]).unwrap();
        let s = label_slice(&labels, &image, Plane::Axial, [0, 0, 0]);
        // World x = i → label voxel round((i − 0.5)/2): i=0 → 0 (−0.25), 1 → 0, 2 → 1 (0.75), 3 → 1.
        // j likewise; image row 0 is j = 2 → b = 1 (0.75), rows 1 and 2 (j = 1, 0) → b = 0.
        assert_eq!(s.pixels, vec![3, 3, 4, 4, 1, 1, 2, 2, 1, 1, 2, 2]);
        let same = Volume::from_vec(image.clone(), (0..24).map(|v| v as u16).collect()).unwrap();
        let s = label_slice(&same, &image, Plane::Axial, [0, 0, 1]);
        assert_eq!(&s.pixels[0..4], &[20, 21, 22, 23]);
    }

    #[test]
    fn centroid_and_centre_voxel() {
        let g = Geometry::new([4, 4, 4], [2.0; 3], [10.0, 0.0, 0.0]).unwrap();
        let mut data = vec![0u16; 64];
        data[g.index(1, 2, 3)] = 1;
        data[g.index(3, 2, 1)] = 2;
        let labels = Volume::from_vec(g.clone(), data).unwrap();
        let c = label_centroid(&labels).unwrap();
        assert_eq!((c.x, c.y, c.z), (14.0, 4.0, 4.0));
        assert_eq!(centre_voxel(&g, &c), [2, 2, 2]);
        assert_eq!(centre_voxel(&g, &Point3::new(-100.0, 100.0, 3.1)), [0, 3, 2]);
        assert!(label_centroid(&Volume::from_vec(g, vec![0u16; 64]).unwrap()).is_none());
    }
}
