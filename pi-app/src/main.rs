//! `laserline`: the thin std program around `laserline-kernel`.
//!
//! Parsing, I/O and hardware only; every decision is made by the kernel.

mod bench;
mod calibrate;
mod replay;
mod report;

// Parsers and readers live in the library target (src/lib.rs) so the fuzz
// targets can reach them; `crate::frames` etc. resolve through this import.
use laserline::{frames, options, ranges};

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Laser line obstacle detector for mobile robots.
#[derive(Parser, Debug)]
#[command(name = "laserline", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the detector on image files or folders (PNG, JPEG, PPM/PGM), one
    /// JSON line per frame on stdout.
    Replay(replay::ReplayArgs),
    /// Fit the range model to a calibration record, or find the stripe on
    /// clear-floor frames.
    Calibrate(calibrate::CalibrateArgs),
    /// Time the kernel on image files against a plain read of the same
    /// stripe bytes; prints one JSON object.
    Bench(bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Replay(a) => replay::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Bench(a) => bench::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("laserline: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
