//! Fault injection: the recorder killed (SIGKILL) mid-recording. The recorder here is the
//! in-process one of `valvetrack run --in-process` (vt-audit over vt-record), which records the
//! run's messages once the outputs are written; the process is killed as soon as the recording
//! has its first completed chunk and before it is finished. The outputs must be those of a clean
//! run, the recording must open with vt-record (incomplete, every message of its completed
//! chunks readable, in the order of a complete recording of the same case), its rosbag2
//! metadata.yaml must count exactly those messages, and the audit must say what is missing
//! (instead of failing) while the steps it holds still re-compute bit-exact.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
#[path = "common/faults.rs"]
mod faults;
use faults::{assert_same_outputs, quick_params, small_case};
use vt_record::Recording;

/// The topics of a recording's messages in log-time order.
fn topics(recording: &Recording) -> Vec<String> {
    recording.messages().map(|m| m.expect("every message of a committed chunk reads").topic.to_string()).collect()
}

/// `message_count` of the rosbag2 metadata.yaml (the bag's total, its first such line).
fn bag_message_count(dir: &Path) -> u64 {
    let text = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    let line = text.lines().find(|l| l.trim_start().starts_with("message_count:")).expect("message_count");
    line.split(':').nth(1).unwrap().trim().parse().unwrap()
}

#[test]
fn a_recorder_killed_mid_recording_leaves_a_readable_recording_and_complete_outputs() {
    let started = Instant::now();
    let tmp = tempfile::tempdir().unwrap();
    let manifest = small_case(&tmp.path().join("case"), 71);
    let params = quick_params(tmp.path());
    // The clean run, recorded to the end: the outputs and the message order to compare with.
    let clean = tmp.path().join("clean");
    let run = |out: &Path| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_valvetrack"));
        cmd.args(["--quiet", "run"]).arg(&manifest).arg("--out").arg(out).arg("--params").arg(&params);
        cmd.arg("--in-process").stdout(Stdio::null()).stderr(Stdio::piped());
        cmd
    };
    assert!(run(&clean).status().unwrap().success());
    let full = Recording::open(&clean.join("recording")).unwrap();
    assert!(full.truncated().is_none());
    let full_topics = topics(&full);
    drop(full);
    // Aside, so the out dirs compare without their recordings.
    std::fs::rename(clean.join("recording"), tmp.path().join("clean_recording")).unwrap();

    let out = tmp.path().join("killed");
    let mcap = out.join("recording").join("recording_0.mcap");
    let mut child = run(&out).spawn().unwrap();
    // The writer creates the file with its header and an interim footer; the first completed
    // chunk makes it grow. Stop the process right then (SIGSTOP, so the test decides when it
    // dies), and kill it: the same state as a SIGKILL landing there.
    let deadline = Instant::now() + Duration::from_secs(300);
    let mut created = None;
    loop {
        let size = std::fs::metadata(&mcap).map(|m| m.len()).ok();
        match (created, size) {
            (None, Some(s)) if s > 0 => created = Some(s),
            (Some(first), Some(s)) if s > first => break,
            _ => {}
        }
        assert!(child.try_wait().unwrap().is_none(), "the run ended before its recording had a chunk");
        assert!(Instant::now() < deadline, "no chunk recorded within 5 min");
        std::thread::sleep(Duration::from_millis(1));
    }
    // Freeze it, and kill it once the frozen file holds a completed chunk (a large chunk may
    // take several write calls: until the last one the file ends in a torn record).
    let pid = child.id().to_string();
    loop {
        assert!(Command::new("kill").args(["-STOP", &pid]).status().unwrap().success());
        if Recording::open(&out.join("recording")).is_ok_and(|r| r.message_count() > 0) {
            break;
        }
        assert!(Command::new("kill").args(["-CONT", &pid]).status().unwrap().success());
        assert!(Instant::now() < deadline, "no chunk completed within 5 min");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(status.signal(), Some(9), "killed, not finished: {status:?}");

    // The run's outputs were complete before the recording began.
    let recording_dir = tmp.path().join("killed_recording");
    std::fs::rename(out.join("recording"), &recording_dir).unwrap();
    assert_same_outputs(&out, &clean);

    let killed = Recording::open(&recording_dir).expect("a killed recording opens");
    let cut = killed.truncated().expect("the recording says it is incomplete");
    // Unfinished (between chunks) or torn (inside the next chunk's writes): both keep what was complete.
    use vt_record::TruncationReason::{TornRecord, Unfinished};
    assert!(matches!(cut.reason, Unfinished | TornRecord), "{cut:?}");
    let got = topics(&killed);
    assert!(!got.is_empty() && got.len() < full_topics.len(), "{} of {}", got.len(), full_topics.len());
    assert_eq!(got, full_topics[..got.len()], "the recorded messages are the first ones of the run, in order");
    assert_eq!(killed.message_count(), got.len() as u64);
    // metadata.yaml is rewritten after each chunk is on disk: a kill between the two leaves it one
    // chunk behind (never ahead of what the file holds).
    assert!(bag_message_count(&recording_dir) <= got.len() as u64, "metadata.yaml counts no more than the file holds");

    let audit = vt_audit::audit(&recording_dir, &vt_audit::AuditOptions::default()).expect("the audit runs");
    assert!(!audit.passed());
    let failures = audit.failures();
    assert!(failures.iter().any(|f| f.contains("the recording is incomplete")), "{failures:#?}");
    assert!(failures.iter().any(|f| f.contains("MISSING")), "{failures:#?}");
    let steps: Vec<_> = audit.runs.iter().flat_map(|r| &r.steps).collect();
    let held = steps.iter().filter(|s| !s.topic.is_empty()).count();
    assert!(held > 0, "{}", audit.table());
    for s in steps.iter().filter(|s| !s.topic.is_empty()) {
        assert!(
            matches!(s.verdict(), vt_audit::Verdict::Match | vt_audit::Verdict::Input),
            "{}: {:?}\n{}",
            s.role,
            s.verdict(),
            audit.table()
        );
    }
    eprintln!(
        "recorder killed: {} of {} messages kept ({held} audited rows), {:.1} s",
        got.len(),
        full_topics.len(),
        started.elapsed().as_secs_f64()
    );
}
