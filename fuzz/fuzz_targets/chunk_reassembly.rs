//! Chunk reassembly (vt-ros `reassembly.rs`, pure): a payload cut into pieces and delivered
//! in the order, duplication, corruption and timing the input says. Whatever completes must be
//! the payload (size and SHA-256 are checked by the reassembler), and nothing panics.
//!
//! The module is compiled in from its source file: it is pure (std and vt-msgs only), and
//! depending on vt-ros would build RustDDS and ros2-client with the sanitizer.
#![no_main]
use std::time::{Duration, Instant};

use libfuzzer_sys::fuzz_target;
use vt_msgs::Chunk;

#[allow(dead_code)]
#[path = "../../libs/ros/src/reassembly.rs"]
mod reassembly;
use reassembly::{piece_ranges, Outcome, Reassembler};

const TYPE: &str = "valvetrack_msgs/msg/Volume";

fuzz_target!(|data: &[u8]| {
    let Some((&[chunk_byte, payload_len], rest)) = data.split_first_chunk::<2>() else { return };
    let len = (payload_len as usize).min(rest.len());
    let (payload, ops) = rest.split_at(len);
    let ranges = piece_ranges(payload.len(), 1 + chunk_byte as usize % 32);
    let sha = vt_msgs::sha256_hex(payload);
    let chunk = |index: usize, transfer_id: u64| Chunk {
        writer: "w".into(),
        transfer_id,
        type_name: TYPE.into(),
        index: index as u32,
        count: ranges.len() as u32,
        total_bytes: payload.len() as u64,
        sha256: sha.clone(),
        data: payload[ranges[index].clone()].to_vec(),
    };
    let mut r = Reassembler::new(TYPE);
    let start = Instant::now();
    let mut now = start;
    for pair in ops.chunks(2) {
        let (op, arg) = (pair[0], *pair.get(1).unwrap_or(&0));
        let index = arg as usize % ranges.len();
        let transfer = (op >> 4) as u64 % 3;
        let mut c = chunk(index, transfer);
        match op % 8 {
            0..=2 => {}
            3 => c.data.iter_mut().for_each(|b| *b ^= arg | 1),
            4 => c.count = c.count.wrapping_add(arg as u32),
            5 => c.total_bytes = c.total_bytes.wrapping_add(arg as u64).wrapping_sub(3),
            6 => c.index = c.index.wrapping_add(u32::from(arg) << 24),
            _ => {
                now += Duration::from_millis(arg as u64 * 40);
                let _ = r.expire(now, Duration::from_secs(5));
                continue;
            }
        }
        if let Outcome::Complete(done) = r.accept(c, now) {
            assert_eq!(done.bytes, payload, "a completed transfer is the payload");
            assert_eq!(done.sha256, sha);
        }
    }
    let _ = r.expire(now + Duration::from_secs(3600), Duration::from_secs(5));
});
