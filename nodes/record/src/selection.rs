//! Which topics the record node records: vt-audit's selection (every case topic of the node's
//! namespace, or the `topics` parameter), less the volumes with `no_images`.

use vt_audit::RecordedTopic;

/// The recorded topics for the `topics` parameter (see `vt_audit::select_topics`) and `no_images`.
pub fn select(names: &[String], namespace: &str, no_images: bool) -> Result<Vec<&'static RecordedTopic>, String> {
    let mut chosen = vt_audit::select_topics(names, namespace)?;
    chosen.retain(|t| !(no_images && t.is_image));
    Ok(chosen)
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_audit::RECORDED_TOPICS;

    #[test]
    fn all_by_default_and_no_volumes_without_images() {
        assert_eq!(select(&[], "/vt", false).unwrap().len(), RECORDED_TOPICS.len());
        let without = select(&[], "/vt", true).unwrap();
        assert_eq!(without.len(), RECORDED_TOPICS.iter().filter(|t| !t.is_image).count());
        assert!(without.iter().all(|t| !t.is_image));
        assert!(without.iter().any(|t| t.relative_name == "strain/marker"));
        let names = ["strain/result".to_string(), "/vt/case/open_frame".to_string()];
        assert_eq!(select(&names, "/vt", false).unwrap().len(), 2);
        assert_eq!(select(&names, "/vt", true).unwrap().len(), 1);
    }
}
