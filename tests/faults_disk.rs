//! Fault injection: a full disk while the outputs are written. The out dir is a tmpfs of half
//! the size a clean run's files need, mounted in a private mount namespace (`unshare -m`, so
//! nothing outside the test sees it). `valvetrack run` must exit non-zero with an error naming
//! the file it could not write and "No space left on device"; every file left under its final
//! name must be complete (the clean run's bytes), and no temporary file may be left behind.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

mod common;
#[path = "common/faults.rs"]
mod faults;
use faults::{clean_run, files, quick_params, small_case, timeless};

/// Runs `valvetrack --quiet run ARGS --out <tiny>/out` with `<tiny>` a tmpfs of `bytes` bytes in
/// a mount namespace of its own; copies what it wrote to `kept` (the tmpfs goes with the
/// namespace). Returns (exit code, stderr).
fn run_on_a_tiny_disk(tmp: &Path, bytes: u64, args: &[&str], kept: &Path) -> (Option<i32>, String) {
    let tiny = tmp.join("tiny");
    std::fs::create_dir_all(&tiny).unwrap();
    std::fs::create_dir_all(kept).unwrap();
    let script = r#"mount -t tmpfs -o size="$1" valvetrack-full "$2" || exit 99
        tiny="$2"; kept="$3"; shift 3
        "$@" --out "$tiny/out"; status=$?
        cp -a "$tiny/out/." "$kept/" 2>/dev/null
        exit $status"#;
    let out = Command::new("unshare")
        .args(["-m", "--propagation", "private", "sh", "-c", script, "sh"])
        .arg(bytes.to_string())
        .arg(&tiny)
        .arg(kept)
        .arg(env!("CARGO_BIN_EXE_valvetrack"))
        .arg("--quiet")
        .args(args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_ne!(out.status.code(), Some(99), "mounting the tmpfs failed: {stderr}");
    (out.status.code(), stderr)
}

/// What a full disk must leave: some files (the writing began), each complete, none missing
/// from a clean run's set, and no temporary file. Returns how many were written.
fn assert_only_complete_files(kept: &Path, clean: &Path) -> usize {
    let (got, clean) = (files(kept), files(clean));
    assert!(!got.is_empty() && got.len() < clean.len(), "{:?}", got.keys());
    for (rel, bytes) in &got {
        let expected = clean.get(rel).unwrap_or_else(|| panic!("{} is not an output of a clean run", rel.display()));
        assert!(timeless(rel, bytes) == timeless(rel, expected), "{} is not complete", rel.display());
    }
    got.len()
}

fn setup() -> (tempfile::TempDir, PathBuf, PathBuf, PathBuf, u64) {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = small_case(&tmp.path().join("case"), 61);
    let params = quick_params(tmp.path());
    let clean = tmp.path().join("clean");
    clean_run(&manifest, &params, &clean);
    let need: u64 = files(&clean).values().map(|b| b.len() as u64).sum();
    (tmp, manifest, params, clean, need)
}

#[test]
fn a_full_disk_stops_the_in_process_run_with_the_file_named_and_only_complete_files() {
    let started = Instant::now();
    let (tmp, manifest, params, clean, need) = setup();
    let kept = tmp.path().join("kept");
    let (m, p) = (manifest.to_str().unwrap(), params.to_str().unwrap());
    let (code, stderr) =
        run_on_a_tiny_disk(tmp.path(), need / 2, &["run", m, "--params", p, "--in-process", "--no-record"], &kept);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("No space left on device"), "{stderr}");
    let named = stderr.lines().any(|l| l.contains("/tiny/out/") && l.contains("No space left on device"));
    assert!(named, "the error names the file: {stderr}");
    let n = assert_only_complete_files(&kept, &clean);
    eprintln!(
        "in-process full disk: {n} complete files of {}, {:.1} s",
        files(&clean).len(),
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn a_full_disk_fails_the_graph_run_with_the_file_named_and_only_complete_files() {
    let started = Instant::now();
    let (tmp, manifest, params, clean, need) = setup();
    let kept = tmp.path().join("kept");
    let (m, p) = (manifest.to_str().unwrap(), params.to_str().unwrap());
    let (code, stderr) = run_on_a_tiny_disk(tmp.path(), need / 2, &["run", m, "--params", p, "--no-record"], &kept);
    assert_eq!(code, Some(1), "{stderr}");
    // The strain node's report step names the file; the coordinator fails the case with it.
    let named = stderr.lines().any(|l| l.contains("/tiny/out/") && l.contains("No space left on device"));
    assert!(named, "the error names the file: {stderr}");
    assert!(stderr.contains("the node graph failed"), "{stderr}");
    let n = assert_only_complete_files(&kept, &clean);
    eprintln!("graph full disk: {n} complete files, {:.1} s", started.elapsed().as_secs_f64());
}
