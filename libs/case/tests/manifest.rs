//! Reading, validating and writing `case.yaml` (no image files needed).

use std::path::Path;

use vt_case::{
    effective_pressure_mmhg, effective_thickness_mm, load_manifest, parse_manifest, save_manifest, Case, CaseError,
    Group, Modality,
};

const VALID: &str = "\
case_id: TAV-A
group: adult-trileaflet
modality: tee
open_image: open.nii.gz
closed_image: closed.nii.gz
open_segmentation: seg_open.nii.gz
closed_segmentation: seg_closed.nii.gz
leaflet_labels: {L: 1, R: 2, N: 3}
thickness_mm: 1.2
pressure_mmhg: 75
";

fn parse(text: &str) -> Result<(vt_case::Manifest, Vec<vt_case::Warning>), CaseError> {
    parse_manifest(text, Path::new("case.yaml"))
}

fn error(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

#[test]
fn valid_manifest_round_trips_through_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("case.yaml");
    std::fs::write(&path, VALID).unwrap();
    let (m, warnings) = load_manifest(&path).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(m.case_id, "TAV-A");
    assert_eq!(m.group, Group::AdultTrileaflet);
    assert_eq!(m.modality, Modality::Tee);
    assert_eq!(m.leaflet_labels["R"], 2);
    assert_eq!(m.pressure_mmhg, Some(75.0));
    let copy = dir.path().join("copy.yaml");
    save_manifest(&copy, &m).unwrap();
    let (again, _) = load_manifest(&copy).unwrap();
    assert_eq!(again, m);
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn relative_paths_resolve_against_the_manifest_directory() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("case.yaml");
    std::fs::write(&path, VALID.replace("closed_image: closed.nii.gz", "closed_image: /data/closed.nii.gz")).unwrap();
    let (case, _) = Case::load(&path).unwrap();
    assert_eq!(case.open_image().path, dir.path().join("open.nii.gz"));
    assert_eq!(case.open_image().frame, None);
    assert_eq!(case.closed_image().path, Path::new("/data/closed.nii.gz"));
    assert_eq!(case.open_segmentation(), dir.path().join("seg_open.nii.gz"));
    assert_eq!(case.closed_segmentation(), Some(dir.path().join("seg_closed.nii.gz")));
    assert_eq!(case.medial_surface(), None);
}

#[test]
fn cine_form_gives_frames_of_one_file() {
    let text = VALID.replace(
        "open_image: open.nii.gz\nclosed_image: closed.nii.gz\n",
        "image: cine.nii.gz\nopen_frame: 3\nclosed_frame: 11\n",
    );
    let (m, _) = parse(&text).unwrap();
    let case = Case::new("/cases/a/case.yaml", m).unwrap();
    assert_eq!(case.open_image().path, Path::new("/cases/a/cine.nii.gz"));
    assert_eq!((case.open_image().frame, case.closed_image().frame), (Some(3), Some(11)));
}

#[test]
fn defaults_by_group() {
    let text = VALID.replace("thickness_mm: 1.2\npressure_mmhg: 75\n", "").replace("adult-trileaflet", "pediatric");
    let (m, _) = parse(&text).unwrap();
    assert_eq!((m.thickness_mm, m.pressure_mmhg), (None, None));
    assert_eq!(effective_thickness_mm(&m), 1.0);
    assert_eq!(effective_pressure_mmhg(&m), 45.0);
    let (m, _) = parse(&VALID.replace("thickness_mm: 1.2", "thickness_mm: 0.8")).unwrap();
    assert_eq!(effective_thickness_mm(&m), 0.8);
}

#[test]
fn missing_field_is_named() {
    let msg = error(&VALID.replace("case_id: TAV-A\n", ""));
    assert!(msg.starts_with("case.yaml: missing field `case_id`"), "{msg}");
}

#[test]
fn wrong_enum_value_names_field_and_choices() {
    let msg = error(&VALID.replace("group: adult-trileaflet", "group: adult"));
    assert!(
        msg.starts_with(
            "case.yaml: field `group`: unknown variant `adult`, expected one of `adult-trileaflet`, `adult-bicuspid`, `pediatric`"
        ),
        "{msg}"
    );
    let msg = error(&VALID.replace("modality: tee", "modality: mri"));
    assert!(msg.contains("field `modality`: unknown variant `mri`, expected `tee` or `ct`"), "{msg}");
}

#[test]
fn wrong_type_names_the_nested_field() {
    let msg = error(&VALID.replace("{L: 1, R: 2, N: 3}", "{L: 1, R: two, N: 3}"));
    assert!(msg.starts_with("case.yaml: field `leaflet_labels.R`: invalid type"), "{msg}");
    let msg = error(&VALID.replace("pressure_mmhg: 75", "pressure_mmhg: high"));
    assert!(msg.starts_with("case.yaml: field `pressure_mmhg`: invalid type: string \"high\""), "{msg}");
}

