//! The calibrated floor: cleaning a clear-floor frame's line into a prior
//! ([`reject_off_floor`], [`floor_scatter`]) and how far a frame's floor
//! may move from it ([`PriorBand`]).

use super::fit::fit_quadratic;
use super::FloorLine;
use crate::config::Span;
use crate::range::FloorGeometry;

/// Largest radius (columns) of the prior's smoothing.
pub(super) const PRIOR_RADIUS_MAX: usize = 31;

/// Drops the calibration points that are not on the floor line: something
/// else red in view (a red decal, clothing, a lamp) that was the strongest
/// in its column. The floor line is smooth across the image (straight for
/// an ideal camera, a gentle curve through lens distortion or along a
/// pipe), so a quadratic is fitted robustly: from the median row, refitted
/// eight times on the points within three robust spreads of the last fit
/// (1.4826 times the median absolute residual), never less than 1 % of
/// `height` rows or 2 rows; the points farther than that from the final
/// fit become NaN. `rows` holds one row per column (NaN: none), `scratch`
/// at least as many entries. When fewer than three points are left for a
/// fit, the last fit stands.
///
/// Returns the points' robust spread about the final fit (1.4826 times
/// their median absolute residual, rows, before any is dropped), `None`
/// when there were no points: a floor line's points lie within a row or so
/// of it; points that are no line at all (red things at many rows, the
/// laser hidden) spread by tens of rows, and widen what is kept until
/// nothing is dropped. [`Steering::calibrate`](super::Steering::calibrate) refuses a spread above
/// [`MAX_OFF_LINE`].
pub fn reject_off_floor(rows: &mut [f32], scratch: &mut [f32], height: u16) -> Option<f32> {
    let w = rows.len().min(scratch.len()).min(u16::MAX as usize);
    let (rows, scratch) = (&mut rows[..w], &mut scratch[..w]);
    let floor_tol = (0.01 * height as f32).max(2.0);
    let med = median_of_finite(rows, scratch, None)?;
    let mut line = FloorLine::straight(med, 0.0);
    let mut refits = 0;
    let (tol, spread) = loop {
        let l = line;
        let spread = 1.4826 * median_of_finite(rows, scratch, Some(l))?;
        let tol = (3.0 * spread).max(floor_tol);
        if refits == 8 {
            break (tol, spread);
        }
        refits += 1;
        let kept = |x: u16| {
            Some(rows[x as usize])
                .filter(|&r| r.is_finite() && libm::fabsf(r - l.row(x as f32)) <= tol)
        };
        match fit_quadratic(w as u16, kept) {
            Some(next) => line = next,
            None => break (tol, spread),
        }
    };
    for (x, r) in rows.iter_mut().enumerate() {
        if r.is_finite() && libm::fabsf(*r - line.row(x as f32)) > tol {
            *r = f32::NAN;
        }
    }
    Some(spread)
}

/// A calibration whose line points spread more than this fraction of the
/// height about the robust floor line [`reject_off_floor`] fits is
/// refused: they are red things at several rows, not a laser line. A bright
/// room's red decals pass [`MAX_SCATTER`] when the line is lost, because
/// each decal's points agree with their neighbours. On the simulator's
/// clear-floor calibrations (seeds 2 and 6, 2400 of them, pipes too) a line
/// spreads by at most 1.5 % of the height (7 rows at 480); the two whose
/// points were decals, by 13 % and 39 %.
pub const MAX_OFF_LINE: f32 = 0.04;

/// How far the finite `rows` (one per column, NaN: none) scatter about
/// their own local course, in rows: 1.4826 × the median distance of each
/// point from the median of the points within `w/64` columns of it (at
/// most 31), the σ of a normal scatter. A floor line is smooth however it
/// curves (a pipe), so its points sit within a row or so of that course;
/// points strewn over the stripe (no line seen: a room too bright for the
/// laser, the laser off) scatter by tens of rows. `None` with fewer than
/// three points; `scratch` needs as many entries as `rows`.
pub fn floor_scatter(rows: &[f32], scratch: &mut [f32]) -> Option<f32> {
    let w = rows.len().min(scratch.len());
    let rows = &rows[..w];
    let r = (w / 64).clamp(1, PRIOR_RADIUS_MAX);
    let mut win = [0.0f32; 2 * PRIOR_RADIUS_MAX + 1];
    let mut n = 0;
    for (x, &v) in rows.iter().enumerate() {
        if !v.is_finite() {
            continue;
        }
        let (lo, hi) = (x.saturating_sub(r), (x + r).min(w - 1));
        let mut k = 0;
        for &u in rows[lo..=hi].iter().filter(|u| u.is_finite()) {
            win[k] = u;
            k += 1;
        }
        let near = &mut win[..k];
        near.sort_unstable_by(|a, b| a.total_cmp(b));
        scratch[n] = libm::fabsf(v - near[k / 2]);
        n += 1;
    }
    if n < 3 {
        return None;
    }
    let d = &mut scratch[..n];
    d.sort_unstable_by(|a, b| a.total_cmp(b));
    Some(1.4826 * d[n / 2])
}

