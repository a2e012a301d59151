//! Reading, validating and writing `case.yaml`.

use std::path::Path;

use crate::leaflets::check_leaflet_labels;
use crate::{CaseError, Manifest, Warning};

/// The keys of `case.yaml` (DESIGN §3); any other key gives a warning.
pub const MANIFEST_KEYS: [&str; 14] = [
    "case_id",
    "group",
    "modality",
    "open_image",
    "closed_image",
    "image",
    "open_frame",
    "closed_frame",
    "open_segmentation",
    "closed_segmentation",
    "leaflet_labels",
    "thickness_mm",
    "pressure_mmhg",
    "medial_surface",
];

/// Plausible leaflet thickness (mm) and transvalvular pressure (mmHg); outside is a warning.
pub const PLAUSIBLE_THICKNESS_MM: (f64, f64) = (0.3, 3.0);
pub const PLAUSIBLE_PRESSURE_MMHG: (f64, f64) = (10.0, 200.0);

/// Leaflet thickness used for the case: the manifest's, else the group default.
pub fn effective_thickness_mm(manifest: &Manifest) -> f64 {
    manifest.thickness_mm.unwrap_or_else(|| manifest.group.default_thickness_mm())
}

/// Transvalvular pressure used for the case: the manifest's, else the group default.
pub fn effective_pressure_mmhg(manifest: &Manifest) -> f64 {
    manifest.pressure_mmhg.unwrap_or_else(|| manifest.group.default_pressure_mmhg())
}

/// The manifest of a case given as its directory (then `DIR/case.yaml`) or as the manifest itself.
pub fn manifest_path(path: &Path) -> std::path::PathBuf {
    if path.is_dir() {
        path.join("case.yaml")
    } else {
        path.to_path_buf()
    }
}

/// Reads and validates `case.yaml`. Unknown keys and implausible values are warnings.
pub fn load_manifest(path: impl AsRef<Path>) -> Result<(Manifest, Vec<Warning>), CaseError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io { path: path.to_path_buf(), source })?;
    parse_manifest(&text, path)
}

/// Parses manifest text; `path` is only used in messages.
pub fn parse_manifest(text: &str, path: &Path) -> Result<(Manifest, Vec<Warning>), CaseError> {
    let manifest_error = |message: String| CaseError::Manifest { path: path.to_path_buf(), message };
    let value: serde_yaml::Value =
        serde_yaml::from_str(text).map_err(|e| manifest_error(format!("not valid YAML: {e}")))?;
    let Some(mapping) = value.as_mapping() else {
        return Err(manifest_error(format!(
            "expected a mapping of keys ({}), found {}",
            MANIFEST_KEYS.join(", "),
            kind_of(&value)
        )));
    };
    let mut warnings = unknown_key_warnings(mapping, path);
    // Deserialise from the text (not the Value) so that errors carry line and column.
    let deserializer = serde_yaml::Deserializer::from_str(text);
    let manifest: Manifest = serde_path_to_error::deserialize(deserializer).map_err(|e| {
        let field = e.path().to_string();
        let full = e.into_inner().to_string();
        // serde_yaml already prefixes its own path ("group: unknown variant …"); keep one.
        let message = full.strip_prefix(&format!("{field}: ")).map(str::to_string).unwrap_or(full);
        if field == "." || field.is_empty() {
            manifest_error(message)
        } else {
            CaseError::Field { path: path.to_path_buf(), field, message }
        }
    })?;
    warnings.extend(validate_manifest(&manifest, path)?);
    Ok((manifest, warnings))
}

fn kind_of(value: &serde_yaml::Value) -> &'static str {
    match value {
        serde_yaml::Value::Null => "an empty document",
        serde_yaml::Value::Bool(_) => "a boolean",
        serde_yaml::Value::Number(_) => "a number",
        serde_yaml::Value::String(_) => "a string",
        serde_yaml::Value::Sequence(_) => "a list",
        serde_yaml::Value::Mapping(_) => "a mapping",
        serde_yaml::Value::Tagged(_) => "a tagged value",
    }
}

fn unknown_key_warnings(mapping: &serde_yaml::Mapping, path: &Path) -> Vec<Warning> {
    let known = MANIFEST_KEYS.join(", ");
    mapping
        .keys()
        .filter_map(|key| {
            let name = match key.as_str() {
                Some(s) if MANIFEST_KEYS.contains(&s) => return None,
                Some(s) => s.to_string(),
                None => serde_yaml::to_string(key).map(|s| s.trim().to_string()).unwrap_or_default(),
            };
            Some(Warning {
                file: path.to_path_buf(),
                field: Some(name),
                message: format!("unknown key, ignored (known keys: {known})"),
            })
        })
        .collect()
}

