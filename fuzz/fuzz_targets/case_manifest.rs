//! The case manifest (`case.yaml`): YAML, typed fields, validation, warnings.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = vt_case::parse_manifest(text, std::path::Path::new("case.yaml"));
    }
});
