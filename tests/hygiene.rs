//! Patient-data hygiene (issue 9): a case whose NIfTI headers and manifest carry
//! identifying text. `valvetrack run` leaves the header text out of every output; `valvetrack
//! anonymise` makes a copy with none of it (nor the case id and file names), whose voxels and
//! geometry are bit-identical; `run --no-images` records no volume and its audit passes,
//! re-computing what the recorded messages allow. Every output file is searched byte-wise,
//! gzip and the recording's zstd chunks decompressed.

use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Output;

use vt_volume::nifti_io::{anonymise_nifti_bytes, read_header_bytes};

mod common;
use common::{valvetrack, QUICK};

/// Header text of the identifying case: (offset, text) at descrip, aux_file, intent_name, db_name.
const HEADER_TEXT: [(usize, &str); 4] =
    [(148, "DOE^JANE 1961-02-03 MRN 123456"), (228, "jane.aux"), (328, "DOEINTENT"), (14, "MRN-DB-99")];
/// Values of manifest keys other tools write (unknown to case.yaml) and a comment.
const MANIFEST_TEXT: [&str; 4] = ["Jane Q. Doe", "1961-02-03", "MRN 123456", "SMITH-WELBY"];
/// The identifying case id and file-name stem.
const CASE_ID: &str = "DOE-JANE-MRN123456";
const FILE_STEM: &str = "DOE_JANE";

fn header_and_manifest_strings() -> Vec<String> {
    let mut all: Vec<String> = HEADER_TEXT.iter().map(|(_, t)| t.to_string()).collect();
    all.extend(["DOE^JANE", "MRN 123456"].map(String::from));
    all.extend(MANIFEST_TEXT.map(String::from));
    all
}

fn ok(run: &Output) -> String {
    let (stdout, stderr) = (String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert!(run.status.success(), "stdout: {stdout}\nstderr: {stderr}");
    stdout.to_string()
}

/// The case of `phantom` with identifying header text in every NIfTI (stored uncompressed,
/// named after the patient) and identifying manifest keys.
fn identifying_case(phantom: &Path, dir: &Path) -> PathBuf {
    fs::create_dir_all(dir).unwrap();
    let files = [("open", "open.nii.gz"), ("closed", "closed.nii.gz"), ("seg_open", "seg_open.nii.gz")];
    let files = files.into_iter().chain([("seg_closed", "seg_closed.nii.gz")]);
    let mut names = Vec::new();
    for (key, file) in files {
        let (mut plain, _) = anonymise_nifti_bytes(&fs::read(phantom.join(file)).unwrap(), file).unwrap();
        for (offset, text) in HEADER_TEXT {
            plain[offset..offset + text.len()].copy_from_slice(text.as_bytes());
        }
        assert!(read_header_bytes(&plain, file).unwrap().has_text_fields);
        let name = format!("{FILE_STEM}_{key}.nii");
        fs::write(dir.join(&name), plain).unwrap();
        names.push(name);
    }
    let manifest = format!(
        "# referring physician: SMITH-WELBY\ncase_id: {CASE_ID}\npatient_name: Jane Q. Doe\nbirth_date: '1961-02-03'\n\
         patient_id: MRN 123456\ngroup: adult-trileaflet\nmodality: tee\nopen_image: {}\nclosed_image: {}\n\
         open_segmentation: {}\nclosed_segmentation: {}\nleaflet_labels: {{L: 1, R: 2, N: 3}}\nthickness_mm: 1.2\n",
        names[0], names[1], names[2], names[3]
    );
    fs::write(dir.join("case.yaml"), manifest).unwrap();
    dir.join("case.yaml")
}

/// Every file under `dir` (recursively) with what a reader of it sees: the raw bytes, gzip
/// decompressed, and for an MCAP recording every message, schema and metadata value.
fn readable_contents(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let raw = fs::read(&path).unwrap();
            let name = path.to_string_lossy().to_string();
            if name.ends_with(".gz") {
                let mut plain = Vec::new();
                flate2::read::MultiGzDecoder::new(&raw[..]).read_to_end(&mut plain).unwrap();
                out.push((path.clone(), plain));
            }
            if name.ends_with(".mcap") {
                let recording = vt_record::Recording::open(&path).unwrap();
                for m in recording.messages() {
                    out.push((path.clone(), m.unwrap().data));
                }
                for t in recording.topics() {
                    out.push((path.clone(), format!("{} {} {}", t.name, t.schema_text, t.qos_yaml).into_bytes()));
                }
                let info = recording.info().unwrap().to_metadata();
                out.push((path.clone(), format!("{info:?}").into_bytes()));
            }
            out.push((path, raw));
        }
    }
    out
}

fn assert_absent(strings: &[String], contents: &[(PathBuf, Vec<u8>)], outputs: &[&Output]) {
    for s in strings {
        let needle = s.as_bytes();
        for (path, bytes) in contents {
            assert!(!bytes.windows(needle.len()).any(|w| w == needle), "{s:?} found in {}", path.display());
        }
        for o in outputs {
            for stream in [&o.stdout, &o.stderr] {
                assert!(!stream.windows(needle.len()).any(|w| w == needle), "{s:?} in the output of a command");
            }
        }
    }
}

