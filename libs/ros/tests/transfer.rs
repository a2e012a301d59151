//! Large messages over the chunk transport between two runtimes: bit-exact, integrity failures reported to the
//! publisher naming the reader, no reader → the named error, and across two processes.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{args, options, peak_rss_mib, start, test_volume, ChildLines, WAIT};
use vt_launch::NodeKind;
use vt_msgs::{DirectRegistration, DisplacementField, Registration, Volume};
use vt_ros::topics::{DIRECT_REGISTRATION, OPEN_FRAME};
use vt_ros::{NodeRuntime, RosError};

const MIB: usize = 1024 * 1024;

fn registration_with_field(bytes: usize) -> DirectRegistration {
    let values = bytes / 8;
    let mut reg = DirectRegistration::default();
    reg.header.case_id = "field".into();
    reg.registration = Registration {
        warp: DisplacementField {
            name: "warp".into(),
            data: (0..values).map(|i| (i as f64 * 0.001).sin() * 3.0 + 1e-12 * i as f64).collect(),
            ..Default::default()
        },
        ..Default::default()
    };
    reg
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_40_mb_volume_and_a_6_mb_field_arrive_bit_exact_in_process() {
    let mut ingest = start(NodeKind::Ingest, "ingest", "/vt/t1", 204).await;
    let mut register = start(NodeKind::Register, "register", "/vt/t1", 204).await;
    let mut frames = register.large_subscription::<Volume>(&OPEN_FRAME).unwrap();
    let mut publisher = ingest.large_publisher::<Volume>(&OPEN_FRAME).unwrap();
    let volume = test_volume(40 * MIB);
    let cdr_sha = vt_msgs::sha256_hex(&vt_msgs::encode(&volume).unwrap());
    let sent = publisher.publish(&volume, 1).await.unwrap();
    let publish_s = sent.elapsed.as_secs_f64();
    let (got, info) = frames.next(WAIT).await.unwrap();
    assert!(got == volume, "the volume differs");
    assert_eq!(sent.chunks, 41, "40 MiB of data plus the header make 41 chunks of 1 MiB");
    assert_eq!((info.sha256.as_str(), info.bytes, info.chunks), (cdr_sha.as_str(), sent.bytes, 41));
    assert_eq!((info.writer.as_str(), info.transfer_id), ("/vt/t1/ingest", sent.transfer_id));
    assert_eq!(sent.readers, vec!["/vt/t1/register".to_string()]);
    eprintln!(
        "in-process 40 MiB volume: first chunk to ack {publish_s:.3} s = {:.0} MB/s, reassembly {:.3} s",
        sent.bytes as f64 / 1e6 / publish_s,
        info.elapsed.as_secs_f64()
    );

    let mut fields = register.large_subscription::<DirectRegistration>(&DIRECT_REGISTRATION).unwrap();
    let mut field_publisher = ingest.large_publisher::<DirectRegistration>(&DIRECT_REGISTRATION).unwrap();
    let reg = registration_with_field(6 * MIB);
    let sent = field_publisher.publish(&reg, 1).await.unwrap();
    let field_s = sent.elapsed.as_secs_f64();
    let (got, _) = fields.next(WAIT).await.unwrap();
    let same_bits =
        got.registration.warp.data.iter().zip(&reg.registration.warp.data).all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(same_bits && got.registration.warp.data.len() == 6 * MIB / 8 && got == reg);
    assert_eq!(sent.chunks, 7);
    eprintln!(
        "in-process 6 MiB displacement field: {field_s:.3} s = {:.0} MB/s; peak RSS of the process (both nodes) {:.0} MiB",
        sent.bytes as f64 / 1e6 / field_s,
        peak_rss_mib()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_corrupted_transfer_is_rejected_and_publish_names_the_reader() {
    let mut ingest = start(NodeKind::Ingest, "ingest", "/vt/t2", 205).await;
    let mut register = start(NodeKind::Register, "register", "/vt/t2", 205).await;
    let mut frames = register.large_subscription::<Volume>(&OPEN_FRAME).unwrap();
    let mut publisher = ingest.large_publisher::<Volume>(&OPEN_FRAME).unwrap();
    let volume = test_volume(3 * MIB);
    let mut cdr = vt_msgs::encode(&volume).unwrap();
    let announced = vt_msgs::sha256_hex(&cdr);
    cdr[2 * MIB + 12345] ^= 0x01;
    let err = publisher.publish_encoded(&cdr, &announced, 1).await.unwrap_err();
    let RosError::Rejected { reader, error, .. } = &err else { panic!("{err}") };
    assert_eq!(reader, "/vt/t2/register");
    assert!(error.starts_with(&format!("SHA-256 mismatch: announced {announced}")), "{error}");
    assert!(err.to_string().starts_with("/vt/t2/case/open_frame: reader /vt/t2/register rejected transfer"), "{err}");
    // Nothing corrupted reaches the node; the next good transfer does.
    assert!(matches!(frames.next(Duration::from_millis(300)).await, Err(RosError::ReceiveTimeout { .. })));
    publisher.publish(&volume, 1).await.unwrap();
    assert!(frames.next(WAIT).await.unwrap().0 == volume);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn publish_without_a_reader_times_out_naming_the_consumer() {
    let mut node_args = args(NodeKind::Ingest, "ingest", "/vt/t3");
    node_args.set_text("test", "ingest", "transfer_timeout_s", "1.0").unwrap();
    let mut ingest = NodeRuntime::start_with("ingest", node_args, options(206)).await.unwrap();
    let mut publisher = ingest.large_publisher::<Volume>(&OPEN_FRAME).unwrap();
    let started = Instant::now();
    let err = publisher.publish(&test_volume(MIB), 1).await.unwrap_err().to_string();
    let waited = started.elapsed().as_secs_f64();
    let expected =
        format!("no reader of /vt/t3/case/open_frame after 1 s: is {} running?", OPEN_FRAME.consumers_phrase());
    assert_eq!(err, expected);
    assert!(expected.contains("the register") || expected.contains(", register"), "{expected}");
    assert!((1.0..2.0).contains(&waited), "{waited}");
}

/// Both ends are node processes of their own (the probe binary), so their peak memory is theirs alone.
#[test]
fn a_40_mb_volume_crosses_two_processes_bit_exact() {
    let probe = env!("CARGO_BIN_EXE_vt-ros-probe");
    let spawn = |args: &[&str]| Command::new(probe).args(args).stdout(Stdio::piped()).spawn().unwrap();
    let mut receiver = spawn(&["receive", "207", "/vt/t4", "1"]);
    let received = ChildLines::new(receiver.stdout.take().unwrap());
    received.expect("ready", WAIT);
    let mut sender = spawn(&["send", "207", "/vt/t4", "40", "1048576", "4"]);
    let sent = ChildLines::new(sender.stdout.take().unwrap());
    let expected = vt_msgs::sha256_hex(&test_volume(40 * MIB).data);
    let sent_line = sent.expect("sent ", Duration::from_secs(60));
    let received_line = received.expect("received ", WAIT);
    let fields = |line: &str| line.split(' ').map(str::to_string).collect::<Vec<_>>();
    let (s, r) = (fields(&sent_line), fields(&received_line));
    assert_eq!((s[1].as_str(), s[2].as_str()), ((40 * MIB).to_string().as_str(), expected.as_str()));
    assert_eq!((r[1].as_str(), r[2].as_str()), ((40 * MIB).to_string().as_str(), expected.as_str()));
    let sender_rss = sent.expect("peak_rss_mib ", WAIT);
    let receiver_rss = received.expect("peak_rss_mib ", WAIT);
    assert!(sender.wait().unwrap().success() && receiver.wait().unwrap().success());
    let seconds: f64 = s[3].parse().unwrap();
    eprintln!(
        "two processes, 40 MiB volume: {seconds:.3} s from first chunk to ack = {:.0} MB/s; sender {sender_rss}, receiver {receiver_rss}",
        40.0 * MIB as f64 / 1e6 / seconds
    );
}
