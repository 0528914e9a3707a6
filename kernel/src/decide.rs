//! Steering decisions.
//!
//! [`thesis()`] is the 2022 thesis's rule, kept as the baseline the product is
//! measured against. The product's own rule is [`Steering`] (see its docs).
//! Its parts each have a module: the floor line's fit (`fit`), the
//! calibrated floor and its band (`prior`: [`PriorBand`],
//! [`reject_off_floor`]), and the obstacles the fit takes for floor
//! (`faces`: steps within the tolerance, faces brighter than the floor);
//! this file classifies the columns, finds the gaps and decides.

use crate::config::Config;
use crate::detector::FrameSummary;
use crate::line::LineProfile;

/// Where to go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Decision {
    /// The corridor is clear.
    Forward,
    /// Turn left: the left side has more free floor.
    Left,
    /// Turn right: the right side has more free floor.
    Right,
    /// Do not move: blocked both sides, no line, overflow or fault.
    #[default]
    Stop,
}

impl Decision {
    /// The word used in JSON output.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Decision::Forward => "forward",
            Decision::Left => "left",
            Decision::Right => "right",
            Decision::Stop => "stop",
        }
    }
}

impl core::fmt::Display for Decision {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

mod faces;
mod fit;
mod prior;
mod thesis;

pub use faces::clip_score;
pub use prior::{
    floor_scatter, reject_off_floor, PriorBand, PriorError, MAX_OFF_LINE, MAX_SCATTER,
};
pub use thesis::{thesis, ThesisWidths};

use faces::{bright_faces, raised_steps, Faces};
use fit::{fit_floor, fit_quadratic};
use prior::{fill_gaps, running_mean, running_median, PRIOR_RADIUS_MAX};

/// What a stretch of non-floor columns is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum GapKind {
    /// The line is displaced toward "nearer" than the floor: something
    /// stands in the way.
    Obstacle,
    /// The line is displaced the other way (farther), or gone: a hole, a
    /// drop, or a surface that returns no laser. Never driven into.
    Hole,
}

impl GapKind {
    /// The word used in JSON output.
    pub const fn as_str(&self) -> &'static str {
        match self {
            GapKind::Obstacle => "obstacle",
            GapKind::Hole => "hole",
        }
    }
}

/// A stretch of columns `[left, right)` where the line is not on the floor.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Gap {
    /// First column.
    pub left: u16,
    /// One past the last column.
    pub right: u16,
    /// What it is.
    pub kind: GapKind,
    /// Mean line row over the gap's columns that have a line (full frame);
    /// `None` when the line vanished over the whole gap.
    pub row: Option<f32>,
    /// Columns of the gap that have a line at all.
    pub seen: u16,
}

/// Why the decision is what it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Reason {
    /// The corridor's line is on the floor.
    #[default]
    Clear,
    /// The corridor is blocked and one side has clearly more free floor.
    Blocked,
    /// The corridor is blocked and neither side is clearly freer.
    BothSidesBlocked,
    /// No usable laser line in the stripe.
    NoLine,
    /// A buffer overflowed; the frame cannot be trusted.
    Overflow,
    /// Hysteresis is holding the previous decision.
    Holding,
}

impl Reason {
    /// The word used in JSON output.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Reason::Clear => "clear",
            Reason::Blocked => "blocked",
            Reason::BothSidesBlocked => "both_sides_blocked",
            Reason::NoLine => "no_line",
            Reason::Overflow => "overflow",
            Reason::Holding => "holding",
        }
    }
}

/// Most gaps reported per frame.
pub const MAX_GAPS: usize = 16;

/// The floor line `row = a + b · x + c · x²` (full-frame rows and
/// columns). A flat floor draws a straight line through a pinhole; the
/// quadratic term absorbs lens distortion (a few rows of bow across a wide
/// lens), and is bounded so that it cannot bend around an obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FloorLine {
    /// Row at column 0.
    pub a: f32,
    /// Rows per column (tilt).
    pub b: f32,
    /// Bow (rows per column²).
    pub c: f32,
}

impl FloorLine {
    /// A straight line `row = a + b · x`.
    pub const fn straight(a: f32, b: f32) -> FloorLine {
        FloorLine { a, b, c: 0.0 }
    }

    /// The floor row at column `x`.
    pub fn row(&self, x: f32) -> f32 {
        self.a + (self.b + self.c * x) * x
    }
}

/// The decision with everything that explains it.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Verdict {
    /// Where to go.
    pub decision: Decision,
    /// Why.
    pub reason: Reason,
    /// Whether the corridor holds non-floor columns beyond the tolerance.
    pub corridor_blocked: bool,
    /// Fraction of all columns whose line is on the floor.
    pub line_coverage: f32,
    /// Fraction of the columns left / right of the corridor's centre whose
    /// line is on the floor.
    pub free_left: f32,
    /// See `free_left`.
    pub free_right: f32,
    /// The floor line this frame was judged against, if one was found.
    pub floor: Option<FloorLine>,
    /// Non-floor stretches, left to right (at most [`MAX_GAPS`]; when there
    /// are more, the last one reported reaches to the end of the last).
    pub gaps: heapless::Vec<Gap, MAX_GAPS>,
}

impl Verdict {
    fn stop(reason: Reason) -> Verdict {
        Verdict {
            decision: Decision::Stop,
            reason,
            corridor_blocked: true,
            line_coverage: 0.0,
            free_left: 0.0,
            free_right: 0.0,
            floor: None,
            gaps: heapless::Vec::new(),
        }
    }
}

/// Frames to wait before changing course (in sequences only).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Hysteresis {
    /// Consecutive clear frames needed to return to `Forward`.
    pub to_forward: u8,
    /// Consecutive frames of the other turn needed to swap left ↔ right.
    pub swap_turn: u8,
}

impl Default for Hysteresis {
    fn default() -> Self {
        Hysteresis {
            to_forward: 3,
            swap_turn: 3,
        }
    }
}

/// Tuning of the steering rule. The defaults are derived from the physics
/// of a thin line on a floor, not from particular frames; see
/// [`Steering`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SteeringParams {
    /// A column is floor when its line is within this many rows of the floor
    /// line. `None`: 0.7 % of the frame height, at least 2 rows.
    pub floor_tolerance: Option<f32>,
    /// Non-floor stretches narrower than this fraction of the width are
    /// ignored (a missed pixel, a speck of dust).
    pub min_gap: f32,
    /// The corridor is blocked when its non-floor columns exceed this
    /// fraction of its width.
    pub corridor_tolerance: f32,
    /// A side is "clearly freer" when its free fraction exceeds the other's
    /// by this much.
    pub side_margin: f32,
    /// Fewer usable line columns than this fraction of the width: no line.
    pub min_line: f32,
    /// Largest bow of the floor line (lens distortion), as a fraction of the
    /// frame height, between the centre and the ends of the line.
    pub max_bow: f32,
    /// Whether an obstacle moves the line up the image (smaller row).
    ///
    /// Geometry decides it: with the laser mounted *above* the camera and
    /// pitched down to the floor (as on the real drive in the tests), the
    /// sheet meets a nearer obstacle higher up and the camera sees it higher
    /// in the image; with the laser *below* the camera it is seen lower.
    /// Default `true`.
    pub nearer_is_up: bool,
    /// Hysteresis for sequences; `None` for independent frames.
    pub hysteresis: Option<Hysteresis>,
    /// Whether a gap is floor when the line goes on along the floor line
    /// through it, below what the columns' best segments show: as the
    /// columns' peaks ([`LineProfile::peak`]) where there is no segment (a
    /// line too faint for the threshold, as on a red rug), or as their
    /// runner-up segments (under a brighter red stripe elsewhere in the
    /// column); see [`Steering`], step 4. With a calibrated floor, also
    /// whether such peaks as bright as the calibration's are line points
    /// for the floor fit (step 1). The detector takes the peaks
    /// with the automatic threshold only: with a fixed one only the
    /// runner-ups count. Default `true`.
    pub faint_floor: bool,
    /// A box whose face stands within the floor tolerance of the floor line
    /// (at the line's own distance) moves the line by less than the
    /// tolerance, but as a step: a stretch of at least `min_gap` columns
    /// nearer than the floor line by at least this fraction of the
    /// tolerance, and by three times the floor columns' own scatter about
    /// it, with the floor beyond both ends back within half of that, is an
    /// obstacle. A tilted or bowed floor drifts; it does not step. 0 turns
    /// it off. Default 0.4: over 3600 simulated scenes (seeds 1–6,
    /// calibrated), false forwards 44 → 39, false turns 34 → 35
    /// (a distractor merged with the line over 18 columns).
    pub min_step: f32,
    /// A surface square to the laser (a wall, a box's face, a hole's far
    /// wall) returns several times what the floor does at its grazing
    /// incidence: a stretch of floor columns at least `min_gap` wide whose
    /// line is displaced from the calibrated floor by more than the
    /// tolerance (within the tilt band, so taken for a tilted floor), and
    /// whose peaks are at least this many times the calibration's in the
    /// same columns (medians over the stretch), is an obstacle (nearer) or
    /// a hole (farther). Only with a calibrated floor whose peaks are known
    /// ([`Steering::set_prior_peaks`]); 0 turns it off. A floor tilted
    /// within the robot's limits changes its incidence and distance
    /// little: over 1344 clear simulated scenes (seeds 1–6) its line was at
    /// most 1.6 times the calibration's. A column whose calibration line
    /// clipped (redness from 96, the knee's score at red 240; other
    /// channels from 240) is not compared: that peak says how much the
    /// sensor lost, not how bright the floor's line is. Whether a clipped
    /// line in the frame is compared depends on
    /// [`locked_exposure`](Self::locked_exposure). Default 2.
    pub face_brightness: f32,
    /// Whether the camera's exposure and gain are locked at the
    /// calibration's, as `laserline run` locks them unless
    /// `--auto-exposure`. A line that clips is brighter than its peak says,
    /// so with the exposure locked a clipped peak is a lower bound of its
    /// brightness and [`face_brightness`](Self::face_brightness) compares
    /// it: a wall across the view clips (2.5 to 4.5 times the
    /// calibration's peak where the calibration's did not clip). With
    /// auto exposure a room darker than the calibration's brightens the
    /// floor's own line until it clips, so a clipped line in the frame is
    /// not compared (`false`): calibrated at 400 lux and auto-exposed for
    /// each scene's own light, comparing clipped lines turned 47 of 156
    /// clear simulated scenes into turns, against 6 without. Default
    /// `true`: over seeds 7–22 (9600 simulated scenes, never tuned on),
    /// false forwards 89 → 65 and the same false turns; with the exposure
    /// locked at a calibration at 400, 100 or 20 lux (seed 1, 400 scenes,
    /// `light_change` with `LOCK=1`), the same false turns as without.
    pub locked_exposure: bool,
    /// With a calibrated floor, a forward verdict whose floor may be a face
    /// as wide as most of the view is checked against the floor beyond it:
    /// a stretch of at least `min_gap` columns, nine in ten of them with
    /// a line, farther than the fitted floor by at least this fraction of
    /// the tilt band's middle (pitch), while that farther line is itself
    /// within the band of the calibrated floor and the fitted floor is
    /// nearer than the calibrated one by more than the tolerance. Both
    /// could be the floor, tilted; one frame cannot tell which. Taking the
    /// farther one for the floor is the safe reading, since obstacles
    /// bring the line nearer: when that floor blocks the corridor, the
    /// verdict is the one on that floor ([`Steering`], step 2). 0 turns it
    /// off. Default 1.
    pub far_floor_step: f32,
}

impl SteeringParams {
    /// [`min_gap`](Self::min_gap) in columns of a frame `width` wide: at
    /// least 2.
    fn min_gap_columns(&self, width: u16) -> u16 {
        libm::ceilf(self.min_gap * width as f32).max(2.0) as u16
    }
}

