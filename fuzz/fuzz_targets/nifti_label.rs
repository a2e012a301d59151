//! NIfTI-1 label maps: integer and float stored types, range and integrality checks.
#![no_main]
use libfuzzer_sys::fuzz_target;
use vt_volume::nifti_io::read_labels_bytes;

fuzz_target!(|data: &[u8]| {
    let _ = read_labels_bytes(data, "fuzz.nii", None);
    let _ = read_labels_bytes(data, "fuzz.nii", Some(0));
});
