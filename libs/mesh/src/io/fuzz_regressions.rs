//! Inputs found by the fuzz targets (fuzz/fuzz_targets/mesh_*.rs) that once hung or crashed a
//! reader, kept as bytes: each must now end quickly in a typed error naming the file.

use std::time::{Duration, Instant};

/// A binary PLY with an element `bace` of 3.3·10^13 items and no properties: the reader
/// looped over the empty items for hours (libFuzzer timeout).
const PLY_EMPTY_ELEMENT_COUNT: &[u8] = include_bytes!("fuzz_regressions/ply_empty_element_count.bin");

#[test]
fn a_huge_count_of_an_element_without_properties_ends_at_once() {
    let started = Instant::now();
    let result = super::read_mesh_bytes(PLY_EMPTY_ELEMENT_COUNT, "empty_element.ply");
    assert!(started.elapsed() < Duration::from_secs(2), "{:?}", started.elapsed());
    let message = result.unwrap_err().to_string();
    assert!(message.contains("empty_element.ply"), "{message}");
}