#[test]
fn identifying_text_reaches_no_output_and_anonymise_removes_the_rest() {
    let tmp = tempfile::tempdir().unwrap();
    let phantom = tmp.path().join("phantom");
    ok(&valvetrack(&[&"phantom", &"--size", &"small", &"--seed", &"3", &"--out", &phantom]));
    let manifest = identifying_case(&phantom, &tmp.path().join("idcase"));
    let params = tmp.path().join("quick.json");
    fs::write(&params, QUICK).unwrap();

    // The run of the identifying case: no header or manifest text anywhere (the case id and
    // file names are the user's names for the case and are reported as given).
    let out = tmp.path().join("out");
    let run = valvetrack(&[&"run", &manifest, &"--out", &out, &"--params", &params, &"--in-process"]);
    ok(&run);
    let contents = readable_contents(&out);
    assert!(contents.iter().any(|(p, _)| p.ends_with("report.json")));
    assert!(contents.iter().any(|(p, _)| p.extension().is_some_and(|e| e == "mcap")));
    assert!(contents.iter().any(|(p, _)| p.extension().is_some_and(|e| e == "vtk")));
    assert!(contents.iter().any(|(p, _)| p.to_string_lossy().ends_with(".nii.gz")));
    assert_absent(&header_and_manifest_strings(), &contents, &[&run]);

    // Anonymise: the copy and what the command prints hold none of it, nor the case id or names.
    let anon = tmp.path().join("anon");
    let anonymise = valvetrack(&[&"anonymise", &manifest, &"--out", &anon, &"--case-id", &"study-007"]);
    let printed = ok(&anonymise);
    for line in ["descrip (27 characters)", "aux_file (8 characters)", "intent_name (9 characters)"] {
        assert!(printed.contains(line), "{printed}");
    }
    assert!(printed.contains("manifest keys dropped (not defined by case.yaml): patient_name, birth_date, patient_id"));
    let mut everything = header_and_manifest_strings();
    everything.extend([CASE_ID, FILE_STEM, "DOE-JANE", "DOE_JANE"].map(String::from));
    let anon_contents = readable_contents(&anon);
    assert_eq!(anon_contents.len(), 5, "case.yaml and four volumes");
    assert_absent(&everything, &anon_contents, &[&anonymise]);
    let text = fs::read_to_string(anon.join("case.yaml")).unwrap();
    assert!(text.contains("case_id: study-007") && text.contains("open_image: open.nii"), "{text}");

    // Blank headers; voxels and geometry bit-identical to the original's.
    for (original, copy, labels) in [
        ("DOE_JANE_open.nii", "open.nii", false),
        ("DOE_JANE_closed.nii", "closed.nii", false),
        ("DOE_JANE_seg_open.nii", "seg_open.nii", true),
        ("DOE_JANE_seg_closed.nii", "seg_closed.nii", true),
    ] {
        let (a, b) = (manifest.with_file_name(original), anon.join(copy));
        assert!(!vt_volume::read_header(&b).unwrap().has_text_fields, "{copy}");
        let (raw_a, raw_b) = (fs::read(&a).unwrap(), fs::read(&b).unwrap());
        assert_eq!(raw_a.len(), raw_b.len());
        assert_eq!(raw_a[352..], raw_b[352..], "{copy}: voxel bytes");
        for (offset, text) in HEADER_TEXT {
            assert!(raw_b[offset..offset + text.len()].iter().all(|&c| c == 0), "{copy} at {offset}");
        }
        if labels {
            let (x, y) = (vt_volume::read_labels(&a, None).unwrap(), vt_volume::read_labels(&b, None).unwrap());
            assert_eq!((x.geometry(), x.data()), (y.geometry(), y.data()));
        } else {
            let (x, y) = (vt_volume::read_gray(&a, None).unwrap(), vt_volume::read_gray(&b, None).unwrap());
            let bits = |v: &vt_volume::GrayVolume| v.data().iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!((x.geometry(), bits(&x)), (y.geometry(), bits(&y)));
        }
    }

    // The anonymised case, run and recorded without images, audited.
    let out2 = tmp.path().join("out2");
    let run2 = valvetrack(&[
        &"run",
        &anon.join("case.yaml"),
        &"--out",
        &out2,
        &"--params",
        &params,
        &"--in-process",
        &"--no-images",
    ]);
    ok(&run2);
    let rec = out2.join("recording");
    let recording = vt_record::Recording::open(&rec).unwrap();
    assert!(!recording.info().unwrap().images_included);
    let topics: Vec<&str> = recording.topics().iter().map(|t| t.name.as_str()).collect();
    for volume in ["open_frame", "closed_frame", "open_segmentation", "closed_segmentation"] {
        assert!(!topics.contains(&format!("/vt/case/{volume}").as_str()), "{topics:?}");
    }
    for kept in ["info", "direct/registration", "medial/model", "fe/closure", "tracking/result", "strain/result"] {
        let name = if kept == "info" { "/vt/case/info".to_string() } else { format!("/vt/{kept}") };
        assert!(topics.contains(&name.as_str()), "{name} in {topics:?}");
    }
    assert!(topics.contains(&"/vt/case/report"), "{topics:?}");
    let audit = valvetrack(&[&"audit", &rec]);
    let table = ok(&audit);
    let verdict = |step: &str| {
        let line =
            table.lines().find(|l| l.split_whitespace().next() == Some(step)).unwrap_or_else(|| panic!("{table}"));
        line.split_whitespace().skip(5).collect::<Vec<_>>().join(" ")
    };
    for step in ["fe", "strain"] {
        assert!(verdict(step).starts_with("match"), "{table}");
    }
    for step in ["direct", "medial", "tracking", "report"] {
        assert!(verdict(step).starts_with("inputs not recorded"), "{table}");
    }
    assert_eq!(table.matches("not recorded: the recording was made without images").count(), 4, "{table}");
    assert!(table.contains("not re-computed (recorded without images): direct, medial, tracking, report"), "{table}");
    assert_absent(&everything, &readable_contents(&out2), &[&run2, &audit]);
}
