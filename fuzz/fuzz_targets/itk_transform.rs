//! ITK transform files (`#Insight Transform File`, LPS): the input follows the magic line so
//! every run exercises the ITK parser.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let text = format!("#Insight Transform File V1.0\n{text}");
        if let Ok(a) = vt_transform::parse_affine(&text, "fuzz.txt") {
            assert!(a.matrix.iter().all(|v| v.is_finite()));
        }
    }
});