#[test]
fn both_image_forms_are_refused() {
    let msg = error(&VALID.replace("open_segmentation:", "image: cine.nii.gz\nopen_segmentation:"));
    assert!(msg.starts_with("case.yaml: field `image`: both image forms are given"), "{msg}");
    assert!(msg.contains("`open_image`, `closed_image` and `image`"), "{msg}");
}

#[test]
fn incomplete_or_absent_image_forms_are_refused() {
    let msg = error(&VALID.replace("closed_image: closed.nii.gz\n", ""));
    assert!(msg.starts_with("case.yaml: field `closed_image`: missing; `open_image` is given"), "{msg}");
    let cine =
        VALID.replace("open_image: open.nii.gz\nclosed_image: closed.nii.gz\n", "image: cine.nii.gz\nopen_frame: 3\n");
    let msg = error(&cine);
    assert!(msg.starts_with("case.yaml: field `closed_frame`: missing"), "{msg}");
    let msg = error(&VALID.replace("open_image: open.nii.gz\nclosed_image: closed.nii.gz\n", ""));
    assert!(msg.starts_with("case.yaml: no image given"), "{msg}");
    let same = VALID.replace(
        "open_image: open.nii.gz\nclosed_image: closed.nii.gz\n",
        "image: c.nii\nopen_frame: 3\nclosed_frame: 3\n",
    );
    assert!(error(&same).contains("field `closed_frame`: is 3, the same frame as `open_frame`"));
}

#[test]
fn unknown_keys_are_warnings() {
    let (m, warnings) = parse(&format!("{VALID}scanner: X7-2t\nnotes: from Slicer\n")).unwrap();
    assert_eq!(m.case_id, "TAV-A");
    assert_eq!(warnings.len(), 2);
    assert_eq!(warnings[0].field.as_deref(), Some("scanner"));
    assert!(warnings[0]
        .to_string()
        .starts_with("case.yaml: field `scanner`: unknown key, ignored (known keys: case_id,"));
    assert_eq!(warnings[1].field.as_deref(), Some("notes"));
}

#[test]
fn thickness_and_pressure_must_be_positive_and_are_checked_for_plausibility() {
    let msg = error(&VALID.replace("thickness_mm: 1.2", "thickness_mm: -1"));
    assert_eq!(msg, "case.yaml: field `thickness_mm`: is -1, expected a positive number of mm");
    let msg = error(&VALID.replace("pressure_mmhg: 75", "pressure_mmhg: 0"));
    assert!(msg.starts_with("case.yaml: field `pressure_mmhg`: is 0"), "{msg}");
    let (_, w) = parse(
        &VALID.replace("thickness_mm: 1.2", "thickness_mm: 4.5").replace("pressure_mmhg: 75", "pressure_mmhg: 5"),
    )
    .unwrap();
    let w: Vec<String> = w.iter().map(|w| w.to_string()).collect();
    assert_eq!(
        w,
        [
            "case.yaml: field `thickness_mm`: 4.5 mm is outside the plausible range 0.3–3 mm",
            "case.yaml: field `pressure_mmhg`: 5 mmHg is outside the plausible range 10–200 mmHg",
        ]
    );
}

#[test]
fn leaflet_names_are_checked() {
    let msg = error(&VALID.replace("{L: 1, R: 2, N: 3}", "{L: 1, X: 2}"));
    assert!(msg.starts_with("case.yaml: field `leaflet_labels.X`: `X` is not a leaflet name"), "{msg}");
    assert!(parse(&VALID.replace("{L: 1, R: 2, N: 3}", "{LR: 1, N: 3}")).is_ok());
    assert!(parse(&VALID.replace("{L: 1, R: 2, N: 3}", "{U: 1}")).is_ok());
}

#[test]
fn not_a_mapping_and_bad_yaml_are_errors() {
    assert!(error("").starts_with("case.yaml: expected a mapping of keys"), "{}", error(""));
    assert!(error("- a\n- b\n").contains("found a list"));
    let msg = error("case_id: [unclosed\n");
    assert!(msg.starts_with("case.yaml: not valid YAML"), "{msg}");
}

#[test]
fn missing_manifest_file_is_an_io_error_naming_it() {
    let err = load_manifest("/nonexistent/dir/case.yaml").unwrap_err();
    assert!(matches!(err, CaseError::Io { .. }));
    assert!(err.to_string().starts_with("/nonexistent/dir/case.yaml: "), "{err}");
}

#[test]
fn save_refuses_an_invalid_manifest() {
    let (mut m, _) = parse(VALID).unwrap();
    m.image = Some("cine.nii.gz".into());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("case.yaml");
    assert!(save_manifest(&path, &m).is_err());
    assert!(!path.exists());
}
