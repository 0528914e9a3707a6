//! Accuracy over random simulated scenes: ours against the thesis, on the
//! same frames.
//!
//! * **false forward**: `forward` when the corridor is blocked (unsafe),
//!   over blocked scenes;
//! * **false turn**: anything but `forward` when the corridor is clear,
//!   over clear scenes;
//! * **direction**: the right turn, over blocked scenes where one side is
//!   clearly freer;
//! * **stop**: `stop`, over blocked scenes where neither side is clearly
//!   freer. Without it a rule that turned whenever blocked would gain
//!   direction for free: with the side margin at 0.1 instead of 0.2, the
//!   calibrated product turned the right way in 594 of 623 such scenes
//!   over seeds 1–3 (573 with 0.2) but stopped in only 243 of 494 where it
//!   should have (412).

use crate::pipeline::{product_decision, thesis_decision, Product};
use crate::sim::{random_scene, shoot, Light};
use laserline_kernel::Decision;
use serde::Serialize;

/// One scene's result.
#[derive(Clone, Debug, Serialize)]
pub struct Outcome {
    /// The suite's seed.
    pub seed: u64,
    /// Scene index in the suite.
    pub index: u64,
    /// Light bin.
    pub light: &'static str,
    /// Scene tags (`pipe`, `box-red`, `hole`, …).
    pub label: String,
    /// Truth: corridor blocked.
    pub blocked: bool,
    /// Truth: one side clearly freer.
    pub clearly_freer: bool,
    /// Truth: what to do.
    #[serde(serialize_with = "dec")]
    pub expected: Decision,
    /// Ours on the RGB24 frame.
    #[serde(serialize_with = "dec")]
    pub ours: Decision,
    /// Ours on the same frame as YUYV.
    #[serde(serialize_with = "dec")]
    pub ours_yuyv: Decision,
    /// The thesis on the RGB24 frame.
    #[serde(serialize_with = "dec")]
    pub thesis: Decision,
    /// Ours with a floor-line prior from a clear-floor calibration frame
    /// (only when asked for: it renders a second frame per scene).
    #[serde(serialize_with = "dec_opt")]
    pub ours_calibrated: Option<Decision>,
}

fn dec_opt<S: serde::Serializer>(d: &Option<Decision>, s: S) -> Result<S::Ok, S::Error> {
    match d {
        Some(d) => s.serialize_str(d.as_str()),
        None => s.serialize_none(),
    }
}

fn dec<S: serde::Serializer>(d: &Decision, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(d.as_str())
}

/// Renders scene `index` of the suite `seed` and runs every pipeline on it;
/// with `calibrated`, also ours with a calibrated floor prior.
pub fn run_scene(seed: u64, index: u64, width: u32, height: u32, calibrated: bool) -> Outcome {
    let scene = random_scene(seed, index, width, height);
    let shot = shoot(&scene);
    let mut product = Product::for_scene(&scene);
    let ours = product_decision(&shot.frame, &mut product).decision;
    let ours_yuyv = product_decision(&shot.frame.to_yuyv(), &mut product).decision;
    let thesis = thesis_decision(&shot.frame);
    let ours_calibrated = calibrated.then(|| match Product::calibrated_for_scene(&scene) {
        Some(mut p) => product_decision(&shot.frame, &mut p).decision,
        None => Decision::Stop,
    });
    let t = &shot.truth;
    Outcome {
        seed,
        index,
        light: t.light,
        label: t.label.clone(),
        blocked: t.blocked,
        clearly_freer: t.clearly_freer,
        expected: t.expected,
        ours,
        ours_yuyv,
        thesis,
        ours_calibrated,
    }
}

/// Error counts of one pipeline over a set of scenes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Tally {
    /// Blocked scenes.
    pub blocked: u32,
    /// …of which the pipeline said forward.
    pub false_forward: u32,
    /// Clear scenes.
    pub free: u32,
    /// …of which the pipeline did not say forward.
    pub false_turn: u32,
    /// Blocked scenes with a clearly freer side.
    pub direction_scenes: u32,
    /// …of which the pipeline turned the right way.
    pub direction_right: u32,
    /// Blocked scenes with neither side clearly freer: stop expected.
    pub stop_scenes: u32,
    /// …of which the pipeline stopped.
    pub stop_right: u32,
}

impl Tally {
    /// Adds one scene judged as `said`.
    pub fn add(&mut self, o: &Outcome, said: Decision) {
        if o.blocked {
            self.blocked += 1;
            self.false_forward += (said == Decision::Forward) as u32;
            if o.clearly_freer {
                self.direction_scenes += 1;
                self.direction_right += (said == o.expected) as u32;
            } else {
                self.stop_scenes += 1;
                self.stop_right += (said == Decision::Stop) as u32;
            }
        } else {
            self.free += 1;
            self.false_turn += (said != Decision::Forward) as u32;
        }
    }

    /// False forwards over blocked scenes (0 when there are none).
    pub fn false_forward_rate(&self) -> f64 {
        ratio(self.false_forward, self.blocked)
    }

    /// False turns over clear scenes.
    pub fn false_turn_rate(&self) -> f64 {
        ratio(self.false_turn, self.free)
    }

    /// Right turns over blocked scenes with a clearly freer side (1 when
    /// there are none).
    pub fn direction_accuracy(&self) -> f64 {
        if self.direction_scenes == 0 {
            1.0
        } else {
            ratio(self.direction_right, self.direction_scenes)
        }
    }

