//! NIfTI-1 grayscale reading (`.nii` or `.nii.gz` bytes): header checks, size limits, every
//! frame index form; and the anonymiser, which must keep the voxels it is given.
#![no_main]
use libfuzzer_sys::fuzz_target;
use vt_volume::nifti_io::{anonymise_nifti_bytes, read_gray_bytes, read_header_bytes};

fuzz_target!(|data: &[u8]| {
    let name = "fuzz.nii";
    let _ = read_header_bytes(data, name);
    let _ = read_gray_bytes(data, name, None);
    let _ = read_gray_bytes(data, name, Some(1));
    if let Ok((clean, _)) = anonymise_nifti_bytes(data, name) {
        let again = anonymise_nifti_bytes(&clean, name).expect("an anonymised file reads again");
        assert!(!again.1.removed_anything(), "anonymising twice removes nothing more");
        assert_eq!(again.0, clean);
    }
});
