//! `laserline`: the thin std program around `laserline-kernel`.
//!
//! Parsing, I/O and hardware only; every decision is made by the kernel.

mod annotate;
mod capture;
mod config_file;
mod frames;
mod gpio;
mod options;
mod pipeline;
mod replay;
mod report;
mod run;
mod strobe;

use clap::{CommandFactory, Parser, Subcommand};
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
    /// Live capture from a V4L2 camera (or raw frames on stdin): a JSON
    /// line per frame on stdout, steering and laser on GPIO pins.
    Run(Box<run::RunArgs>),
    /// List the V4L2 devices, their formats and frame sizes.
    Devices,
}

fn main() -> ExitCode {
    let raw: Vec<std::ffi::OsString> = std::env::args_os().collect();
    let (args, from_file) = match config_file::merge(&Cli::command(), raw) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("laserline: error: {e:#}");
            return ExitCode::from(2);
        }
    };
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            if from_file.keys.is_empty() || !e.use_stderr() {
                e.exit();
            }
            eprint!("{}", from_file.explain(&e.to_string()));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Replay(a) => replay::run(a),
        Command::Run(a) => run::run(*a),
        Command::Devices => {
            capture::list_devices(&mut std::io::stdout().lock()).map(|_| ExitCode::SUCCESS)
        }
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("laserline: error: {}", from_file.explain(&format!("{e:#}")));
            ExitCode::from(2)
        }
    }
}
