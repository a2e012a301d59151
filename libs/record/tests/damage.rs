//! Truncated, corrupt and garbage files, and the writer's input checks.

mod support;

use support::*;
use vt_record::{RecordError, Recording, RecordingWriter, TruncationReason};

/// (start, end) of every chunk record, from the mcap crate's chunk indexes.
fn chunk_extents(bytes: &[u8]) -> Vec<(u64, u64)> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    summary.chunk_indexes.iter().map(|c| (c.chunk_start_offset, c.chunk_start_offset + c.chunk_length)).collect()
}

#[test]
fn a_cut_file_reads_the_complete_chunks_before_the_cut_at_every_cut_point() {
    let tmp = tempfile::tempdir().unwrap();
    let (summary, committed_after_chunk) = write_monotonic(&tmp.path().join("full"), 240, 900);
    let bytes = std::fs::read(&summary.mcap_path).unwrap();
    let chunks = chunk_extents(&bytes);
    assert_eq!(chunks.len(), committed_after_chunk.len());
    assert!(chunks.len() >= 6, "{} chunks", chunks.len());
    let header_end = chunks[0].0 as usize; // magic, header and the info metadata precede chunk 1

    let cut_path = tmp.path().join("cut.mcap");
    let mut checked = 0;
    // Cut inside the header, inside and at the end of each chunk, in the summary.
    let mut cuts: Vec<usize> = (0..bytes.len()).step_by(173).collect();
    cuts.extend(chunks.iter().flat_map(|&(s, e)| [s as usize, s as usize + 5, e as usize - 1, e as usize]));
    for cut in cuts {
        std::fs::write(&cut_path, &bytes[..cut]).unwrap();
        let result = Recording::open(&cut_path);
        if cut < header_end.min(30) {
            // Inside the magic or header: not a recording, a typed error naming the file.
            let err = result.unwrap_err();
            assert!(matches!(err, RecordError::Corrupt { .. }), "cut {cut}: {err}");
            assert!(err.to_string().contains("cut.mcap"), "{err}");
            continue;
        }
        let rec = result.unwrap_or_else(|e| panic!("cut {cut}: {e}"));
        let complete = chunks.iter().filter(|&&(_, end)| end as usize <= cut).count();
        let want = if complete == 0 { 0 } else { committed_after_chunk[complete - 1] };
        let truncation = rec.truncated().copied().expect("a cut file is truncated");
        assert!(truncation.offset as usize <= cut, "cut {cut}: offset {}", truncation.offset);
        assert_eq!(truncation.file_bytes as usize, cut);
        if truncation.reason == TruncationReason::EndsBetweenRecords {
            assert_eq!(truncation.offset as usize, cut);
        }
        // Messages of complete chunks only; the summary section adds nothing.
        assert_eq!(rec.message_count(), want, "cut {cut}");
        let got: Vec<_> = rec.messages().map(|m| m.unwrap().data).collect();
        assert_eq!(got, (0..want).map(payload).collect::<Vec<_>>(), "cut {cut}");
        checked += 1;
    }
    assert!(checked > 20);
}

