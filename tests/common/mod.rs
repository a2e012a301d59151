//! What the CLI test files share: running the built binary.

use std::process::{Command, Output};

/// Runs `valvetrack --quiet ARGS…` and returns its output.
pub fn valvetrack(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_valvetrack"));
    cmd.arg("--quiet");
    for a in args {
        cmd.arg(a);
    }
    cmd.output().expect("the valvetrack binary runs")
}

/// Paper registration settings with fewer iterations and a coarse mesh, for tests about
/// commands, files and the node graph (the method's accuracy is tested in the libraries).
#[allow(dead_code)]
pub const QUICK: &str = r#"{
  "medial": {"edge_mm": 1.5},
  "fe": {"end_s": 0.08},
  "direct": {"affine": {"iterations": [30, 15]}, "deformable": {"iterations": [30, 15]}},
  "binary": {"affine": {"iterations": [30, 15]}, "deformable": {"iterations": [30, 15]}},
  "synthetic": {"affine": {"iterations": [30, 15]}, "deformable": {"iterations": [30, 15]}}
}"#;
