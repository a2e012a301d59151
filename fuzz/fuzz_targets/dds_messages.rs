//! DDS messages: vt-msgs `decode` of every message type (the first byte picks the type), and
//! a decoded message encodes again.
#![no_main]
use libfuzzer_sys::fuzz_target;
use vt_msgs::*;

fn round_trip<T: RosMessage>(bytes: &[u8]) {
    if let Ok(m) = decode::<T>(bytes) {
        let again = encode(&m).expect("a decoded message encodes");
        let twice = encode(&decode::<T>(&again).expect("and decodes again")).expect("and encodes again");
        assert_eq!(twice, again, "decode ∘ encode is the identity on what decodes");
    }
}

macro_rules! by_selector {
    ($selector:expr, $bytes:expr, $($t:ty),* $(,)?) => {{
        let types: &[fn(&[u8])] = &[$(round_trip::<$t>),*];
        types[$selector as usize % types.len()]($bytes)
    }};
}

fuzz_target!(|data: &[u8]| {
    let Some((&selector, bytes)) = data.split_first() else { return };
    by_selector!(
        selector,
        bytes,
        Provenance,
        CaseHeader,
        VolumeGeometry,
        Volume,
        DataArray,
        TriangleMesh,
        ValveAxis,
        StepOutcome,
        ConvergenceSeries,
        MedialModel,
        AffineTransform,
        DisplacementField,
        Registration,
        DirectRegistration,
        FeFrame,
        FeSummary,
        FeClosure,
        TrackingResult,
        StrainField,
        Statistic,
        LeafletStatistics,
        StrainResult,
        CaseInfo,
        CaseReport,
        Progress,
        CaseRequest,
        WorkerStatus,
        Chunk,
        ChunkAck,
        ProcessCaseGoal,
        ProcessCaseResult,
        ProcessCaseFeedback,
        Time,
        Header,
        Point,
    );
});
