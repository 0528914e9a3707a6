//! Every free scene the calibrated product does not drive through, with
//! the gaps that block its corridor (debugging aid): `cargo run --release
//! -p laserline-tests --example ft_audit -- SEED...` (600 scenes a seed).
//! Each line: scene, label, lux, decision, reason, line coverage, and each
//! corridor gap as `left..right:kind:columns seen:white N` (N: columns
//! whose pixel at the truth's row is clipped white, the laser on white
//! paper).
use laserline_kernel::decide::Decision;
use laserline_tests::pipeline::{calibrated_runs, seed_args};

fn main() {
    for run in calibrated_runs(seed_args(), 600) {
        let (t, seed, i) = (&run.shot.truth, run.seed, run.index);
        if t.expected != Decision::Forward {
            continue;
        }
        let Some(v) = &run.verdict else {
            println!("{seed}/{i} {}: no calibration (stop)", t.label);
            continue;
        };
        if v.decision == Decision::Forward {
            continue;
        }
        let (c0, c1) = (t.corridor[0], t.corridor[1]);
        let f = &run.shot.frame;
        let gaps: Vec<String> = v
            .gaps
            .iter()
            .filter(|g| g.right > c0 && g.left < c1)
            .map(|g| {
                // Columns whose pixel at the truth's row is clipped white
                // (the laser on white paper, bloomed).
                let white = (g.left..g.right)
                    .filter(|&x| {
                        let Some(r) = t.columns[x as usize].row else {
                            return false;
                        };
                        let o = r.round() as usize * f.stride() + x as usize * 3;
                        f.data
                            .get(o..o + 3)
                            .is_some_and(|p| p.iter().all(|&c| c >= 230))
                    })
                    .count();
                format!(
                    "{}..{}:{:?}:{}:white {white}",
                    g.left, g.right, g.kind, g.seen
                )
            })
            .collect();
        println!(
            "{seed}/{i} {} lux {:.0} {:?} {:?} coverage {:.2} | {}",
            t.label,
            t.lux,
            v.decision,
            v.reason,
            v.line_coverage,
            gaps.join(" ")
        );
    }
}