/// A calibration whose line points scatter more than this fraction of the
/// height about their own course ([`floor_scatter`]) is refused: no laser
/// line was seen clearly enough to be the floor's. On the simulator's
/// clear-floor calibrations (seeds 1–4, 2400 frames, dark pipes to bright
/// rooms) a seen line scatters by at most 0.52 rows at 480, and the frames
/// where the bright room hid the line by 5 to 95: this is 2.4 rows.
pub const MAX_SCATTER: f32 = 0.005;

/// The median of the finite rows (`from` `None`), or of their distances
/// from the line `from`, sorted in `scratch`; `None` when there are none.
fn median_of_finite(rows: &[f32], scratch: &mut [f32], from: Option<FloorLine>) -> Option<f32> {
    let mut n = 0;
    for (x, &r) in rows.iter().enumerate() {
        if r.is_finite() {
            scratch[n] = from.map_or(r, |l| libm::fabsf(r - l.row(x as f32)));
            n += 1;
        }
    }
    let v = &mut scratch[..n];
    v.sort_unstable_by(|a, b| a.total_cmp(b));
    (n > 0).then(|| v[n / 2])
}

/// `out[x]` = median of `src[x − r ..= x + r]` (clipped at the ends).
pub(super) fn running_median(src: &[f32], out: &mut [f32], r: usize) {
    let mut win = [0.0f32; 2 * PRIOR_RADIUS_MAX + 1];
    for (x, o) in out.iter_mut().enumerate() {
        let (lo, hi) = (x.saturating_sub(r), (x + r).min(src.len() - 1));
        let n = hi - lo + 1;
        let w = &mut win[..n];
        w.copy_from_slice(&src[lo..=hi]);
        w.sort_unstable_by(|a, b| a.total_cmp(b));
        *o = if n % 2 == 1 {
            w[n / 2]
        } else {
            0.5 * (w[n / 2 - 1] + w[n / 2])
        };
    }
}

/// `out[x]` = mean of `src[x − r ..= x + r]` (clipped at the ends).
pub(super) fn running_mean(src: &[f32], out: &mut [f32], r: usize) {
    for (x, o) in out.iter_mut().enumerate() {
        let (lo, hi) = (x.saturating_sub(r), (x + r).min(src.len() - 1));
        *o = src[lo..=hi].iter().sum::<f32>() / (hi - lo + 1) as f32;
    }
}

/// Fills the NaN entries of `rows` linearly between known neighbours, and
/// with the nearest known value beyond the first and last. At least one
/// entry must be known.
pub(super) fn fill_gaps(rows: &mut [f32]) {
    let Some(first) = rows.iter().position(|r| !r.is_nan()) else {
        return;
    };
    let v = rows[first];
    rows[..first].fill(v);
    let mut last = first;
    for x in first + 1..rows.len() {
        if rows[x].is_nan() {
            continue;
        }
        let (a, b) = (rows[last], rows[x]);
        let n = (x - last) as f32;
        for (k, r) in rows[last + 1..x].iter_mut().enumerate() {
            *r = a + (b - a) * (k + 1) as f32 / n;
        }
        last = x;
    }
    let v = rows[last];
    rows[last + 1..].fill(v);
}

/// How far (rows) a frame's floor may be from the calibrated one: the
/// robot's pitch and roll on uneven ground (see [`Steering::set_prior`](super::Steering::set_prior)).
///
/// The two differ because the geometry does. A pitch moves the whole line
/// along the laser sheet, nearer or farther: exactly what a wall across the
/// view does, so the middle's band is also the nearest a wall can stand
/// and still be taken for floor, and should be no wider than the robot
/// really pitches. A roll turns the line about the middle, which no
/// frontal surface does. Both scale with how far the line moves per radian
/// of tilt, which depends on the build (camera and laser heights, where the
/// laser meets the floor): [`PriorBand::for_geometry`] turns tilt limits
/// in radians into rows for one build ([`PriorBand::from_tilt`] does it
/// from a measured rows-per-radian, to first order).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PriorBand {
    /// Largest shift of the line's middle column (pitch), rows.
    pub middle: f32,
    /// Largest shift of either end relative to the middle (roll), rows.
    pub ends: f32,
}

