//! Obstacles that the floor fit takes for floor: a box face within the
//! floor tolerance shows as a step ([`raised_steps`]); a surface square to
//! the laser returns several times the floor's light ([`bright_faces`]).

use super::Class;
use crate::line::{LinePoint, LineProfile};
use crate::pixel::Channel;

/// How many σ of the floor columns' scatter a step must reach
/// ([`SteeringParams::min_step`](super::SteeringParams::min_step)).
const STEP_SIGMAS: f32 = 3.0;

/// Marks as nearer the floor columns of every stretch at least `min_len`
/// wide whose line lies nearer than the floor line by at least `step` rows
/// (and [`STEP_SIGMAS`] times the floor columns' scatter), with a step at
/// both ends: the floor columns beyond each end (up to eight) lie within
/// half of it, or a gap or the frame's edge is there (not both). Returns
/// how many columns it marked. See [`SteeringParams::min_step`](super::SteeringParams::min_step).
pub(super) fn raised_steps(
    class: &mut [Class],
    rows: &[f32],
    floor: &[f32],
    step: f32,
    min_len: u16,
    nearer_is_up: bool,
) -> usize {
    let w = class.len();
    // The nearer-displacement of floor column `x` from the floor line.
    let near = |class: &[Class], x: usize| -> Option<f32> {
        if class[x] != Class::Floor {
            return None;
        }
        let d = rows[x] - floor[x];
        Some(if nearer_is_up { -d } else { d })
    };
    // Median nearer-displacement of the floor columns from `from` walking
    // by `dir`, up to 8 and up to the next non-floor column; None when
    // there are none (a gap or the frame's end).
    let outside = |class: &[Class], from: isize, dir: isize| -> Option<f32> {
        let mut v = [0f32; 8];
        let mut n = 0;
        let mut x = from;
        while x >= 0 && (x as usize) < w && n < v.len() {
            let Some(d) = near(class, x as usize) else {
                break;
            };
            v[n] = d;
            n += 1;
            x += dir;
        }
        if n == 0 {
            return None;
        }
        let v = &mut v[..n];
        v.sort_unstable_by(|a, b| a.total_cmp(b));
        Some(v[n / 2])
    };
    // The floor columns' scatter about the floor line (σ from the median
    // absolute residual, in 1/20-row bins): a step must stand out of it.
    let mut bins = [0u16; 128];
    let mut n_floor = 0u32;
    for x in 0..w {
        if let Some(d) = near(class, x) {
            let b = ((libm::fabsf(d) * 20.0) as usize).min(127);
            bins[b] = bins[b].saturating_add(1);
            n_floor += 1;
        }
    }
    let mut acc = 0u32;
    let mut med = 127usize;
    for (i, &c) in bins.iter().enumerate() {
        acc += c as u32;
        if 2 * acc >= n_floor {
            med = i;
            break;
        }
    }
    let sigma = 1.4826 * (med as f32 + 0.5) / 20.0;
    let step = step.max(STEP_SIGMAS * sigma);
    // Stretches are marked after the scan, so that the floor beyond one's
    // end is read before it is marked; a scan that fills the list marks it
    // and goes on (the marked stretches then end the walks beside them as
    // a gap does), so that no stretch is left out.
    let mut moved = 0;
    let mut x = 0;
    while x < w {
        let mut found: heapless::Vec<(usize, usize), 32> = heapless::Vec::new();
        while x < w && !found.is_full() {
            if !near(class, x).is_some_and(|d| d >= step) {
                x += 1;
                continue;
            }
            let s = x;
            while x < w && near(class, x).is_some_and(|d| d >= step) {
                x += 1;
            }
            if (x - s) < min_len as usize {
                continue;
            }
            let before = outside(class, s as isize - 1, -1);
            let after = outside(class, x as isize, 1);
            let low = |o: Option<f32>| o.is_none_or(|d| d < step / 2.0);
            if low(before) && low(after) && (before.is_some() || after.is_some()) {
                let _ = found.push((s, x)); // never full: checked above
            }
        }
        for &(s, e) in &found {
            class[s..e].fill(Class::Near);
            moved += e - s;
        }
    }
    moved
}

