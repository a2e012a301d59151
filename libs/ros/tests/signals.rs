//! SIGTERM and SIGINT set a node's shutdown signal: the node process exits 0 at once.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{ChildLines, WAIT};

fn signal_stops_the_node(signal: i32, domain: &str) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_vt-ros-probe"))
        .args(["wait-signal", domain])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = ChildLines::new(child.stdout.take().unwrap());
    lines.expect("ready", WAIT);
    let sent = Instant::now();
    // SAFETY: kill(2) on the pid of our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
    assert_eq!(lines.expect("shutdown ", Duration::from_secs(2)), "shutdown true");
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(sent.elapsed() < Duration::from_secs(2), "the node did not exit within 2 s of the signal");
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(status.code(), Some(0));
    eprintln!("signal {signal}: exited 0 after {:.3} s", sent.elapsed().as_secs_f64());
}

#[test]
fn sigterm_sets_the_shutdown_signal_and_the_node_exits_0() {
    signal_stops_the_node(libc::SIGTERM, "216");
}

#[test]
fn sigint_sets_the_shutdown_signal_and_the_node_exits_0() {
    signal_stops_the_node(libc::SIGINT, "218");
}
