//! Which recording a message goes into: the one fixed recording, or its run's own.
//!
//! Per run (a `path` with `{out_dir}` or `{case_id}`, what a worker's and a cohort's graphs
//! use): every run seen by a message gets a [`Recorder`]; its case/report is committed to disk
//! at once (the gate) and the recording is closed `close_after` later, so messages of other
//! topics that DDS delivers after the report (it keeps no order between topics) still go in, and
//! a finished case's recording is whole while the worker goes on with the next case. The
//! strain marker carries no run id: it goes to the latest run of its case (`ns`).
//!
//! A restarted record node receives the transient-local history of the topics (the last
//! case/info, case/report, step results): runs of the earlier instance. So a run whose case/info
//! was made before this node started, or that is first seen by its case/report, is not recorded
//! here (it is still relayed): an earlier recording holds it, and nothing makes a second,
//! partial one. `DIR-2` then only comes from a case run again into the same out dir.

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use vt_msgs::{CaseInfo, RosMessage};
use vt_record::RecordingSummary;

use crate::recorder::{Destination, Item, Recorder};

/// The case and run a message belongs to (the marker names its case only), and when its
/// sender made it (header stamp, Unix epoch ns).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Owner {
    pub case_id: String,
    pub run_id: Option<String>,
    pub made_ns: u64,
}

/// What became of a message that was not recorded (the node logs it).
pub type NotRecorded = String;

pub struct Recordings {
    destination: Destination,
    start_time_ns: u64,
    images_included: bool,
    close_after: Duration,
    /// The fixed recording.
    single: Option<Recorder>,
    /// Per run: the open recordings, and when each closes (set by its report).
    open: BTreeMap<String, (Recorder, Option<Instant>)>,
    /// Runs whose recording is closed.
    closed: BTreeSet<String>,
    /// Runs that started before this node: not recorded here.
    earlier: BTreeSet<String>,
    latest_run_of_case: BTreeMap<String, String>,
}

impl Recordings {
    pub fn new(
        destination: Destination,
        start_time_ns: u64,
        images_included: bool,
        close_after: Duration,
    ) -> anyhow::Result<Recordings> {
        let single = match destination {
            Destination::Fixed(_) => Some(Recorder::new(destination.clone(), start_time_ns, images_included)?),
            Destination::PerRun(_) => None,
        };
        Ok(Recordings {
            destination,
            start_time_ns,
            images_included,
            close_after,
            single,
            open: BTreeMap::new(),
            closed: BTreeSet::new(),
            earlier: BTreeSet::new(),
            latest_run_of_case: BTreeMap::new(),
        })
    }

    /// Records `item` of `owner`; a report is committed to disk before this returns. `Ok(Some)`
    /// says why the message was not recorded.
    pub fn write(
        &mut self,
        item: Item,
        owner: &Owner,
        is_report: bool,
        now: Instant,
    ) -> anyhow::Result<Option<NotRecorded>> {
        if let Some(single) = self.single.as_mut() {
            single.write(item)?;
            if is_report {
                single.commit()?;
            }
            return Ok(None);
        }
        if let Some(run) = &owner.run_id {
            self.latest_run_of_case.insert(owner.case_id.clone(), run.clone());
        }
        let Some(run) = owner.run_id.as_ref().or_else(|| self.latest_run_of_case.get(&owner.case_id)).cloned() else {
            return Ok(Some(format!("{}: no run of case {} seen: not recorded", item.name, owner.case_id)));
        };
        if self.closed.contains(&run) {
            return Ok(Some(format!("{}: came after run {run}'s recording was closed: not recorded", item.name)));
        }
        if self.earlier.contains(&run) {
            return Ok(Some(format!("{}: run {run} started before this record node: not recorded", item.name)));
        }
        if item.topic.type_name == CaseInfo::TYPE_NAME && owner.made_ns < self.start_time_ns {
            self.open.remove(&run);
            self.earlier.insert(run.clone());
            return Ok(Some(format!(
                "run {run} of case {} started before this record node (a restart?): not recorded here",
                owner.case_id
            )));
        }
        if !self.open.contains_key(&run) {
            if is_report {
                return Ok(Some(format!(
                    "{}: run {run} is first seen by its report (recorded by an earlier record node): not recorded",
                    item.name
                )));
            }
            let recorder = Recorder::new(self.destination.clone(), self.start_time_ns, self.images_included)?;
            self.open.insert(run.clone(), (recorder, None));
        }
        let Some((recorder, close_at)) = self.open.get_mut(&run) else { anyhow::bail!("internal: run {run} not open") };
        recorder.write(item)?;
        if is_report {
            recorder.commit()?;
            *close_at = Some(now + self.close_after);
        }
        Ok(None)
    }

