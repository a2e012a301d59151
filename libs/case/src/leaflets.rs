//! Leaflet names of `leaflet_labels`: L (left coronary), R (right coronary),
//! N (non-coronary); a fused cusp is the concatenation of its cusps (LR, RN, LN, in any
//! order); U is a unicuspid valve's single leaflet.

use std::collections::BTreeMap;

/// Checks the names and values of `leaflet_labels`; the error is the message for the
/// field (the caller adds the file and the key).
pub(crate) fn check_leaflet_labels(labels: &BTreeMap<String, u16>) -> Result<(), (String, String)> {
    let field = |name: &str| format!("leaflet_labels.{name}");
    if labels.is_empty() {
        return Err((
            "leaflet_labels".into(),
            "is empty; expected leaflet name → label value, e.g. {L: 1, R: 2, N: 3}".into(),
        ));
    }
    let mut owner_of_cusp: BTreeMap<char, &str> = BTreeMap::new();
    let mut owner_of_value: BTreeMap<u16, &str> = BTreeMap::new();
    for (name, &value) in labels {
        check_name(name).map_err(|m| (field(name), m))?;
        if value == 0 {
            return Err((field(name), "label value 0 is the background; expected a value 1..=65535".into()));
        }
        if let Some(other) = owner_of_value.insert(value, name) {
            return Err((field(name), format!("label value {value} is also used by leaflet `{other}`")));
        }
        for cusp in name.chars() {
            if let Some(other) = owner_of_cusp.insert(cusp, name) {
                return Err((field(name), format!("cusp {cusp} is also part of leaflet `{other}`")));
            }
        }
    }
    if labels.contains_key("U") && labels.len() > 1 {
        return Err((field("U"), "a unicuspid valve (U) has exactly one leaflet".into()));
    }
    Ok(())
}

fn check_name(name: &str) -> Result<(), String> {
    let expected = "expected L, R, N, a fused pair (LR, RN, LN) or U (unicuspid)";
    if name == "U" {
        return Ok(());
    }
    let chars: Vec<char> = name.chars().collect();
    let valid_letters = chars.iter().all(|c| matches!(c, 'L' | 'R' | 'N'));
    let distinct = chars.len() != 2 || chars[0] != chars[1];
    if !(1..=2).contains(&chars.len()) || !valid_letters || !distinct {
        return Err(format!("`{name}` is not a leaflet name; {expected}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(entries: &[(&str, u16)]) -> BTreeMap<String, u16> {
        entries.iter().map(|(n, v)| (n.to_string(), *v)).collect()
    }

    #[test]
    fn accepts_the_valve_types() {
        assert!(check_leaflet_labels(&map(&[("L", 1), ("R", 2), ("N", 3)])).is_ok());
        assert!(check_leaflet_labels(&map(&[("LR", 1), ("N", 3)])).is_ok());
        assert!(check_leaflet_labels(&map(&[("RN", 1), ("L", 2)])).is_ok());
        assert!(check_leaflet_labels(&map(&[("U", 1)])).is_ok());
    }

    #[test]
    fn rejects_bad_names_values_and_overlaps() {
        let err = |m: &[(&str, u16)]| check_leaflet_labels(&map(m)).unwrap_err();
        assert_eq!(err(&[("X", 1)]).0, "leaflet_labels.X");
        assert!(err(&[("LL", 1)]).1.contains("not a leaflet name"));
        assert!(err(&[("LRN", 1)]).1.contains("not a leaflet name"));
        assert!(err(&[("L", 0)]).1.contains("background"));
        assert!(err(&[("L", 1), ("R", 1)]).1.contains("also used by leaflet `L`"));
        assert!(err(&[("L", 1), ("LR", 2)]).1.contains("cusp L is also part of leaflet `L`"));
        assert!(err(&[("U", 1), ("N", 2)]).1.contains("unicuspid"));
        assert!(err(&[]).1.contains("is empty"));
    }
}
