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
