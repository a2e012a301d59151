//! Which topics the record node records: every case topic of vt-audit's map in the node's
//! namespace, or the `topics` selection, less the volumes with `no_images`.

use vt_audit::{RecordedTopic, RECORDED_TOPICS};

/// The recorded topics for the `topics` parameter (names relative to the namespace, as in
/// vt-audit's map, or absolute in `namespace`; empty = all) and `no_images`.
pub fn select(names: &[String], namespace: &str, no_images: bool) -> Result<Vec<&'static RecordedTopic>, String> {
    let mut chosen = Vec::new();
    for name in names {
        let topic = RECORDED_TOPICS
            .iter()
            .find(|t| t.relative_name == name.trim_start_matches('/') || t.name_in(namespace) == *name)
            .ok_or_else(|| {
                let known: Vec<&str> = RECORDED_TOPICS.iter().map(|t| t.relative_name).collect();
                format!("topics: `{name}` is not a recorded valvetrack topic (known: {})", known.join(", "))
            })?;
        if !chosen.contains(&topic) {
            chosen.push(topic);
        }
    }
    if names.is_empty() {
        chosen = RECORDED_TOPICS.iter().collect();
    }
    chosen.retain(|t| !(no_images && t.is_image));
    Ok(chosen)
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_msgs::RosMessage;

    #[test]
    fn all_by_default_a_selection_by_name_and_no_volumes_without_images() {
        assert_eq!(select(&[], "/vt", false).unwrap().len(), RECORDED_TOPICS.len());
        let without = select(&[], "/vt", true).unwrap();
        assert_eq!(without.len(), RECORDED_TOPICS.iter().filter(|t| !t.is_image).count());
        assert!(without.iter().all(|t| t.type_name != vt_msgs::Volume::TYPE_NAME || !t.is_image));
        assert!(without.iter().any(|t| t.relative_name == "strain/marker"));
        let names = ["strain/result".to_string(), "/vt/case/open_frame".to_string(), "strain/result".to_string()];
        let picked: Vec<&str> = select(&names, "/vt", false).unwrap().iter().map(|t| t.relative_name).collect();
        assert_eq!(picked, ["strain/result", "case/open_frame"]);
        assert_eq!(select(&names, "/vt", true).unwrap().len(), 1);
        let e = select(&["progress".to_string()], "/vt", false).unwrap_err();
        assert!(e.contains("`progress` is not a recorded valvetrack topic"), "{e}");
    }
}
