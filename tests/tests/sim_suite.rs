//! The simulator suite of issue 3: 500 seeded random scenes (light from a
//! dark pipe to a bright room; wooden, dark, white, red, grey and blue
//! boxes, holes, drops, near walls, tilted floors, pipes, red distractors,
//! decals), each rendered at 640×480 and judged three ways: ours as a robot
//! builder deploys it (calibrated once on a clear floor of the same rig,
//! `laserline calibrate stripe`), ours on each frame alone, and the thesis.
//!
//! The targets for ours are false forward ≤ 1 % of blocked scenes,
//! false turn ≤ 3 % of clear scenes, direction right in ≥ 95 % of blocked
//! scenes with a clearly freer side. They are printed with the table, met
//! or not. What is asserted is the targets, which this seed meets,
//! and a floor under today's stop count (seed 1, 500 scenes: calibrated
//! false forward 0.3 % (1/306), false turn 1.0 % (2/194; 3 before a candidate
//! floor's own support had to lie on its side of the best line), direction 96.5 %
//! (166/172; 165 before a line through the floor on both sides of a wide
//! box could be the floor, 164 before the floor columns beside a gap stopped counting as
//! a side's free floor, `decide::edge_spread`), and stop where neither side is
//! clearly freer 92.5 % (124/134; 119 before that line, 121 before the stripe was widened to
//! every row the floor band allows, 119 before a box face's steps within
//! the floor tolerance made it an obstacle, 118 just after): the issue sets no target for it, but
//! without it direction could be bought by turning whenever blocked), so
//! that no change makes it worse unnoticed, and that ours beats the thesis
//! on the same scenes on the three counts (the thesis never
//! stops). The false-turn floor is the issue's own target. The floor band
//! from the robot's tilt limits in rows of its build
//! (`pipeline::tilt_band`) brought these from 2.3 %, 4.1 %, 94.8 % and
//! 84.3 % with a fixed band of 4 % of the height (with that band the
//! false-forward floor fails); that band taken from the geometry's floor
//! row rather than its slope, and a line too faint for the threshold taken
//! for floor where its peaks follow the floor line
//! (`SteeringParams::faint_floor`), from 3.6 % false turns to 2.1 % (without
//! the faint line, 3.1 %: the false-turn floor fails); and the line taken
//! where it goes on as the runner-up under a brighter red strip, 1.5 %. The
//! misses that remain are listed;
//! most are obstacles that move the line by about the tolerance (a box face
//! a row or two off the floor line), walls as wide as the view within the
//! tilt a pitched floor may have, and, in a bright room, a faint line lost
//! in noise, decals that hide it or red things that outshine it. Seed 1 is
//! the seed the rule was developed on; other seeds score worse (see the
//! accuracy binary with `--seed`), which is why the other floors have
//! margin. On each frame alone only a ceiling on false forwards is
//! asserted (`MAX_ALONE_FALSE_FORWARD`), besides beating the thesis.
//!
//! `cargo test -p laserline-tests --test sim_suite -- --nocapture` prints the
//! table; `cargo run --release -p laserline-tests --bin accuracy --
//! --calibrated` prints it for any seed and size.

use laserline_kernel::Decision;
use laserline_tests::accuracy::{by_light, by_tag, format_table, run_with, Tally};

const SEED: u64 = 1;
const SCENES: u64 = 500;

/// Regression floors for the calibrated product (see the module docs):
/// the three targets, which this seed meets (0.3 %, 0.5 %, 97.1 %:
/// four more direction misses fail), and a floor for stopping (90 %,
/// raised from 85 % when the CI seed reached 124 of 134; at 125 now, five
/// more stop misses fail).
const MAX_FALSE_FORWARD: f64 = 0.01;
const MAX_FALSE_TURN: f64 = 0.03;
const MIN_DIRECTION: f64 = 0.95;
const MIN_STOP: f64 = 0.90;

/// A regression ceiling for the product on each frame alone (no
/// calibration), where one frame cannot tell a wall or a box wider than
/// the view from the floor: false forwards on this seed, 36 of 306 since
/// the floor fit without a prior takes lines through points a sixth, a
/// third and two thirds of the width apart from either end (39 before).
const MAX_ALONE_FALSE_FORWARD: u32 = 36;

fn line(name: &str, t: &Tally) -> String {
    format!(
        "{name}: false forward {}/{} = {:.1}%, false turn {}/{} = {:.1}%, direction {}/{} = {:.1}%, stop {}/{} = {:.1}%",
        t.false_forward,
        t.blocked,
        100.0 * t.false_forward_rate(),
        t.false_turn,
        t.free,
        100.0 * t.false_turn_rate(),
        t.direction_right,
        t.direction_scenes,
        100.0 * t.direction_accuracy(),
        t.stop_right,
        t.stop_scenes,
        100.0 * t.stop_accuracy()
    )
}

