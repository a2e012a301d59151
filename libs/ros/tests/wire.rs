//! What other DDS participants see and may send: ROS 2 names and types on the wire, and a raw chunk writer
//! that sends a transfer of the wrong type or stops halfway (the reader answers with an error ack each time).

mod common;

use std::time::{Duration, Instant};

use common::{args, options, start, test_volume};
use ros2_client::{MessageTypeName, Name};
use vt_launch::NodeKind;
use vt_msgs::{Chunk, ChunkAck, Progress, Volume};
use vt_ros::topics::{QosClass, OPEN_FRAME, PROGRESS};
use vt_ros::NodeRuntime;

async fn wait_for_topic(runtime: &NodeRuntime, name: &str) -> Option<String> {
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        let topics = runtime.context().domain_participant().discovered_topics();
        if let Some(t) = topics.iter().find(|t| t.topic_name() == name) {
            return Some(t.type_name().clone());
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    None
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn topics_carry_ros2_names_and_types_on_the_wire() {
    let mut a = start(NodeKind::Ingest, "ingest", "/vt/w5", 208).await;
    let b = start(NodeKind::Register, "register", "/vt/w5", 208).await;
    let _progress = a.publisher::<Progress>(&PROGRESS).unwrap();
    let _frames = a.large_publisher::<Volume>(&OPEN_FRAME).unwrap();
    let expect = [
        ("rt/vt/w5/progress", "valvetrack_msgs::msg::dds_::Progress_"),
        ("rt/vt/w5/case/open_frame/chunks", "valvetrack_msgs::msg::dds_::Chunk_"),
        ("rt/vt/w5/case/open_frame/acks", "valvetrack_msgs::msg::dds_::ChunkAck_"),
        ("rt/rosout", "rcl_interfaces::msg::dds_::Log_"),
    ];
    for (name, type_name) in expect {
        assert_eq!(wait_for_topic(&b, name).await.as_deref(), Some(type_name), "{name}");
    }
}

/// A node whose chunks/acks endpoints are raw ros2-client ones (another implementation, as far as the reader
/// can tell).
struct RawWriter {
    chunks: ros2_client::Publisher<Chunk>,
    acks: ros2_client::Subscription<ChunkAck>,
}

fn raw_writer(runtime: &mut NodeRuntime, topic: &str) -> RawWriter {
    let node = runtime.ros_node();
    let chunk_qos = QosClass::Progress.profile().history(ros2_client::qos::History::KeepAll);
    let chunk_topic = node
        .create_topic(
            &Name::parse(&format!("{topic}/chunks")).unwrap(),
            MessageTypeName::new("valvetrack_msgs", "Chunk"),
            &chunk_qos,
        )
        .unwrap();
    let ack_topic = node
        .create_topic(
            &Name::parse(&format!("{topic}/acks")).unwrap(),
            MessageTypeName::new("valvetrack_msgs", "ChunkAck"),
            &QosClass::Large.profile(),
        )
        .unwrap();
    RawWriter {
        chunks: node.create_publisher(&chunk_topic, None).unwrap(),
        acks: node.create_subscription(&ack_topic, None).unwrap(),
    }
}

impl RawWriter {
    async fn ack_of(&self, transfer_id: u64, limit: Duration) -> ChunkAck {
        let deadline = Instant::now() + limit;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let (ack, _) = tokio::time::timeout(left, self.acks.async_take()).await.expect("no ack in time").unwrap();
            if ack.transfer_id == transfer_id {
                return ack;
            }
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wrong_type_and_half_sent_transfers_get_error_acks() {
    let mut reader_args = args(NodeKind::Register, "register", "/vt/w6");
    reader_args.set_text("test", "register", "transfer_timeout_s", "1.0").unwrap();
    let mut register = NodeRuntime::start_with("register", reader_args, options(209)).await.unwrap();
    let mut frames = register.large_subscription::<Volume>(&OPEN_FRAME).unwrap();
    let mut other = start(NodeKind::Ingest, "forger", "/vt/w6", 209).await;
    let raw = raw_writer(&mut other, "/vt/w6/case/open_frame");
    let cdr = vt_msgs::encode(&test_volume(3000)).unwrap();
    let sha = vt_msgs::sha256_hex(&cdr);
    let piece = cdr.len().div_ceil(3);
    let chunk = |id: u64, index: u32, type_name: &str| Chunk {
        type_name: type_name.into(),
        writer: "/vt/w6/forger".into(),
        transfer_id: id,
        index,
        count: 3,
        total_bytes: cdr.len() as u64,
        sha256: sha.clone(),
        data: cdr[index as usize * piece..((index as usize + 1) * piece).min(cdr.len())].to_vec(),
    };
    // Volatile chunks: repeat the first until the reader has matched and answered.
    let mut wrong = None;
    for _ in 0..50 {
        raw.chunks.async_publish(chunk(1, 0, "valvetrack_msgs/msg/TriangleMesh")).await.unwrap();
        if let Ok(ack) = tokio::time::timeout(Duration::from_millis(200), raw.ack_of(1, Duration::from_secs(1))).await {
            wrong = Some(ack);
            break;
        }
    }
    let wrong = wrong.expect("no ack for the wrong type");
    assert_eq!((wrong.reader.as_str(), wrong.writer.as_str(), wrong.ok), ("/vt/w6/register", "/vt/w6/forger", false));
    assert_eq!(wrong.error, "carries valvetrack_msgs/msg/TriangleMesh, this topic is valvetrack_msgs/msg/Volume");

    let sent = Instant::now();
    raw.chunks.async_publish(chunk(2, 0, <Volume as vt_msgs::RosMessage>::TYPE_NAME)).await.unwrap();
    raw.chunks.async_publish(chunk(2, 2, <Volume as vt_msgs::RosMessage>::TYPE_NAME)).await.unwrap();
    let expired = raw.ack_of(2, Duration::from_secs(5)).await;
    let after = sent.elapsed();
    assert!(!expired.ok);
    assert_eq!(
        expired.error,
        format!("incomplete after 1 s without a chunk: 2 of 3 chunks ({} of {} bytes)", cdr.len() - piece, cdr.len())
    );
    assert!(after >= Duration::from_secs(1) && after < Duration::from_millis(1800), "{after:?}");

    // The same writer's complete transfer is accepted and acknowledged.
    for index in 0..3 {
        raw.chunks.async_publish(chunk(3, index, <Volume as vt_msgs::RosMessage>::TYPE_NAME)).await.unwrap();
    }
    let good = raw.ack_of(3, Duration::from_secs(5)).await;
    assert!(good.ok, "{}", good.error);
    assert!(frames.next(Duration::from_secs(5)).await.unwrap().0 == test_volume(3000));
}
