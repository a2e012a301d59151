//! `valvetrack`: patient-specific aortic-valve leaflet strain from 4D echo and CT.
//!
//! Each subcommand lives in `commands/`; they parse arguments, call the libraries
//! and print. Errors reach `main` as `anyhow::Error` with context and exit with 1.

mod commands;
mod progress;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "valvetrack",
    version,
    about = "Aortic-valve leaflet strain from 4D echocardiography and 4D CT",
    long_about = "valvetrack measures patient-specific aortic-valve leaflet strain from two frames \
of a 4D TEE or CT (valve open, valve closed) and a segmentation of the open leaflets.\n\n\
Start with a phantom case:\n  valvetrack phantom --out case1\n  valvetrack check case1/case.yaml\n\n\
World coordinates are RAS millimetres as in NIfTI and 3D Slicer; strains are fractions.",
    propagate_version = true
)]
struct Cli {
    /// No progress bars (for scripts and logs); results and errors are still printed.
    #[arg(long, short, global = true)]
    quiet: bool,

    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Phantom(commands::phantom::Args),
    Check(commands::check::Args),
    Metrics(commands::metrics::Args),
    Info(commands::info::Args),
    Convert(commands::convert::Args),
    Medial(commands::medial::Args),
    Register(commands::register::Args),
    Greedy(commands::greedy::Args),
    Simulate(commands::simulate::Args),
    Run(commands::run::Args),
    Cohort(commands::cohort::Args),
    Launch(commands::launch::Args),
    Audit(commands::audit::Args),
    Replay(commands::replay::Args),
    Anonymise(commands::anonymise::Args),
    Keystore(commands::keystore::Args),
    #[cfg(feature = "rerun")]
    View(commands::view::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let bars = progress::ProgressBars::new(cli.quiet);
    let result = match cli.command {
        Command::Phantom(a) => commands::phantom::run(a, &bars),
        Command::Check(a) => commands::check::run(a),
        Command::Metrics(a) => commands::metrics::run(a),
        Command::Info(a) => commands::info::run(a),
        Command::Convert(a) => commands::convert::run(a),
        Command::Medial(a) => commands::medial::run(a, &bars),
        Command::Register(a) => commands::register::run(a, &bars),
        Command::Greedy(a) => commands::greedy::run(a, &bars),
        Command::Simulate(a) => commands::simulate::run(a, &bars),
        Command::Run(a) => commands::run::run(a, &bars),
        Command::Cohort(a) => commands::cohort::run(a),
        Command::Audit(a) => commands::audit::run(a),
        Command::Anonymise(a) => commands::anonymise::run(a),
        Command::Keystore(a) => commands::keystore::run(a),
        #[cfg(feature = "rerun")]
        Command::View(a) => commands::view::run(a),
        // Its own exit codes: 1 a node failed, 2 a bad launch file.
        Command::Launch(a) => return commands::launch::run(a),
        // Its own exit codes, as `launch`: 1 the replay failed, 128 + signal when stopped.
        Command::Replay(a) => return commands::replay::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