/// Checks what serde cannot: exactly one image form, leaflet names, positive and
/// plausible thickness and pressure. Returns the warnings.
pub fn validate_manifest(m: &Manifest, path: &Path) -> Result<Vec<Warning>, CaseError> {
    let field_error =
        |field: &str, message: String| CaseError::Field { path: path.to_path_buf(), field: field.into(), message };
    if m.case_id.trim().is_empty() {
        return Err(field_error("case_id", "is empty; expected a case name such as TAV-A".into()));
    }
    check_image_form(m, path)?;
    check_leaflet_labels(&m.leaflet_labels).map_err(|(field, message)| field_error(&field, message))?;
    let mut warnings = Vec::new();
    let quantities = [
        ("thickness_mm", m.thickness_mm, "mm", PLAUSIBLE_THICKNESS_MM),
        ("pressure_mmhg", m.pressure_mmhg, "mmHg", PLAUSIBLE_PRESSURE_MMHG),
    ];
    for (field, value, unit, (lo, hi)) in quantities {
        let Some(v) = value else { continue };
        if !v.is_finite() || v <= 0.0 {
            return Err(field_error(field, format!("is {v}, expected a positive number of {unit}")));
        }
        if !(lo..=hi).contains(&v) {
            warnings.push(Warning {
                file: path.to_path_buf(),
                field: Some(field.into()),
                message: format!("{v} {unit} is outside the plausible range {lo}–{hi} {unit}"),
            });
        }
    }
    Ok(warnings)
}

/// Exactly one of (open_image + closed_image) or (image + open_frame + closed_frame).
fn check_image_form(m: &Manifest, path: &Path) -> Result<(), CaseError> {
    let two_files = [("open_image", m.open_image.is_some()), ("closed_image", m.closed_image.is_some())];
    let cine = [
        ("image", m.image.is_some()),
        ("open_frame", m.open_frame.is_some()),
        ("closed_frame", m.closed_frame.is_some()),
    ];
    let given = |keys: &[(&str, bool)]| keys.iter().filter(|k| k.1).map(|k| format!("`{}`", k.0)).collect::<Vec<_>>();
    let missing =
        |keys: &[(&str, bool)]| keys.iter().filter(|k| !k.1).map(|k| format!("`{}`", k.0)).collect::<Vec<_>>();
    let error =
        |field: &str, message: String| CaseError::Field { path: path.to_path_buf(), field: field.into(), message };
    let (g2, gc) = (given(&two_files), given(&cine));
    match (g2.is_empty(), gc.is_empty()) {
        (false, false) => Err(error(
            "image",
            format!(
                "both image forms are given ({} and {}); expected exactly one: `open_image` + `closed_image`, \
                 or `image` (4D) + `open_frame` + `closed_frame`",
                g2.join(", "),
                gc.join(", ")
            ),
        )),
        (true, true) => Err(CaseError::Manifest {
            path: path.to_path_buf(),
            message: "no image given; expected `open_image` + `closed_image`, or `image` (4D) + `open_frame` + \
                      `closed_frame`"
                .into(),
        }),
        (false, true) if g2.len() < 2 => {
            let absent = missing(&two_files);
            Err(error(absent[0].trim_matches('`'), format!("missing; {} is given, so expected both", g2.join(", "))))
        }
        (true, false) if gc.len() < 3 => {
            let absent = missing(&cine);
            Err(error(
                absent[0].trim_matches('`'),
                format!("missing; {} is given, so expected `image`, `open_frame` and `closed_frame`", gc.join(", ")),
            ))
        }
        _ => match (m.open_frame, m.closed_frame) {
            (Some(o), Some(c)) if o == c => Err(error(
                "closed_frame",
                format!("is {c}, the same frame as `open_frame`; expected two different frames"),
            )),
            _ => Ok(()),
        },
    }
}

/// Writes `case.yaml` atomically (temporary file in the same directory, then rename).
/// Refuses a manifest that `load_manifest` would reject.
pub fn save_manifest(path: impl AsRef<Path>, manifest: &Manifest) -> Result<(), CaseError> {
    let path = path.as_ref();
    validate_manifest(manifest, path)?;
    let io = |source| CaseError::Io { path: path.to_path_buf(), source };
    let text = serde_yaml::to_string(manifest).map_err(|e| CaseError::Manifest {
        path: path.to_path_buf(),
        message: format!("cannot serialise the manifest: {e}"),
    })?;
    vt_atomic_file::write_bytes(path, text.as_bytes()).map_err(io)
}
