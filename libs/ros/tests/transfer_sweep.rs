//! Which chunk size and window move a 40 MiB volume fast and loss-free between two node processes on this
//! machine. Each combination runs twice (a receiver and a sender probe process each time); the table goes to
//! stderr (the README's throughput numbers). DDS_NOTES §1 predicts window × chunk ≤ about half the effective
//! receive buffer (8 MiB here) is safe; every combination below keeps at most 4 MiB in flight and must arrive
//! bit-exact, and the default (1 MiB × 4) must beat 20 MB/s even on a loaded machine.

mod common;

use std::process::{Command, Stdio};
use std::time::Duration;

use common::{test_volume, ChildLines, WAIT};

const MIB: usize = 1024 * 1024;
const DOMAIN: &str = "219";

/// Kernel UDP receive-buffer overflows so far in this network namespace.
fn rcvbuf_errors() -> u64 {
    let snmp = std::fs::read_to_string("/proc/net/snmp").unwrap_or_default();
    let udp: Vec<&str> = snmp.lines().filter(|l| l.starts_with("Udp:")).collect();
    let (Some(names), Some(values)) = (udp.first(), udp.get(1)) else { return 0 };
    let column = names.split_whitespace().position(|n| n == "RcvbufErrors");
    column.and_then(|c| values.split_whitespace().nth(c)).and_then(|v| v.parse().ok()).unwrap_or(0)
}

/// One transfer: (seconds from first chunk to ack, sender peak MiB, receiver peak MiB).
fn transfer(run: usize, chunk: usize, window: usize, expected_sha: &str) -> (f64, f64, f64) {
    let probe = env!("CARGO_BIN_EXE_vt-ros-probe");
    let spawn = |args: &[&str]| Command::new(probe).args(args).stdout(Stdio::piped()).spawn().unwrap();
    // One domain for the whole sweep (runs are sequential), a namespace per run.
    let namespace = format!("/sweep{run}");
    let mut receiver = spawn(&["receive", DOMAIN, &namespace, "1"]);
    let received = ChildLines::new(receiver.stdout.take().unwrap());
    received.expect("ready", WAIT);
    let (chunk, window) = (chunk.to_string(), window.to_string());
    let mut sender = spawn(&["send", DOMAIN, &namespace, "40", &chunk, &window, "20.0"]);
    let sent = ChildLines::new(sender.stdout.take().unwrap());
    let sent_line = sent.expect("sent ", Duration::from_secs(30));
    let received_line = received.expect("received ", WAIT);
    assert_eq!(received_line.split(' ').nth(2), Some(expected_sha), "chunk {chunk} window {window}");
    assert_eq!(sent_line.split(' ').nth(2), Some(expected_sha));
    let rss = |lines: &ChildLines| -> f64 {
        lines.expect("peak_rss_mib ", WAIT).split(' ').nth(1).and_then(|v| v.parse().ok()).unwrap_or(0.0)
    };
    let (sender_rss, receiver_rss) = (rss(&sent), rss(&received));
    assert!(sender.wait().unwrap().success() && receiver.wait().unwrap().success());
    (sent_line.split(' ').nth(3).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN), sender_rss, receiver_rss)
}

#[test]
fn chunk_size_and_window_sweep_for_a_40_mb_volume() {
    let expected = vt_msgs::sha256_hex(&test_volume(40 * MIB).data);
    // 8 MiB in flight (1 MiB × 8, 2 MiB × 4) overflowed the receive buffer here (23–25 drops, once a 13 s repair
    // stall), as DDS_NOTES found; they are left out to keep the test fast.
    let combos = [(256 * 1024, 4), (256 * 1024, 16), (MIB, 2), (MIB, 4), (2 * MIB, 2), (4 * MIB, 1)];
    let mut table = String::from("| chunk | window | in flight | run 1 s | run 2 s | best MB/s | UDP rcvbuf drops | peak RSS sender / receiver MiB |\n|---|---|---|---|---|---|---|---|\n");
    let mut run = 0;
    let mut default_best = f64::INFINITY;
    for (chunk, window) in combos {
        let drops_before = rcvbuf_errors();
        let mut times = Vec::new();
        let mut rss = (0.0f64, 0.0f64);
        for _ in 0..2 {
            run += 1;
            let (seconds, sender, receiver) = transfer(run, chunk, window, &expected);
            times.push(seconds);
            rss = (rss.0.max(sender), rss.1.max(receiver));
        }
        let best = times.iter().cloned().fold(f64::INFINITY, f64::min);
        if (chunk, window) == (MIB, 4) {
            default_best = best;
        }
        table.push_str(&format!(
            "| {} KiB | {window} | {} MiB | {:.3} | {:.3} | {:.0} | {} | {:.0} / {:.0} |\n",
            chunk / 1024,
            chunk * window / MIB,
            times[0],
            times[1],
            40.0 * MIB as f64 / 1e6 / best,
            rcvbuf_errors() - drops_before,
            rss.0,
            rss.1
        ));
    }
    eprintln!("{table}");
    let throughput = 40.0 * MIB as f64 / 1e6 / default_best;
    assert!(throughput > 20.0, "the default 1 MiB × 4 moved only {throughput:.0} MB/s");
}
