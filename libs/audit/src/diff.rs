//! The numeric difference report between a recorded message and its re-computation: both
//! flattened into fields by path (headers left out, `flatten.rs`), numeric arrays compared
//! element by element (volume data read by its encoding: f32, u16 or u8), other values
//! compared as they are. `report_json` is parsed and walked as JSON, so a report's difference
//! names the report.json field (`report_json.strain.exact.all.areal.mean`).

use std::collections::BTreeMap;

use serde_json::Value;

use crate::flatten::Leaf;
use crate::message::CaseMsg;
use crate::AuditError;

/// How one field differs.
#[derive(Debug, Clone, PartialEq)]
pub enum Difference {
    /// A numeric field or array: `differing` of `max(recorded_len, recomputed_len)` elements
    /// differ in their bits (NaN equals NaN; a length difference counts as differing
    /// elements), the largest absolute difference over the elements both have.
    Numbers { recorded_len: usize, recomputed_len: usize, differing: usize, max_abs: f64 },
    /// Any other value (text, flag, list length), shown shortened.
    Value { recorded: String, recomputed: String },
}

/// A differing field, by its path (`exact.areal`, `frames[3].mesh.vertices`, `report_json.strain.exact.all.areal.mean`).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldDifference {
    pub field: String,
    pub difference: Difference,
}

impl std::fmt::Display for FieldDifference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.difference {
            Difference::Numbers { recorded_len, recomputed_len, differing, max_abs } => {
                let total = (*recorded_len).max(*recomputed_len);
                write!(f, "{}: {differing} of {total} elements differ, max |difference| {max_abs:.6e}", self.field)?;
                if recorded_len != recomputed_len {
                    write!(f, " (lengths {recorded_len} recorded, {recomputed_len} recomputed)")?;
                }
                Ok(())
            }
            Difference::Value { recorded, recomputed } => {
                write!(f, "{}: recorded {recorded}, recomputed {recomputed}", self.field)
            }
        }
    }
}

/// Every field in which `recomputed` differs from `recorded` (empty when they agree in every
/// field but the headers).
pub fn differences(recorded: &CaseMsg, recomputed: &CaseMsg) -> Result<Vec<FieldDifference>, AuditError> {
    Ok(field_differences(&recorded.flatten()?, &recomputed.flatten()?))
}

/// Every field in which the flattened message `b` differs from `a`.
pub(crate) fn field_differences(a: &BTreeMap<String, Leaf>, b: &BTreeMap<String, Leaf>) -> Vec<FieldDifference> {
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    let mut out = Vec::new();
    let none = Leaf::Numbers(Vec::new());
    for key in keys {
        let (x, y) = (a.get(key).unwrap_or(&none), b.get(key).unwrap_or(&none));
        match (x, y) {
            (Leaf::Numbers(p), Leaf::Numbers(q)) => compare_numbers(key, p, q, &mut out),
            (Leaf::Bytes(p), Leaf::Bytes(q)) => {
                let encoding = volume_encoding(a, key);
                compare_numbers(key, &voxels(p, encoding), &voxels(q, encoding), &mut out);
            }
            (Leaf::Text(p), Leaf::Text(q)) if key.ends_with("report_json") && p.len() == 1 && q.len() == 1 => {
                match (serde_json::from_str::<Value>(&p[0]), serde_json::from_str::<Value>(&q[0])) {
                    (Ok(ja), Ok(jb)) => walk(key, &ja, &jb, &mut out),
                    _ if p != q => push_value(key, &Value::from(p[0].as_str()), &Value::from(q[0].as_str()), &mut out),
                    _ => {}
                }
            }
            (Leaf::Text(p), Leaf::Text(q)) => {
                if p != q {
                    let at = p.iter().zip(q).position(|(u, v)| u != v).unwrap_or(p.len().min(q.len()));
                    let shown =
                        |t: &[String]| t.get(at).map_or_else(|| format!("{} values", t.len()), |s| format!("{s:?}"));
                    let field = if p.len() == 1 && q.len() == 1 { key.clone() } else { format!("{key}[{at}]") };
                    out.push(FieldDifference {
                        field,
                        difference: Difference::Value { recorded: shown(p), recomputed: shown(q) },
                    });
                }
            }
            _ => push_value(key, &Value::from(format!("{x:?}")), &Value::from(format!("{y:?}")), &mut out),
        }
    }
    out
}

/// The encoding of a volume's `data` field at `key` (its sibling `encoding`).
fn volume_encoding(fields: &BTreeMap<String, Leaf>, key: &str) -> Option<f64> {
    let prefix = if key == "data" { "" } else { key.strip_suffix(".data")? };
    let name = if prefix.is_empty() { "encoding".to_string() } else { format!("{prefix}.encoding") };
    match fields.get(&name) {
        Some(Leaf::Numbers(e)) if e.len() == 1 => Some(e[0]),
        _ => None,
    }
}

