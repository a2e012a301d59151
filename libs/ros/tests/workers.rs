//! Heartbeats over DDS: the coordinator's directory sees a worker within a period, sees it go when it stops
//! (at once, from its STATE_STOPPING goodbye) and when it falls silent (after the window).

mod common;

use std::time::{Duration, Instant};

use common::start;
use vt_launch::NodeKind;
use vt_msgs::WorkerStatus;

fn status(worker: &str) -> WorkerStatus {
    WorkerStatus {
        worker: worker.into(),
        action: format!("/vt/{worker}/process_case"),
        capacity: 2,
        active_cases: vec!["c1".into()],
        state: WorkerStatus::STATE_BUSY,
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_directory_tracks_heartbeats_goodbyes_and_silence() {
    let mut coordinator = start(NodeKind::Coordinator, "coordinator", "/vt", 217).await;
    let directory = coordinator.worker_directory().unwrap();
    let mut w1 = start(NodeKind::Ingest, "ingest", "/vt/w1", 217).await;
    let mut w2 = start(NodeKind::Ingest, "ingest", "/vt/w2", 217).await;
    let period = Duration::from_millis(100);
    let window = Duration::from_millis(600);
    let beat1 = w1.heartbeat(|| status("w1"), period).unwrap();
    let beat2 = w2.heartbeat(|| status("w2"), period).unwrap();
    let alive = directory.wait_for(2, window, Duration::from_secs(10)).await.unwrap();
    assert_eq!(alive.iter().map(|w| w.worker.as_str()).collect::<Vec<_>>(), ["w1", "w2"]);
    assert_eq!(alive[0].action, "/vt/w1/process_case");
    assert_eq!((alive[0].capacity, alive[0].active_cases.clone()), (2, vec!["c1".to_string()]));
    assert!(alive[0].header.stamp.sec > 1_700_000_000, "stamped with the wall clock");

    // w1 says goodbye: gone within a few milliseconds, long before the window.
    let stopped = Instant::now();
    beat1.stop().await;
    while directory.alive(window).len() != 1 {
        assert!(stopped.elapsed() < Duration::from_millis(500), "the goodbye was not seen");
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    assert_eq!(directory.gone(window), ["w1"]);

    // w2 falls silent (a killed worker sends no goodbye): gone once the window has passed.
    let silent = Instant::now();
    drop(beat2);
    while !directory.alive(window).is_empty() {
        assert!(silent.elapsed() < Duration::from_secs(3), "the silent worker stayed alive");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let after = silent.elapsed();
    assert!(after >= window - period && after <= window + Duration::from_millis(400), "{after:?}");
    assert_eq!(directory.gone(window), ["w1", "w2"]);
}