    /// Stops over blocked scenes with neither side clearly freer (1 when
    /// there are none).
    pub fn stop_accuracy(&self) -> f64 {
        if self.stop_scenes == 0 {
            1.0
        } else {
            ratio(self.stop_right, self.stop_scenes)
        }
    }
}

fn ratio(a: u32, b: u32) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// One row of the table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Light bin, or `total`, or a scene tag.
    pub name: String,
    /// Scenes in the row.
    pub scenes: u32,
    /// Ours (RGB24).
    pub ours: Tally,
    /// Ours (YUYV).
    pub ours_yuyv: Tally,
    /// The thesis.
    pub thesis: Tally,
    /// Ours, calibrated (all zero unless asked for).
    pub ours_calibrated: Tally,
}

fn row(name: &str, outcomes: &[&Outcome]) -> Row {
    let mut r = Row {
        name: name.to_string(),
        scenes: outcomes.len() as u32,
        ours: Tally::default(),
        ours_yuyv: Tally::default(),
        thesis: Tally::default(),
        ours_calibrated: Tally::default(),
    };
    for o in outcomes {
        r.ours.add(o, o.ours);
        r.ours_yuyv.add(o, o.ours_yuyv);
        r.thesis.add(o, o.thesis);
        if let Some(d) = o.ours_calibrated {
            r.ours_calibrated.add(o, d);
        }
    }
    r
}

/// Rows by light level (dark, dim, lit, bright) and the total.
pub fn by_light(outcomes: &[Outcome]) -> Vec<Row> {
    let mut rows: Vec<Row> = Light::ALL
        .iter()
        .map(|l| {
            let sel: Vec<&Outcome> = outcomes.iter().filter(|o| o.light == l.as_str()).collect();
            row(l.as_str(), &sel)
        })
        .collect();
    rows.push(row("total", &outcomes.iter().collect::<Vec<_>>()));
    rows
}

/// Scene features reported separately.
pub const TAGS: [&str; 14] = [
    "free",
    "pipe",
    "tilted",
    "box-wood",
    "box-dark",
    "box-white",
    "box-red",
    "box-grey",
    "box-blue",
    "two-boxes",
    "hole",
    "drop",
    "near-wall",
    "red-distractor",
];

/// Rows by scene feature (a scene can be in several).
pub fn by_tag(outcomes: &[Outcome]) -> Vec<Row> {
    TAGS.iter()
        .map(|t| {
            let sel: Vec<&Outcome> = outcomes
                .iter()
                .filter(|o| o.label.split(' ').any(|w| w == *t))
                .collect();
            row(t, &sel)
        })
        .filter(|r| r.scenes > 0)
        .collect()
}

fn cell(a: u32, b: u32, rate: f64) -> String {
    if b == 0 {
        "      -       ".to_string()
    } else {
        format!("{:5.1}% {:>3}/{:<3}", 100.0 * rate, a, b)
    }
}

/// Which tally of a row a table group shows.
type Pick = fn(&Row) -> &Tally;

/// The table as text: one line per row; ours calibrated (when the rows
/// have it), ours from each frame alone, and the thesis side by side.
pub fn format_table(rows: &[Row]) -> String {
    let calibrated = rows
        .iter()
        .any(|r| r.ours_calibrated.blocked + r.ours_calibrated.free > 0);
    let mut groups: Vec<(&str, Pick)> = Vec::new();
    if calibrated {
        groups.push(("ours, calibrated on a clear floor", |r| &r.ours_calibrated));
    }
    groups.push(("ours, each frame alone", |r| &r.ours));
    groups.push(("thesis (red > 80, area, 30% rule)", |r| &r.thesis));
    let mut s = String::new();
    s.push_str(&format!("{:<15} {:>6}", "", ""));
    for (name, _) in &groups {
        s.push_str(&format!(" | {name:^59}"));
    }
    s.push('\n');
    s.push_str(&format!("{:<15} {:>6}", "scenes", "n"));
    for _ in &groups {
        s.push_str(&format!(
            " | {:^14} {:^14} {:^14} {:^14}",
            "false fwd", "false turn", "direction", "stop"
        ));
    }
    s.push('\n');
    for r in rows {
        s.push_str(&format!("{:<15} {:>6}", r.name, r.scenes));
        for (_, get) in &groups {
            let t = get(r);
            s.push_str(&format!(
                " | {} {} {} {}",
                cell(t.false_forward, t.blocked, t.false_forward_rate()),
                cell(t.false_turn, t.free, t.false_turn_rate()),
                cell(
                    t.direction_right,
                    t.direction_scenes,
                    t.direction_accuracy()
                ),
                cell(t.stop_right, t.stop_scenes, t.stop_accuracy()),
            ));
        }
        s.push('\n');
    }
    s
}

/// Runs `n` scenes of suite `seed`, on up to four threads (every scene is
/// independent, so the result does not depend on the thread count).
pub fn run(seed: u64, n: u64, width: u32, height: u32) -> Vec<Outcome> {
    run_with(seed, n, width, height, false)
}

/// As [`run`], optionally with the calibrated variant of ours.
pub fn run_with(seed: u64, n: u64, width: u32, height: u32, calibrated: bool) -> Vec<Outcome> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .clamp(1, 4) as u64;
    let mut out: Vec<Outcome> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                s.spawn(move || {
                    (t..n)
                        .step_by(threads as usize)
                        .map(|i| run_scene(seed, i, width, height, calibrated))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    });
    out.sort_by_key(|o| o.index);
    out
}