impl PriorBand {
    /// The same band in the middle and at the ends.
    pub const fn uniform(rows: f32) -> PriorBand {
        PriorBand {
            middle: rows,
            ends: rows,
        }
    }

    /// The band for tilts up to `pitch` and `roll` (radians) of a build
    /// whose floor line moves `rows_per_radian` rows when the robot pitches
    /// by one radian ([`FloorGeometry::pitch_rows_per_radian`]),
    /// at least `min_rows` either way (the calibration's own error).
    ///
    /// A roll by `r` lowers the floor on one side and raises it on the
    /// other: at an image column `u = tan(angle from the optical axis)` the
    /// laser meets the floor as if the robot had pitched by `u · r`, so the
    /// ends (`end_tan`: `u` of the first and last column, half the width
    /// over the focal length) move `end_tan · r · rows_per_radian` from the
    /// middle. Non-finite inputs give a band that [`Steering::set_prior`](super::Steering::set_prior)
    /// refuses.
    pub fn from_tilt(
        rows_per_radian: f32,
        pitch: f32,
        roll: f32,
        end_tan: f32,
        min_rows: f32,
    ) -> PriorBand {
        // `f32::max` would turn a NaN into `min_rows`: keep it a NaN.
        let at_least = |rows: f32| {
            if rows.is_finite() {
                rows.max(min_rows)
            } else {
                f32::NAN
            }
        };
        let k = libm::fabsf(rows_per_radian);
        PriorBand {
            middle: at_least(k * libm::fabsf(pitch)),
            ends: at_least(k * libm::fabsf(roll) * libm::fabsf(end_tan)),
        }
    }

    /// The smallest band, as a fraction of the frame height, that
    /// [`for_geometry`](Self::for_geometry) gives: the calibration's own
    /// error (about the floor tolerance) must fit inside it.
    pub const MIN_FRACTION: f32 = 0.01;

    /// The band for tilts up to `pitch` and `roll` (radians) of the build
    /// `geometry`, for frames `width` × `height`, at least
    /// [`MIN_FRACTION`](Self::MIN_FRACTION) of the height.
    ///
    /// As [`from_tilt`](Self::from_tilt) (the ends at `u` = half the width
    /// over the focal length, square pixels: the end columns pitched by `u
    /// · roll` more than the middle), but on the geometry's own floor row
    /// rather than its slope: the line moves faster one way than the other
    /// (nearer floor, steeper rays), and at the ends the roll adds to a
    /// pitch. So `middle` is the larger move of the floor row at `±pitch`,
    /// `ends` the largest move of an end from the middle at any pitch
    /// within `±pitch`. (A linear band was 1–2 rows short at the ends on
    /// simulated builds at the full roll: scene 1/66 rolled 0.0297 rad,
    /// its left end 14 rows from the middle, the linear band 12.1.) A
    /// geometry whose sheet misses the floor at some tilt gives a band
    /// that [`Steering::set_prior`](super::Steering::set_prior) refuses.
    pub fn for_geometry(
        geometry: &FloorGeometry,
        width: u16,
        height: u16,
        pitch: f32,
        roll: f32,
    ) -> PriorBand {
        let min_rows = Self::MIN_FRACTION * height as f32;
        let (p, u) = (libm::fabsf(pitch), width as f32 / 2.0 / geometry.focal_px);
        let r = libm::fabsf(roll) * u;
        let row = |d: f32| geometry.pitched_floor_row(d).unwrap_or(f32::NAN);
        let r0 = row(0.0);
        // A NaN anywhere makes the band NaN (`f32::max` would drop it).
        let most = |a: f32, b: f32| {
            if a.is_nan() || b.is_nan() {
                f32::NAN
            } else {
                a.max(b)
            }
        };
        let middle = most(libm::fabsf(row(p) - r0), libm::fabsf(row(-p) - r0));
        let mut ends = 0.0f32;
        // The move of an end is monotonic in the middle's pitch: the
        // extremes and the level floor bound it.
        for m in [-p, 0.0, p] {
            let rm = row(m);
            for e in [m - r, m + r] {
                ends = most(ends, libm::fabsf(row(e) - rm));
            }
        }
        let at_least = |rows: f32| {
            if rows.is_finite() {
                rows.max(min_rows)
            } else {
                f32::NAN
            }
        };
        PriorBand {
            middle: at_least(middle),
            ends: at_least(ends),
        }
    }