#[test]
fn simulated_scenes_accuracy() {
    let outcomes = run_with(SEED, SCENES, 640, 480, true);
    let rows = by_light(&outcomes);
    let table = format_table(&rows);
    eprintln!("{SCENES} scenes, seed {SEED}, 640x480\n{table}");
    eprintln!("by scene feature:\n{}", format_table(&by_tag(&outcomes)));
    let total = rows.last().expect("a total row");
    assert_eq!(total.scenes as u64, SCENES);

    // The suite must be the mix it claims to be, or the rates mean little.
    for r in &rows[..rows.len() - 1] {
        assert!(
            r.scenes >= 100,
            "light bin {}: only {} scenes",
            r.name,
            r.scenes
        );
        assert!(
            r.ours.blocked >= 30 && r.ours.free >= 30,
            "light bin {}: {:?}",
            r.name,
            r.ours
        );
    }
    assert!(total.ours.direction_scenes >= 100, "{:?}", total.ours);

    // Every variant ran on the same scenes.
    let c = &total.ours_calibrated;
    for t in [&total.thesis, &total.ours_yuyv, c] {
        assert_eq!(
            (t.blocked, t.free, t.direction_scenes, t.stop_scenes),
            (
                total.ours.blocked,
                total.ours.free,
                total.ours.direction_scenes,
                total.ours.stop_scenes
            )
        );
    }

    let met = |ok: bool| if ok { "met" } else { "NOT met" };
    eprintln!(
        "issue 3 targets, calibrated: false forward <= 1%: {}; false turn <= 3%: {}; direction >= 95%: {}",
        met(c.false_forward_rate() <= 0.01),
        met(c.false_turn_rate() <= 0.03),
        met(c.direction_accuracy() >= 0.95)
    );
    eprintln!("{}", line("ours calibrated", c));
    eprintln!("{}", line("ours, each frame alone", &total.ours));
    eprintln!(
        "{}",
        line("ours on YUYV, each frame alone", &total.ours_yuyv)
    );
    eprintln!("{}", line("thesis", &total.thesis));

    let mut failures = Vec::new();
    if c.false_forward_rate() > MAX_FALSE_FORWARD {
        failures.push(format!(
            "calibrated false forward above {:.0}%",
            100.0 * MAX_FALSE_FORWARD
        ));
    }
    if c.false_turn_rate() > MAX_FALSE_TURN {
        failures.push(format!(
            "calibrated false turn above {:.0}%",
            100.0 * MAX_FALSE_TURN
        ));
    }
    if c.direction_accuracy() < MIN_DIRECTION {
        failures.push(format!(
            "calibrated direction below {:.0}%",
            100.0 * MIN_DIRECTION
        ));
    }
    if c.stop_accuracy() < MIN_STOP {
        failures.push(format!(
            "calibrated stop (where neither side is clearly freer) below {:.0}%",
            100.0 * MIN_STOP
        ));
    }
    if total.ours.false_forward > MAX_ALONE_FALSE_FORWARD {
        failures.push(format!(
            "each frame alone: {} false forwards, more than {MAX_ALONE_FALSE_FORWARD}",
            total.ours.false_forward
        ));
    }
    // Better than the thesis on every count, calibrated or not.
    let th = &total.thesis;
    for (name, t) in [("calibrated", c), ("each frame alone", &total.ours)] {
        if t.false_forward >= th.false_forward
            || t.false_turn >= th.false_turn
            || t.direction_right <= th.direction_right
        {
            failures.push(format!(
                "ours {name} does not beat the thesis on every count"
            ));
        }
    }
    // The same frames as YUYV are judged as well as RGB (two scenes of slack:
    // chroma is shared by pixel pairs).
    let y = &total.ours_yuyv;
    if y.false_forward > total.ours.false_forward + 2 {
        failures.push(format!(
            "YUYV false forward {} vs RGB {}",
            y.false_forward, total.ours.false_forward
        ));
    }
    let wrong: Vec<String> = outcomes
        .iter()
        .filter_map(|o| {
            let d = o.ours_calibrated?;
            let bad = (o.blocked && d == Decision::Forward)
                || (!o.blocked && d != Decision::Forward)
                || (o.blocked && o.clearly_freer && d != o.expected)
                || (o.blocked && !o.clearly_freer && d != Decision::Stop);
            bad.then(|| {
                format!(
                    "  scene {} ({}): expected {}, calibrated {} — {}",
                    o.index,
                    o.light,
                    o.expected.as_str(),
                    d.as_str(),
                    o.label
                )
            })
        })
        .collect();
    eprintln!(
        "calibrated misses ({}; see one with `cargo run --release -p laserline-tests --bin scene -- --index N --out N.png`):\n{}",
        wrong.len(),
        wrong.join("\n")
    );
    assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
}
