//! Write → read round trips, checked against the writer's input and against the mcap
//! crate's own summary reader.

mod support;

use std::collections::HashMap;

use support::*;
use vt_record::{qos_yaml, QosDurability, QosHistory, QosProfile, QosReliability, Recording, TruncationReason};

/// A permutation of 0..n: log times out of order across chunks, so the reader must merge.
fn shuffled_time(i: u64, n: u64) -> u64 {
    5_000 + ((i * 7919) % n) * 1000
}

#[test]
fn round_trip_keeps_bytes_times_order_counts_and_metadata() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run1");
    let n = 300u64;
    let (mut w, a, b) = writer(&dir, 1500);
    assert_eq!(w.add_topic("/a", TYPE_A, SCHEMA_A, "").unwrap(), a, "same topic and type: same id");
    let mut expected: HashMap<u64, (&str, u64, Vec<u8>)> = HashMap::new();
    for i in 0..n {
        let (topic, name) = if i % 3 == 0 { (b, "/b") } else { (a, "/a") };
        let t = shuffled_time(i, n);
        w.write(topic, t, t + 3, &payload(i)).unwrap();
        expected.insert(t, (name, t + 3, payload(i)));
    }
    let summary = w.finish().unwrap();
    assert_eq!(summary.message_count, n);
    assert_eq!(summary.topics, vec![("/a".to_owned(), 200), ("/b".to_owned(), 100)]);
    assert_eq!((summary.start_ns, summary.end_ns), (5_000, 5_000 + (n - 1) * 1000));
    assert!(summary.chunk_count >= 5, "{} chunks", summary.chunk_count);
    assert_eq!(summary.mcap_path, dir.canonicalize().unwrap().join("run1_0.mcap"));

    // The mcap crate's summary section agrees with the writer.
    let bytes = std::fs::read(&summary.mcap_path).unwrap();
    assert_eq!(bytes.len() as u64, summary.file_bytes);
    let mcap_summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let stats = mcap_summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count, n);
    assert_eq!(stats.chunk_count as u64, summary.chunk_count);
    assert_eq!(mcap_summary.chunk_indexes.len() as u64, summary.chunk_count);
    // Chunks are bounded: the 1500-byte target plus at most one message record (≤ 31 + 104).
    for chunk in &mcap_summary.chunk_indexes {
        assert_eq!(chunk.compression, "zstd");
        assert!(chunk.uncompressed_size <= 1500 + 135 + 200, "chunk of {} bytes", chunk.uncompressed_size);
    }

    for path in [dir.clone(), summary.mcap_path.clone()] {
        let rec = Recording::open(&path).unwrap();
        assert_eq!(rec.truncated(), None);
        assert_eq!(rec.profile(), "ros2");
        assert_eq!(rec.info(), Some(&info()));
        assert_eq!(rec.message_count(), n);
        let topics: Vec<_> = rec
            .topics()
            .iter()
            .map(|t| (t.name.as_str(), t.type_name.as_str(), t.schema_text.as_str(), t.message_count))
            .collect();
        assert_eq!(topics, vec![("/a", TYPE_A, SCHEMA_A, 200), ("/b", TYPE_B, SCHEMA_B, 100)]);
        assert!(rec.topics().iter().all(|t| t.schema_encoding == "ros2msg" && t.message_encoding == "cdr"));
        let rosbag2 = rec.metadata("rosbag2").unwrap();
        assert_eq!(rosbag2["ROS_DISTRO"], vt_record::ROS_DISTRO);
        let yaml: serde_yaml::Value = serde_yaml::from_str(&rosbag2["serialized_metadata"]).unwrap();
        assert_eq!(yaml["message_count"].as_u64(), Some(n));

        let messages: Vec<_> = rec.messages().map(Result::unwrap).collect();
        assert_eq!(messages.len() as u64, n);
        for (k, m) in messages.iter().enumerate() {
            assert_eq!(m.log_time_ns, 5_000 + k as u64 * 1000, "log-time order");
            let (topic, publish, data) = &expected[&m.log_time_ns];
            assert_eq!((&*m.topic, m.publish_time_ns, &m.data), (*topic, *publish, data));
            assert_eq!(rec.topics()[m.topic_index].name, *topic);
        }
    }

    let yaml: serde_yaml::Value =
        serde_yaml::from_str(&std::fs::read_to_string(dir.join("metadata.yaml")).unwrap()).unwrap();
    let bag = &yaml["rosbag2_bagfile_information"];
    assert_eq!(bag["message_count"].as_u64(), Some(n));
    assert_eq!(bag["relative_file_paths"][0].as_str(), Some("run1_0.mcap"));
    assert_eq!(bag["topics_with_message_count"][1]["message_count"].as_u64(), Some(100));
    assert_eq!(bag["duration"]["nanoseconds"].as_u64(), Some((n - 1) * 1000));
    assert_eq!(bag["custom_data"]["extra.note"].as_str(), Some("hello: world"));
}

#[test]
fn the_same_input_gives_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let one = write_monotonic(&tmp.path().join("x").join("rec"), 120, 700).0;
    let two = write_monotonic(&tmp.path().join("y").join("rec"), 120, 700).0;
    assert_eq!(std::fs::read(one.mcap_path).unwrap(), std::fs::read(two.mcap_path).unwrap());
    assert_eq!(
        std::fs::read(one.dir.join("metadata.yaml")).unwrap(),
        std::fs::read(two.dir.join("metadata.yaml")).unwrap()
    );
}

