//! NIfTI-1 3-vector images (Greedy/ITK warps): the 5D layout checks and the component planes.
#![no_main]
use libfuzzer_sys::fuzz_target;
use vt_volume::nifti_io::read_vector3_bytes;

fuzz_target!(|data: &[u8]| {
    let _ = read_vector3_bytes(data, "fuzz_warp.nii");
});
