//! Accuracy of ours and the thesis on the same random simulated scenes.
//!
//! `cargo run --release -p laserline-tests --bin accuracy -- [--scenes N]
//! [--seed S | --seed S-T] [--size WxH] [--json] [--list]`
//!
//! Prints one table by light level (false forward over blocked scenes,
//! false turn over clear scenes, direction accuracy over blocked scenes with
//! a clearly freer side), then the same by scene feature and ours on YUYV.
//! `--json` prints one JSON object instead; `--list` adds every scene;
//! `--calibrated` adds ours with a floor-line prior measured on a clear
//! floor first (renders a second frame per scene). `--seed S-T` runs the
//! suites of seeds S to T (inclusive) and counts them together, with a
//! line on stderr as each seed ends.

use laserline_tests::accuracy::{by_light, by_tag, format_table, run_with, Row};
use std::process::ExitCode;
use std::time::Instant;

struct Args {
    scenes: u64,
    /// First and last seed.
    seeds: (u64, u64),
    width: u32,
    height: u32,
    json: bool,
    list: bool,
    calibrated: bool,
}

const USAGE: &str =
    "usage: accuracy [--scenes N] [--seed S | --seed S-T] [--size WxH] [--json] [--list] [--calibrated]";

fn parse() -> Result<Args, String> {
    let mut a = Args {
        scenes: 600,
        seeds: (1, 1),
        width: 640,
        height: 480,
        json: false,
        list: false,
        calibrated: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value; {USAGE}"));
        match arg.as_str() {
            "--scenes" => {
                let v = value("--scenes")?;
                a.scenes = v
                    .parse()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or(format!("--scenes {v:?}: expected a positive integer"))?;
            }
            "--seed" => {
                let v = value("--seed")?;
                let (lo, hi) = v.split_once('-').unwrap_or((&v, &v));
                a.seeds = match (lo.parse::<u64>(), hi.parse::<u64>()) {
                    (Ok(lo), Ok(hi)) if lo <= hi => (lo, hi),
                    _ => {
                        return Err(format!(
                            "--seed {v:?}: expected an integer or a range S-T with S <= T"
                        ))
                    }
                };
            }
            "--size" => {
                let v = value("--size")?;
                let p = v
                    .split_once('x')
                    .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)));
                match p {
                    Some((w, h)) if (32..=1024).contains(&w) && (32..=4096).contains(&h) => {
                        (a.width, a.height) = (w, h)
                    }
                    _ => return Err(format!("--size {v:?}: expected WxH, 32 <= W <= 1024")),
                }
            }
            "--json" => a.json = true,
            "--list" => a.list = true,
            "--calibrated" => a.calibrated = true,
            "-h" | "--help" => return Err(USAGE.to_string()),
            other => return Err(format!("unknown argument {other:?}; {USAGE}")),
        }
    }
    Ok(a)
}

fn summary(what: &str, r: &Row, t: &laserline_tests::accuracy::Tally) -> String {
    format!(
        "{what} ({} scenes): false forward {}/{}, false turn {}/{}, direction {}/{}, stop {}/{}",
        r.scenes,
        t.false_forward,
        t.blocked,
        t.false_turn,
        t.free,
        t.direction_right,
        t.direction_scenes,
        t.stop_right,
        t.stop_scenes
    )
}

fn main() -> ExitCode {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("accuracy: {e}");
            return ExitCode::from(2);
        }
    };
    let t0 = Instant::now();
    let (first, last) = a.seeds;
    let mut outcomes = Vec::new();
    for seed in first..=last {
        outcomes.extend(run_with(seed, a.scenes, a.width, a.height, a.calibrated));
        if last > first {
            eprintln!(
                "accuracy: seed {seed} done ({} of {}, {:.0} s)",
                seed - first + 1,
                last - first + 1,
                t0.elapsed().as_secs_f64()
            );
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    let seeds = if last > first {
        format!("seeds {first}-{last}")
    } else {
        format!("seed {first}")
    };
    let light = by_light(&outcomes);
    let tags = by_tag(&outcomes);
    if a.json {
        let mut j = serde_json::json!({
            "seed": first,
            "last_seed": last,
            "scenes": a.scenes,
            "width": a.width,
            "height": a.height,
            "by_light": light,
            "by_tag": tags,
            "seconds": secs,
        });
        if a.list {
            j["outcomes"] = serde_json::to_value(&outcomes).unwrap_or_default();
        }
        println!("{j}");
        return ExitCode::SUCCESS;
    }
    println!(
        "laserline accuracy: {} simulated scenes a seed, {seeds}, {}x{} ({:.1} s)\n",
        a.scenes, a.width, a.height, secs
    );
    print!("{}", format_table(&light));
    println!("\nby scene feature (a scene may have several):");
    print!("{}", format_table(&tags));
    if let Some(total) = light.last() {
        println!("\n{}", summary("ours on YUYV", total, &total.ours_yuyv));
        if a.calibrated {
            println!(
                "{}",
                summary("ours calibrated", total, &total.ours_calibrated)
            );
            for r in &light[..light.len() - 1] {
                println!("  {}", summary(&r.name, r, &r.ours_calibrated));
            }
        }
    }
    if a.list {
        println!();
        for o in &outcomes {
            let mark = |d: laserline_kernel::Decision| if d == o.expected { ' ' } else { '*' };
            let cal = o
                .ours_calibrated
                .map(|d| format!(" calibrated {:<8}{}", d.as_str(), mark(d)))
                .unwrap_or_default();
            println!(
                "{:>3}/{:<4} {:<7} expected {:<8} ours {:<8}{}{cal} thesis {:<8}{} {}",
                o.seed,
                o.index,
                o.light,
                o.expected.as_str(),
                o.ours.as_str(),
                mark(o.ours),
                o.thesis.as_str(),
                mark(o.thesis),
                o.label
            );
        }
    }
    ExitCode::SUCCESS
}
