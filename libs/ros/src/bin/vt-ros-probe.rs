//! A small node for the two-process tests of vt-ros (and for trying the transport by hand, inside a private
//! network namespace):
//!
//! - `vt-ros-probe wait-signal DOMAIN`: a node that prints `ready` and exits 0 when SIGINT/SIGTERM sets its
//!   shutdown signal (exit 3 if none comes within 30 s).
//! - `vt-ros-probe receive DOMAIN NAMESPACE COUNT`: a register node that receives COUNT volumes on
//!   `case/open_frame` and prints `received BYTES SHA256 SECONDS` for each, then `peak_rss_mib X`.
//! - `vt-ros-probe send DOMAIN NAMESPACE MIB CHUNK_BYTES WINDOW [TIMEOUT_S]`: an ingest node that sends one MIB-MiB volume to one
//!   reader and prints `sent BYTES SHA256 SECONDS` and `peak_rss_mib X`.
//!
//! With the SROS2 variables set (ROS_SECURITY_ENABLE=true, ROS_SECURITY_KEYSTORE, ROS_SECURITY_ENCLAVE) the node
//! is secured, which is how DDS Security between two processes was measured (README, DDS Security).

use std::process::ExitCode;
use std::time::Duration;

use vt_launch::{NodeArgs, NodeKind};
use vt_msgs::Volume;
use vt_ros::topics::OPEN_FRAME;
use vt_ros::{NodeRuntime, RuntimeOptions};

fn node(kind: NodeKind, namespace: &str, extra: &[(&str, &str)]) -> Result<NodeArgs, String> {
    let mut args = NodeArgs::new(kind);
    args.set_namespace("probe", namespace).map_err(|e| e.to_string())?;
    for (name, value) in extra {
        args.set_text("probe", kind.name(), name, value).map_err(|e| e.to_string())?;
    }
    Ok(args)
}

/// Loopback only; secured when the SROS2 variables say so (ROS_SECURITY_ENABLE=true, …).
fn options(domain: &str) -> Result<RuntimeOptions, String> {
    let mut options = RuntimeOptions::new(vt_ros::parse_domain_id(Some(domain)).map_err(|e| e.to_string())?);
    options.localhost_only = true;
    options.security = vt_ros::SecurityOptions::from_env().map_err(|e| e.to_string())?;
    Ok(options)
}

fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(0.0, |kb| kb / 1024.0)
}

/// A volume of `mib` MiB whose bytes depend on every index (so a misplaced chunk changes the hash).
fn test_volume(mib: usize) -> Volume {
    let n = mib * 1024 * 1024;
    Volume {
        role: "open_frame".into(),
        geometry: vt_msgs::VolumeGeometry { dims: [256, 256, (n / (256 * 256)) as u32], ..Default::default() },
        encoding: Volume::ENCODING_BINARY_U8,
        data: (0..n).map(|i| (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17) as u8).collect(),
        ..Default::default()
    }
}

async fn run(args: &[String]) -> Result<u8, String> {
    match args {
        [cmd, domain] if cmd == "wait-signal" => {
            let runtime = NodeRuntime::start_with("ingest", node(NodeKind::Ingest, "/probe", &[])?, options(domain)?)
                .await
                .map_err(|e| e.to_string())?;
            println!("ready");
            let set = runtime.shutdown().wait_timeout(Duration::from_secs(30)).await;
            println!("shutdown {set}");
            Ok(if set { 0 } else { 3 })
        }
        [cmd, domain, namespace, count] if cmd == "receive" => {
            let count: usize = count.parse().map_err(|_| format!("bad count `{count}`"))?;
            let mut runtime =
                NodeRuntime::start_with("register", node(NodeKind::Register, namespace, &[])?, options(domain)?)
                    .await
                    .map_err(|e| e.to_string())?;
            let mut frames = runtime.large_subscription::<Volume>(&OPEN_FRAME).map_err(|e| e.to_string())?;
            println!("ready");
            for _ in 0..count {
                let (volume, info) = frames.next(Duration::from_secs(120)).await.map_err(|e| e.to_string())?;
                let sha = vt_msgs::sha256_hex(&volume.data);
                println!("received {} {sha} {:.3}", volume.data.len(), info.elapsed.as_secs_f64());
            }
            println!("peak_rss_mib {:.1}", peak_rss_mib());
            // Stay until the acks are surely out (ACKed by DDS is not consumed on the other side).
            tokio::time::sleep(Duration::from_millis(500)).await;
            Ok(0)
        }
        [cmd, domain, namespace, mib, chunk, window, timeout @ ..] if cmd == "send" && timeout.len() <= 1 => {
            let mib: usize = mib.parse().map_err(|_| format!("bad size `{mib}`"))?;
            let timeout = timeout.first().map_or("60.0", String::as_str);
            let extra =
                [("chunk_bytes", chunk.as_str()), ("chunk_window", window.as_str()), ("transfer_timeout_s", timeout)];
            let mut runtime = NodeRuntime::start_with("ingest", node(NodeKind::Ingest, namespace, &extra)?, options(domain)?)
                .await
                .map_err(|e| e.to_string())?;
            let mut publisher = runtime.large_publisher::<Volume>(&OPEN_FRAME).map_err(|e| e.to_string())?;
            let volume = test_volume(mib);
            let info = publisher.publish(&volume, 1).await.map_err(|e| e.to_string())?;
            println!("sent {} {} {:.3}", volume.data.len(), vt_msgs::sha256_hex(&volume.data), info.elapsed.as_secs_f64());
            println!("peak_rss_mib {:.1}", peak_rss_mib());
            Ok(0)
        }
        _ => Err("usage: vt-ros-probe wait-signal DOMAIN | receive DOMAIN NS COUNT | send DOMAIN NS MIB CHUNK WINDOW [TIMEOUT_S]".into()),
    }
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args).await {
        Ok(code) => ExitCode::from(code),
        Err(message) => {
            eprintln!("vt-ros-probe: {message}");
            ExitCode::from(2)
        }
    }
}
