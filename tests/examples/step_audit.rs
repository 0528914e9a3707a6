//! Audit (debugging aid) for the farther-floor rule
//! ([`SteeringParams::far_floor_step`](laserline_kernel::decide::SteeringParams)):
//! every forward verdict of the calibrated product beside a *seen* farther
//! stretch of line (a hole gap with a line in nine of ten columns), with
//! how far that line is from the calibrated floor (in tilt bands) and from
//! the fitted floor (rows): where the fitted floor could be a wide face and
//! the farther line the floor. `cargo run --release -p laserline-tests
//! --example step_audit -- SEED...` (600 scenes a seed).
use laserline_kernel::decide::{Decision, GapKind};
use laserline_tests::pipeline::{calibrated_runs, seed_args, tilt_band};

fn main() {
    for run in calibrated_runs(seed_args(), 600) {
        let (Some(p), Some(v)) = (&run.product, &run.verdict) else {
            continue;
        };
        let Some(floor) = v.floor.filter(|_| v.decision == Decision::Forward) else {
            continue;
        };
        // The widest such stretch: (width, from the calibration in bands,
        // from the fit in rows, band).
        let mut best: Option<(u16, f32, f32, f32)> = None;
        for g in v.gaps.iter().filter(|g| g.kind == GapKind::Hole) {
            let w = g.right - g.left;
            let (Some(row), true) = (g.row, g.seen as u32 * 10 >= w as u32 * 9) else {
                continue;
            };
            let mid = (g.left + g.right) / 2;
            let Some((prior, band)) = p
                .prior_row(mid)
                .and_then(|r| Some((r, tilt_band(&run.scene, r)?)))
            else {
                continue;
            };
            if best.is_none_or(|b| w > b.0) {
                let from_fit = row - floor.row(mid as f32);
                best = Some((w, (row - prior) / band.middle, from_fit, band.middle));
            }
        }
        if let Some((w, from_prior, from_fit, band)) = best {
            let t = &run.shot.truth;
            println!(
                "{}/{} expected {:?} width {w} from the calibration {from_prior:.2} bands, \
                 from the fit {from_fit:.1} rows (band {band:.1}) {}",
                run.seed, run.index, t.expected, t.label
            );
        }
    }
}
