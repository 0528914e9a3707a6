//! The line is thin: its score against the rows above and below it.
//!
//! A global threshold cannot tell the laser from a surface that scores as
//! high: a red box, a red rug, a lit beige floor under the red channel. What
//! sets the laser apart is its shape across the rows: it is a few rows
//! thick, while a surface covers many rows. The ridge score of a pixel is
//! its score minus the higher of the scores `d` rows above and `d` rows
//! below it, saturating at zero:
//!
//! ```text
//! ridge(y) = s(y) − max(s(y − d), s(y + d))
//! ```
//!
//! On a line thinner than `2d` rows both neighbours are background, and the
//! line keeps its full height; on a surface at least one neighbour is the
//! surface itself, and the score drops to about zero; at a surface's edge
//! (a step) the neighbour on the surface side cancels it. A line across a
//! red surface keeps what the laser adds to the surface. Rows near the ends
//! of the stripe use the neighbour that exists.
//!
//! Streaming costs latency, not passes: row `y` is known once row `y + d`
//! has arrived, so the detector keeps the last `2d + 1` rows of scores in a
//! ring (its `RING` parameter, [`RING`] rows by default) and emits each row
//! `d` rows late, the last `d` at the end of the frame.

/// Largest ridge distance accepted ([`crate::Config::ridge`]).
pub const MAX_DISTANCE: u8 = 15;

/// Rows in the detector's ring by default: `2 · MAX_DISTANCE + 1`, enough
/// for every ridge distance.
pub const RING: usize = ring_rows(MAX_DISTANCE);

/// Rows of scores a ridge distance `d` keeps: `2d + 1` (the row `d` above,
/// the centre, the row just arrived `d` below, and those between).
pub const fn ring_rows(d: u8) -> usize {
    2 * d as usize + 1
}

/// `out = centre − max(above, below)` per pixel, saturating; a missing
/// neighbour is left out (both missing: `out = centre`).
pub fn ridge_row(centre: &[u8], above: Option<&[u8]>, below: Option<&[u8]>, out: &mut [u8]) {
    match (above, below) {
        (Some(a), Some(b)) => {
            for (((o, &c), &a), &b) in out.iter_mut().zip(centre).zip(a).zip(b) {
                *o = c.saturating_sub(a.max(b));
            }
        }
        (Some(n), None) | (None, Some(n)) => {
            for ((o, &c), &n) in out.iter_mut().zip(centre).zip(n) {
                *o = c.saturating_sub(n);
            }
        }
        (None, None) => {
            for (o, &c) in out.iter_mut().zip(centre) {
                *o = c;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_keeps_its_height_a_surface_and_a_step_vanish() {
        // Column 0: a line of 90 on a floor of 20. Column 1: a surface of 90.
        // Column 2: a step from 20 up to 90 (the centre on the surface).
        let above = [20u8, 90, 20];
        let centre = [90u8, 90, 90];
        let below = [20u8, 90, 90];
        let mut out = [0u8; 3];
        ridge_row(&centre, Some(&above), Some(&below), &mut out);
        assert_eq!(out, [70, 0, 0]);
        ridge_row(&centre, None, Some(&below), &mut out);
        assert_eq!(out, [70, 0, 0]);
        ridge_row(&centre, Some(&above), None, &mut out);
        assert_eq!(out, [70, 0, 70]);
        ridge_row(&centre, None, None, &mut out);
        assert_eq!(out, centre);
    }
}