    /// Rows a stripe keeps above and below every row a calibrated floor
    /// may take ([`floor_rows`](Self::floor_rows)), as a fraction of the
    /// height: the line's own thickness and the rows the ridge score
    /// compares it with.
    pub const MARGIN_FRACTION: f32 = 0.02;

    /// The rows every floor line this band allows around the calibrated
    /// floor `prior` (row per column, `None` where unknown) can take, with
    /// `margin` rows either side, clipped to `height`: the stripe must hold
    /// them, or a tilt the band accepts moves the floor's line out of view
    /// and it reads as a hole.
    ///
    /// A frame's floor is the prior moved by a straight correction whose
    /// middle moves at most `middle` and whose ends move at most `ends`
    /// from the middle ([`Steering::set_prior`](super::Steering::set_prior)), so column `x` may move by
    /// `middle + ends · t`, `t` its distance from the middle column over
    /// half the width. `None` when no column is known, the width is zero
    /// or the band or margin is not finite.
    pub fn floor_rows(
        &self,
        width: u16,
        height: u16,
        prior: impl Fn(u16) -> Option<f32>,
        margin: f32,
    ) -> Option<Span> {
        if height == 0 || !(self.middle.is_finite() && self.ends.is_finite() && margin.is_finite())
        {
            return None;
        }
        let mid = (width.checked_sub(1)? as f32) / 2.0;
        let half = mid.max(1.0);
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for x in 0..width {
            let Some(r) = prior(x).filter(|r| r.is_finite()) else {
                continue;
            };
            let d = libm::fabsf(self.middle)
                + libm::fabsf(self.ends) * libm::fabsf(x as f32 - mid) / half;
            lo = lo.min(r - d);
            hi = hi.max(r + d);
        }
        if lo > hi {
            return None;
        }
        let m = libm::fabsf(margin);
        // At most the last row (so that `top + 1` cannot overflow).
        let top = libm::floorf(lo - m).clamp(0.0, (height - 1) as f32) as u16;
        let bottom = libm::ceilf(hi + 1.0 + m).clamp(0.0, height as f32) as u16;
        Some(Span::new(top, bottom.max(top + 1).min(height)))
    }
}

/// Why a calibrated floor was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum PriorError {
    /// The width is zero or larger than the steering's capacity.
    Width,
    /// The band is not a positive number of rows.
    Band,
    /// Too few columns had a floor row (at least 20 % are needed).
    TooFewColumns {
        /// Columns with a row.
        known: u16,
    },
    /// The calibration frame's line points scatter about their own course
    /// by more than [`MAX_SCATTER`] of the height ([`floor_scatter`]).
    Scattered {
        /// Their scatter, rows (rounded up).
        rows: u16,
    },
    /// The calibration frame's line points spread about the best smooth
    /// floor line through them by more than [`MAX_OFF_LINE`] of the height
    /// ([`reject_off_floor`]): red things at several rows, no laser line.
    OffLine {
        /// Their spread, rows (rounded up).
        rows: u16,
    },
}

impl core::fmt::Display for PriorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PriorError::Width => f.write_str("floor: width is zero or too large"),
            PriorError::Band => {
                f.write_str("floor: band must be a positive number of rows, middle and ends")
            }
            PriorError::TooFewColumns { known } => write!(
                f,
                "floor: only {known} columns have a floor row (20 % of the width needed)"
            ),
            PriorError::Scattered { rows } => write!(
                f,
                "floor: the line's points scatter by {rows} rows about their course: no clear \
                 laser line (a room too bright for the laser, or the laser off?)"
            ),
            PriorError::OffLine { rows } => write!(
                f,
                "floor: the line's points spread by {rows} rows about any smooth floor line: red \
                 things at several rows, no clear laser line (a room too bright for the laser?)"
            ),
        }
    }
}