#[test]
fn drop_without_finish_keeps_exactly_the_completed_chunks() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("dropped");
    let (mut w, a, _) = writer(&dir, 600);
    for i in 0..57 {
        w.write(a, 100 + i, 100 + i, &payload(i)).unwrap();
    }
    let committed = w.messages_committed();
    assert!(committed > 0 && committed < 57, "committed {committed}");
    let chunks = w.chunks_completed();
    drop(w);

    let rec = Recording::open(&dir).unwrap();
    let cut = rec.truncated().copied().unwrap();
    assert_eq!(cut.reason, TruncationReason::Unfinished);
    assert_eq!(cut.file_bytes, std::fs::metadata(rec.mcap_path()).unwrap().len());
    // The interim tail after the data: DataEnd (13) + Footer (29) + magic (8).
    assert_eq!(cut.offset + 50, cut.file_bytes);
    assert_eq!(rec.message_count(), committed);
    let got: Vec<_> = rec.messages().map(|m| m.unwrap()).collect();
    let want: Vec<_> = (0..committed).map(payload).collect();
    assert_eq!(got.iter().map(|m| m.data.clone()).collect::<Vec<_>>(), want);

    // The mcap crate reads it linearly too, and metadata.yaml has the committed counts.
    let bytes = std::fs::read(rec.mcap_path()).unwrap();
    assert_eq!(mcap::MessageStream::new(&bytes).unwrap().count() as u64, committed);
    assert!(mcap::Summary::read(&bytes).unwrap().is_none(), "no summary section");
    let yaml: serde_yaml::Value =
        serde_yaml::from_str(&std::fs::read_to_string(dir.join("metadata.yaml")).unwrap()).unwrap();
    assert_eq!(yaml["rosbag2_bagfile_information"]["message_count"].as_u64(), Some(committed));
    assert!(chunks >= 1);
}

#[test]
fn qos_text_is_kept_on_the_channel() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("qos");
    let qos = qos_yaml(&[QosProfile {
        history: QosHistory::KeepAll,
        depth: 0,
        reliability: QosReliability::Reliable,
        durability: QosDurability::TransientLocal,
    }]);
    let mut w = vt_record::RecordingWriter::create(&dir, &info()).unwrap();
    let t = w.add_topic("/q", TYPE_A, SCHEMA_A, &qos).unwrap();
    w.write(t, 1, 1, &payload(3)).unwrap();
    w.finish().unwrap();
    let rec = Recording::open(&dir).unwrap();
    assert_eq!(rec.topics()[0].qos_yaml, qos.trim());
    assert!(rec.topics()[0].qos_yaml.contains("durability: transient_local"));
    let yaml: serde_yaml::Value =
        serde_yaml::from_str(&std::fs::read_to_string(dir.join("metadata.yaml")).unwrap()).unwrap();
    let profile = &yaml["rosbag2_bagfile_information"]["topics_with_message_count"][0]["topic_metadata"]
        ["offered_qos_profiles"][0];
    assert_eq!(profile["history"].as_str(), Some("keep_all"));
}

#[test]
fn writer_and_recording_can_move_to_another_thread() {
    fn assert_send<T: Send>() {}
    assert_send::<vt_record::RecordingWriter>();
    assert_send::<Recording>();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("threads");
    let (mut w, a, _) = writer(&dir, 4096);
    let summary = std::thread::spawn(move || {
        w.write(a, 7, 7, &payload(7)).unwrap();
        w.finish().unwrap()
    })
    .join()
    .unwrap();
    assert_eq!(summary.message_count, 1);
    assert_eq!(Recording::open(&dir).unwrap().messages().next().unwrap().unwrap().data, payload(7));
}

#[test]
fn complete_chunk_makes_a_few_messages_survive_a_drop_and_a_bad_file_list_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("milestone");
    let (mut w, a, b) = writer(&dir, 1 << 20);
    w.write(a, 10, 10, &payload(1)).unwrap();
    w.write(b, 20, 20, &payload(2)).unwrap();
    assert_eq!(w.messages_committed(), 0);
    w.complete_chunk().unwrap();
    w.complete_chunk().unwrap(); // nothing open: no empty chunk
    assert_eq!((w.messages_committed(), w.chunks_completed()), (2, 1));
    w.write(a, 30, 30, &payload(3)).unwrap();
    drop(w);
    let rec = Recording::open(&dir).unwrap();
    let got: Vec<_> =
        rec.messages().map(|m| m.unwrap()).map(|m| (m.topic.to_string(), m.log_time_ns, m.data)).collect();
    assert_eq!(got, vec![("/a".to_owned(), 10, payload(1)), ("/b".to_owned(), 20, payload(2))]);

    let yaml = dir.join("metadata.yaml");
    let text = std::fs::read_to_string(&yaml).unwrap().replace("milestone_0.mcap", "../milestone_0.mcap");
    std::fs::write(&yaml, text).unwrap();
    assert!(matches!(Recording::open(&dir).unwrap_err(), vt_record::RecordError::NotARecording { .. }));
}
