//! Cutting a message's CDR into chunks and putting it back together: pure logic, no DDS, so every rule
//! (duplicates, disagreeing chunks, size and hash checks, expiry) is unit-tested with a fake clock.

use std::collections::{BTreeMap, HashMap, HashSet, VecDeque};
use std::ops::Range;
use std::time::{Duration, Instant};

use vt_msgs::Chunk;

/// The byte ranges of the pieces of a `len`-byte payload cut into `chunk_bytes` pieces (at least one piece).
pub fn piece_ranges(len: usize, chunk_bytes: usize) -> Vec<Range<usize>> {
    let size = chunk_bytes.max(1);
    let count = len.div_ceil(size).max(1);
    (0..count).map(|i| i * size..((i + 1) * size).min(len)).collect()
}

/// A transfer: the writing node's name and its transfer id.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct TransferKey {
    pub writer: String,
    pub transfer_id: u64,
}

/// A transfer put back together and verified.
#[derive(Debug)]
pub struct Completed {
    pub key: TransferKey,
    pub bytes: Vec<u8>,
    pub chunks: u32,
    pub sha256: String,
    /// From its first chunk to its last.
    pub elapsed: Duration,
}

/// A transfer given up on; `error` is what the reader acknowledges.
#[derive(Debug, PartialEq)]
pub struct Failure {
    pub key: TransferKey,
    pub error: String,
}

#[derive(Debug)]
pub enum Outcome {
    /// More chunks to come.
    Pending,
    /// A chunk seen before (or of a transfer already finished): ignored.
    Duplicate,
    Complete(Completed),
    Failed(Failure),
}

struct Partial {
    type_name: String,
    count: u32,
    total_bytes: u64,
    sha256: String,
    pieces: BTreeMap<u32, Vec<u8>>,
    received: u64,
    started: Instant,
    last_seen: Instant,
}

/// Reassembles the transfers of one topic.
pub struct Reassembler {
    expected_type: String,
    partial: HashMap<TransferKey, Partial>,
    finished: HashSet<TransferKey>,
    finished_order: VecDeque<TransferKey>,
}

/// How many finished transfers are remembered so their late duplicates are ignored.
const REMEMBERED: usize = 1024;

impl Reassembler {
    /// `expected_type` is the topic's `package/msg/Type`; chunks of another type are rejected.
    pub fn new(expected_type: &str) -> Reassembler {
        Reassembler {
            expected_type: expected_type.to_string(),
            partial: HashMap::new(),
            finished: HashSet::new(),
            finished_order: VecDeque::new(),
        }
    }

    /// Transfers with some but not all chunks.
    pub fn in_progress(&self) -> usize {
        self.partial.len()
    }

    pub fn accept(&mut self, chunk: Chunk, now: Instant) -> Outcome {
        let key = TransferKey { writer: chunk.writer.clone(), transfer_id: chunk.transfer_id };
        if self.finished.contains(&key) {
            return Outcome::Duplicate;
        }
        if let Err(error) = self.check(&key, &chunk) {
            self.partial.remove(&key);
            self.finish(key.clone());
            return Outcome::Failed(Failure { key, error });
        }
        let partial = self.partial.entry(key.clone()).or_insert_with(|| Partial {
            type_name: chunk.type_name.clone(),
            count: chunk.count,
            total_bytes: chunk.total_bytes,
            sha256: chunk.sha256.clone(),
            pieces: BTreeMap::new(),
            received: 0,
            started: now,
            last_seen: now,
        });
        if partial.pieces.contains_key(&chunk.index) {
            return Outcome::Duplicate;
        }
        partial.last_seen = now;
        partial.received += chunk.data.len() as u64;
        if partial.received > partial.total_bytes {
            let error = format!("{} bytes received, more than the announced {}", partial.received, partial.total_bytes);
            self.partial.remove(&key);
            self.finish(key.clone());
            return Outcome::Failed(Failure { key, error });
        }
        partial.pieces.insert(chunk.index, chunk.data);
        if partial.pieces.len() < partial.count as usize {
            return Outcome::Pending;
        }
        let Some(done) = self.partial.remove(&key) else {
            return Outcome::Pending;
        };
        self.finish(key.clone());
        complete(key, done, now)
    }

