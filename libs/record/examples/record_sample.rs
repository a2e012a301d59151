//! Writes a sample recording for the third-party reader tests (tests/interop/test_recording.py).
//!
//! Usage: `record_sample OUT_DIR [--messages N] [--chunk-size BYTES] [--slow]`
//!
//! Message `i` (0-based) has log time `1e9 + i·1e6` ns and publish time 500 ns earlier.
//! Even `i`: `/chatter` (`std_msgs/msg/String`) with `data = "hello {i}"`. Odd `i`:
//! `/sample` (`valvetrack_msgs/msg/Sample`) with `header.stamp = {sec: i, nanosec: 1000·i}`,
//! `header.frame_id = "frame{i}"`, `data[k] = (31·i + k) mod 256` for `k < 37·(i mod 13)`,
//! `affine[j] = i + j/4`. After every completed chunk it prints `chunk K messages M` (M =
//! messages in the completed chunks). `--slow` writes one message every 10 ms forever (for
//! a SIGKILL test); otherwise it writes N messages (default 200), finishes and prints
//! `finished messages N chunks K`.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use byteorder::LittleEndian;
use serde::Serialize;
use vt_record::{
    qos_yaml, QosDurability, QosHistory, QosProfile, QosReliability, RecordingInfo, RecordingWriter, WriterOptions,
    SCHEMA_SEPARATOR,
};

#[derive(Serialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}

#[derive(Serialize)]
struct Header {
    stamp: Time,
    frame_id: String,
}

#[derive(Serialize)]
struct Sample {
    header: Header,
    #[serde(with = "serde_bytes")]
    data: Vec<u8>,
    affine: [f64; 16],
}

#[derive(Serialize)]
struct StringMsg {
    data: String,
}

const STRING_SCHEMA: &str = "string data\n";
const SAMPLE_TEXT: &str = "std_msgs/Header header\nuint8[] data\nfloat64[16] affine\n";
const HEADER_TEXT: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const TIME_TEXT: &str = "int32 sec\nuint32 nanosec\n";

/// The Sample schema in rosbag2's concatenated form.
fn sample_schema() -> String {
    format!(
        "{SAMPLE_TEXT}{SCHEMA_SEPARATOR}\nMSG: std_msgs/Header\n{HEADER_TEXT}{SCHEMA_SEPARATOR}\nMSG: builtin_interfaces/Time\n{TIME_TEXT}"
    )
}

/// Encapsulation header (CDR little endian) + CDR body.
fn cdr<T: Serialize>(value: &T) -> Result<Vec<u8>, String> {
    let body = cdr_encoding::to_vec::<T, LittleEndian>(value).map_err(|e| e.to_string())?;
    let mut out = vec![0, 1, 0, 0];
    out.extend_from_slice(&body);
    Ok(out)
}

fn message(i: u64) -> Result<Vec<u8>, String> {
    if i.is_multiple_of(2) {
        return cdr(&StringMsg { data: format!("hello {i}") });
    }
    let len = 37 * (i % 13) as usize;
    let sample = Sample {
        header: Header { stamp: Time { sec: i as i32, nanosec: 1000 * i as u32 }, frame_id: format!("frame{i}") },
        data: (0..len).map(|k| ((31 * i as usize + k) % 256) as u8).collect(),
        affine: std::array::from_fn(|j| i as f64 + j as f64 / 4.0),
    };
    cdr(&sample)
}

struct Args {
    out: PathBuf,
    messages: u64,
    chunk_size: u64,
    slow: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut args = std::env::args().skip(1);
    let mut out = None;
    let mut parsed = Args { out: PathBuf::new(), messages: 200, chunk_size: 4096, slow: false };
    while let Some(arg) = args.next() {
        let mut number = |name: &str| -> Result<u64, String> {
            let v = args.next().ok_or(format!("{name} needs a value"))?;
            v.parse().map_err(|_| format!("{name}: {v:?} is not a number"))
        };
        match arg.as_str() {
            "--messages" => parsed.messages = number("--messages")?,
            "--chunk-size" => parsed.chunk_size = number("--chunk-size")?,
            "--slow" => parsed.slow = true,
            other if out.is_none() && !other.starts_with("--") => out = Some(PathBuf::from(other)),
            other => return Err(format!("unexpected argument {other:?}")),
        }
    }
    parsed.out = out.ok_or("usage: record_sample OUT_DIR [--messages N] [--chunk-size BYTES] [--slow]")?;
    Ok(parsed)
}

fn run() -> Result<(), String> {
    let args = parse_args()?;
    let info = RecordingInfo {
        software_version: "record_sample 1".into(),
        commit: "0123456789abcdef".into(),
        parameters_json: format!(r#"{{"messages":{}}}"#, args.messages),
        host: "sample-host".into(),
        start_time_ns: 1_700_000_000_000_000_000,
        case_ids: vec!["case-a".into(), "case-b".into()],
        images_included: false,
        extra: BTreeMap::from([("purpose".to_owned(), "interop test".to_owned())]),
    };
    let options = WriterOptions { chunk_size: args.chunk_size };
    let mut writer = RecordingWriter::create_with_options(&args.out, &info, options).map_err(|e| e.to_string())?;
    let qos = qos_yaml(&[QosProfile {
        history: QosHistory::KeepLast,
        depth: 10,
        reliability: QosReliability::Reliable,
        durability: QosDurability::Volatile,
    }]);
    let chatter =
        writer.add_topic("/chatter", "std_msgs/msg/String", STRING_SCHEMA, &qos).map_err(|e| e.to_string())?;
    let sample =
        writer.add_topic("/sample", "valvetrack_msgs/msg/Sample", &sample_schema(), &qos).map_err(|e| e.to_string())?;
    let mut chunks = 0;
    let mut i = 0u64;
    while args.slow || i < args.messages {
        let topic = if i.is_multiple_of(2) { chatter } else { sample };
        let log_time = 1_000_000_000 + i * 1_000_000;
        writer.write(topic, log_time, log_time - 500, &message(i)?).map_err(|e| e.to_string())?;
        if writer.chunks_completed() > chunks {
            chunks = writer.chunks_completed();
            println!("chunk {chunks} messages {}", writer.messages_committed());
        }
        if args.slow {
            std::thread::sleep(Duration::from_millis(10));
        }
        i += 1;
    }
    let summary = writer.finish().map_err(|e| e.to_string())?;
    println!("finished messages {} chunks {}", summary.message_count, summary.chunk_count);
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("record_sample: {e}");
            ExitCode::FAILURE
        }
    }
}
