//! The simulator suite of issue 3: 500 seeded random scenes (light from a
//! dark pipe to a bright room; wooden, dark, white, red, grey and blue
//! boxes, holes, drops, near walls, tilted floors, pipes, red distractors,
//! decals), each rendered at 640×480 and judged by ours and by the thesis.
//!
//! Done when, for ours: false forward ≤ 1 % of blocked scenes, false turn
//! ≤ 3 % of clear scenes, direction right in ≥ 95 % of blocked scenes with a
//! clearly freer side. The thesis baseline is computed on the same scenes and
//! printed, and nothing is asserted about its accuracy.
//!
//! `cargo test -p laserline-tests --test sim_suite -- --nocapture` prints the
//! table; `cargo run --release -p laserline-tests --bin accuracy` prints the
//! same table for any seed and size.

use laserline_tests::accuracy::{by_light, by_tag, format_table, run};

const SEED: u64 = 1;
const SCENES: u64 = 500;

#[test]
fn simulated_scenes_meet_the_accuracy_targets() {
    let outcomes = run(SEED, SCENES, 640, 480);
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

    // The baseline ran on the same scenes.
    let th = &total.thesis;
    assert_eq!(
        (th.blocked, th.free, th.direction_scenes),
        (
            total.ours.blocked,
            total.ours.free,
            total.ours.direction_scenes
        )
    );

    let o = &total.ours;
    let mut failures = Vec::new();
    if o.false_forward_rate() > 0.01 {
        failures.push(format!(
            "false forward {}/{} = {:.1}% of blocked scenes (limit 1%)",
            o.false_forward,
            o.blocked,
            100.0 * o.false_forward_rate()
        ));
    }
    if o.false_turn_rate() > 0.03 {
        failures.push(format!(
            "false turn {}/{} = {:.1}% of clear scenes (limit 3%)",
            o.false_turn,
            o.free,
            100.0 * o.false_turn_rate()
        ));
    }
    if o.direction_accuracy() < 0.95 {
        failures.push(format!(
            "direction right {}/{} = {:.1}% of blocked scenes with a clearly freer side (need 95%)",
            o.direction_right,
            o.direction_scenes,
            100.0 * o.direction_accuracy()
        ));
    }
    // The same frames as YUYV must be as safe.
    let y = &total.ours_yuyv;
    if y.false_forward_rate() > 0.01 {
        failures.push(format!(
            "YUYV: false forward {}/{} = {:.1}% of blocked scenes (limit 1%)",
            y.false_forward,
            y.blocked,
            100.0 * y.false_forward_rate()
        ));
    }
    let wrong: Vec<String> = outcomes
        .iter()
        .filter(|o| {
            (o.blocked && o.ours == laserline_kernel::Decision::Forward)
                || (!o.blocked && o.ours != laserline_kernel::Decision::Forward)
                || (o.blocked && o.clearly_freer && o.ours != o.expected)
        })
        .take(40)
        .map(|o| {
            format!(
                "  scene {} ({}): expected {}, ours {} — {}",
                o.index,
                o.light,
                o.expected.as_str(),
                o.ours.as_str(),
                o.label
            )
        })
        .collect();
    assert!(
        failures.is_empty(),
        "ours misses the targets:\n{}\n{table}\nfirst wrong scenes (see them with \
         `cargo run --release -p laserline-tests --bin scene -- --index N --out N.png`):\n{}",
        failures.join("\n"),
        wrong.join("\n")
    );
}
