//! The same case twice gives the same report numbers (timings aside) and the same artefacts,
//! also with a different number of threads.

mod common;

use common::*;
use vt_case::Modality;
use vt_phantom::{Age, ValveType};

#[test]
fn the_same_case_twice_gives_identical_numbers() {
    let (_dir, case) = make_case(ValveType::Tav, Age::Adult, Modality::Tee, 5);
    // The paper's registration settings: with the quick 30x15 iterations this small phantom's
    // tracking loses its leaflets since the engine smooths the field as Greedy does.
    let params = test_params();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| vt_pipeline::run_case(&case, &params, &vt_observe::Silent).unwrap())
    };
    let (a, b) = (run(1), run(3));
    let (mut ra, mut rb) = (a.report.clone(), b.report.clone());
    assert!(ra.errors.is_empty(), "{:?}", ra.errors);
    assert!(ra.timings_s.contains_key("fe") && ra.timings_s.contains_key("total"));
    ra.timings_s.clear();
    rb.timings_s.clear();
    assert_eq!(ra, rb);
    assert_eq!(ra.parameters_hash, params.hash().unwrap());
    let (ta, tb) = (a.tracking.unwrap(), b.tracking.unwrap());
    assert_eq!(ta.tracked, tb.tracked);
    assert_eq!(ta.proposed.data(), tb.proposed.data());
    assert_eq!(ta.phi3.warp.data(), tb.phi3.warp.data());
}
