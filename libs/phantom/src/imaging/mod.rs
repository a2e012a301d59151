//! Image appearance: TEE-like (speckle, beam-space PSF, dropout) and CT-like (HU, PSF,
//! correlated noise, motion blur) renderings of any [`Anatomy`](crate::anatomy::Anatomy).
//!
//! Both modalities start from the same tissue sampling ([`sample_tissue`]) so that a
//! geometry change shows up identically in both. All randomness comes from ChaCha
//! streams keyed by (seed, fixed chunk index), never by thread, so the output bits do
//! not depend on the rayon thread count.

mod ct;
mod noise;
mod psf;
mod sampling;
mod sector;
mod tee;

#[cfg(test)]
pub(crate) mod test_anatomy;

pub use ct::{render_ct, CtParams};
pub use sampling::{sample_tissue, sample_tissue_mean, TissueVolumes};
pub use tee::{render_tee, render_tee_envelope, TeeParams};

/// Errors of the imaging code. Each names the parameter or grid and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum ImagingError {
    #[error("parameter {name} = {value}: expected {expected}")]
    Parameter { name: &'static str, value: String, expected: &'static str },
    #[error("{0}")]
    Grid(String),
    #[error(transparent)]
    Volume(#[from] vt_volume::VolumeError),
    #[error("{path}: {message}")]
    Output { path: std::path::PathBuf, message: String },
}

/// Checks that a parameter is finite and inside `[lo, hi]`.
pub(crate) fn check_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), ImagingError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ImagingError::Parameter { name, value: value.to_string(), expected })
    }
}