    /// Closes the per-run recordings whose time after their report is up.
    pub fn close_due(&mut self, now: Instant) -> anyhow::Result<Vec<RecordingSummary>> {
        let due: Vec<String> = self
            .open
            .iter()
            .filter(|(_, (_, at))| at.is_some_and(|at| at <= now))
            .map(|(run, _)| run.clone())
            .collect();
        let mut summaries = Vec::new();
        for run in due {
            if let Some((recorder, _)) = self.open.remove(&run) {
                self.closed.insert(run);
                summaries.extend(recorder.finish()?);
            }
        }
        Ok(summaries)
    }

    /// Closes every recording.
    pub fn finish(self) -> anyhow::Result<Finished> {
        let mut summaries = Vec::new();
        let mut dropped = Vec::new();
        if let Some(single) = self.single {
            summaries.extend(single.finish()?);
        }
        for (run, (recorder, _)) in self.open {
            let waiting = recorder.waiting();
            match recorder.finish()? {
                Some(summary) => summaries.push(summary),
                None => dropped.push((run, waiting)),
            }
        }
        Ok(Finished { summaries, dropped })
    }
}

/// The recordings closed at the end.
pub struct Finished {
    pub summaries: Vec<RecordingSummary>,
    /// Runs that never had their case/info, so no directory: (run, messages not recorded).
    pub dropped: Vec<(String, usize)>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_audit::topic_for_role;
    use vt_msgs::{CaseReport, Marker, Volume};

    fn item(role: &str, cdr: Vec<u8>, at: u64) -> Item {
        let topic = topic_for_role(role).unwrap();
        Item { topic, name: topic.name_in("/vt/w1"), log_time_ns: at, publish_time_ns: at, cdr }
    }

    /// A message made at 200 ns (the recordings below start at 100).
    fn owner(case: &str, run: Option<&str>) -> Owner {
        Owner { case_id: case.into(), run_id: run.map(str::to_string), made_ns: 200 }
    }

    fn info(case: &str, out_dir: &str) -> Vec<u8> {
        let mut info = CaseInfo { out_dir: out_dir.into(), ..Default::default() };
        info.header.case_id = case.into();
        vt_msgs::encode(&info).unwrap()
    }

    fn topics_in(dir: &std::path::Path) -> Vec<String> {
        let rec = vt_record::Recording::open(dir).unwrap();
        rec.messages().map(|m| m.unwrap().topic.to_string()).collect()
    }