/// Byte data as numbers: voxels of a volume's encoding (f32, u16, u8), else the bytes.
fn voxels(bytes: &[u8], encoding: Option<f64>) -> Vec<f64> {
    match encoding {
        Some(0.0) => bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64).collect(),
        Some(1.0) => bytes.chunks_exact(2).map(|c| u16::from_le_bytes([c[0], c[1]]) as f64).collect(),
        _ => bytes.iter().map(|&b| b as f64).collect(),
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn shorten(v: &Value) -> String {
    let text = v.to_string();
    match text.char_indices().nth(60) {
        Some((cut, _)) => format!("{}…", &text[..cut]),
        None => text,
    }
}

fn push_value(path: &str, a: &Value, b: &Value, out: &mut Vec<FieldDifference>) {
    out.push(FieldDifference {
        field: path.to_string(),
        difference: Difference::Value { recorded: shorten(a), recomputed: shorten(b) },
    });
}

fn walk(path: &str, a: &Value, b: &Value, out: &mut Vec<FieldDifference>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for key in keys {
                let (va, vb) = (x.get(key).unwrap_or(&Value::Null), y.get(key).unwrap_or(&Value::Null));
                walk(&join(path, key), va, vb, out);
            }
        }
        (Value::Array(x), Value::Array(y)) => match (numbers(x), numbers(y)) {
            (Some(na), Some(nb)) => compare_numbers(path, &na, &nb, out),
            _ => {
                if x.len() != y.len() {
                    push_value(&format!("{path}.len()"), &x.len().into(), &y.len().into(), out);
                }
                for (i, (va, vb)) in x.iter().zip(y).enumerate() {
                    walk(&format!("{path}[{i}]"), va, vb, out);
                }
            }
        },
        (Value::Number(_) | Value::Null, Value::Number(_) | Value::Null) => {
            compare_numbers(path, &[number(a)], &[number(b)], out)
        }
        _ if a == b => {}
        _ => push_value(path, a, b, out),
    }
}

/// A JSON number (serde_json writes NaN as null).
fn number(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// The array as numbers, if every element is one (or null, a NaN).
fn numbers(values: &[Value]) -> Option<Vec<f64>> {
    values.iter().map(|v| if v.is_null() { Some(f64::NAN) } else { v.as_f64() }).collect()
}

fn compare_numbers(path: &str, a: &[f64], b: &[f64], out: &mut Vec<FieldDifference>) {
    let mut differing = a.len().abs_diff(b.len());
    let mut max_abs = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        let same = x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        if !same {
            differing += 1;
            let d = (x - y).abs();
            if d.is_nan() || d > max_abs {
                max_abs = d;
            }
        }
    }
    if differing > 0 {
        out.push(FieldDifference {
            field: path.to_string(),
            difference: Difference::Numbers { recorded_len: a.len(), recomputed_len: b.len(), differing, max_abs },
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_msgs::{StrainField, StrainResult, Volume};

    #[test]
    fn counts_differing_elements_and_the_largest_difference() {
        let field = |areal: Vec<f64>| StrainField { mode: "exact".into(), areal, ..Default::default() };
        let a = StrainResult { exact: field(vec![0.1, 0.2, 0.3, f64::NAN]), ..Default::default() };
        let mut b = a.clone();
        b.exact.areal = vec![0.1, 0.25, 0.0, f64::NAN, 1.0];
        b.header.case_id = "other".into(); // headers are not compared
        b.outcome.step = "strain".into();
        let d = differences(&CaseMsg::Strain(a), &CaseMsg::Strain(b)).unwrap();
        assert_eq!(d.len(), 2, "{d:?}");
        assert_eq!(d[0].field, "exact.areal");
        let Difference::Numbers { recorded_len, recomputed_len, differing, max_abs } = d[0].difference else {
            panic!("{d:?}")
        };
        assert_eq!((recorded_len, recomputed_len, differing), (4, 5, 3));
        assert!((max_abs - 0.3).abs() < 1e-15, "{max_abs}");
        assert_eq!(d[1].field, "outcome.step");
        assert_eq!(d[1].to_string(), "outcome.step: recorded \"\", recomputed \"strain\"");
    }

    #[test]
    fn nested_messages_are_indexed_and_report_json_is_walked() {
        use vt_msgs::{CaseReport, FeClosure, FeFrame};
        let frame = |x: f64| FeFrame {
            mesh: vt_msgs::TriangleMesh { vertices: vec![0.0, x], ..Default::default() },
            ..Default::default()
        };
        let a = FeClosure { frames: vec![frame(1.0), frame(2.0)], ..Default::default() };
        let mut b = FeClosure { frames: vec![frame(1.0), frame(2.5)], ..Default::default() };
        b.frames[0].header.run_id = "another run".into();
        let d = differences(&CaseMsg::Fe(a), &CaseMsg::Fe(b)).unwrap();
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].to_string(), "frames[1].mesh.vertices: 1 of 2 elements differ, max |difference| 5.000000e-1");
        let report = |json: &str| CaseMsg::Report(CaseReport { report_json: json.into(), ..Default::default() });
        let d = differences(
            &report(r#"{"strain": {"mean": 0.25}, "id": "a"}"#),
            &report(r#"{"strain": {"mean": 0.5}, "id": "a"}"#),
        )
        .unwrap();
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].to_string(), "report_json.strain.mean: 1 of 1 elements differ, max |difference| 2.500000e-1");
    }

    #[test]
    fn volume_data_is_compared_as_voxels_of_its_encoding() {
        let voxels = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let a = Volume { encoding: Volume::ENCODING_GRAY_F32, data: voxels(&[1.0, 2.0, 3.0]), ..Default::default() };
        let b = Volume { data: voxels(&[1.0, 2.5, 3.0]), ..a.clone() };
        let d = differences(&CaseMsg::Volume(a.clone()), &CaseMsg::Volume(b)).unwrap();
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].to_string(), "data: 1 of 3 elements differ, max |difference| 5.000000e-1");
        assert!(differences(&CaseMsg::Volume(a.clone()), &CaseMsg::Volume(a)).unwrap().is_empty());
    }
}