impl Default for SteeringParams {
    fn default() -> Self {
        SteeringParams {
            floor_tolerance: None,
            min_gap: 0.015,
            corridor_tolerance: 0.05,
            side_margin: 0.2,
            min_line: 0.1,
            max_bow: 0.03,
            nearer_is_up: true,
            hysteresis: None,
            faint_floor: true,
            min_step: 0.4,
            face_brightness: 2.0,
            locked_exposure: true,
            far_floor_step: 1.0,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Class {
    Floor,
    Near,
    Far,
    Missing,
    /// No segment, but the column's peak is on the floor line, above half
    /// the threshold.
    Faint,
}

/// The product's steering rule.
///
/// 1. **Usable points.** A column's line point counts when a neighbour
///    within two columns has a point within two rows: a real line is
///    continuous, a noise speck is not. With a calibrated floor whose
///    peaks are known ([`Steering::set_prior_peaks`]), a column with no
///    segment whose peak is at least three quarters of the calibration's
///    there is a point at the peak's row, when a neighbour within two
///    columns has a point or such a peak within a row of it: the floor's
///    own line, as bright as on the clear floor, under a threshold that a
///    brighter face across most of the view lifted above it. Without
///    those points the fit has only the face and takes it for a tilted
///    floor. They only support the fit: whether the frame has a line at
///    all counts the columns with a segment, so a frame without one
///    stops for no line.
/// 2. **The floor line.** On a flat floor the laser draws a straight line
///    (possibly tilted). It is found in every frame by a deterministic
///    consensus fit over pairs of points; among lines that explain at least
///    half as many columns as the best, the *farthest* wins, because
///    obstacles only ever bring the line nearer. With a calibrated floor
///    ([`Steering::set_prior`]) the floor is that shape moved by a straight
///    correction within the band (pitch in the middle, roll at the ends):
///    the best-supported one, unless a farther one closer to the
///    calibration has support of its own (the floor beside a wide box), or
///    another one has support of its own on both sides of everything the
///    best one explains, and is farther (the floor around a box) or closer
///    to the calibration (the floor around a hole). Support of its own
///    lies on the side of the best line that the other takes in the
///    middle; lines through points two thirds of the width apart (the
///    floor on both sides of a wide box, rolled) compete only as such
///    others. When that floor leaves the corridor clear but is nearer than
///    the calibrated floor, beside a stretch of line farther than it by
///    more than the band's pitch and itself within the band, the two are
///    one frame's ambiguity: a face as wide as most of the view with the
///    floor beyond it, or a pitched floor beside a hole. The farther one
///    is then the floor if that blocks the corridor: a false turn rather
///    than a collision ([`SteeringParams::far_floor_step`]).
/// 3. **Columns** are floor (within the tolerance of the floor line, or
///    with the column's runner-up segment on it, at least half as bright,
///    under a line that is not farther: past a drop's edge the laser
///    lights the bottom and leaves a piece on the edge),
///    obstacle (nearer), hole (farther) or missing (a hole, never driven
///    into, unless step 4 finds a faint line there). A stretch of floor
///    columns that steps nearer than the floor line and back, by less than
///    the tolerance, is obstacle ([`SteeringParams::min_step`]). With a
///    calibrated floor, a stretch of floor columns displaced from it by
///    more than the tolerance whose line is at least twice as bright as the
///    calibration's is a surface square to the laser that the fit took for
///    a tilted floor: obstacle when nearer, hole when farther
///    ([`SteeringParams::face_brightness`]). A stretch twice `min_gap`
///    wide or wider whose columns have no segment, each column's peak
///    above half the threshold and within the tolerance of the floor line,
///    on a smooth course, is floor: the floor's own line, under a
///    threshold that a brighter surface beside it lifted.
/// 4. **Gaps** are stretches of non-floor columns wider than `min_gap`.
///    A stretch is floor when the line goes on through it along the floor
///    line: at least three quarters of its columns show it, at a mean
///    distance from the floor line of at most 0.4 tolerances, and every
///    nearer column is among them. A column shows it with no segment at
///    all but its peak score (above half the threshold) within the
///    tolerance (the line too faint for the threshold: on a red rug the
///    ridge score keeps only what the laser adds over the red), or with
///    its runner-up segment within the tolerance, however faint, under a
///    brighter one elsewhere (a thin red stripe on the floor). Noise that
///    falls within the tolerance is spread across it, half a tolerance
///    away on average. The laser's sheet stops at the first surface it
///    meets: where it lights a box it cannot also light the floor behind
///    it, so a box's columns show the floor line only as noise, and a
///    hole's show noise or the laser elsewhere.
/// 5. **The corridor** is blocked when its gap columns exceed the tolerance.
///    Gaps outside the corridor never make it turn. When blocked, the robot
///    turns to the side (left or right of the corridor's centre) with
///    clearly more floor, else stops. A side's floor does not count the
///    floor columns beside each gap ([`edge_spread`]: 2 at 640 wide),
///    where the optics spread the line's light past its end.
/// 6. `Stop` when there is no usable line, on overflow, or on any fault.
pub struct Steering<const W: usize> {
    params: SteeringParams,
    class: [Class; W],
    rows: [f32; W],
    /// Calibrated floor row per column (see [`Steering::set_prior`]).
    prior: [f32; W],
    /// Calibrated peak score per column (0: not known; see
    /// [`Steering::set_prior_peaks`]).
    prior_peak: [u8; W],
    /// Columns and band of the prior; `None`: no prior.
    prior_of: Option<(u16, PriorBand)>,
    /// This frame's floor row per column.
    floor: [f32; W],
    held: Option<Decision>,
    pending: Option<(Decision, u8)>,
}

impl<const W: usize> Steering<W> {
    /// A steering rule with `params`.
    pub fn new(params: SteeringParams) -> Self {
        const { assert!(W > 0 && W <= u16::MAX as usize) };
        Steering {
            params,
            class: [Class::Missing; W],
            rows: [f32::NAN; W],
            prior: [f32::NAN; W],
            prior_peak: [0; W],
            prior_of: None,
            floor: [f32::NAN; W],
            held: None,
            pending: None,
        }
    }

    /// The parameters in force.
    pub fn params(&self) -> &SteeringParams {
        &self.params
    }

    /// Forgets the hysteresis state (a new sequence).
    pub fn reset(&mut self) {
        self.held = None;
        self.pending = None;
    }

    /// Sets the calibrated floor: the row the line takes on a clear floor,
    /// per column, for frames `width` columns wide (`rows(x)`, `None` where
    /// it was not seen: filled in linearly from the nearest known columns),
    /// and how far (rows) a frame's floor may be from it: `band`, the
    /// robot's pitch and roll on uneven ground. From then on
    /// the floor of every frame is this shape moved by a small straight
    /// correction, which can be told from an obstacle across most of the
    /// view — a single frame cannot.
    pub fn set_prior(
        &mut self,
        width: u16,
        rows: impl Fn(u16) -> Option<f32>,
        band: PriorBand,
    ) -> Result<(), PriorError> {
        let w = width as usize;
        if w == 0 || w > W {
            return Err(PriorError::Width);
        }
        let positive = |r: f32| r.is_finite() && r > 0.0;
        if !(positive(band.middle) && positive(band.ends)) {
            return Err(PriorError::Band);
        }
        let mut known = 0usize;
        for x in 0..width {
            let r = rows(x).filter(|r| r.is_finite());
            self.prior[x as usize] = r.unwrap_or(f32::NAN);
            known += r.is_some() as usize;
        }
        if known < 2 || (known as f32) < 0.2 * w as f32 {
            return Err(PriorError::TooFewColumns {
                known: known as u16,
            });
        }
        fill_gaps(&mut self.prior[..w]);
        self.prior_peak.fill(0);
        // The floor is smooth across the image, its measurement is not:
        // a running median (a speck, a reflection) then a running mean.
        let r = (w / 64).clamp(1, PRIOR_RADIUS_MAX);
        self.floor[..w].copy_from_slice(&self.prior[..w]);
        running_median(&self.floor[..w], &mut self.prior[..w], r);
        self.floor[..w].copy_from_slice(&self.prior[..w]);
        running_mean(&self.floor[..w], &mut self.prior[..w], r);
        self.floor[..w].fill(f32::NAN);
        self.prior_of = Some((width, band));
        Ok(())
    }

    /// Calibrates on a frame of a clear floor: its usable line points on
    /// the floor line ([`reject_off_floor`]: not a red thing elsewhere in
    /// view) become the prior (see [`set_prior`](Self::set_prior)). A frame
    /// whose points scatter about their own course ([`floor_scatter`] above
    /// [`MAX_SCATTER`]), or lie off any smooth floor line
    /// ([`reject_off_floor`]'s spread above [`MAX_OFF_LINE`]), is refused:
    /// a wrong prior is worse than none.
    pub fn calibrate(
        &mut self,
        profile: &LineProfile<W>,
        summary: &FrameSummary,
        config: &Config,
        band: PriorBand,
    ) -> Result<(), PriorError> {
        if summary.flags.overflow() {
            return Err(PriorError::TooFewColumns { known: 0 });
        }
        let width = profile.width().min(W as u16);
        let w = width as usize;
        // Whether there is a line at all: the scatter of every column's
        // point, before the usable-point filter (which keeps little clusters
        // of noise as well as the line).
        for x in 0..width {
            self.floor[x as usize] = profile.at(x).map_or(f32::NAN, |p| p.row);
        }
        if let Some(s) = floor_scatter(&self.floor[..w], &mut self.rows[..w]) {
            if s > MAX_SCATTER * config.height as f32 {
                self.floor[..w].fill(f32::NAN);
                return Err(PriorError::Scattered {
                    rows: libm::ceilf(s).min(u16::MAX as f32) as u16,
                });
            }
        }
        self.usable_points(profile, width, false);
        let spread = reject_off_floor(&mut self.rows[..w], &mut self.floor[..w], config.height);
        // `floor` was the fit's scratch: no judged frame's floor, whether
        // the prior is refused here or by `set_prior`.
        self.floor[..w].fill(f32::NAN);
        if let Some(s) = spread.filter(|&s| s > MAX_OFF_LINE * config.height as f32) {
            return Err(PriorError::OffLine {
                rows: libm::ceilf(s).min(u16::MAX as f32) as u16,
            });
        }
        let rows = self.rows;
        self.set_prior(
            width,
            |x| Some(rows[x as usize]).filter(|r| !r.is_nan()),
            band,
        )?;
        self.set_prior_peaks(width, |x| {
            profile
                .at(x)
                .filter(|_| !rows[x as usize].is_nan())
                .map(|p| p.peak)
        })
    }

    /// Sets the calibrated floor's peak score per column (`None` or 0
    /// where not known), for [`SteeringParams::face_brightness`]: after
    /// [`set_prior`](Self::set_prior), which forgets them, for frames of
    /// the same `width`. [`calibrate`](Self::calibrate) sets them itself.
    pub fn set_prior_peaks(
        &mut self,
        width: u16,
        peaks: impl Fn(u16) -> Option<u8>,
    ) -> Result<(), PriorError> {
        if self.prior_of.map(|(w, _)| w) != Some(width) {
            return Err(PriorError::Width);
        }
        for x in 0..width {
            self.prior_peak[x as usize] = peaks(x).unwrap_or(0);
        }
        Ok(())
    }

    /// The calibrated peak score of column `x`, if known.
    pub fn prior_peak(&self, x: u16) -> Option<u8> {
        let (w, _) = self.prior_of?;
        (x < w)
            .then(|| self.prior_peak[x as usize])
            .filter(|&p| p > 0)
    }

    /// Forgets the calibrated floor.
    pub fn clear_prior(&mut self) {
        self.prior_of = None;
    }

    /// The calibrated floor row of column `x`, if a prior is set.
    pub fn prior_row(&self, x: u16) -> Option<f32> {
        let (w, _) = self.prior_of?;
        (x < w).then(|| self.prior[x as usize])
    }

    /// The floor row of column `x` in the last judged frame (`None` when it
    /// had no floor).
    pub fn floor_row(&self, x: u16) -> Option<f32> {
        self.floor.get(x as usize).copied().filter(|r| !r.is_nan())
    }

    /// Usable points into `self.rows`: a column's point counts when a
    /// neighbour within two columns has a point within two rows. With
    /// `faint`, a column with no segment whose peak is at least
    /// [`FAINT_OF_CALIBRATION`] quarters of the calibration's there is a point too,
    /// at the peak's row, when a neighbour within two columns has a point
    /// or such a peak within a row of it: the floor's own line under a
    /// threshold that something brighter lifted, which goes on from column
    /// to column where noise does not.
    // Not inlined: in `judge` the faint branch changed the code around
    // it, 2,332 more x86-64 instructions a 640×480 line frame than before
    // it (callgrind, `laserline-a72-probe --decide`); out of line, 67
    // fewer.
    #[inline(never)]
    ///
    /// Returns how many columns have a usable point, and how many of those
    /// are the laser's own segments (not faint peaks).
    fn usable_points(
        &mut self,
        profile: &LineProfile<W>,
        width: u16,
        faint: bool,
    ) -> (usize, usize) {
        let cal = &self.prior_peak;
        let faint_row = |x: u16| -> Option<f32> {
            if profile.at(x).is_some() {
                return None;
            }
            let c = cal[x as usize] as u32;
            let pk = profile.peak(x)?;
            (c > 0 && 4 * pk.score as u32 >= FAINT_OF_CALIBRATION * c).then_some(pk.row as f32)
        };
        let (mut usable, mut seen) = (0, 0);
        for x in 0..width {
            let lo = x.saturating_sub(2);
            let hi = x.saturating_add(2).min(width - 1);
            let at = profile.at(x);
            let segment = at.is_some();
            let row = match at {
                Some(pt) => (lo..=hi)
                    .filter(|&n| n != x)
                    .filter_map(|n| profile.at(n))
                    .any(|q| libm::fabsf(q.row - pt.row) <= 2.0)
                    .then_some(pt.row),
                None if !faint => None,
                None => faint_row(x).filter(|&r| {
                    (lo..=hi)
                        .filter(|&n| n != x)
                        .filter_map(|n| profile.at(n).map(|q| q.row).or_else(|| faint_row(n)))
                        .any(|q| libm::fabsf(q - r) <= 1.0)
                }),
            };
            usable += row.is_some() as usize;
            seen += (row.is_some() && segment) as usize;
            self.rows[x as usize] = row.unwrap_or(f32::NAN);
        }
        (usable, seen)
    }

    /// Judges one finished frame.
    pub fn decide(
        &mut self,
        profile: &LineProfile<W>,
        summary: &FrameSummary,
        config: &Config,
    ) -> Verdict {
        let raw = self.judge(profile, summary, config);
        self.hold(raw)
    }

    fn hold(&mut self, mut v: Verdict) -> Verdict {
        let Some(h) = self.params.hysteresis else {
            return v;
        };
        let held = match self.held {
            None => v.decision,
            Some(prev) => {
                let want = v.decision;
                // Stopping or turning away is never delayed; going forward
                // again needs `to_forward` clear frames in a row, and a turn
                // swaps sides only after `swap_turn` frames.
                let needed = match (prev, want) {
                    _ if prev == want => 0,
                    (_, Decision::Stop) => 0,
                    (_, Decision::Forward) => h.to_forward,
                    (Decision::Forward | Decision::Stop, _) => 0,
                    _ => h.swap_turn,
                };
                let count = match self.pending {
                    Some((d, n)) if d == want => n.saturating_add(1),
                    _ => 1,
                };
                if count >= needed {
                    self.pending = None;
                    want
                } else {
                    self.pending = Some((want, count));
                    prev
                }
            }
        };
        if held != v.decision {
            v.decision = held;
            v.reason = Reason::Holding;
        }
        self.held = Some(held);
        v
    }

    fn judge(&mut self, profile: &LineProfile<W>, summary: &FrameSummary, cfg: &Config) -> Verdict {
        if summary.flags.overflow() {
            return Verdict::stop(Reason::Overflow);
        }
        let width = profile.width().min(W as u16);
        let w = width as usize;
        if w == 0 {
            return Verdict::stop(Reason::NoLine);
        }
        let p = self.params;
        let tol = p
            .floor_tolerance
            .unwrap_or_else(|| (cfg.height as f32 * 0.007).max(2.0));
        // 1. usable points
        let faint = p.faint_floor && self.prior_of.is_some();
        // Whether there is a line: the laser's own segments. A faint
        // point supports the fit of a line that is there; it is no
        // evidence of one (a frame without a segment stops, DESIGN.md §3).
        let (n_usable, n_seen) = self.usable_points(profile, width, faint);
        let rows = &self.rows[..w];
        if (n_seen as f32) < p.min_line * w as f32 || n_seen < 2 {
            return Verdict::stop(Reason::NoLine);
        }
        // 2. the floor line
        let max_sag = cfg.height as f32 * p.max_bow;
        let prior = match self.prior_of {
            Some((pw, band)) if pw == width => Some((&self.prior[..w], band)),
            _ => None,
        };
        // The fit's rows, relative to the calibrated floor when there is
        // one; `floor` is its scratch until the fit is known.
        for x in 0..w {
            self.floor[x] = rows[x] - prior.map_or(0.0, |(t, _)| t[x]);
        }
        let rel_rows = &self.floor[..w];
        let Some(fit) = fit_floor(
            &p,
            width,
            tol,
            max_sag,
            n_usable,
            rel_rows,
            prior.map(|(_, b)| b),
        ) else {
            self.floor[..w].fill(f32::NAN);
            return Verdict::stop(Reason::NoLine);
        };
        let band = prior.map(|(_, b)| b);
        let v = self.verdict_for(profile, summary, cfg, fit, tol);
        // The fitted floor may be a face as wide as most of the view, with
        // the floor beyond it (step 2).
        let Some(band) = band.filter(|_| v.decision == Decision::Forward && p.far_floor_step > 0.0)
        else {
            return v;
        };
        let Some(alt) = self.far_floor(&v, fit, band, tol, width) else {
            return v;
        };
        let on_alt = self.verdict_for(profile, summary, cfg, alt, tol);
        if on_alt.decision != Decision::Forward {
            return on_alt;
        }
        // Forward on either floor: the fitted one's classes and floor rows
        // again, which the verdict and `floor_row` report.
        self.verdict_for(profile, summary, cfg, fit, tol)
    }

    /// The farther floor beside a forward verdict `v` on the floor `fit`
    /// (relative to the calibrated floor), as a correction of the
    /// calibrated floor within `band`, when there is one
    /// ([`SteeringParams::far_floor_step`]): the widest such stretch, its
    /// rows' mean refined over the whole width as the fit's candidates are.
    fn far_floor(
        &self,
        v: &Verdict,
        fit: FloorLine,
        band: PriorBand,
        tol: f32,
        width: u16,
    ) -> Option<FloorLine> {
        let p = self.params;
        let w = width as usize;
        let (rows, prior) = (&self.rows[..w], &self.prior[..w]);
        let rel = |x: u16| -> Option<f32> {
            let r = rows.get(x as usize)? - prior.get(x as usize)?;
            (!r.is_nan()).then_some(r)
        };
        let min_gap = p.min_gap_columns(width);
        // Nearer by `d` rows: up the image when `nearer_is_up`.
        let nearer = |d: f32| if p.nearer_is_up { -d } else { d };
        let mut best: Option<(u16, f32)> = None;
        for g in v.gaps.iter().filter(|g| g.kind == GapKind::Hole) {
            let span = g.right - g.left;
            if span < min_gap || 10 * (g.seen as u32) < 9 * (span as u32) {
                continue;
            }
            let (n, sum) = (g.left..g.right)
                .filter_map(rel)
                .fold((0u32, 0.0f32), |(n, s), r| (n + 1, s + r));
            if n == 0 {
                continue;
            }
            let far = sum / n as f32;
            let at = fit.row((g.left + g.right) as f32 / 2.0);
            let step = nearer(at - far);
            if libm::fabsf(far) <= band.middle
                && nearer(at) > tol
                && step >= p.far_floor_step * band.middle
                && best.is_none_or(|(s, _)| span > s)
            {
                best = Some((span, far));
            }
        }
        let (_, far) = best?;
        fit::refine_correction(FloorLine::straight(far, 0.0), width, tol, &rel, band)
    }

    /// Steps 3 to 5 on the floor `fit` (relative to the calibrated floor
    /// when there is one): the columns' classes, the gaps and the verdict.
    fn verdict_for(
        &mut self,
        profile: &LineProfile<W>,
        summary: &FrameSummary,
        cfg: &Config,
        fit: FloorLine,
        tol: f32,
    ) -> Verdict {
        let width = profile.width().min(W as u16);
        let w = width as usize;
        let p = self.params;
        let prior = match self.prior_of {
            Some((pw, band)) if pw == width => Some((&self.prior[..w], band)),
            _ => None,
        };
        let rows = &self.rows[..w];
        let usable = |x: u16| -> Option<f32> {
            let r = rows[x as usize];
            (!r.is_nan()).then_some(r)
        };
        for x in 0..width {
            let base = prior.map_or(0.0, |(t, _)| t[x as usize]);
            self.floor[x as usize] = base + fit.row(x as f32);
        }
        let floor_rows = &self.floor[..w];
        let floor = match prior {
            None => fit,
            // The reported line: the floor's best quadratic.
            Some(_) => fit_quadratic(width, |x| Some(floor_rows[x as usize])).unwrap_or(fit),
        };
        // 3. classify
        let mut floor_cols = 0usize;
        for x in 0..width {
            let fr = floor_rows[x as usize];
            let mut c = match usable(x) {
                None => Class::Missing,
                Some(r) => {
                    let d = r - fr;
                    if libm::fabsf(d) <= tol {
                        Class::Floor
                    } else if (d < 0.0) == p.nearer_is_up {
                        Class::Near
                    } else {
                        Class::Far
                    }
                }
            };
            // Something brighter (a red tape, a reflection) may hide the
            // line: the runner-up on the floor, at least half as bright,
            // is the line. Not under a thin line farther than the floor:
            // that is the laser past a drop's edge, with the edge keeping
            // a piece of the footprint on the floor; a thin red strip
            // beyond the line looks the same in one column, and the gaps
            // (step 4) keep it floor when the line goes on along the
            // floor line under it.
            if c != Class::Floor {
                if let Some(alt) = profile.second(x) {
                    let main = profile.at(x);
                    let main_peak = main.map_or(0, |m| m.peak) as u32;
                    let main_thick = main.map_or(0, |m| m.thickness) as u32;
                    let on_floor = libm::fabsf(alt.row - fr) <= tol;
                    let bright = c != Class::Far && 2 * alt.peak as u32 >= main_peak;
                    // A laser line is thin; a red decal or the lit edge of
                    // a red box above it is a thick band. Under a band at
                    // least twice as thick, a thin runner-up that continues
                    // in the neighbouring columns is the line, however
                    // faint.
                    let thin = main_thick >= 2 * alt.thickness as u32 + THICK_MARGIN
                        && continues(profile, x, width, alt.row);
                    if on_floor && (bright || thin) {
                        c = Class::Floor;
                    }
                }
            }
            // No segment at all: the column's peak may be a faint line.
            if p.faint_floor && c == Class::Missing && profile.at(x).is_none() {
                let on_floor = profile.peak(x).is_some_and(|pk| {
                    2 * pk.score as u32 > summary.threshold as u32
                        && libm::fabsf(pk.row as f32 - fr) <= tol
                });
                if on_floor {
                    c = Class::Faint;
                }
            }
            if c == Class::Floor {
                floor_cols += 1;
            }
            self.class[x as usize] = c;
        }
        let min_gap = p.min_gap_columns(width);
        if p.min_step > 0.0 {
            floor_cols -= raised_steps(
                &mut self.class[..w],
                rows,
                floor_rows,
                p.min_step * tol,
                min_gap,
                p.nearer_is_up,
            );
        }
        if p.face_brightness > 0.0 {
            if let Some((prior, _)) = prior {
                floor_cols -= bright_faces(
                    &mut self.class[..w],
                    Faces {
                        profile,
                        prior,
                        prior_peak: &self.prior_peak[..w],
                        floor: floor_rows,
                        tol,
                        ratio: p.face_brightness,
                        min_len: min_gap,
                        nearer_is_up: p.nearer_is_up,
                        clip: clip_score(cfg.channel),
                        locked: p.locked_exposure,
                    },
                );
            }
        }
        // A faint floor line beside something brighter: see
        // [`faint_runs`].
        let peak_row = |x: usize| profile.peak(x as u16).map_or(f32::NAN, |pk| pk.row as f32);
        floor_cols += faint_runs(&mut self.class[..w], peak_row, FAINT_RUN * min_gap as usize);
        // 4. gaps, ignoring specks narrower than min_gap
        let mut gaps: heapless::Vec<Gap, MAX_GAPS> = heapless::Vec::new();
        let (mut blocked_cols, mut free_l, mut free_r) = (0u32, 0u32, 0u32);
        let centre = (cfg.corridor.start + cfg.corridor.end) / 2;
        let mut x = 0u16;
        while x < width {
            if self.class[x as usize] == Class::Floor {
                if x < centre {
                    free_l += 1;
                } else {
                    free_r += 1;
                }
                x += 1;
                continue;
            }
            let start = x;
            let (mut near, mut seen, mut sum_row) = (0u16, 0u16, 0.0f32);
            // Columns with no laser segment whose peak is on the floor
            // line (`Faint`), or whose runner-up segment is on it, and how
            // far those lie from it; nearer columns with no runner-up there.
            let (mut on_line, mut on_dev, mut near_alone) = (0u16, 0.0f32, 0u16);
            while x < width && self.class[x as usize] != Class::Floor {
                let fr = floor_rows[x as usize];
                let class = self.class[x as usize];
                let alt = profile
                    .second(x)
                    .map(|a| libm::fabsf(a.row - fr))
                    .filter(|&d| d <= tol);
                let dev = match class {
                    Class::Faint => profile.peak(x).map(|pk| libm::fabsf(pk.row as f32 - fr)),
                    _ => alt,
                };
                if let Some(d) = dev {
                    on_line += 1;
                    on_dev += d;
                } else if class == Class::Near {
                    near_alone += 1;
                }
                near += (class == Class::Near) as u16;
                if let Some(r) = usable(x) {
                    seen += 1;
                    sum_row += r;
                }
                x += 1;
            }
            let faint_floor = p.faint_floor
                && near_alone == 0
                && on_line as f32 >= FAINT_SHARE * (x - start) as f32
                && on_dev <= FAINT_SPREAD * tol * on_line as f32;
            if x - start < min_gap || faint_floor {
                // A speck, or a faint line on the floor: count it as
                // floor on its side.
                for c in start..x {
                    if c < centre {
                        free_l += 1;
                    } else {
                        free_r += 1;
                    }
                }
                continue;
            }
            let overlap = x
                .min(cfg.corridor.end)
                .saturating_sub(start.max(cfg.corridor.start));
            blocked_cols += overlap as u32;
            // Nearer points anywhere in the gap mean something stands there.
            let kind = if near * 4 >= seen.max(1) && near > 0 {
                GapKind::Obstacle
            } else {
                GapKind::Hole
            };
            let gap = Gap {
                left: start,
                right: x,
                kind,
                row: (seen > 0).then(|| sum_row / seen as f32),
                seen,
            };
            if let Err(g) = gaps.push(gap) {
                if let Some(last) = gaps.last_mut() {
                    last.right = g.right;
                }
            }
        }
        let spread = edge_spread(width);
        let (trim_l, trim_r) = edge_columns(&self.class[..w], &gaps, centre, spread);
        let (free_l, free_r) = (free_l.saturating_sub(trim_l), free_r.saturating_sub(trim_r));
        let corridor_w = cfg.corridor.len().max(1) as f32;
        let corridor_blocked = blocked_cols as f32 > p.corridor_tolerance * corridor_w;
        let left_w = centre.max(1) as f32;
        let right_w = (width.saturating_sub(centre)).max(1) as f32;
        let (fl, fr) = (free_l as f32 / left_w, free_r as f32 / right_w);
        let (decision, reason) = if !corridor_blocked {
            (Decision::Forward, Reason::Clear)
        } else if fl > fr + p.side_margin {
            (Decision::Left, Reason::Blocked)
        } else if fr > fl + p.side_margin {
            (Decision::Right, Reason::Blocked)
        } else {
            (Decision::Stop, Reason::BothSidesBlocked)
        };
        Verdict {
            decision,
            reason,
            corridor_blocked,
            line_coverage: floor_cols as f32 / w as f32,
            free_left: fl,
            free_right: fr,
            floor: Some(floor),
            gaps,
        }
    }
}

/// Floor columns beside each end of a gap that do not count as a side's
/// free floor, for a frame `width` columns wide: one per 320 columns, at
/// least one. A line's light reaches past its end: the optics blur it
/// (and a clipped line blooms), and a column the edge only partly covers
/// still shows the floor's line in its other part. On the simulated
/// scenes the gaps' edges lay a column and a half inside the truth's on
/// each side at 640 columns (the `edge_bias` example, seed 2, 400
/// scenes: mean +1.5 to +1.7 on the left and −1.3 to −1.7 on the right
/// with the row smoothing at 1, 5, 11 or 21 columns: not the smoothing's
/// spread), and 0.9 at 320. At 1640 (5 columns) it was not measured.
/// Over seeds 1–6 at 640×480 (3600 scenes) taking 2 such columns off a
/// side's floor turned 12 more of the blocked scenes with a clearly freer
/// side the right way (1176 → 1188 of 1260; the margin was missed by a
/// few columns) for 3 fewer stops where neither side is (838 → 835 of
/// 961), and changed no forward decision: it does not touch the
/// corridor's test. 1 column: 1183 and 834; 3: 1187 and 834. At 320×240
/// (seeds 1–3, 1800 scenes) 1 column: direction 559 → 561 of 624, stop
/// right 430 → 423 of 496; 2: 556 and 422.
pub const fn edge_spread(width: u16) -> u16 {
    let s = width / 320;
    if s == 0 {
        1
    } else {
        s
    }
}

/// The floor columns within `spread` of a gap in `gaps` (sorted,
/// disjoint), each counted once, left and right of `centre`.
fn edge_columns(class: &[Class], gaps: &[Gap], centre: u16, spread: u16) -> (u32, u32) {
    let width = class.len() as u16;
    let (mut left, mut right) = (0u32, 0u32);
    // Columns before `done` are counted already (two gaps close together).
    let mut done = 0u16;
    for g in gaps {
        let before = g.left.saturating_sub(spread).max(done)..g.left;
        let after = g.right.max(done)..g.right.saturating_add(spread).min(width);
        done = after.end;
        for c in before.chain(after) {
            if class.get(c as usize) == Some(&Class::Floor) {
                if c < centre {
                    left += 1;
                } else {
                    right += 1;
                }
            }
        }
    }
    (left, right)
}

/// Share of a gap's columns whose peaks must lie on the floor line for the
/// gap to be a faint stretch of it ([`SteeringParams::faint_floor`]).
const FAINT_SHARE: f32 = 0.75;

/// Largest mean distance of those peaks from the floor line, in floor
/// tolerances. Noise that lands within the tolerance averages 0.5; over the
/// 1800 simulated scenes of seeds 1–3 this bound took 1193 columns for
/// floor, all truly floor, where 0.5 took 1340 and 33 of a hole's or an
/// obstacle's.
const FAINT_SPREAD: f32 = 0.4;

/// A column with no segment whose peak is at least this many quarters of
/// the calibrated floor line's peak there is a usable point of a faint line
/// (see [`Steering::usable_points`]). Over seeds 1–6 of the simulator
/// (3600 scenes, calibrated), three quarters turned false forwards 32 → 29,
/// false turns 35 → 34, direction 1192 → 1200 of 1260 and stop right 871 →
/// 877 of 961 (16 scenes better, 1 worse, all in bright or lit rooms).
/// Half the calibration's gave the same within a few scenes (29, 33, 1200,
/// 875: ten scenes changed, both ways); three quarters is the stricter.
/// Such points only support the fit: whether there is a line at all
/// counts the columns with a segment, so a frame with none stops.
const FAINT_OF_CALIBRATION: u32 = 3;

/// A stretch of [`Class::Faint`] columns this many times the narrowest
/// gap ([`SteeringParams::min_gap`]) wide is floor ([`faint_runs`]).
const FAINT_RUN: usize = 2;

/// The most a faint stretch's peak row moves from column to column, on
/// average, for [`faint_runs`] to take it for a line (rows).
const FAINT_STEP: f32 = 0.5;

/// Marks as floor every stretch of at least `min_len` columns that are all
/// [`Class::Faint`] (no laser segment, but each column's peak on the floor
/// line above half the threshold) and whose peak row `row(x)` moves by at
/// most [`FAINT_STEP`] rows from one column to the next on average. Returns
/// how many columns it marked.
///
/// The automatic threshold sits half way up to the median column peak, so
/// a surface that returns far more light than the floor (a white box face
/// square to the laser, over more than half the width) lifts it above the
/// floor's own line, which is then seen only as the columns' peaks. The
/// gaps' faint rule (step 4) takes such a stretch for floor only when it is
/// a gap of its own; beside the face it is part of the face's gap, and the
/// side it is on counted no free floor. A box hides the floor line behind
/// it; noise puts a column's peak within the tolerance of the floor line by
/// chance, but not along a smooth course: a line's peak row steps by its
/// slope (at most 0.35 rows a column for a floor line), peaks strewn over
/// the tolerance (± 3.4 rows at 480) by about two rows.
///
/// Over seeds 1–6 (3600 scenes, 640×480): calibrated, direction 1191 →
/// 1192 of 1260 (2/394, a white box over 170..567 in a lit room, the
/// floor's line beside it at 33–48 under a threshold of 58: `stop`, now
/// `left`); each frame alone 1098 → 1099; nothing else changed but a free
/// scene that turned and now stops (3/411, each frame alone and YUYV).
/// The real drive's verdicts and gaps are the same. Measured and
/// dropped: the stretches without the smoothness test (the existing noise
/// test fails), at once, twice and four times the narrowest gap: twice,
/// direction 1191 → 1192 and stop right 871 → 872 calibrated; at once a
/// false turn more; and with the gaps' mean distance from the floor line
/// (0.4 tolerances) instead, which a floor tilted from the calibration
/// fails: 1 scene of 10,800 decisions.
// Not inlined: in `judge` it changed the code of the loops around it, and
// the decision on a 640×480 line frame cost 11,100 more x86-64 instructions
// (callgrind, `laserline-a72-probe --decide`); out of line, 3,300 more.
#[inline(never)]
fn faint_runs(class: &mut [Class], row: impl Fn(usize) -> f32, min_len: usize) -> usize {
    let mut marked = 0;
    let mut x = 0;
    // Most frames have no faint column: a search, not a walk column by
    // column, and the steps only of a stretch long enough.
    while let Some(i) = class[x..].iter().position(|&c| c == Class::Faint) {
        let s = x + i;
        let n = class[s..]
            .iter()
            .take_while(|&&c| c == Class::Faint)
            .count();
        x = s + n;
        if n >= min_len.max(2) {
            let steps: f32 = (s + 1..x).map(|c| libm::fabsf(row(c) - row(c - 1))).sum();
            if steps <= FAINT_STEP * (n - 1) as f32 {
                class[s..x].fill(Class::Floor);
                marked += n;
            }
        }
    }
    marked
}

/// Rows by which a band must exceed twice a runner-up's thickness for the
/// runner-up to be the line under it (see [`continues`]).
const THICK_MARGIN: u32 = 3;

/// Whether a neighbour within two columns of `x` has a segment (best or
/// runner-up) within 1.5 rows of `row`: the line goes on, noise does not.
fn continues<const W: usize>(profile: &LineProfile<W>, x: u16, width: u16, row: f32) -> bool {
    let lo = x.saturating_sub(2);
    let hi = x.saturating_add(2).min(width.saturating_sub(1));
    (lo..=hi).filter(|&n| n != x).any(|n| {
        [profile.at(n), profile.second(n)]
            .into_iter()
            .flatten()
            .any(|q| libm::fabsf(q.row - row) <= 1.5)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Span;
    use crate::range::FloorGeometry;

    use crate::config::Threshold;
    use crate::detector::Detector;
    use crate::pixel::PixelFormat;

    const W: usize = 200;
    const H: usize = 60;

    /// A grey frame with a laser line: `row(x)` gives the line row of
    /// column x, or `None` for no laser there.
    fn frame(row: impl Fn(usize) -> Option<usize>) -> std::vec::Vec<u8> {
        let mut f = std::vec![20u8; W * H];
        for x in 0..W {
            if let Some(r) = row(x) {
                for dy in 0..3 {
                    f[(r + dy) * W + x] = 200;
                }
            }
        }
        f
    }

    fn verdict_of(f: &[u8], steering: &mut Steering<W>) -> Verdict {
        let mut c = Config::new(W as u16, H as u16, PixelFormat::Gray8);
        c.stripe = Span::new(0, H as u16);
        c.corridor = Span::new(60, 140);
        c.threshold = Threshold::Fixed(100);
        let mut d: Detector<W, 100, 200, 64> = Detector::new(c).unwrap();
        let s = d.process_frame(f, W, false).unwrap();
        steering.decide(d.profile(), &s, &c)
    }

    /// The verdict's gaps as (left, right, kind).
    fn spans(v: &Verdict) -> std::vec::Vec<(u16, u16, GapKind)> {
        v.gaps.iter().map(|g| (g.left, g.right, g.kind)).collect()
    }

    fn decide_frame(f: &[u8]) -> Verdict {
        verdict_of(f, &mut Steering::new(SteeringParams::default()))
    }

    extern crate std;

    #[test]
    fn clear_floor_is_forward_even_tilted() {
        let v = decide_frame(&frame(|x| Some(30 + x / 20)));
        assert_eq!((v.decision, v.reason), (Decision::Forward, Reason::Clear));
        assert!(v.line_coverage > 0.95);
        assert!(v.gaps.is_empty());
    }

    #[test]
    fn a_box_face_within_the_tolerance_is_an_obstacle_by_its_steps() {
        // Calibrated at row 31 (the line's centre). The line two rows
        // nearer (up) over 80..120: within the floor tolerance (2 rows),
        // but a step up and back down on a floor exactly on its line.
        let steer = |min_step: f32| {
            let mut st = Steering::new(SteeringParams {
                min_step,
                ..SteeringParams::default()
            });
            st.set_prior(W as u16, |_| Some(31.0), PriorBand::uniform(3.0))
                .unwrap();
            st
        };
        let on = || steer(SteeringParams::default().min_step);
        let f = frame(|x| Some(if (80..120).contains(&x) { 28 } else { 30 }));
        let v = raw_verdict(&f, &mut on());
        assert!(v.corridor_blocked, "{v:?}");
        assert_eq!(spans(&v), [(80, 120, GapKind::Obstacle)], "{v:?}");
        // Off, it is floor; a step farther (a dip) is not taken either.
        let v = raw_verdict(&f, &mut steer(0.0));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        let dip = frame(|x| Some(if (80..120).contains(&x) { 32 } else { 30 }));
        assert_eq!(raw_verdict(&dip, &mut on()).decision, Decision::Forward);
        // On a floor whose line scatters by a row from column to column
        // (smooth only beside the stretch), the same step does not stand
        // out of the scatter.
        let rough = frame(|x| {
            Some(match x {
                80..120 => 28,
                70..80 | 120..130 => 30,
                _ => 29 + 2 * (x % 2),
            })
        });
        let v = raw_verdict(&rough, &mut on());
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
    }

    #[test]
    fn more_steps_than_one_scan_holds_are_all_obstacles() {
        // Floor columns on a line at row 30, two of every six a row nearer
        // (up): 34 steps of two columns, more than the 32 one scan of
        // `raised_steps` collects. Each is marked; no other column is.
        let mut cl = std::vec![Class::Floor; 200];
        let rows: std::vec::Vec<f32> = (0..200)
            .map(|x| if x % 6 < 2 { 29.0 } else { 30.0 })
            .collect();
        let floor = [30.0f32; 200];
        let moved = raised_steps(&mut cl, &rows, &floor, 0.8, 2, true);
        assert_eq!(moved, 2 * 34);
        for (x, c) in cl.iter().enumerate() {
            assert_eq!(*c == Class::Near, x % 6 < 2, "column {x}");
        }
    }

    #[test]
    fn obstacle_in_corridor_turns_to_the_freer_side() {
        // Displaced up (nearer) over 70..130, and missing over 150..200.
        let v = decide_frame(&frame(|x| match x {
            70..130 => Some(15),
            150.. => None,
            _ => Some(35),
        }));
        assert_eq!(v.decision, Decision::Left, "{v:?}");
        assert!(v.corridor_blocked);
        let g = v.gaps[0];
        assert_eq!((g.left, g.right, g.kind), (70, 130, GapKind::Obstacle));
        assert_eq!(v.gaps[1].kind, GapKind::Hole);
        assert_eq!(v.gaps[1].row, None);
    }

    #[test]
    fn the_floor_beside_a_gap_is_not_a_sides_free_floor() {
        // A box over 70..90 (corridor 60..140, centre 100): 20 of the left
        // half's 100 columns, and the edge_spread floor columns beside
        // each end, are not its free floor. Without those, 0.8 against 1.0
        // would miss the side margin (0.2) by nothing and stop.
        let v = decide_frame(&frame(|x| {
            Some(if (70..90).contains(&x) { 15 } else { 35 })
        }));
        assert_eq!(spans(&v), [(70, 90, GapKind::Obstacle)]);
        let edges = 2.0 * edge_spread(W as u16) as f32;
        assert_eq!(v.free_left, (100.0 - 20.0 - edges) / 100.0, "{v:?}");
        assert_eq!(v.free_right, 1.0);
        assert_eq!((v.decision, v.reason), (Decision::Right, Reason::Blocked));
    }

    #[test]
    fn edge_columns_count_each_floor_column_once() {
        use Class::{Floor, Missing, Near};
        let gap = |left, right| Gap {
            left,
            right,
            kind: GapKind::Obstacle,
            row: None,
            seen: 0,
        };
        let mut class = [Floor; 40];
        class[10..14].fill(Near);
        class[17..20].fill(Near);
        // Not floor beside the second gap's right end: not counted.
        class[20] = Missing;
        class[38..].fill(Near);
        let gaps = [gap(10, 14), gap(17, 20), gap(38, 40)];
        // Left of 16: 8, 9 and 14, 15 (15 is also before the second gap:
        // counted once); right: 16, 21 (20 is missing), 36, 37; the frame
        // ends at 40.
        assert_eq!(edge_columns(&class, &gaps, 16, 2), (4, 4));
        assert_eq!(edge_columns(&class, &[gap(0, 40)], 16, 2), (0, 0));
        assert_eq!(edge_columns(&class, &[], 16, 2), (0, 0));
        // One column: 9, 14 left; 16 and 37 right (20, missing, is the
        // only one beside the second gap's right end).
        assert_eq!(edge_columns(&class, &gaps, 16, 1), (2, 2));
        assert_eq!(edge_spread(200), 1);
        assert_eq!(edge_spread(640), 2);
        assert_eq!(edge_spread(1640), 5);
    }

    #[test]
    fn a_shifted_segment_does_not_cover_the_width() {
        // The thesis counts the displaced segment as line: forward. We don't.
        let v = decide_frame(&frame(|x| {
            if (80..120).contains(&x) {
                Some(10)
            } else {
                Some(40)
            }
        }));
        assert_ne!(v.decision, Decision::Forward);
        assert_eq!(v.reason, Reason::BothSidesBlocked);
    }

    #[test]
    fn obstacles_outside_the_corridor_never_turn() {
        let v = decide_frame(&frame(|x| if x < 40 { Some(10) } else { Some(40) }));
        assert_eq!(v.decision, Decision::Forward);
        assert_eq!(v.gaps.len(), 1);
    }

    #[test]
    fn no_line_is_stop() {
        let v = decide_frame(&frame(|_| None));
        assert_eq!((v.decision, v.reason), (Decision::Stop, Reason::NoLine));
    }

    #[test]
    fn a_hole_moves_the_line_down_and_blocks() {
        let v = decide_frame(&frame(|x| {
            if (90..110).contains(&x) {
                Some(52)
            } else {
                Some(30)
            }
        }));
        assert_ne!(v.decision, Decision::Forward);
        assert_eq!(v.gaps[0].kind, GapKind::Hole);
    }

    #[test]
    fn hysteresis_returns_to_forward_only_after_clear_frames() {
        let p = SteeringParams {
            hysteresis: Some(Hysteresis {
                to_forward: 3,
                swap_turn: 2,
            }),
            ..Default::default()
        };
        let mut st: Steering<W> = Steering::new(p);
        let clear = frame(|_| Some(35));
        let left = frame(|x| if x >= 90 { None } else { Some(35) });
        assert_eq!(verdict_of(&clear, &mut st).decision, Decision::Forward);
        assert_eq!(verdict_of(&left, &mut st).decision, Decision::Left); // at once
        assert_eq!(verdict_of(&clear, &mut st).reason, Reason::Holding);
        assert_eq!(verdict_of(&clear, &mut st).decision, Decision::Left);
        assert_eq!(verdict_of(&clear, &mut st).decision, Decision::Forward);
        let none = frame(|_| None);
        assert_eq!(verdict_of(&none, &mut st).decision, Decision::Stop); // at once
        assert_eq!(verdict_of(&clear, &mut st).decision, Decision::Stop); // held
        assert_eq!(verdict_of(&clear, &mut st).decision, Decision::Stop);
        assert_eq!(verdict_of(&clear, &mut st).decision, Decision::Forward);
        let right = frame(|x| if x < 110 { None } else { Some(35) });
        assert_eq!(verdict_of(&right, &mut st).decision, Decision::Right);
        assert_eq!(verdict_of(&left, &mut st).decision, Decision::Right); // held
        assert_eq!(verdict_of(&left, &mut st).decision, Decision::Left);
    }

    /// The verdict on `f` with the scores as they are (no smoothing, no
    /// ridge), so that a test draws exactly the segments it means.
    fn raw_verdict(f: &[u8], steering: &mut Steering<W>) -> Verdict {
        let c = raw_config(Threshold::Fixed(100));
        let mut d: Detector<W, 100, 200, 64> = Detector::new(c).unwrap();
        let s = d.process_frame(f, W, false).unwrap();
        steering.decide(d.profile(), &s, &c)
    }

    /// As [`raw_verdict`], with the automatic threshold primed from `f`.
    fn auto_verdict(f: &[u8], steering: &mut Steering<W>) -> Verdict {
        let c = raw_config(Threshold::Auto);
        let mut d: Detector<W, 100, 200, 64> = Detector::new(c).unwrap();
        let s = d.process_frame(f, W, true).unwrap();
        steering.decide(d.profile(), &s, &c)
    }

    /// The tests' grey `W × H` frames: the whole frame is the stripe, the
    /// corridor columns 60..140, the scores as they are (no smoothing, no
    /// ridge), with `threshold`.
    fn raw_config(threshold: Threshold) -> Config {
        let mut c = Config::new(W as u16, H as u16, PixelFormat::Gray8);
        c.stripe = Span::new(0, H as u16);
        c.corridor = Span::new(60, 140);
        c.threshold = threshold;
        c.smooth = 1;
        c.ridge = 0;
        c
    }

    /// A grey frame (20) with a peaked line: `line(x)` gives the row and
    /// the peak of column x (the rows either side score three quarters of
    /// it), or `None` for no laser there.
    fn peaked(line: impl Fn(usize) -> Option<(usize, u8)>) -> std::vec::Vec<u8> {
        let mut f = std::vec![20u8; W * H];
        for x in 0..W {
            if let Some((r, peak)) = line(x) {
                let flank = (peak as u32 * 3 / 4) as u8;
                f[(r - 1) * W + x] = flank;
                f[r * W + x] = peak;
                f[(r + 1) * W + x] = flank;
            }
        }
        f
    }

    #[test]
    fn a_line_too_faint_for_the_threshold_is_floor_along_the_floor_line() {
        // The line scores 200 (threshold 110: half-way from the floor's 20);
        // on a red rug over 80..120 the laser adds only 80.
        let rug = |row: usize, peak: u8| {
            peaked(move |x| {
                Some(if (80..120).contains(&x) {
                    (row, peak)
                } else {
                    (40, 200)
                })
            })
        };
        let st = |faint_floor| {
            Steering::new(SteeringParams {
                faint_floor,
                ..SteeringParams::default()
            })
        };
        let f = rug(40, 80);
        let v = auto_verdict(&f, &mut st(true));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        // No line segment there: without the rule, a hole in the corridor.
        let v = auto_verdict(&f, &mut st(false));
        assert!(v.corridor_blocked, "{v:?}");
        // Off the floor line, or not above half the threshold: not floor.
        for f in [rug(20, 80), rug(40, 50)] {
            let v = auto_verdict(&f, &mut st(true));
            assert!(v.corridor_blocked, "{v:?}");
        }
        // Peaks within the tolerance (2 rows) but spread across it, as
        // noise is: not a line.
        let f = peaked(|x| match x {
            80..120 => Some((if x % 8 < 4 { 38 } else { 42 }, 80)),
            _ => Some((40, 200)),
        });
        let v = auto_verdict(&f, &mut st(true));
        assert!(v.corridor_blocked, "{v:?}");
        // Beside a box (the line nearer over 110..120): the faint line
        // beside it is floor ([`faint_runs`]), the box is not.
        let f = peaked(|x| match x {
            80..110 => Some((40, 80)),
            110..120 => Some((20, 200)),
            _ => Some((40, 200)),
        });
        let v = auto_verdict(&f, &mut st(true));
        assert!(v.corridor_blocked, "{v:?}");
        assert_eq!(spans(&v), [(110, 120, GapKind::Obstacle)], "{v:?}");
        // A box's columns among faint ones, three quarters of the gap
        // faint, in stretches too short for `faint_runs`: the gap is not
        // taken for floor, faint peaks or not.
        let f = peaked(|x| match x {
            80..120 if x % 8 == 0 || x % 8 == 2 => Some((20, 200)),
            80..120 => Some((40, 80)),
            _ => Some((40, 200)),
        });
        let v = auto_verdict(&f, &mut st(true));
        assert!(v.corridor_blocked, "{v:?}");
        assert_eq!(spans(&v), [(80, 120, GapKind::Obstacle)], "{v:?}");
    }

    #[test]
    fn a_faint_floor_line_beside_a_bright_face_is_the_free_side() {
        // Calibrated at row 40. A white face square to the laser over
        // 70..200, nearer (row 30), returns 200; the floor's line over
        // 0..70 only 80. The face's columns are most of the width, so the
        // automatic threshold (half way up to the median peak: 110) is
        // above the floor's line, which shows only as each column's peak.
        let f = peaked(|x| {
            if x < 70 {
                Some((40, 80))
            } else {
                Some((30, 200))
            }
        });
        let mut st: Steering<W> = Steering::new(SteeringParams::default());
        st.set_prior(W as u16, |_| Some(40.0), PriorBand::uniform(3.0))
            .unwrap();
        let v = auto_verdict(&f, &mut st);
        // The left is free floor: turn there, not stop.
        assert_eq!(
            (v.decision, v.reason),
            (Decision::Left, Reason::Blocked),
            "{v:?}"
        );
        assert_eq!(spans(&v), [(70, 200, GapKind::Obstacle)], "{v:?}");
        // The same peaks spread across the tolerance, as noise is: no
        // floor, and no side to turn to.
        let f = peaked(|x| match x {
            0..70 => Some((if x % 8 < 4 { 38 } else { 42 }, 80)),
            _ => Some((30, 200)),
        });
        let v = auto_verdict(&f, &mut st);
        assert_eq!(v.decision, Decision::Stop, "{v:?}");
    }

    #[test]
    fn the_laser_past_a_drops_edge_is_a_hole_though_the_edge_still_shows() {
        // The floor's line at row 40 (200). Over 80..120 the floor ends
        // inside the sheet's footprint: most of the light falls past the
        // edge onto the drop's bottom, farther (down, the laser above the
        // camera: row 50, 250), and the edge keeps a fainter piece of the
        // footprint's near part, `edge` (150: more than half as bright).
        let drop = |far: usize, edge: usize| {
            let mut f = peaked(|x| {
                Some(if (80..120).contains(&x) {
                    (edge, 150)
                } else {
                    (40, 200)
                })
            });
            for x in 80..120 {
                f[(far - 1) * W + x] = 187;
                f[far * W + x] = 250;
                f[(far + 1) * W + x] = 187;
            }
            f
        };
        let st = || Steering::new(SteeringParams::default());
        // The piece two rows nearer than the floor line (the tolerance):
        // a hole, not floor under a brighter stripe.
        let v = raw_verdict(&drop(50, 38), &mut st());
        assert!(v.corridor_blocked, "{v:?}");
        assert_eq!(spans(&v), [(80, 120, GapKind::Hole)], "{v:?}");
        // The line going on along the floor line under a thin red strip
        // beyond it, or under one in front of it: floor.
        for f in [drop(50, 40), drop(30, 40)] {
            let v = raw_verdict(&f, &mut st());
            assert_eq!(v.decision, Decision::Forward, "{v:?}");
        }
    }

    #[test]
    fn a_line_that_goes_on_under_a_brighter_stripe_is_floor() {
        // The line at row 40 (200); over 80..120 a thin red strip on the
        // floor at row 25 (250) outshines it, and the line there is weaker
        // (120): less than half the strip, as thin as it, but above the
        // threshold (100), so each column's runner-up.
        let striped = |line: &dyn Fn(usize) -> Option<usize>| {
            let mut f = peaked(|x| {
                Some(match x {
                    80..120 => (line(x)?, 120),
                    _ => (40, 200),
                })
            });
            for x in 80..120 {
                f[24 * W + x] = 187;
                f[25 * W + x] = 250;
                f[26 * W + x] = 187;
            }
            f
        };
        let st = |faint_floor| {
            Steering::new(SteeringParams {
                faint_floor,
                ..SteeringParams::default()
            })
        };
        let f = striped(&|_| Some(40));
        let v = raw_verdict(&f, &mut st(true));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        // The strip is the columns' line: without the rule, an obstacle.
        let v = raw_verdict(&f, &mut st(false));
        assert!(v.corridor_blocked, "{v:?}");
        assert_eq!(v.gaps.first().map(|g| g.kind), Some(GapKind::Obstacle));
        // The runner-up off the floor line (tolerance: 2 rows), spread
        // across the tolerance as noise is, missing under a quarter of the
        // strip (a box there: the sheet cannot also light the floor behind
        // it), or just off the line under a tenth of it: an obstacle.
        let off = |_: usize| Some(44usize);
        let spread = |x: usize| Some(if x % 8 < 4 { 38 } else { 42 });
        let part = |x: usize| (x < 110).then_some(40);
        let stray = |x: usize| Some(if x < 116 { 40 } else { 43 });
        let lines: [&dyn Fn(usize) -> Option<usize>; 4] = [&off, &spread, &part, &stray];
        for line in lines {
            let v = raw_verdict(&striped(line), &mut st(true));
            assert!(v.corridor_blocked, "{v:?}");
        }
    }

    /// A line at row `on` over the columns `span`, at `off` elsewhere.
    fn lifted(span: core::ops::Range<usize>, on: usize, off: usize) -> std::vec::Vec<u8> {
        frame(|x| Some(if span.contains(&x) { on } else { off }))
    }

    /// A steering calibrated on a level floor whose line is at `row`.
    fn calibrated(row: f32, band: f32) -> Steering<W> {
        let mut st = Steering::new(SteeringParams::default());
        st.set_prior(W as u16, |_| Some(row), PriorBand::uniform(band))
            .unwrap();
        st
    }

    #[test]
    fn a_faint_line_under_a_bright_band_is_the_floor() {
        // A red decal, 12 rows thick and brighter than the laser, above
        // the line in the corridor; the laser (faint) goes on under it.
        let mut f = frame(|_| Some(40));
        for x in 0..W {
            for y in 40..43 {
                f[y * W + x] = 110;
            }
            if (80..120).contains(&x) {
                for y in 10..22 {
                    f[y * W + x] = 250;
                }
            }
        }
        let v = raw_verdict(&f, &mut Steering::new(SteeringParams::default()));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        // The same band over a box face, where only specks of the floor
        // line show (every fourth column): not a line, so blocked.
        for x in 80..120 {
            if x % 4 != 0 {
                for y in 40..43 {
                    f[y * W + x] = 20;
                }
            }
        }
        let v = raw_verdict(&f, &mut Steering::new(SteeringParams::default()));
        assert!(v.corridor_blocked, "{v:?}");
    }

    #[test]
    fn floor_on_both_sides_of_a_wide_box_is_the_floor() {
        // Calibrated at row 31, within 4.5 rows for pitch and roll. This
        // frame is pitched: the floor is 4 rows farther (down), on both
        // sides of a box that brings the line back to the calibrated row,
        // so the box is both closer to the calibration and wider than the
        // floor on its two sides together.
        let f = lifted(45..155, 30, 34);
        let v = raw_verdict(&f, &mut calibrated(31.0, 4.5));
        assert!(v.corridor_blocked, "{v:?}");
        assert_eq!(v.decision, Decision::Stop, "{v:?}");
        // With floor on one side only, the wide stretch at the calibrated
        // row is the floor and the other a hole (outside the corridor).
        let f = frame(|x| if x >= 45 { Some(30) } else { Some(34) });
        let v = raw_verdict(&f, &mut calibrated(31.0, 4.5));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        assert_eq!(v.gaps.first().map(|g| g.kind), Some(GapKind::Hole), "{v:?}");
    }

    #[test]
    fn a_face_across_most_of_the_view_with_the_floor_beyond_it_is_not_driven_into() {
        // Calibrated at row 30, within 8 rows for pitch. A box face 6 rows
        // nearer (up) covers columns 20.. and the corridor; the floor
        // shows only at the left end, 6 rows farther. Each line is within
        // the band; they are 12 rows (more than the band) apart, and the
        // face is no closer to the calibration than the floor. Taken for
        // the floor, the face is driven into.
        let f = frame(|x| Some(if x < 20 { 36 } else { 24 }));
        for f in [f.clone(), mirrored(&f)] {
            let v = raw_verdict(&f, &mut calibrated(30.0, 8.0));
            assert!(v.corridor_blocked, "{v:?}");
            assert_ne!(v.decision, Decision::Forward, "{v:?}");
            let mut off = calibrated(30.0, 8.0);
            off.params.far_floor_step = 0.0;
            assert_eq!(raw_verdict(&f, &mut off).decision, Decision::Forward);
        }
        // The floor at the calibrated row with a hole's bottom at the band's
        // far edge beside it, 8 rows farther: the floor is not nearer than
        // the calibration, so it is the floor.
        let f = frame(|x| Some(if x < 20 { 38 } else { 30 }));
        let v = raw_verdict(&f, &mut calibrated(30.0, 8.0));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        // A face nearer by less than the band than the floor beyond it is
        // left to the rest of the rule (a floor pitched towards the robot
        // and a hole beside it look the same).
        let f = frame(|x| Some(if x < 20 { 34 } else { 27 }));
        let v = raw_verdict(&f, &mut calibrated(30.0, 8.0));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
    }

    #[test]
    fn a_box_beside_a_tilted_floor_does_not_make_the_calibrated_row_floor() {
        // Calibrated at row 32 (the line's centre), within 8 rows. This
        // frame is pitched and rolled: the floor runs from row 21 to 35,
        // 4 rows nearer than the calibration in the middle, and a box at
        // the right end brings the line to row 31, back near the
        // calibrated row. The calibrated row is farther than the floor in
        // the middle and closer to the calibration, with support of its
        // own (the box): but that support is nearer than the floor where
        // it is, so it is an obstacle on the floor, not the floor beside
        // one.
        let f = frame(|x| {
            Some(if x >= 185 {
                30
            } else {
                (20.0 + 14.0 * x as f32 / 199.0).round() as usize
            })
        });
        let v = raw_verdict(&f, &mut calibrated(32.0, 8.0));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        assert_eq!(
            v.gaps
                .iter()
                .map(|g| (g.left, g.kind))
                .collect::<std::vec::Vec<_>>(),
            [(185, GapKind::Obstacle)],
            "{v:?}"
        );
    }

    #[test]
    fn rolled_floor_on_both_sides_of_a_wide_box_is_the_floor() {
        // Calibrated at the box's row (21, the line's centre), within 13
        // rows. The robot is pitched and rolled: the floor runs from row
        // 29 to 37 on both sides of a box over 45..155 that brings the
        // line back to the calibrated row. No line through two points a
        // third of the width apart lies on the floor, and no flat shift
        // of the calibration explains both sides: only a line through
        // points two thirds apart does.
        let f = frame(|x| {
            Some(if (45..155).contains(&x) {
                20
            } else {
                (28.0 + 8.0 * x as f32 / 199.0).round() as usize
            })
        });
        let v = raw_verdict(&f, &mut calibrated(21.0, 13.0));
        assert!(v.corridor_blocked, "{v:?}");
        assert_eq!(v.decision, Decision::Stop, "{v:?}");
        assert_eq!(spans(&v), [(45, 155, GapKind::Obstacle)], "{v:?}");
    }

    #[test]
    fn floor_on_both_sides_of_a_wide_hole_is_the_floor() {
        // Calibrated at row 31; the floor is there on both sides of a hole
        // whose bottom shows the line 4 rows farther (down), over more
        // columns than the floor.
        let f = lifted(45..155, 34, 30);
        let v = raw_verdict(&f, &mut calibrated(31.0, 4.5));
        assert!(v.corridor_blocked, "{v:?}");
        assert_eq!(v.gaps.first().map(|g| g.kind), Some(GapKind::Hole), "{v:?}");
    }

    /// Calibrated flat at row 30 with `band`.
    fn calibrated_with(band: PriorBand) -> Steering<W> {
        let mut st = Steering::new(SteeringParams::default());
        st.set_prior(W as u16, |_| Some(30.0), band).unwrap();
        st
    }

    #[test]
    fn a_roll_is_held_to_the_ends_band_and_a_shift_to_the_middle_one() {
        // The robot rolled: the line turns about the middle, 8 rows up at
        // the left end and 8 down at the right.
        let rolled = frame(|x| Some((30.0 + 8.0 * (x as f32 - 100.0) / 100.0).round() as usize));
        let narrow = PriorBand::uniform(3.0);
        let wide_ends = PriorBand {
            middle: 3.0,
            ends: 10.0,
        };
        let v = raw_verdict(&rolled, &mut calibrated_with(wide_ends));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        let v = raw_verdict(&rolled, &mut calibrated_with(narrow));
        assert!(v.corridor_blocked, "{v:?}");
        // A wall across the view: the line 6 rows nearer everywhere. Only
        // the middle's band can take it for a pitch, however wide the ends.
        let wall = frame(|_| Some(24));
        let wide_ends = PriorBand {
            middle: 3.0,
            ends: 20.0,
        };
        let v = raw_verdict(&wall, &mut calibrated_with(wide_ends));
        assert_eq!(v.decision, Decision::Stop, "{v:?}");
        assert_eq!(
            v.gaps.first().map(|g| g.kind),
            Some(GapKind::Obstacle),
            "{v:?}"
        );
        // A band wide enough in the middle cannot tell it from a pitch.
        let v = raw_verdict(&wall, &mut calibrated_with(PriorBand::uniform(8.0)));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
    }

    #[test]
    fn a_band_from_tilt_limits() {
        // 1000 rows per radian, 0.02 rad of pitch, 0.03 of roll, the ends
        // at tan = 0.6: 20 rows in the middle, 18 at the ends.
        let b = PriorBand::from_tilt(-1000.0, 0.02, 0.03, 0.6, 4.0);
        assert!(
            (b.middle - 20.0).abs() < 1e-3 && (b.ends - 18.0).abs() < 1e-3,
            "{b:?}"
        );
        // A build whose line hardly moves: never below the floor.
        let b = PriorBand::from_tilt(100.0, 0.02, 0.03, 0.6, 4.0);
        assert_eq!(b, PriorBand::uniform(4.0));
        // No sensitivity known: a band the prior refuses, not the floor.
        let b = PriorBand::from_tilt(f32::NAN, 0.02, 0.03, 0.6, 4.0);
        let mut st: Steering<W> = Steering::new(SteeringParams::default());
        assert_eq!(
            st.set_prior(W as u16, |_| Some(30.0), b),
            Err(PriorError::Band)
        );
        let half = PriorBand {
            middle: 5.0,
            ends: 0.0,
        };
        assert_eq!(
            st.set_prior(W as u16, |_| Some(30.0), half),
            Err(PriorError::Band)
        );
    }

    #[test]
    fn a_band_for_a_geometry_covers_every_tilt_within_the_limits() {
        // Simulated scene 1/66's build: camera 142 mm over a laser at 57,
        // the line 327 mm out at row 383 of 480, f = 530 px (62.2°).
        let g = FloorGeometry::from_floor_row(142.4, 56.8, 326.6, 530.5, 240.0, 383.3).unwrap();
        let (pitch, roll, u) = (0.02f32, 0.03f32, 320.0 / 530.5);
        let b = PriorBand::for_geometry(&g, 640, 480, pitch, roll);
        let row = |d: f32| g.pitched_floor_row(d).unwrap();
        // Every pitch and roll within the limits, on a grid: the middle
        // within `middle`, the end columns (pitched `u · roll` more or less)
        // within `ends` of the middle.
        let mut worst_end = 0.0f32;
        for i in -10..=10 {
            let p = pitch * i as f32 / 10.0;
            assert!((row(p) - row(0.0)).abs() <= b.middle + 1e-3, "{p} {b:?}");
            for j in -10..=10 {
                let r = roll * j as f32 / 10.0;
                let end = (row(p + u * r) - row(p)).abs();
                assert!(end <= b.ends + 1e-3, "{p} {r}: {end} {b:?}");
                worst_end = worst_end.max(end);
            }
        }
        // Tight: the worst tilt on the grid reaches the band.
        assert!(b.ends - worst_end < 1e-3, "{worst_end} {b:?}");
        // The linear band falls short at the ends: the line moves faster
        // when the sheet meets the floor nearer.
        let k = g.pitch_rows_per_radian().unwrap();
        let linear = PriorBand::from_tilt(k, pitch, roll, u, 4.8);
        assert!(b.ends > linear.ends + 0.3, "{b:?} {linear:?}");
        // A sheet that misses the floor within the limits: refused.
        let grazing =
            FloorGeometry::from_floor_row(142.4, 56.8, 3000.0, 530.5, 240.0, 250.0).unwrap();
        let b = PriorBand::for_geometry(&grazing, 640, 480, 0.05, roll);
        let mut st: Steering<W> = Steering::new(SteeringParams::default());
        assert_eq!(
            st.set_prior(W as u16, |_| Some(30.0), b),
            Err(PriorError::Band)
        );
    }

    #[test]
    fn a_box_a_little_nearer_is_not_averaged_into_the_floor() {
        // Floor at the calibrated row 36; a box over 60..140 brings the
        // line 3 rows nearer: 1.5 tolerances. A fit that took it in would
        // lift the floor toward it until it passed for floor.
        let f = lifted(60..140, 32, 35);
        let v = raw_verdict(&f, &mut calibrated(36.0, 4.0));
        assert!(v.corridor_blocked, "{v:?}");
        let g = v.gaps.first().map(|g| (g.left, g.right, g.kind));
        assert_eq!(g, Some((60, 140, GapKind::Obstacle)), "{v:?}");
    }

    #[test]
    fn lens_bow_is_still_floor() {
        // 6 rows of bow across the width, as a real wide lens shows.
        let v = decide_frame(&frame(|x| {
            let u = (x as f32 - 100.0) / 100.0;
            Some((36.0 - 6.0 * u * u) as usize)
        }));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
    }

    /// A steering calibrated on frame `f` (threshold 100, no smoothing or
    /// ridge), and what the calibration said.
    fn calibrated_on(f: &[u8]) -> (Steering<W>, Result<(), PriorError>) {
        calibrated_by(f, SteeringParams::default(), PriorBand::uniform(4.0))
    }

    /// As [`calibrated_on`], with steering `params` and `band`.
    fn calibrated_by(
        f: &[u8],
        params: SteeringParams,
        band: PriorBand,
    ) -> (Steering<W>, Result<(), PriorError>) {
        let mut c = Config::new(W as u16, H as u16, PixelFormat::Gray8);
        c.stripe = Span::new(0, H as u16);
        c.threshold = Threshold::Fixed(100);
        c.smooth = 1;
        c.ridge = 0;
        let mut d: Detector<W, 100, 200, 64> = Detector::new(c).unwrap();
        let s = d.process_frame(f, W, false).unwrap();
        let mut st = Steering::new(params);
        let r = st.calibrate(d.profile(), &s, &c, band);
        (st, r)
    }

    /// `f` mirrored left to right.
    fn mirrored(f: &[u8]) -> std::vec::Vec<u8> {
        f.chunks(W)
            .flat_map(|row| row.iter().rev().copied())
            .collect()
    }

    #[test]
    fn a_box_across_the_corridor_with_short_floor_either_side_is_an_obstacle() {
        // Without a calibration. A tilted floor (row 30 + x/10) seen in two
        // stretches of 62 columns, each under a third of the 200, either
        // side of a box face nearer (row 24) across the corridor. Lines
        // through points a third of the width apart joined the face to
        // itself or to the floor, never the floor to itself: the floor was
        // a steep line from the face down to the left-hand stretch, that
        // stretch an obstacle, the right-hand one a hole and a third of
        // the face floor.
        let f = peaked(|x| {
            Some(match x {
                62..138 => (24, 110),
                _ => (30 + x / 10, 110),
            })
        });
        for f in [f.clone(), mirrored(&f)] {
            let v = raw_verdict(&f, &mut Steering::new(SteeringParams::default()));
            assert_eq!(spans(&v), [(62, 138, GapKind::Obstacle)], "{v:?}");
            assert_ne!(v.decision, Decision::Forward, "{v:?}");
        }
    }

    #[test]
    fn the_floor_beside_a_wide_box_is_the_farther_line_with_most_floor_of_its_own() {
        // Calibrated at row 30 (band 8). Pitched, the floor is at row 27;
        // a box 5 rows nearer covers 120 of the 200 columns (the
        // best-supported line), and a short red mark on the floor's right
        // end happens to lie at the calibrated row. Both are farther than
        // the box and closer to the calibration; the mark is closer still,
        // but 10 columns against the floor's 70. The floor tolerance is
        // a row, so that no line crossing from the box's face to the floor
        // explains more than the box (at 2 rows one does, in 200 columns).
        let params = SteeringParams {
            floor_tolerance: Some(1.0),
            ..SteeringParams::default()
        };
        let cal = peaked(|_| Some((30, 110)));
        let (mut st, r) = calibrated_by(&cal, params, PriorBand::uniform(8.0));
        r.unwrap();
        let f = peaked(|x| {
            Some(match x {
                0..120 => (22, 110),
                180..190 => (30, 110),
                _ => (27, 110),
            })
        });
        let v = raw_verdict(&f, &mut st);
        assert_eq!(
            spans(&v),
            [(0, 120, GapKind::Obstacle), (180, 190, GapKind::Hole)],
            "{v:?}"
        );
        assert_eq!(v.decision, Decision::Right, "{v:?}");
    }

    #[test]
    fn a_rolled_floor_on_both_sides_of_a_wide_box_is_one_line() {
        // Calibrated level (row 30, band 8 rows); the robot has rolled, so
        // the floor runs from row 26 to 34. A box 80 columns wide in the
        // middle, its face 15 rows nearer (outside the band), leaves 60
        // columns of floor on either side: no two floor points a third of
        // the width apart lie on the same side, and a level line through
        // the left floor explains as much as any shorter candidate.
        let cal = peaked(|_| Some((30, 110)));
        let params = SteeringParams::default();
        let (mut st, r) = calibrated_by(&cal, params, PriorBand::uniform(8.0));
        r.unwrap();
        let tilted = |x: usize| 26 + x / 25;
        let f = peaked(|x| {
            Some(if (60..140).contains(&x) {
                (15, 110)
            } else {
                (tilted(x), 110)
            })
        });
        let v = raw_verdict(&f, &mut st);
        // The floor on both sides is one rolled line: only the box is a
        // gap, and the sides are equally free.
        assert_eq!(spans(&v), [(60, 140, GapKind::Obstacle)], "{v:?}");
        assert_eq!(v.decision, Decision::Stop, "{v:?}");
        // Without the box the rolled floor is clear.
        let mut st = calibrated_by(&cal, params, PriorBand::uniform(8.0)).0;
        let v = raw_verdict(&peaked(|x| Some((tilted(x), 110))), &mut st);
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
    }

    #[test]
    fn a_faint_floor_line_as_bright_as_the_calibrations_holds_the_fit() {
        // Calibrated on a floor whose line (row 40) peaks at 120, with a
        // band of 12 rows. A face over 40..200, 10 rows nearer (within the
        // band) and 200 bright (less than twice the calibration's: the
        // face-brightness rule does not see it), sets the automatic
        // threshold at 110; the floor's line over 0..40 peaks at 100 and
        // shows only as the columns' peaks.
        let floor = peaked(|_| Some((40, 120)));
        let face = |floor_line: &dyn Fn(usize) -> usize| {
            peaked(|x| {
                Some(if x < 40 {
                    (floor_line(x), 100)
                } else {
                    (30, 200)
                })
            })
        };
        let calibrated = |faint_floor: bool| {
            let params = SteeringParams {
                faint_floor,
                ..SteeringParams::default()
            };
            let (st, r) = calibrated_by(&floor, params, PriorBand::uniform(12.0));
            r.unwrap();
            assert_eq!(st.prior_peak(10), Some(120));
            st
        };
        let f = face(&|_| 40);
        // Its peaks are points: the floor beside the face, farther and on
        // the calibration, is the floor, the face an obstacle, the left free.
        let v = auto_verdict(&f, &mut calibrated(true));
        assert_eq!(spans(&v), [(40, 200, GapKind::Obstacle)], "{v:?}");
        assert_eq!(v.decision, Decision::Left, "{v:?}");
        // Without them the fit has only the face, takes it for a pitched
        // floor, and the robot drives into it.
        let v = auto_verdict(&f, &mut calibrated(false));
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        // Peaks that jump from column to column are noise, not a line: they
        // do not move the fit off the face.
        let f = face(&|x| [36, 40, 44][x % 3]);
        let v = auto_verdict(&f, &mut calibrated(true));
        let fl = v.floor.expect("a floor");
        assert!(libm::fabsf(fl.row(100.0) - 30.0) < 1.0, "{v:?}");
        // Nor do peaks under three quarters of the calibration's.
        let dim = peaked(|x| Some(if x < 40 { (40, 85) } else { (30, 200) }));
        let v = auto_verdict(&dim, &mut calibrated(true));
        let fl = v.floor.expect("a floor");
        assert!(libm::fabsf(fl.row(100.0) - 30.0) < 1.0, "{v:?}");
    }

    #[test]
    fn faint_points_are_no_line_of_their_own() {
        // Calibrated on a line at row 40 peaking at 120. In a stream the
        // automatic threshold comes from the frame before: after a frame
        // whose line peaks at 200 it is 110, and the next frame's line,
        // at 100, has no segment anywhere. Its peaks are as bright as
        // three quarters of the calibration's, but with no segment there
        // is no line: stop (DESIGN.md §3), as without a calibration.
        let floor = peaked(|_| Some((40, 120)));
        let (mut st, r) =
            calibrated_by(&floor, SteeringParams::default(), PriorBand::uniform(12.0));
        r.unwrap();
        let c = raw_config(Threshold::Auto);
        let mut d: Detector<W, 100, 200, 64> = Detector::new(c).unwrap();
        d.process_frame(&peaked(|_| Some((40, 200))), W, true)
            .unwrap();
        let s = d
            .process_frame(&peaked(|_| Some((40, 100))), W, false)
            .unwrap();
        assert_eq!(s.line_columns, 0, "{s:?}");
        assert_eq!(d.profile().peak(100).map(|k| k.score), Some(100));
        let v = st.decide(d.profile(), &s, &c);
        assert_eq!(
            (v.decision, v.reason),
            (Decision::Stop, Reason::NoLine),
            "{v:?}"
        );
    }

    #[test]
    fn a_bright_face_taken_for_a_tilted_floor_is_an_obstacle() {
        // Calibrated on a floor whose line (row 30) peaks at 110, with a
        // band of 8 rows: a pitch may move the line that far.
        let calibrate_with = |params: SteeringParams| {
            let floor = peaked(|_| Some((30, 110)));
            let (st, r) = calibrated_by(&floor, params, PriorBand::uniform(8.0));
            r.unwrap();
            assert_eq!(st.prior_peak(100), Some(110));
            st
        };
        let calibrate = |face_brightness: f32| {
            calibrate_with(SteeringParams {
                face_brightness,
                ..SteeringParams::default()
            })
        };
        let on = || calibrate(SteeringParams::default().face_brightness);
        // A wall across the view, 6 rows nearer: within the band, so the
        // fit takes it for a pitched floor, but 2.1 times as bright.
        let wall = peaked(|_| Some((24, 230)));
        let v = raw_verdict(&wall, &mut on());
        assert_eq!(v.decision, Decision::Stop, "{v:?}");
        assert_eq!(spans(&v), [(0, W as u16, GapKind::Obstacle)], "{v:?}");
        let v = raw_verdict(&wall, &mut calibrate(0.0));
        assert_eq!(v.decision, Decision::Forward, "off: {v:?}");
        // A pitched floor: as far, its line a little brighter.
        let v = raw_verdict(&peaked(|_| Some((24, 150))), &mut on());
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        // A brighter floor where the calibration's was: not displaced.
        let v = raw_verdict(&peaked(|_| Some((30, 230))), &mut on());
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        // A hole's far wall square to the laser, farther: a hole.
        let v = raw_verdict(&peaked(|_| Some((36, 230))), &mut on());
        assert_eq!(spans(&v), [(0, W as u16, GapKind::Hole)], "{v:?}");
        // A bright face over part of the view, the fit on the floor beside
        // it: only the face's columns are marked, by the step rule or this
        // one.
        let part = peaked(|x| Some(if x < 120 { (24, 230) } else { (30, 110) }));
        let v = raw_verdict(&part, &mut on());
        assert_eq!(spans(&v), [(0, 120, GapKind::Obstacle)], "{v:?}");
        assert_eq!(v.decision, Decision::Right, "{v:?}");
        // A clipped line (from 240 up in luma) is brighter than its peak
        // says. With the exposure locked (the default) its peak is a lower
        // bound: at 250 against 110, a face. With auto exposure it may be
        // the floor's own line in a darker room than the calibration's: no
        // comparison.
        let clipped = peaked(|_| Some((24, 250)));
        let v = raw_verdict(&clipped, &mut on());
        assert_eq!(spans(&v), [(0, W as u16, GapKind::Obstacle)], "{v:?}");
        let mut free = calibrate_with(SteeringParams {
            locked_exposure: false,
            ..SteeringParams::default()
        });
        let v = raw_verdict(&clipped, &mut free);
        assert_eq!(v.decision, Decision::Forward, "auto exposure: {v:?}");
        // Short of twice the calibration's, clipped or not: no face.
        let v = raw_verdict(&peaked(|_| Some((24, 210))), &mut on());
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
        // Without the calibration's peaks (a prior set by rows alone) the
        // rule has nothing to compare with.
        let mut st = Steering::new(SteeringParams::default());
        st.set_prior(W as u16, |_| Some(31.0), PriorBand::uniform(8.0))
            .unwrap();
        assert_eq!(st.prior_peak(100), None);
        assert_eq!(raw_verdict(&wall, &mut st).decision, Decision::Forward);
        assert_eq!(
            st.set_prior_peaks(W as u16 - 1, |_| Some(110)),
            Err(PriorError::Width)
        );
        st.set_prior_peaks(W as u16, |_| Some(110)).unwrap();
        assert_eq!(raw_verdict(&wall, &mut st).decision, Decision::Stop);
    }

    /// An RGB24 frame of dark grey (20) with a red line: `line(x)` gives
    /// the row and colour of column x; the rows either side are three
    /// quarters of the way from the grey to it.
    fn red_line(line: impl Fn(usize) -> Option<(usize, [u8; 3])>) -> std::vec::Vec<u8> {
        let mut f = std::vec![20u8; W * H * 3];
        for x in 0..W {
            if let Some((r, c)) = line(x) {
                let flank = c.map(|v| 20 + ((v as u32 - 20) * 3 / 4) as u8);
                for (y, px) in [(r - 1, flank), (r, c), (r + 1, flank)] {
                    f[(y * W + x) * 3..(y * W + x) * 3 + 3].copy_from_slice(&px);
                }
            }
        }
        f
    }

    #[test]
    fn a_clipped_red_line_is_compared_only_with_an_unclipped_calibration() {
        let mut c = Config::new(W as u16, H as u16, PixelFormat::Rgb24);
        c.stripe = Span::new(0, H as u16);
        c.corridor = Span::new(60, 140);
        c.channel = crate::Channel::Redness;
        c.threshold = Threshold::Fixed(40);
        c.smooth = 1;
        c.ridge = 0;
        let scores = |f: &[u8]| {
            let mut d: Detector<W, 100, 200, 64> = Detector::new(c).unwrap();
            let s = d.process_frame(f, W * 3, false).unwrap();
            (d, s)
        };
        let calibrated = |colour: [u8; 3], params: SteeringParams| {
            let (d, s) = scores(&red_line(|_| Some((30, colour))));
            let mut st = Steering::new(params);
            st.calibrate(d.profile(), &s, &c, PriorBand::uniform(8.0))
                .unwrap();
            st
        };
        let judge = |f: &[u8], st: &mut Steering<W>| {
            let (d, s) = scores(f);
            st.decide(d.profile(), &s, &c)
        };
        let free = SteeringParams {
            locked_exposure: false,
            ..SteeringParams::default()
        };
        // A wall across the view, 6 rows nearer (within the band), its line
        // clipped: redness 200 (the knee's score at red 255 is 126), where
        // the calibration's line scored 80 without clipping.
        let wall = red_line(|_| Some((24, [255, 55, 55])));
        let mut st = calibrated([180, 100, 100], SteeringParams::default());
        assert_eq!(st.prior_peak(100), Some(80));
        let v = judge(&wall, &mut st);
        assert_eq!(
            spans(&v),
            [(0, W as u16, GapKind::Obstacle)],
            "locked: {v:?}"
        );
        let v = judge(&wall, &mut calibrated([180, 100, 100], free));
        assert_eq!(v.decision, Decision::Forward, "auto exposure: {v:?}");
        // A calibration whose line clipped (redness 100, from 96 up) says
        // nothing of how bright the floor's line is: a line at 210 is not
        // compared with it, locked or not.
        let mut st = calibrated([200, 100, 100], SteeringParams::default());
        assert_eq!(st.prior_peak(100), Some(100));
        let v = judge(&red_line(|_| Some((24, [255, 45, 45]))), &mut st);
        assert_eq!(v.decision, Decision::Forward, "{v:?}");
    }

    #[test]
    fn a_calibration_without_a_clear_line_is_refused() {
        // A laser hidden by a bright room: the strongest point of each
        // column lands anywhere, in little clusters of two or three columns
        // (which is what the usable-point filter keeps).
        let mut seed = 11u32;
        let rows: std::vec::Vec<usize> = (0..W / 3 + 1)
            .map(|_| {
                seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
                2 + (seed >> 16) as usize % 50
            })
            .collect();
        let (st, e) = calibrated_on(&frame(|x| Some(rows[x / 3])));
        assert!(
            matches!(e, Err(PriorError::Scattered { rows }) if rows >= 2),
            "{e:?}"
        );
        assert_eq!(st.prior_row(0), None, "no prior from it");
        // A line curved like a pipe's, 12 rows from the middle to the ends,
        // is a line.
        let (_, r) = calibrated_on(&frame(|x| {
            let u = (x as f32 - 100.0) / 100.0;
            Some((40.0 - 12.0 * u * u).round() as usize)
        }));
        assert_eq!(r, Ok(()));
    }

    #[test]
    fn a_calibration_on_red_things_at_several_rows_is_refused() {
        // A bright room hides the line; red decals 25 columns wide, each at
        // its own row, are the strongest in their columns. Each agrees with
        // its neighbours (no scatter about their own course), but no floor
        // line runs through them (scene 6/339's calibration was such a
        // "floor", from row 4 to row 399).
        let rows = [5usize, 40, 12, 50, 25, 3, 45, 30];
        let f = frame(|x| Some(rows[x / 25]));
        let (st, e) = calibrated_on(&f);
        assert!(
            matches!(e, Err(PriorError::OffLine { rows }) if rows >= 10),
            "{e:?}"
        );
        assert_eq!(st.prior_row(0), None, "no prior from it");
        assert!(e.is_err_and(|e| std::format!("{e}").contains("rows about any smooth floor")));
        // A line with two such decals on it, a fifth of the width, is a
        // line: they are dropped.
        let (st, r) = calibrated_on(&frame(|x| match x {
            30..50 => Some(5),
            120..140 => Some(50),
            _ => Some(30),
        }));
        assert_eq!(r, Ok(()));
        assert!(
            st.prior_row(40).is_some_and(|r| (r - 31.0).abs() < 1.5),
            "{:?}",
            st.prior_row(40)
        );
    }

    #[test]
    /// Calibrating past a red decal brighter than the line: the decal's
    /// columns do not pull the prior off the floor (before, the running
    /// median took a band wider than its window as the floor).
    fn calibration_ignores_a_red_thing_above_the_line() {
        let mut f = frame(|_| Some(40));
        for x in 70..110 {
            for y in 10..13 {
                f[y * W + x] = 250;
            }
        }
        let (st, r) = calibrated_on(&f);
        assert_eq!(r, Ok(()));
        for x in 0..W as u16 {
            let r = st.prior_row(x).unwrap();
            assert!((r - 41.0).abs() < 0.5, "column {x}: prior {r}");
        }
    }

    proptest::proptest! {

        /// `edge_columns` counts exactly the floor columns within
        /// `spread` of a gap's end, each once, on its side of the centre:
        /// never more than a side's floor.
        #[test]
        fn edge_columns_are_the_floor_beside_the_gaps(
            floor in proptest::collection::vec(proptest::prelude::any::<bool>(), 0..300),
            centre in 0u16..320,
            spread in 0u16..6,
        ) {
            let class: std::vec::Vec<Class> = floor
                .iter()
                .map(|&f| if f { Class::Floor } else { Class::Near })
                .collect();
            // The gaps: every stretch of non-floor columns.
            let mut gaps = std::vec::Vec::new();
            let mut x = 0;
            while x < class.len() {
                let s = x;
                while x < class.len() && class[x] != Class::Floor {
                    x += 1;
                }
                if x > s {
                    gaps.push(Gap { left: s as u16, right: x as u16, kind: GapKind::Hole, row: None, seen: 0 });
                }
                x += 1;
            }
            let k = spread as usize;
            let near = |c: usize| gaps.iter().any(|g| {
                let (l, r) = (g.left as usize, g.right as usize);
                (c < l && l - c <= k) || (c >= r && c - r < k)
            });
            let (mut l, mut r, mut fl, mut fr) = (0u32, 0u32, 0u32, 0u32);
            for (c, cl) in class.iter().enumerate() {
                if *cl != Class::Floor {
                    continue;
                }
                let left = c < centre as usize;
                if left { fl += 1 } else { fr += 1 }
                if near(c) {
                    if left { l += 1 } else { r += 1 }
                }
            }
            let got = edge_columns(&class, &gaps, centre, spread);
            proptest::prop_assert_eq!(got, (l, r));
            proptest::prop_assert!(got.0 <= fl && got.1 <= fr);
        }
    }
}