impl core::error::Error for PriorError {}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;

    #[test]
    fn reject_off_floor_drops_red_things_and_keeps_a_curved_floor() {
        let mut scratch = [0.0f32; 640];
        // A tilted floor line with a 60-column cluster high in the frame,
        // and one column without a point.
        let mut rows: std::vec::Vec<f32> = (0..640).map(|x| 255.0 + x as f32 * 0.04).collect();
        rows[500..560].fill(20.0);
        rows[10] = f32::NAN;
        let before = rows.clone();
        reject_off_floor(&mut rows, &mut scratch, 480);
        assert!(rows[500..560].iter().all(|r| r.is_nan()));
        assert!(rows[10].is_nan());
        assert_eq!(rows.iter().filter(|r| r.is_finite()).count(), 640 - 61);
        assert_eq!(rows[300], before[300]);
        // Decals: a third of the columns, in four clusters at other rows
        // (as a bright room's red paper makes them), on a floor 24 rows
        // lower in the middle than at the ends (a pipe).
        let floor = |x: usize| {
            let u = x as f32 / 319.5 - 1.0;
            402.0 - 24.0 * u * u
        };
        let mut rows: std::vec::Vec<f32> = (0..640).map(floor).collect();
        for (span, row) in [
            (48..90, 300.0),
            (200..250, 184.0),
            (336..410, 250.0),
            (496..530, 401.0 + 40.0),
        ] {
            rows[span].fill(row);
        }
        reject_off_floor(&mut rows, &mut scratch, 480);
        for (x, r) in rows.iter().enumerate() {
            let decal = [48..90, 200..250, 336..410, 496..530]
                .iter()
                .any(|s| s.contains(&x));
            assert_eq!(r.is_nan(), decal, "column {x}: {r}");
        }
        // Too few points to fit: nothing dropped, nothing panics.
        let mut two = [100.0, f32::NAN, 300.0];
        reject_off_floor(&mut two, &mut scratch, 480);
        assert_eq!((two[0], two[2]), (100.0, 300.0));
        let mut none = [f32::NAN; 4];
        reject_off_floor(&mut none, &mut scratch, 480);
        reject_off_floor(&mut [], &mut [], 480);
        // A short scratch only limits the columns looked at.
        let mut rows = [10.0f32; 8];
        reject_off_floor(&mut rows, &mut scratch[..4], 480);
        assert_eq!(rows, [10.0; 8]);
    }

    #[test]
    fn floor_scatter_is_small_on_any_smooth_line_and_large_on_noise() {
        let mut scratch = [0.0f32; 640];
        let arc: std::vec::Vec<f32> = (0..640)
            .map(|x| {
                let u = (x as f32 - 320.0) / 320.0;
                300.0 - 40.0 * u * u + if x % 2 == 0 { 0.3 } else { -0.3 }
            })
            .collect();
        let s = floor_scatter(&arc, &mut scratch).unwrap();
        assert!(s < 0.6, "{s}");
        let mut seed = 3u32;
        let noise: std::vec::Vec<f32> = (0..640)
            .map(|_| {
                seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
                200.0 + ((seed >> 16) % 100) as f32
            })
            .collect();
        let s = floor_scatter(&noise, &mut scratch).unwrap();
        assert!(s > 10.0, "{s}");
        // Missing columns are skipped; too few points: no answer.
        let mut gappy = arc.clone();
        for r in gappy.iter_mut().step_by(3) {
            *r = f32::NAN;
        }
        assert!(floor_scatter(&gappy, &mut scratch).unwrap() < 0.6);
        assert_eq!(floor_scatter(&[1.0, f32::NAN, 2.0], &mut scratch), None);
        assert_eq!(floor_scatter(&[], &mut []), None);
    }

    #[test]
    fn floor_rows_hold_the_band_around_the_prior() {
        let band = PriorBand {
            middle: 10.0,
            ends: 5.0,
        };
        // A flat prior at row 300: the ends may move 15 rows, plus 2.
        let s = band.floor_rows(641, 480, |_| Some(300.0), 2.0).unwrap();
        assert_eq!((s.start, s.end), (283, 318));
        // Exactly: 300.5 ± 15 is 285.5..=315.5, the rows 285..=316.
        let s = band.floor_rows(641, 480, |_| Some(300.5), 0.0).unwrap();
        assert_eq!((s.start, s.end), (285, 317));
        // A pipe's curve, deepest at the ends: the ends bound both sides
        // here; only the known columns count.
        let curve =
            |x: u16| (!x.is_multiple_of(7)).then(|| 300.0 + ((x as f32 - 320.0) / 32.0).powi(2));
        let s = band.floor_rows(641, 480, curve, 0.0).unwrap();
        let ends = [1u16, 639].map(|x| curve(x).unwrap());
        // The top: beside the bottom of the curve (column 319, 300.001
        // moved up by 10 + 5/320), not at it.
        assert_eq!(s.start, 289);
        assert_eq!(s.end, (ends[0].max(ends[1]) + 15.0 + 1.0).ceil() as u16);
        // Clipped to the frame, never empty.
        let s = band.floor_rows(640, 480, |_| Some(478.0), 4.0).unwrap();
        assert_eq!((s.start, s.end), (459, 480));
        let s = band.floor_rows(640, 480, |_| Some(900.0), 0.0).unwrap();
        assert_eq!((s.start, s.end), (479, 480));
        // The tallest frame, the floor below it: its last row, no overflow.
        let s = band.floor_rows(640, u16::MAX, |_| Some(1e9), 0.0).unwrap();
        assert_eq!((s.start, s.end), (u16::MAX - 1, u16::MAX));
        // Nothing known, no width, no height, or a band that is not a number.
        assert_eq!(band.floor_rows(640, 480, |_| None, 0.0), None);
        assert_eq!(band.floor_rows(0, 480, |_| Some(3.0), 0.0), None);
        assert_eq!(band.floor_rows(640, 0, |_| Some(3.0), 0.0), None);
        assert_eq!(
            PriorBand::uniform(f32::NAN).floor_rows(640, 480, |_| Some(3.0), 0.0),
            None
        );
        assert_eq!(
            band.floor_rows(640, 480, |_| Some(3.0), f32::INFINITY),
            None
        );
    }

    proptest::proptest! {
        /// Every floor line the band lets `fit_floor` take (a straight
        /// correction of the prior, its middle within `middle`, its ends
        /// within `ends` of the middle) lies inside `floor_rows`.
        #[test]
        fn floor_rows_hold_every_allowed_floor(
            width in 3u16..1700,
            base in 0.0f32..500.0,
            bow in -0.001f32..0.001,
            middle in 1.0f32..60.0,
            ends in 1.0f32..60.0,
            m in proptest::prop_oneof![proptest::strategy::Just(-1.0f32), proptest::strategy::Just(1.0f32), -1.0f32..1.0],
            e in proptest::prop_oneof![proptest::strategy::Just(-1.0f32), proptest::strategy::Just(1.0f32), -1.0f32..1.0],
        ) {
            let band = PriorBand { middle, ends };
            let c = (width - 1) as f32 / 2.0;
            let prior = |x: u16| base + bow * (x as f32 - c) * (x as f32 - c);
            let s = band.floor_rows(width, 4000, |x| Some(prior(x)), 0.0).unwrap();
            // Middle moved by m·middle, ends by ±e·ends from it.
            let corr = FloorLine::straight(m * middle - e * ends, e * ends / c);
            for x in 0..width {
                let r = prior(x) + corr.row(x as f32);
                // Rows above the frame are clipped to its top.
                let r = r.max(0.0);
                proptest::prop_assert!(
                    r >= s.start as f32 - 1e-2 && r < s.end as f32,
                    "column {x}: row {r} outside {s:?}"
                );
            }
        }

        /// Any rows at all (NaN, infinities, huge values, any height): no
        /// panic, and the only change is points set to NaN; a floor line
        /// with fewer than a third of the columns off it keeps every point
        /// within a row of it.
        #[test]
        fn reject_off_floor_only_drops_points(
            rows in proptest::collection::vec(
                proptest::prop_oneof![
                    proptest::num::f32::ANY,
                    0.0f32..480.0,
                ],
                0..200,
            ),
            height in proptest::prelude::any::<u16>(),
            a in 0.0f32..480.0,
            b in -0.2f32..0.2,
        ) {
            let mut r = rows.clone();
            let mut scratch = std::vec![0.0f32; r.len()];
            reject_off_floor(&mut r, &mut scratch, height);
            for (x, (&before, &after)) in rows.iter().zip(&r).enumerate() {
                proptest::prop_assert!(
                    after.to_bits() == before.to_bits() || after.is_nan(),
                    "column {x}: {before} became {after}"
                );
            }
            // A line through two thirds of the columns, noise elsewhere.
            let n = rows.len();
            let mut line: std::vec::Vec<f32> = (0..n)
                .map(|x| if x % 3 == 2 { rows[x] } else { a + b * x as f32 })
                .collect();
            let mut scratch = std::vec![0.0f32; n];
            reject_off_floor(&mut line, &mut scratch, 480);
            for x in (0..n).filter(|x| x % 3 != 2) {
                proptest::prop_assert!(n < 9 || line[x].is_finite(), "column {x} of the line dropped");
            }
        }
    }
}
