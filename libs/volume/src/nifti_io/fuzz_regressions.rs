//! Inputs found by the fuzz targets (fuzz/fuzz_targets/nifti_*.rs) that once crashed a reader,
//! kept as bytes: each must now be a typed error naming the file and the field.

use super::*;

/// A header whose vox_offset is 7.3e36: as u64 it saturated to 2^64 − 1 and the required size
/// wrapped around to 31 bytes, so the size check passed and the anonymiser sliced past the end.
const VOX_OFFSET_WRAPS: &[u8] = include_bytes!("fuzz_regressions/vox_offset_wraps.bin");

#[test]
fn a_vox_offset_near_two_to_the_64_is_an_error_not_a_panic() {
    let name = "wrap.nii";
    for message in [
        anonymise_nifti_bytes(VOX_OFFSET_WRAPS, name).unwrap_err().to_string(),
        read_gray_bytes(VOX_OFFSET_WRAPS, name, None).unwrap_err().to_string(),
        read_labels_bytes(VOX_OFFSET_WRAPS, name, None).unwrap_err().to_string(),
        read_header_bytes(VOX_OFFSET_WRAPS, name).unwrap_err().to_string(),
    ] {
        assert!(message.contains(name) && message.contains("vox_offset"), "{message}");
    }
}
