//! The volume type: a grid and one value per voxel.

use crate::{Geometry, VolumeError};

/// Voxel values on a grid. `data.len() == geometry.len()` always holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Volume<T> {
    geometry: Geometry,
    data: Vec<T>,
}

/// Grayscale intensities (uint8 echo, HU for CT) as f32: exact for both.
pub type GrayVolume = Volume<f32>;
/// Label maps: 0 background, 1..=65535 labels (ITK-SNAP's label type).
pub type LabelVolume = Volume<u16>;
/// Binary masks: 0 or 1.
pub type BinaryVolume = Volume<u8>;

impl<T> Volume<T> {
    pub fn from_vec(geometry: Geometry, data: Vec<T>) -> Result<Self, VolumeError> {
        if data.len() != geometry.len() {
            return Err(VolumeError::Geometry(format!(
                "{} values for a grid of {:?} = {} voxels",
                data.len(),
                geometry.dims,
                geometry.len()
            )));
        }
        Ok(Volume { geometry, data })
    }

    /// For operations that size `data` from `geometry` themselves.
    pub(crate) fn from_sized(geometry: Geometry, data: Vec<T>) -> Self {
        debug_assert_eq!(data.len(), geometry.len());
        Volume { geometry, data }
    }

    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    pub fn data(&self) -> &[T] {
        &self.data
    }

    pub fn data_mut(&mut self) -> &mut [T] {
        &mut self.data
    }

    pub fn into_data(self) -> Vec<T> {
        self.data
    }

    pub fn dims(&self) -> [usize; 3] {
        self.geometry.dims
    }

    #[inline]
    pub fn get(&self, i: usize, j: usize, k: usize) -> &T {
        &self.data[self.geometry.index(i, j, k)]
    }

    #[inline]
    pub fn get_mut(&mut self, i: usize, j: usize, k: usize) -> &mut T {
        let idx = self.geometry.index(i, j, k);
        &mut self.data[idx]
    }

    /// Same values, new grid of the same size (e.g. a header fix).
    pub fn with_geometry(self, geometry: Geometry) -> Result<Self, VolumeError> {
        Volume::from_vec(geometry, self.data)
    }

    /// The volume whose voxel `i` (linear index, x fastest) is `f(i)`, computed in parallel.
    /// Cannot fail: it makes exactly one value per voxel.
    pub fn from_index_fn<F: Fn(usize) -> T + Sync + Send>(geometry: Geometry, f: F) -> Volume<T>
    where
        T: Send,
    {
        use rayon::prelude::*;
        let data = (0..geometry.len()).into_par_iter().map(f).collect();
        Volume { geometry, data }
    }

    /// Applies `f` to every voxel (in parallel; order-independent so deterministic).
    pub fn map<U: Send, F: Fn(&T) -> U + Sync + Send>(&self, f: F) -> Volume<U>
    where
        T: Sync,
    {
        use rayon::prelude::*;
        Volume { geometry: self.geometry.clone(), data: self.data.par_iter().map(f).collect() }
    }
}

impl<T: Clone> Volume<T> {
    pub fn filled(geometry: Geometry, value: T) -> Self {
        let n = geometry.len();
        Volume { geometry, data: vec![value; n] }
    }
}

impl LabelVolume {
    /// Sorted distinct non-zero labels present.
    pub fn labels(&self) -> Vec<u16> {
        let mut seen = vec![false; 65536];
        for &v in &self.data {
            seen[v as usize] = true;
        }
        (1..65536).filter(|&l| seen[l]).map(|l| l as u16).collect()
    }

    /// The mean voxel index (i, j, k) of the labelled (non-zero) voxels; None when there are none.
    pub fn labelled_centroid_ijk(&self) -> Option<[f64; 3]> {
        let (mut sum, mut n) = ([0f64; 3], 0usize);
        for (idx, &v) in self.data.iter().enumerate() {
            if v != 0 {
                let ijk = self.geometry.ijk(idx);
                (0..3).for_each(|a| sum[a] += ijk[a] as f64);
                n += 1;
            }
        }
        (n > 0).then(|| sum.map(|s| s / n as f64))
    }

    /// Binary mask of one label (or of all non-zero labels when `label` is None).
    pub fn mask(&self, label: Option<u16>) -> BinaryVolume {
        self.map(|&v| match label {
            Some(l) => (v == l) as u8,
            None => (v != 0) as u8,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_labelled_centroid_is_the_mean_index_of_the_labelled_voxels() {
        let g = Geometry::new([4, 3, 2], [0.5, 1.0, 2.0], [0.0; 3]).unwrap();
        let mut labels = LabelVolume::filled(g, 0);
        *labels.get_mut(1, 2, 0) = 3;
        *labels.get_mut(3, 0, 1) = 1;
        assert_eq!(labels.labelled_centroid_ijk(), Some([2.0, 1.0, 0.5]));
        *labels.get_mut(1, 2, 0) = 0;
        *labels.get_mut(3, 0, 1) = 0;
        assert_eq!(labels.labelled_centroid_ijk(), None);
    }
}
