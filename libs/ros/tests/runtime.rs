//! The node runtime on real DDS: small topics round trip, transient-local case data reaches a late joiner,
//! parameters are ROS 2 parameters, a bad domain id is refused.

mod common;

use std::time::Duration;

use common::{args, start, WAIT};
use ros2_client::ParameterValue;
use vt_launch::NodeKind;
use vt_msgs::{CaseHeader, CaseInfo, Header, Progress, Provenance, Time};
use vt_ros::topics::{CASE_INFO, OPEN_FRAME, PROGRESS};
use vt_ros::{NodeRuntime, RuntimeOptions};

fn case_header(case_id: &str) -> CaseHeader {
    CaseHeader {
        header: Header { stamp: Time { sec: 1_765_000_000, nanosec: 123_456_789 }, frame_id: "ras".into() },
        case_id: case_id.into(),
        run_id: "run-7".into(),
        provenance: Provenance {
            node: "/vt/w1/ingest".into(),
            version: "0.1.0".into(),
            parameters_hash: "ab".repeat(32),
            input_hashes: vec!["cd".repeat(32), "ef".repeat(32)],
            content_hash: "01".repeat(32),
        },
    }
}

fn case_info(case_id: &str) -> CaseInfo {
    CaseInfo {
        header: case_header(case_id),
        case_dir: "/data/c1".into(),
        leaflet_names: vec!["ncc".into(), "lcc".into(), "rcc".into()],
        leaflet_labels: vec![1, 2, 3],
        thickness_mm: 1.2,
        pressure_mmhg: 80.0,
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn small_topic_round_trip_keeps_every_header_field() {
    let mut ingest = start(NodeKind::Ingest, "ingest", "/vt/w1", 201).await;
    let mut strain = start(NodeKind::Strain, "strain", "/vt/w1", 201).await;
    assert_eq!(ingest.full_name(), "/vt/w1/ingest");
    assert_eq!(ingest.topic_name(&PROGRESS), "/vt/w1/progress");
    let subscription = strain.subscription::<Progress>(&PROGRESS).unwrap();
    let publisher = ingest.publisher::<Progress>(&PROGRESS).unwrap();
    let sent = Progress { header: case_header("c1"), stage: "fe".into(), fraction: 0.375, message: "step 3".into() };
    // Progress is volatile: repeat until the reader has matched, then compare what arrived.
    let mut received = None;
    for _ in 0..100 {
        publisher.publish(sent.clone()).await.unwrap();
        if let Ok((m, _)) = subscription.next(Duration::from_millis(100)).await {
            received = Some(m);
            break;
        }
    }
    assert_eq!(received, Some(sent));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_late_joiner_gets_transient_local_case_data() {
    let mut ingest = start(NodeKind::Ingest, "ingest", "/vt/w2", 202).await;
    let publisher = ingest.publisher::<CaseInfo>(&CASE_INFO).unwrap();
    publisher.publish(case_info("old")).await.unwrap();
    publisher.publish(case_info("c2")).await.unwrap();
    // The subscriber's node starts after both were published; keep-last 1 gives it the newest only.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let mut medial = start(NodeKind::Medial, "medial", "/vt/w2", 202).await;
    let subscription = medial.subscription::<CaseInfo>(&CASE_INFO).unwrap();
    let mut got = vec![subscription.next(WAIT).await.unwrap().0];
    while let Ok((m, _)) = subscription.next(Duration::from_millis(700)).await {
        got.push(m);
    }
    let ids: Vec<&str> = got.iter().map(|m| m.header.case_id.as_str()).collect();
    eprintln!("late joiner received {ids:?}");
    // The newest value arrives last; RustDDS 0.15.1 may also replay older unacknowledged samples first.
    assert_eq!(got.last(), Some(&case_info("c2")));
    assert!(ids == ["c2"] || ids == ["old", "c2"], "{ids:?}");
    // A node in another namespace has its own case topics and gets nothing.
    let mut other = start(NodeKind::Medial, "medial", "/vt/w3", 202).await;
    let elsewhere = other.subscription::<CaseInfo>(&CASE_INFO).unwrap();
    let err = elsewhere.next(Duration::from_millis(700)).await.unwrap_err().to_string();
    assert_eq!(err, "nothing arrived on /vt/w3/case/info within 0.7 s");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn parameters_are_declared_and_topics_checked() {
    let mut node_args = args(NodeKind::Ingest, "ingest", "/vt/w4");
    node_args.set_text("test", "ingest", "max_cases", "3").unwrap();
    node_args.set_text("test", "ingest", "chunk_bytes", "65536").unwrap();
    let mut runtime = NodeRuntime::start_with("ingest", node_args, common::options(203)).await.unwrap();
    assert_eq!(runtime.ros_node().get_parameter("max_cases"), Some(ParameterValue::Integer(3)));
    assert_eq!(runtime.ros_node().get_parameter("chunk_bytes"), Some(ParameterValue::Integer(65536)));
    assert_eq!(runtime.ros_node().get_parameter("log_level"), Some(ParameterValue::String("info".into())));
    assert_eq!(runtime.transport().chunk_bytes, 65536);
    assert_eq!(runtime.domain_id(), 203);
    let wrong = runtime.publisher::<Progress>(&CASE_INFO).err().unwrap().to_string();
    assert_eq!(wrong, "topic /vt/w4/case/info carries valvetrack_msgs/msg/CaseInfo, not valvetrack_msgs/msg/Progress");
    let large = runtime.publisher::<vt_msgs::Volume>(&OPEN_FRAME).err().unwrap().to_string();
    assert_eq!(large, "topic /vt/w4/case/open_frame is chunked: use LargePublisher");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_domain_id_out_of_range_is_refused() {
    let err = NodeRuntime::start_with("ingest", args(NodeKind::Ingest, "ingest", "/"), common::options(233))
        .await
        .err()
        .unwrap()
        .to_string();
    assert_eq!(err, "ROS_DOMAIN_ID `233` is not a domain id: expected an integer 0–232");
    let _ = RuntimeOptions::new(0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn log_goes_to_rosout_filtered_by_log_level() {
    let mut node_args = args(NodeKind::Fesim, "fesim", "/vt/w7");
    node_args.set_text("test", "fesim", "log_level", "warn").unwrap();
    let fesim = NodeRuntime::start_with("fesim", node_args, common::options(210)).await.unwrap();
    let mut watcher = start(NodeKind::Record, "watcher", "/vt", 210).await;
    let rosout = watcher.context().get_rosout_topic();
    let logs = watcher.ros_node().create_subscription::<ros2_client::Log>(&rosout, None).unwrap();
    // rosout is volatile for us: log until the watcher has matched; the info lines must never arrive.
    let mut seen = Vec::new();
    for i in 0..100 {
        fesim.log(vt_ros::Level::Info, &format!("info {i}"));
        fesim.log(vt_ros::Level::Warn, &format!("warn {i}"));
        if let Ok(Ok((log, _))) = tokio::time::timeout(Duration::from_millis(50), logs.async_take()).await {
            seen.push((log.get_level(), log.name().to_string(), log.get_msg().to_string()));
            break;
        }
    }
    while let Ok(Ok((log, _))) = tokio::time::timeout(Duration::from_millis(300), logs.async_take()).await {
        seen.push((log.get_level(), log.name().to_string(), log.get_msg().to_string()));
    }
    assert!(!seen.is_empty(), "nothing on rosout");
    for (level, name, msg) in &seen {
        assert_eq!((*level, name.as_str()), (30, "fesim"), "{msg}");
        assert!(msg.starts_with("warn "), "{msg}");
    }
}
