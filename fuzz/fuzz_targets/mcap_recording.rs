//! MCAP recordings (vt-record's reader): records, chunks (zstd), metadata, every message.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(recording) = vt_record::Recording::from_bytes(data.to_vec(), std::path::Path::new("fuzz.mcap")) {
        let _ = recording.info();
        let _ = recording.truncated();
        let mut count = 0u64;
        for message in recording.messages() {
            if message.is_err() {
                break;
            }
            count += 1;
        }
        let _ = count;
    }
});