#[test]
fn garbage_and_corrupt_files_are_errors_naming_file_and_offset() {
    let tmp = tempfile::tempdir().unwrap();
    let garbage = tmp.path().join("garbage.mcap");
    // A deterministic byte soup.
    let soup: Vec<u8> = (0..5000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    std::fs::write(&garbage, &soup).unwrap();
    let err = Recording::open(&garbage).unwrap_err();
    assert!(matches!(err, RecordError::Corrupt { offset: 0, .. }), "{err}");
    assert!(err.to_string().contains("garbage.mcap") && err.to_string().contains("bad magic"), "{err}");

    // The right magic, then garbage: the first record is no header.
    let mut fake = mcap::MAGIC.to_vec();
    fake.extend_from_slice(&soup);
    std::fs::write(&garbage, &fake).unwrap();
    let err = Recording::open(&garbage).unwrap_err();
    assert!(matches!(err, RecordError::Corrupt { offset: 8, .. }), "{err}");

    std::fs::write(&garbage, b"").unwrap();
    assert!(matches!(Recording::open(&garbage).unwrap_err(), RecordError::Corrupt { .. }));

    let (summary, _) = write_monotonic(&tmp.path().join("ok"), 100, 800);
    let bytes = std::fs::read(&summary.mcap_path).unwrap();
    let (first, _) = chunk_extents(&bytes)[0];
    let broken = tmp.path().join("broken.mcap");

    // A chunk length of 2^40: over the reader's record limit, refused without allocating.
    let mut huge = bytes.clone();
    huge[first as usize + 1..first as usize + 9].copy_from_slice(&(1u64 << 40).to_le_bytes());
    std::fs::write(&broken, &huge).unwrap();
    let err = Recording::open(&broken).unwrap_err();
    assert!(matches!(err, RecordError::Corrupt { offset, .. } if offset == first), "{err}");

    // A flipped byte inside the compressed records: a decompression or CRC error at that chunk.
    let mut flipped = bytes.clone();
    let inside = first as usize + 9 + 40 + 30;
    flipped[inside] ^= 0x5a;
    std::fs::write(&broken, &flipped).unwrap();
    let err = Recording::open(&broken).unwrap_err();
    assert!(matches!(err, RecordError::Corrupt { offset, .. } if offset == first), "{err}");
    assert!(err.to_string().contains("broken.mcap"));

    // A directory without any .mcap is not a recording.
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert!(matches!(Recording::open(&empty).unwrap_err(), RecordError::NotARecording { .. }));
    assert!(matches!(Recording::open(&tmp.path().join("missing")).unwrap_err(), RecordError::NotARecording { .. }));
}

#[test]
fn writer_rejects_bad_cdr_conflicting_topics_and_used_directories() {
    let tmp = tempfile::tempdir().unwrap();
    let (mut w, a, _) = writer(&tmp.path().join("w"), 4096);
    let err = w.write(a, 1, 1, &[1, 2, 3, 4, 5]).unwrap_err();
    assert!(matches!(&err, RecordError::BadMessage { topic, .. } if topic == "/a"), "{err}");
    assert!(matches!(w.write(a, 1, 1, &[0, 1]).unwrap_err(), RecordError::BadMessage { .. }));
    w.write(a, 1, 1, &[0, 0, 0, 0, 9]).unwrap(); // CDR big endian is a valid header
    w.write(a, 2, 2, &[0, 1, 0, 0]).unwrap(); // an empty body too

    let err = w.add_topic("/a", TYPE_B, SCHEMA_B, "").unwrap_err();
    assert!(
        matches!(&err, RecordError::TopicTypeConflict { existing, requested, .. } if existing == TYPE_A && requested == TYPE_B),
        "{err}"
    );
    assert!(matches!(w.add_topic("/a", TYPE_A, "uint16 x\n", "").unwrap_err(), RecordError::BadTopic { .. }));
    assert!(matches!(w.add_topic("/c", TYPE_A, "uint16 x\n", "").unwrap_err(), RecordError::BadTopic { .. }));
    assert!(matches!(w.add_topic("no_slash", TYPE_A, SCHEMA_A, "").unwrap_err(), RecordError::BadTopic { .. }));
    assert!(matches!(w.add_topic("/c", "Blob", SCHEMA_A, "").unwrap_err(), RecordError::BadTopic { .. }));
    assert!(matches!(w.add_topic("/c", TYPE_A, SCHEMA_A, "- depth: 1\n").unwrap_err(), RecordError::BadTopic { .. }));
    let summary = w.finish().unwrap();
    assert_eq!(summary.message_count, 2);

    // A topic id of another writer.
    let mut other = RecordingWriter::create(&tmp.path().join("other"), &info()).unwrap();
    other.add_topic("/only", TYPE_A, SCHEMA_A, "").unwrap();
    let (_, _, b) = writer(&tmp.path().join("third"), 4096);
    assert!(matches!(other.write(b, 1, 1, &payload(1)).unwrap_err(), RecordError::UnknownTopic(1)));

    // The directory of a recording, or a file, cannot take a new one; an empty one can.
    assert!(matches!(RecordingWriter::create(&summary.dir, &info()).unwrap_err(), RecordError::NotEmpty { .. }));
    let file = tmp.path().join("plain.txt");
    std::fs::write(&file, b"x").unwrap();
    assert!(RecordingWriter::create(&file, &info()).is_err());
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    RecordingWriter::create(&empty, &info()).unwrap().finish().unwrap();
    assert_eq!(Recording::open(&empty).unwrap().message_count(), 0);
}
