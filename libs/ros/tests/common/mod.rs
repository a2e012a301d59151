//! Shared by the DDS tests: runtimes on a test's own domain (given through the API, never the environment,
//! since tests run in parallel threads). Every participant is loopback-only; the test run itself is inside a
//! private network namespace (scripts/test.sh, or the unshare line of the notes by hand).
#![allow(dead_code)]

use std::time::Duration;

use vt_launch::{NodeArgs, NodeKind};
use vt_ros::{NodeRuntime, RuntimeOptions};

pub fn args(kind: NodeKind, name: &str, namespace: &str) -> NodeArgs {
    let mut args = NodeArgs::new(kind);
    args.set_name("test", name).unwrap();
    args.set_namespace("test", namespace).unwrap();
    args
}

pub fn options(domain_id: u16) -> RuntimeOptions {
    let mut options = RuntimeOptions::new(domain_id);
    options.localhost_only = true;
    options.handle_signals = false;
    options
}

pub async fn start(kind: NodeKind, name: &str, namespace: &str, domain_id: u16) -> NodeRuntime {
    NodeRuntime::start_with(kind.name(), args(kind, name, namespace), options(domain_id)).await.unwrap()
}

pub const WAIT: Duration = Duration::from_secs(10);

/// Peak resident memory of this process (VmHWM), MiB.
pub fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(0.0, |kb| kb / 1024.0)
}

/// A volume of `bytes` bytes whose every byte depends on its index (a misplaced chunk changes it).
pub fn test_volume(bytes: usize) -> vt_msgs::Volume {
    let mut volume = vt_msgs::Volume::default();
    volume.header.case_id = "big".into();
    volume.role = "open_frame".into();
    volume.geometry.dims = [256, 256, (bytes / (256 * 256)) as u32];
    volume.encoding = vt_msgs::Volume::ENCODING_BINARY_U8;
    volume.data = (0..bytes).map(|i| (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17) as u8).collect();
    volume
}

/// A node process's output lines, read on a thread so the test can wait with a timeout.
pub struct ChildLines {
    pub lines: std::sync::mpsc::Receiver<String>,
}

impl ChildLines {
    pub fn new(stdout: std::process::ChildStdout) -> ChildLines {
        use std::io::BufRead;
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        ChildLines { lines }
    }

    /// The next line starting with `prefix` (others skipped), within `limit`.
    pub fn expect(&self, prefix: &str, limit: Duration) -> String {
        let deadline = std::time::Instant::now() + limit;
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) if line.starts_with(prefix) => return line,
                Ok(_) => continue,
                Err(e) => panic!("no line `{prefix}…` from the child within {limit:?}: {e}"),
            }
        }
    }
}
