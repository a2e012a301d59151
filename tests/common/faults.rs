//! What the fault-injection tests (tests/faults_*.rs) share: small cases, the node binaries,
//! the output lines of the processes they start (to act when a run reaches a step, never
//! after a sleep), and the comparison of an out dir with a clean run's.

use std::collections::BTreeMap;
use std::fs;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::common::{valvetrack, QUICK};

/// Where cargo put the valvetrack binary, and beside it the node binaries.
pub fn bin_dir() -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_valvetrack")).parent().unwrap().to_path_buf()
}

/// A small phantom case in `dir`; returns its manifest.
pub fn small_case(dir: &Path, seed: u32) -> PathBuf {
    let out = valvetrack(&[&"phantom", &"--size", &"small", &"--seed", &seed.to_string(), &"--out", &dir]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    dir.join("case.yaml")
}

/// The QUICK parameters as a file in `dir`.
pub fn quick_params(dir: &Path) -> PathBuf {
    let path = dir.join("quick.json");
    fs::write(&path, QUICK).unwrap();
    path
}

pub fn case_id(manifest: &Path) -> String {
    let text = fs::read_to_string(manifest).unwrap();
    let line = text.lines().find(|l| l.starts_with("case_id:")).unwrap();
    line.trim_start_matches("case_id:").trim().trim_matches('"').to_string()
}

/// The clean run of a case: `valvetrack run --in-process --no-record` into `out` (the graph
/// gives the same files, tests/graph_run.rs).
pub fn clean_run(manifest: &Path, params: &Path, out: &Path) {
    let run = valvetrack(&[&"run", &manifest, &"--out", &out, &"--params", &params, &"--in-process", &"--no-record"]);
    assert!(run.status.success(), "clean run: {}", String::from_utf8_lossy(&run.stderr));
}

/// Every line a child prints (stdout and stderr, as they come), kept and echoed to the
/// test's stderr with a tag.
#[derive(Clone, Default)]
pub struct Lines(Arc<Mutex<Vec<String>>>);

impl Lines {
    /// Collects the piped stdout and stderr of `child`.
    pub fn of(child: &mut Child, tag: &str) -> Lines {
        let lines = Lines::default();
        if let Some(out) = child.stdout.take() {
            lines.collect(out, tag);
        }
        if let Some(err) = child.stderr.take() {
            lines.collect(err, tag);
        }
        lines
    }

    fn collect(&self, stream: impl Read + Send + 'static, tag: &str) {
        let (lines, tag) = (self.0.clone(), tag.to_string());
        std::thread::spawn(move || {
            for line in BufReader::new(stream).lines().map_while(Result::ok) {
                eprintln!("[{tag}] {line}");
                lines.lock().unwrap().push(line);
            }
        });
    }

    pub fn all(&self) -> Vec<String> {
        self.0.lock().unwrap().clone()
    }

    /// The lines that satisfy `pred`.
    pub fn matching(&self, pred: impl Fn(&str) -> bool) -> Vec<String> {
        self.all().into_iter().filter(|l| pred(l)).collect()
    }

    /// Waits for the first line that satisfies `pred` (polling every 10 ms), or panics
    /// after `timeout` naming `what` and showing every line so far.
    pub fn wait_for(&self, what: &str, timeout: Duration, pred: impl Fn(&str) -> bool) -> String {
        let start = Instant::now();
        loop {
            if let Some(line) = self.0.lock().unwrap().iter().find(|l| pred(l)) {
                return line.clone();
            }
            assert!(start.elapsed() < timeout, "no line {what} within {timeout:?}:\n{}", self.all().join("\n"));
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// Waits for `child` to exit, at most `timeout` (then kills it and panics with `log`).
pub fn wait_exit(child: &mut Child, timeout: Duration, log: &Lines) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            // Let the reader threads drain what the process printed last.
            std::thread::sleep(Duration::from_millis(300));
            return status;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            panic!("the process did not exit within {timeout:?}:\n{}", log.all().join("\n"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Waits until `dir` holds at least one file (a writer has begun), polling every 2 ms.
pub fn wait_for_a_file(dir: &Path, timeout: Duration) {
    let start = Instant::now();
    while files(dir).is_empty() {
        assert!(start.elapsed() < timeout, "nothing written to {} within {timeout:?}", dir.display());
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Relative path → bytes of every file under `dir` (hidden ones too); empty when `dir` is missing.
pub fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = fs::read_dir(&d) else { continue };
        for entry in entries.map_while(Result::ok) {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if let Ok(bytes) = fs::read(&path) {
                out.insert(path.strip_prefix(dir).unwrap().to_path_buf(), bytes);
            }
        }
    }
    out
}

/// What of a file does not depend on the run's wall times: report.json without `timings_s`
/// (as canonical JSON), report.md without its timing section, every other file as is.
pub fn timeless(rel: &Path, bytes: &[u8]) -> Vec<u8> {
    match rel.to_str() {
        Some("report.json") => {
            let mut report: serde_json::Value = serde_json::from_slice(bytes).expect("report.json parses");
            report.as_object_mut().unwrap().remove("timings_s");
            serde_json::to_vec(&report).unwrap()
        }
        Some("report.md") => {
            let text = String::from_utf8_lossy(bytes);
            text.split("## Timings").next().unwrap().as_bytes().to_vec()
        }
        _ => bytes.to_vec(),
    }
}

/// Whether a path under an out dir is in a recording (`recording/`, `recording-2/`, …: the
/// worker graphs record each case beside its files).
fn in_a_recording(rel: &Path) -> bool {
    rel.components().next().and_then(|c| c.as_os_str().to_str()).is_some_and(|c| c.starts_with("recording"))
}

/// The recordings in a case's out dir that hold its case/report: exactly one when a worker
/// graph ran the case to its end (a lost worker's partial recording holds none).
pub fn recordings_with_the_report(out: &Path) -> Vec<PathBuf> {
    let Ok(entries) = fs::read_dir(out) else { return Vec::new() };
    let mut dirs: Vec<PathBuf> = entries
        .map_while(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_dir() && in_a_recording(p.strip_prefix(out).unwrap()))
        .filter(|p| {
            let rec = vt_record::Recording::open(p).unwrap();
            rec.messages().any(|m| m.unwrap().topic.ends_with("/case/report"))
        })
        .collect();
    dirs.sort();
    dirs
}

/// `got` holds exactly the files of the clean run `clean` (no temporary file, none
/// missing), each with the clean run's bytes (report.json / report.md: all but timings).
/// Recordings are left out: their log times are the run's.
pub fn assert_same_outputs(got: &Path, clean: &Path) {
    let outputs = |dir: &Path| {
        let mut all = files(dir);
        all.retain(|rel, _| !in_a_recording(rel));
        all
    };
    let (got_files, clean_files) = (outputs(got), outputs(clean));
    assert!(clean_files.len() > 20, "{:?}", clean_files.keys());
    let names = |m: &BTreeMap<PathBuf, Vec<u8>>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(&got_files), names(&clean_files), "{} holds other files than the clean run", got.display());
    for (rel, bytes) in &clean_files {
        assert!(
            timeless(rel, &got_files[rel]) == timeless(rel, bytes),
            "{}: {} differs from the clean run's",
            got.display(),
            rel.display()
        );
    }
}

/// Runs `sh -c script` and panics with its output unless it succeeds.
pub fn sh(script: &str) {
    let out = Command::new("sh").args(["-c", script]).output().unwrap();
    assert!(out.status.success(), "{script}: {}", String::from_utf8_lossy(&out.stderr));
}
