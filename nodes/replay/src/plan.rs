//! What a replay publishes and when (pure, no DDS): the selected messages of a recording in
//! log-time order, each with its offset from the first, and the `out_dir` rewrite of a
//! case/info.

use std::time::Duration;

use vt_audit::RecordedTopic;
use vt_msgs::{CaseInfo, RosMessage};
use vt_record::Recording;

/// One message to publish.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    pub topic: &'static RecordedTopic,
    /// The recorded (absolute) topic name, for messages.
    pub recorded_name: String,
    /// Since the first planned message, at the recorded speed.
    pub offset: Duration,
    /// The CDR as recorded (or with case/info's out_dir rewritten).
    pub cdr: Vec<u8>,
}

/// What a plan left out.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Skipped {
    /// Messages of topics that are not valvetrack case topics (by recorded name).
    pub unknown: Vec<(String, u64)>,
    /// Messages of valvetrack topics outside the selection.
    pub unselected: u64,
}

/// The messages of `recording` on the `chosen` topics, in log-time order. `out_dir`: the new
/// out_dir of every case/info (re-sealed: its content hash changes with it).
pub fn plan(
    recording: &Recording,
    chosen: &[&'static RecordedTopic],
    out_dir: Option<&str>,
) -> anyhow::Result<(Vec<Planned>, Skipped)> {
    let mut planned = Vec::new();
    let mut skipped = Skipped::default();
    let mut first: Option<u64> = None;
    for message in recording.messages() {
        let message = message?;
        let Some(topic) = vt_audit::topic_for_name(&message.topic) else {
            match skipped.unknown.iter_mut().find(|(name, _)| **name == *message.topic) {
                Some((_, count)) => *count += 1,
                None => skipped.unknown.push((message.topic.to_string(), 1)),
            }
            continue;
        };
        if !chosen.contains(&topic) {
            skipped.unselected += 1;
            continue;
        }
        let recorded_type = &recording.topics()[message.topic_index].type_name;
        if *recorded_type != topic.type_name {
            anyhow::bail!(
                "{}: recorded as {recorded_type}, but valvetrack's topic is {}",
                message.topic,
                topic.type_name
            );
        }
        let start = *first.get_or_insert(message.log_time_ns);
        let cdr = match (out_dir, topic.type_name) {
            (Some(dir), CaseInfo::TYPE_NAME) => with_out_dir(&message.data, dir)
                .map_err(|e| anyhow::anyhow!("{}: rewriting out_dir: {e}", message.topic))?,
            _ => message.data,
        };
        planned.push(Planned {
            topic,
            recorded_name: message.topic.to_string(),
            offset: Duration::from_nanos(message.log_time_ns.saturating_sub(start)),
            cdr,
        });
    }
    Ok((planned, skipped))
}

/// A case/info's CDR with `out_dir` set, re-sealed.
pub fn with_out_dir(cdr: &[u8], out_dir: &str) -> Result<Vec<u8>, vt_msgs::MsgError> {
    let mut info: CaseInfo = vt_msgs::decode(cdr)?;
    info.out_dir = out_dir.to_string();
    vt_msgs::seal(&mut info)?;
    vt_msgs::encode(&info)
}

/// When a message planned at `offset` is due, at `rate` times the recorded speed.
pub fn due(offset: Duration, rate: f64) -> Duration {
    offset.div_f64(rate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_msgs::{CaseHeader, Marker};
    use vt_record::RecordingWriter;

    fn info(out_dir: &str) -> CaseInfo {
        let mut info = CaseInfo {
            header: CaseHeader { case_id: "c1".into(), run_id: "r1".into(), ..Default::default() },
            out_dir: out_dir.into(),
            case_dir: "/cases/c1".into(),
            ..Default::default()
        };
        vt_msgs::seal(&mut info).unwrap();
        info
    }

    /// A recording with case/info at t = 1 s, a marker at 1.5 s and a foreign topic at 3 s.
    fn recording(dir: &std::path::Path) -> Recording {
        let path = dir.join("rec");
        let mut w = RecordingWriter::create(&path, &Default::default()).unwrap();
        let qos = vt_audit::Delivery::CaseData.qos_yaml();
        let schema = |name| vt_msgs::schema::ros2msg_schema(name).unwrap();
        let t_info = w.add_topic("/vt/case/info", CaseInfo::TYPE_NAME, &schema(CaseInfo::TYPE_NAME), &qos).unwrap();
        let t_marker = w.add_topic("/vt/strain/marker", Marker::TYPE_NAME, &schema(Marker::TYPE_NAME), &qos).unwrap();
        let t_other = w.add_topic("/chatter", CaseInfo::TYPE_NAME, &schema(CaseInfo::TYPE_NAME), &qos).unwrap();
        let info_cdr = vt_msgs::encode(&info("/old/out")).unwrap();
        w.write(t_info, 1_000_000_000, 1_000_000_000, &info_cdr).unwrap();
        w.write(t_marker, 1_500_000_000, 1_500_000_000, &vt_msgs::encode(&Marker::default()).unwrap()).unwrap();
        w.write(t_other, 3_000_000_000, 3_000_000_000, &info_cdr).unwrap();
        w.finish().unwrap();
        Recording::open(&path).unwrap()
    }

    #[test]
    fn the_plan_keeps_order_offsets_and_bytes_and_rewrites_out_dir_sealed() {
        let tmp = tempfile::tempdir().unwrap();
        let rec = recording(tmp.path());
        let all = vt_audit::select_topics(&[], "/vt").unwrap();
        let (p, skipped) = plan(&rec, &all, None).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].recorded_name.as_str(), p[0].offset), ("/vt/case/info", Duration::ZERO));
        assert_eq!((p[1].recorded_name.as_str(), p[1].offset), ("/vt/strain/marker", Duration::from_millis(500)));
        assert_eq!(p[0].cdr, vt_msgs::encode(&info("/old/out")).unwrap());
        assert_eq!(skipped.unknown, [("/chatter".to_string(), 1)]);

        let (p, _) = plan(&rec, &all, Some("/new/out")).unwrap();
        let rewritten: CaseInfo = vt_msgs::decode(&p[0].cdr).unwrap();
        assert_eq!(rewritten.out_dir, "/new/out");
        assert_eq!(rewritten.header.provenance.content_hash, vt_msgs::content_hash(&rewritten).unwrap());
        assert_ne!(rewritten.header.provenance.content_hash, info("/old/out").header.provenance.content_hash);
        assert_eq!((rewritten.header.case_id.as_str(), rewritten.case_dir.as_str()), ("c1", "/cases/c1"));

        let markers = vt_audit::select_topics(&["strain/marker".into()], "/vt").unwrap();
        let (p, skipped) = plan(&rec, &markers, Some("/new/out")).unwrap();
        assert_eq!((p.len(), p[0].offset, skipped.unselected), (1, Duration::ZERO, 1));
    }

    #[test]
    fn due_times_scale_with_the_rate() {
        assert_eq!(due(Duration::from_secs(3), 1.0), Duration::from_secs(3));
        assert_eq!(due(Duration::from_secs(3), 2.0), Duration::from_millis(1500));
        assert_eq!(due(Duration::from_secs(3), 0.5), Duration::from_secs(6));
    }
}