/// What [`bright_faces`] reads.
pub(super) struct Faces<'a, const W: usize> {
    pub(super) profile: &'a LineProfile<W>,
    pub(super) prior: &'a [f32],
    pub(super) prior_peak: &'a [u8],
    pub(super) floor: &'a [f32],
    pub(super) tol: f32,
    pub(super) ratio: f32,
    pub(super) min_len: u16,
    pub(super) nearer_is_up: bool,
    /// Scores from this up are a clipped line ([`clip_score`]).
    pub(super) clip: u8,
    /// Whether the exposure is locked at the calibration's, so that a
    /// clipped line in the frame is a lower bound of its brightness
    /// ([`SteeringParams::locked_exposure`](super::SteeringParams::locked_exposure)).
    pub(super) locked: bool,
}

/// Red at which a sensor is taken as clipped: within 6 % of full scale.
const CLIP_RED: u8 = 240;

/// The score from which a line in `channel` counts as clipped: its peak
/// then says how much the sensor lost, not how bright the line is.
/// [`SteeringParams::face_brightness`](super::SteeringParams::face_brightness)
/// compares no clipped calibration line, and a clipped line in the frame
/// only as a lower bound, with the exposure locked
/// ([`SteeringParams::locked_exposure`](super::SteeringParams::locked_exposure)).
/// For redness that is the knee's score at red 240 ([`crate::pixel`]),
/// 96; for the other channels 240.
pub fn clip_score(channel: Channel) -> u8 {
    match channel {
        Channel::Redness => CLIP_RED
            .saturating_sub(crate::pixel::CLIP_KNEE)
            .saturating_mul(2),
        _ => CLIP_RED,
    }
}

/// Marks as nearer (or farther) every stretch of floor columns at least
/// `min_len` wide whose line is displaced from the calibrated floor by more
/// than the tolerance and is at least `ratio` times as bright as the
/// calibration's (medians over the stretch): a surface square to the laser,
/// which the fit took for a tilted floor. See
/// [`SteeringParams::face_brightness`](super::SteeringParams::face_brightness). Returns how many columns it marked.
pub(super) fn bright_faces<const W: usize>(class: &mut [Class], f: Faces<'_, W>) -> usize {
    let w = class.len();
    // Column `x`'s segment on the floor line: its peak over the
    // calibration's, and its displacement from the calibrated floor.
    let seen = |x: usize| -> Option<(f32, f32)> {
        let cal = f.prior_peak[x];
        if cal == 0 {
            return None;
        }
        let fr = f.floor[x];
        let on = |p: &LinePoint| libm::fabsf(p.row - fr) <= f.tol;
        let x16 = x as u16;
        let seg = f
            .profile
            .at(x16)
            .filter(on)
            .or_else(|| f.profile.second(x16).filter(on))?;
        // A clipped calibration says nothing of the floor's brightness; a
        // clipped line in the frame is at least as bright as its peak when
        // the exposure is the calibration's.
        if cal >= f.clip || (!f.locked && seg.peak >= f.clip) {
            return None;
        }
        Some((seg.peak as f32 / cal as f32, seg.row - f.prior[x]))
    };
    let mut marked = 0;
    let mut x = 0;
    while x < w {
        if class[x] != Class::Floor {
            x += 1;
            continue;
        }
        let s = x;
        while x < w && class[x] == Class::Floor {
            x += 1;
        }
        if x - s < f.min_len as usize {
            continue;
        }
        // The median ratio reaches `ratio` when at most half of them
        // (rounded down) fall short of it: counted, not sorted.
        let (mut n, mut short) = (0, 0);
        for c in s..x {
            if let Some((r, _)) = seen(c) {
                n += 1;
                short += (r < f.ratio) as usize;
            }
        }
        if 2 * n < x - s || short > n / 2 {
            continue;
        }
        // Likewise the median displacement beyond the tolerance, one way
        // or the other: at most half of them not beyond it.
        let (mut n, mut not_up, mut not_down) = (0, 0, 0);
        for c in s..x {
            if let Some((_, d)) = seen(c).filter(|(_, d)| d.is_finite()) {
                n += 1;
                not_up += (d >= -f.tol) as usize;
                not_down += (d <= f.tol) as usize;
            }
        }
        let up = if n > 0 && not_up <= n / 2 {
            true
        } else if n > 0 && not_down <= n / 2 {
            false
        } else {
            continue;
        };
        let kind = if up == f.nearer_is_up {
            Class::Near
        } else {
            Class::Far
        };
        class[s..x].fill(kind);
        marked += x - s;
    }
    marked
}