    /// Gives up on transfers that saw no chunk for `timeout`.
    pub fn expire(&mut self, now: Instant, timeout: Duration) -> Vec<Failure> {
        let stale: Vec<TransferKey> = self
            .partial
            .iter()
            .filter(|(_, p)| now.saturating_duration_since(p.last_seen) >= timeout)
            .map(|(k, _)| k.clone())
            .collect();
        let mut failures = Vec::new();
        for key in stale {
            if let Some(p) = self.partial.remove(&key) {
                let error = format!(
                    "incomplete after {:.0} s without a chunk: {} of {} chunks ({} of {} bytes)",
                    timeout.as_secs_f64(),
                    p.pieces.len(),
                    p.count,
                    p.received,
                    p.total_bytes
                );
                self.finish(key.clone());
                failures.push(Failure { key, error });
            }
        }
        failures
    }

    /// The chunk on its own, and against the first chunk of its transfer.
    fn check(&self, key: &TransferKey, chunk: &Chunk) -> Result<(), String> {
        if chunk.type_name != self.expected_type {
            return Err(format!("carries {}, this topic is {}", chunk.type_name, self.expected_type));
        }
        if chunk.count == 0 || chunk.index >= chunk.count {
            return Err(format!("chunk index {} of count {} is impossible", chunk.index, chunk.count));
        }
        if let Some(p) = self.partial.get(key) {
            if (p.count, p.total_bytes, &p.sha256, &p.type_name)
                != (chunk.count, chunk.total_bytes, &chunk.sha256, &chunk.type_name)
            {
                return Err(format!(
                    "chunk {} disagrees with the transfer's first chunk (count {}/{}, total {}/{} bytes)",
                    chunk.index, chunk.count, p.count, chunk.total_bytes, p.total_bytes
                ));
            }
        }
        Ok(())
    }

    fn finish(&mut self, key: TransferKey) {
        if self.finished.insert(key.clone()) {
            self.finished_order.push_back(key);
        }
        while self.finished_order.len() > REMEMBERED {
            if let Some(old) = self.finished_order.pop_front() {
                self.finished.remove(&old);
            }
        }
    }
}