    #[test]
    fn each_run_goes_into_its_case_directory_and_closes_after_its_report() {
        let dir = tempfile::tempdir().unwrap();
        let (out_a, out_b) = (dir.path().join("a"), dir.path().join("b"));
        let dest = Destination::PerRun("{out_dir}/recording".into());
        let mut r = Recordings::new(dest, 100, true, Duration::from_secs(5)).unwrap();
        let t0 = Instant::now();
        let volume = vt_msgs::encode(&Volume::default()).unwrap();
        let report = vt_msgs::encode(&CaseReport::default()).unwrap();
        let marker = vt_msgs::encode(&Marker::default()).unwrap();
        let (a, b) = (owner("A", Some("ra")), owner("B", Some("rb")));
        assert_eq!(r.write(item("case/open_frame", volume.clone(), 1), &a, false, t0).unwrap(), None);
        assert_eq!(r.write(item("case/info", info("A", out_a.to_str().unwrap()), 2), &a, false, t0).unwrap(), None);
        r.write(item("case/info", info("B", out_b.to_str().unwrap()), 3), &b, false, t0).unwrap();
        r.write(item("case_report", report.clone(), 4), &a, true, t0).unwrap();
        let committed = out_a.join("recording/recording_0.mcap");
        assert_eq!(topics_in(&committed).len(), 3, "the report is on disk before its recording closes");
        // After the report, within close_after: the marker (case only) still goes to run ra.
        r.write(item("strain_marker", marker.clone(), 5), &owner("A", None), false, t0 + Duration::from_secs(4))
            .unwrap();
        assert!(r.close_due(t0 + Duration::from_secs(4)).unwrap().is_empty());
        let closed = r.close_due(t0 + Duration::from_secs(5)).unwrap();
        assert_eq!(closed.len(), 1);
        assert_eq!(closed[0].dir, out_a.join("recording"));
        let late = r.write(item("strain_marker", marker, 6), &owner("A", None), false, t0).unwrap();
        assert!(late.is_some_and(|why| why.contains("run ra's recording was closed")));
        assert_eq!(
            topics_in(&out_a.join("recording")),
            ["/vt/w1/case/open_frame", "/vt/w1/case/info", "/vt/w1/case/report", "/vt/w1/strain/marker"]
        );
        let finished = r.finish().unwrap();
        assert_eq!((finished.summaries.len(), finished.dropped.len()), (1, 0));
        assert_eq!(topics_in(&out_b.join("recording")), ["/vt/w1/case/info"]);
    }

    #[test]
    fn runs_of_an_earlier_node_and_runs_without_case_info_are_not_recorded() {
        let dir = tempfile::tempdir().unwrap();
        let dest = Destination::PerRun(format!("{}/{{case_id}}", dir.path().display()));
        let mut r = Recordings::new(dest, 100, true, Duration::ZERO).unwrap();
        let now = Instant::now();
        let report = vt_msgs::encode(&CaseReport::default()).unwrap();
        let why = r.write(item("case_report", report, 1), &owner("A", Some("old")), true, now).unwrap();
        assert!(why.is_some_and(|w| w.contains("first seen by its report")));
        let volume = vt_msgs::encode(&Volume::default()).unwrap();
        r.write(item("case/open_frame", volume, 2), &owner("B", Some("rb")), false, now).unwrap();
        let why = r.write(item("strain_marker", vec![], 3), &owner("C", None), false, now).unwrap();
        assert!(why.is_some_and(|w| w.contains("no run of case C")));
        // A restarted node: the run under way (its volume came first) started before the node.
        let d = Owner { made_ns: 99, ..owner("D", Some("rd")) };
        r.write(item("case/open_frame", vt_msgs::encode(&Volume::default()).unwrap(), 4), &d, false, now).unwrap();
        let why = r.write(item("case/info", info("D", ""), 5), &d, false, now).unwrap();
        assert!(why.is_some_and(|w| w.contains("started before this record node")));
        let why = r.write(item("case/closed_frame", vec![], 6), &d, false, now).unwrap();
        assert!(why.is_some_and(|w| w.contains("run rd started before this record node: not recorded")));
        let finished = r.finish().unwrap();
        assert!(finished.summaries.is_empty());
        assert_eq!(finished.dropped, [("rb".to_string(), 1)]);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing was created");
    }

    #[test]
    fn a_fixed_recording_takes_every_run() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rec");
        let mut r = Recordings::new(Destination::Fixed(path.clone()), 100, true, Duration::ZERO).unwrap();
        let now = Instant::now();
        r.write(item("case/info", info("A", ""), 1), &owner("A", Some("ra")), false, now).unwrap();
        r.write(item("case/info", info("B", ""), 2), &owner("B", Some("rb")), false, now).unwrap();
        assert!(r.close_due(now + Duration::from_secs(1)).unwrap().is_empty());
        let finished = r.finish().unwrap();
        assert_eq!(finished.summaries[0].message_count, 2);
        assert_eq!(topics_in(&path).len(), 2);
    }
}
