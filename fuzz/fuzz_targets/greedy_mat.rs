//! Greedy/c3d RAS 4x4 `.mat` text.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(a) = vt_transform::parse_affine(text, "fuzz.mat") {
            assert!(a.matrix.iter().all(|v| v.is_finite()));
        }
    }
});