fn complete(key: TransferKey, done: Partial, now: Instant) -> Outcome {
    if done.received != done.total_bytes {
        let error =
            format!("size mismatch: {} bytes in {} chunks, {} announced", done.received, done.count, done.total_bytes);
        return Outcome::Failed(Failure { key, error });
    }
    let mut bytes = Vec::with_capacity(done.received as usize);
    for piece in done.pieces.into_values() {
        bytes.extend_from_slice(&piece);
    }
    let sha256 = vt_msgs::sha256_hex(&bytes);
    if sha256 != done.sha256 {
        let error =
            format!("SHA-256 mismatch: announced {}, reassembled {} bytes hash to {sha256}", done.sha256, bytes.len());
        return Outcome::Failed(Failure { key, error });
    }
    Outcome::Complete(Completed {
        key,
        bytes,
        chunks: done.count,
        sha256,
        elapsed: now.saturating_duration_since(done.started),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TYPE: &str = "valvetrack_msgs/msg/Volume";

    fn chunks(payload: &[u8], size: usize, id: u64) -> Vec<Chunk> {
        let ranges = piece_ranges(payload.len(), size);
        let count = ranges.len() as u32;
        ranges
            .into_iter()
            .enumerate()
            .map(|(i, r)| Chunk {
                type_name: TYPE.into(),
                writer: "/vt/w1/ingest".into(),
                transfer_id: id,
                index: i as u32,
                count,
                total_bytes: payload.len() as u64,
                sha256: vt_msgs::sha256_hex(payload),
                data: payload[r].to_vec(),
            })
            .collect()
    }

    fn payload(n: usize) -> Vec<u8> {
        (0..n).map(|i| (i * 7 + i / 251) as u8).collect()
    }

    #[test]
    fn ranges_cover_the_payload_exactly() {
        assert_eq!(piece_ranges(10, 4), vec![0..4, 4..8, 8..10]);
        assert_eq!(piece_ranges(8, 4), vec![0..4, 4..8]);
        assert_eq!(piece_ranges(0, 4), vec![0..0]);
        assert_eq!(piece_ranges(3, 4), vec![0..3]);
    }

    #[test]
    fn out_of_order_with_duplicates_reassembles_bit_exact() {
        let data = payload(10_000);
        let mut parts = chunks(&data, 1024, 5);
        assert_eq!(parts.len(), 10);
        parts.reverse();
        let t0 = Instant::now();
        let mut r = Reassembler::new(TYPE);
        let dup = parts[3].clone();
        let mut result = None;
        for (i, c) in parts.into_iter().enumerate() {
            if i == 5 {
                assert!(matches!(r.accept(dup.clone(), t0), Outcome::Duplicate));
            }
            match r.accept(c, t0 + Duration::from_millis(i as u64)) {
                Outcome::Pending => assert!(i < 9),
                Outcome::Complete(done) => result = Some(done),
                other => panic!("{other:?}"),
            }
        }
        let done = result.unwrap();
        assert_eq!(done.bytes, data);
        assert_eq!((done.chunks, done.elapsed), (10, Duration::from_millis(9)));
        assert_eq!(r.in_progress(), 0);
        // A late duplicate of a finished transfer is ignored, not a new transfer.
        assert!(matches!(r.accept(dup, t0), Outcome::Duplicate));
        assert_eq!(r.in_progress(), 0);
    }

    #[test]
    fn a_flipped_byte_fails_the_hash() {
        let data = payload(3000);
        let mut parts = chunks(&data, 1000, 1);
        parts[1].data[17] ^= 0x40;
        let mut r = Reassembler::new(TYPE);
        let now = Instant::now();
        let outcomes: Vec<Outcome> = parts.into_iter().map(|c| r.accept(c, now)).collect();
        let Outcome::Failed(f) = &outcomes[2] else { panic!("{outcomes:?}") };
        assert!(f.error.starts_with("SHA-256 mismatch: announced "), "{}", f.error);
        assert!(f.error.contains("3000 bytes"), "{}", f.error);
    }

    #[test]
    fn sizes_types_and_indices_are_checked() {
        let data = payload(3000);
        let now = Instant::now();
        let mut short = chunks(&data, 1000, 2);
        short[2].data.truncate(999);
        let mut r = Reassembler::new(TYPE);
        let last = short.into_iter().map(|c| r.accept(c, now)).last().unwrap();
        let Outcome::Failed(f) = last else { panic!("{last:?}") };
        assert_eq!(f.error, "size mismatch: 2999 bytes in 3 chunks, 3000 announced");

        let mut long = chunks(&data, 1000, 3);
        long[1].data.extend_from_slice(&[0; 2000]);
        let outcomes: Vec<Outcome> = long.into_iter().map(|c| r.accept(c, now)).collect();
        let Outcome::Failed(f) = &outcomes[1] else { panic!("{outcomes:?}") };
        assert_eq!(f.error, "4000 bytes received, more than the announced 3000");
        // The rest of a failed transfer is ignored.
        assert!(matches!(outcomes[2], Outcome::Duplicate));

        let mut wrong = chunks(&data, 1000, 4);
        wrong[0].type_name = "valvetrack_msgs/msg/TriangleMesh".into();
        let Outcome::Failed(f) = r.accept(wrong[0].clone(), now) else { panic!() };
        assert_eq!(f.error, "carries valvetrack_msgs/msg/TriangleMesh, this topic is valvetrack_msgs/msg/Volume");

        let mut bad = chunks(&data, 1000, 6);
        bad[0].index = 3;
        let Outcome::Failed(f) = r.accept(bad[0].clone(), now) else { panic!() };
        assert_eq!(f.error, "chunk index 3 of count 3 is impossible");

        let mut disagree = chunks(&data, 1000, 7);
        disagree[1].total_bytes = 4000;
        assert!(matches!(r.accept(disagree[0].clone(), now), Outcome::Pending));
        let Outcome::Failed(f) = r.accept(disagree[1].clone(), now) else { panic!() };
        assert!(f.error.starts_with("chunk 1 disagrees"), "{}", f.error);
    }

    #[test]
    fn incomplete_transfers_expire_after_the_timeout() {
        let data = payload(5000);
        let parts = chunks(&data, 1000, 9);
        let t0 = Instant::now();
        let mut r = Reassembler::new(TYPE);
        for c in parts.into_iter().take(3) {
            assert!(matches!(r.accept(c, t0), Outcome::Pending));
        }
        assert!(r.expire(t0 + Duration::from_secs(59), Duration::from_secs(60)).is_empty());
        let failures = r.expire(t0 + Duration::from_secs(60), Duration::from_secs(60));
        assert_eq!(
            failures,
            vec![Failure {
                key: TransferKey { writer: "/vt/w1/ingest".into(), transfer_id: 9 },
                error: "incomplete after 60 s without a chunk: 3 of 5 chunks (3000 of 5000 bytes)".into()
            }]
        );
        assert_eq!(r.in_progress(), 0);
    }
}
