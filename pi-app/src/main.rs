//! `laserline`: the thin std program around `laserline-kernel`.
//!
//! Parsing, I/O and hardware only; every decision is made by the kernel.

mod annotate;
mod bench;
mod calibrate;
mod capture;
mod gpio;
mod pipeline;
mod replay;
mod report;
mod run;

// Parsers and readers live in the library target (src/lib.rs) so the fuzz
// targets can reach them; `crate::frames` etc. resolve through this import.
use laserline::{config_file, frames, options, ranges};

use clap::{CommandFactory, Parser, Subcommand};
use std::process::ExitCode;

/// Laser line obstacle detector for mobile robots.
#[derive(Parser, Debug)]
#[command(name = "laserline", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// Parsed once at start-up; the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
enum Command {
    /// Run the detector on image files or folders (PNG, JPEG, PPM/PGM), one
    /// JSON line per frame on stdout.
    Replay(Box<replay::ReplayArgs>),
    /// Live capture from a V4L2 camera (or raw frames on stdin): a JSON
    /// line per frame on stdout, steering and laser on GPIO pins.
    Run(Box<run::RunArgs>),
    /// List the V4L2 devices, their formats and frame sizes.
    Devices,
    /// Fit the range model to a calibration record, or find the stripe on
    /// clear-floor frames.
    Calibrate(calibrate::CalibrateArgs),
    /// Time the kernel on image files against a plain read of the same
    /// stripe bytes; prints one JSON object.
    Bench(Box<bench::BenchArgs>),
}

fn main() -> ExitCode {
    if let Err(e) = laserline::cpu::check() {
        eprintln!("laserline: error: {e}");
        return ExitCode::from(2);
    }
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
        Command::Replay(a) => replay::run(*a),
        Command::Run(a) => run::run(*a),
        Command::Devices => {
            capture::list_devices(&mut std::io::stdout().lock()).map(|_| ExitCode::SUCCESS)
        }
        Command::Calibrate(a) => calibrate::run(a),
        Command::Bench(a) => bench::run(*a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("laserline: error: {}", from_file.explain(&format!("{e:#}")));
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::OsString;
    use std::path::PathBuf;

    /// The config file shipped in `deploy/` parses into a valid `run`.
    #[test]
    fn the_shipped_config_is_valid_for_run() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/laserline.toml");
        let a = vec![
            OsString::from("laserline"),
            "run".into(),
            "--config".into(),
            p.into(),
        ];
        let (out, from) = config_file::merge(&Cli::command(), a).unwrap();
        assert!(from.keys.contains(&"stripe".to_string()));
        let cli = Cli::try_parse_from(out).unwrap();
        let Command::Run(r) = cli.command else {
            panic!("not run")
        };
        r.detect.validate().unwrap();
        r.pins.layout().unwrap();
        assert_eq!((r.fps, r.format.as_deref()), (30, Some("yuyv")));
        assert_eq!(r.device, PathBuf::from("/dev/video0"));
    }
}
