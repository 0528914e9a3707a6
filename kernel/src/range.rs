//! Range by triangulation: where the line sits in a column says how far
//! away the surface is.
//!
//! Two models, one per way of mounting the laser:
//!
//! * [`RangeModel`] — the 2010 rangefinder paper's: a laser parallel to the
//!   optical axis at baseline `h` from the camera. A surface at distance `D`
//!   puts the line `pfc` pixels from the image centre row, and
//!   `D = h / tan(pfc·rpc + ro)` with `rpc` radians per pixel and `ro` an
//!   alignment offset. [`fit_angle`] is the paper's least-squares fit of the
//!   angle `atan(h/D)` against `pfc`; [`fit_minimax`] fits the same two
//!   parameters to minimise the worst *relative distance* error, which is
//!   what a robot cares about (the angle fit lets far points go badly wrong:
//!   a small angle error there is a large distance error).
//! * [`FloorGeometry`] — a laser pitched down at the floor (the usual robot
//!   mount): camera height, laser height and pitch give the floor row, the
//!   distance of any displaced row and the height of the surface it hit.
//!
//! Both implement [`Ranging`], so [`column_distances`] turns a
//! [`LineProfile`] into a one-row range scan (`None` where there is no
//! line), and [`classify_gap`] says whether a stretch of columns is an
//! obstacle (line nearer than the floor), a hole or drop (farther, or gone),
//! or unknown.
//!
//! Distances are in the unit of `h` (millimetres throughout the project).
//! Nothing here allocates or panics; a reading that has no distance (the
//! angle is not in (0, π/2), or a degenerate model) is `None`, never a fake
//! 0 or −1.

use crate::line::LineProfile;

/// Which side of the camera the laser sits on, along the image's vertical
/// axis. It fixes the sign of `pfc`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum LaserSide {
    /// Laser above the camera: the line is above the centre row and climbs
    /// as the surface comes nearer (`pfc = centre_row − row`). This is the
    /// mount of the real calibration record.
    #[default]
    Above,
    /// Laser below the camera: `pfc = row − centre_row`.
    Below,
}

/// Which way the line moves in the image as the surface comes nearer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Parallax {
    /// Nearer surfaces put the line on a larger row (lower in the image):
    /// camera above the laser.
    NearerIsLower,
    /// Nearer surfaces put the line on a smaller row (higher in the image):
    /// camera below the laser.
    NearerIsHigher,
}

impl Parallax {
    /// Signed displacement of `row` from `floor_row` towards "nearer", in
    /// pixels: positive means nearer than the floor.
    #[inline]
    pub fn nearer_by(self, floor_row: f32, row: f32) -> f32 {
        match self {
            Parallax::NearerIsLower => row - floor_row,
            Parallax::NearerIsHigher => floor_row - row,
        }
    }
}

/// Anything that turns a line row into a distance.
pub trait Ranging {
    /// Distance of the surface that puts the line on `row` (sub-pixel,
    /// full-frame), or `None` when that row has no distance.
    fn distance(&self, row: f32) -> Option<f32>;
    /// Which way the line moves as surfaces come nearer.
    fn parallax(&self) -> Parallax;
}

/// The paper's model `D = h / tan(pfc·rpc + ro)`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RangeModel {
    /// Laser–camera baseline (mm).
    pub h: f32,
    /// Radians per pixel.
    pub rpc: f32,
    /// Alignment offset, radians.
    pub ro: f32,
    /// The image centre row (`image_height / 2`), from which `pfc` counts.
    pub centre_row: f32,
    /// Which side of the camera the laser is on.
    pub side: LaserSide,
}

impl RangeModel {
    /// A model with the laser above the camera.
    pub const fn new(h: f32, rpc: f32, ro: f32, centre_row: f32) -> Self {
        RangeModel {
            h,
            rpc,
            ro,
            centre_row,
            side: LaserSide::Above,
        }
    }

    /// Pixels of `row` from the centre row, positive on the laser's side.
    #[inline]
    pub fn pfc(&self, row: f32) -> f32 {
        match self.side {
            LaserSide::Above => self.centre_row - row,
            LaserSide::Below => row - self.centre_row,
        }
    }

    /// The row at which a surface at `distance` puts the line (the inverse
    /// of [`distance`](Ranging::distance)), `None` for a non-positive
    /// distance or a degenerate model.
    pub fn row_at(&self, distance: f32) -> Option<f32> {
        if !(distance > 0.0 && self.h > 0.0 && self.rpc != 0.0) {
            return None;
        }
        let pfc = (libm::atanf(self.h / distance) - self.ro) / self.rpc;
        let row = match self.side {
            LaserSide::Above => self.centre_row - pfc,
            LaserSide::Below => self.centre_row + pfc,
        };
        row.is_finite().then_some(row)
    }
}

impl Ranging for RangeModel {
    fn distance(&self, row: f32) -> Option<f32> {
        let angle = self.pfc(row) * self.rpc + self.ro;
        if !(angle > 0.0 && angle < core::f32::consts::FRAC_PI_2 && self.h > 0.0) {
            return None;
        }
        let d = self.h / libm::tanf(angle);
        (d.is_finite() && d > 0.0).then_some(d)
    }

    fn parallax(&self) -> Parallax {
        // Nearer means a larger pfc; with rpc > 0 that is away from the
        // centre on the laser's side.
        match (self.side, self.rpc >= 0.0) {
            (LaserSide::Above, true) | (LaserSide::Below, false) => Parallax::NearerIsHigher,
            _ => Parallax::NearerIsLower,
        }
    }
}

/// One calibration point: the line `pfc` pixels from the centre row for a
/// surface measured at `distance`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RangeSample {
    /// Pixels from the centre row, positive on the laser's side.
    pub pfc: f64,
    /// Measured distance (same unit as `h`).
    pub distance: f64,
}

/// Fitted parameters of the paper's model.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RangeFit {
    /// Radians per pixel.
    pub rpc: f64,
    /// Alignment offset, radians.
    pub ro: f64,
}

/// How one calibration point fits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Residual {
    /// The distance the model predicts, `None` when the angle leaves
    /// (0, π/2) (no distance at all).
    pub predicted: Option<f64>,
    /// `(predicted − distance) / distance`, `None` with no prediction.
    pub rel_error: Option<f64>,
}

impl RangeFit {
    /// Predicted distance for a line `pfc` pixels from the centre.
    pub fn predict(&self, h: f64, pfc: f64) -> Option<f64> {
        let angle = pfc * self.rpc + self.ro;
        if !(angle > 0.0 && angle < core::f64::consts::FRAC_PI_2) {
            return None;
        }
        let d = h / libm::tan(angle);
        (d.is_finite() && d > 0.0).then_some(d)
    }

    /// The residual of one sample.
    pub fn residual(&self, h: f64, s: &RangeSample) -> Residual {
        let predicted = self.predict(h, s.pfc);
        Residual {
            predicted,
            rel_error: predicted.map(|p| (p - s.distance) / s.distance),
        }
    }

    /// The worst |relative error| over `samples`; infinite when a sample has
    /// no prediction.
    pub fn max_rel_error(&self, h: f64, samples: &[RangeSample]) -> f64 {
        samples
            .iter()
            .fold(0.0, |m: f64, s| match self.residual(h, s).rel_error {
                Some(e) => m.max(libm::fabs(e)),
                None => f64::INFINITY,
            })
    }

    /// The model for frames whose centre row is `centre_row`.
    pub fn model(&self, h: f64, centre_row: f32, side: LaserSide) -> RangeModel {
        RangeModel {
            h: h as f32,
            rpc: self.rpc as f32,
            ro: self.ro as f32,
            centre_row,
            side,
        }
    }
}

/// Why a fit cannot be made.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum FitError {
    /// Fewer samples than the fit needs.
    TooFewPoints {
        /// Samples given.
        got: usize,
        /// Samples needed.
        need: usize,
    },
    /// The baseline `h` is not a positive finite number.
    Baseline,
    /// Sample `index` has a non-finite `pfc` or a distance that is not a
    /// positive finite number.
    BadSample {
        /// Index into the samples.
        index: usize,
    },
    /// Every sample has the same `pfc`: the slope cannot be told.
    NoSpread,
}

impl core::fmt::Display for FitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FitError::TooFewPoints { got, need } => {
                write!(f, "{got} calibration points, at least {need} needed")
            }
            FitError::Baseline => f.write_str("h: the baseline must be a positive number"),
            FitError::BadSample { index } => write!(
                f,
                "sample {index}: pixel offset must be finite and distance a positive number"
            ),
            FitError::NoSpread => {
                f.write_str("every calibration point has the same pixel offset: no slope to fit")
            }
        }
    }
}

impl core::error::Error for FitError {}

/// Fewest samples either fit accepts: two parameters, and at least one
/// point to check them with.
pub const MIN_SAMPLES: usize = 3;

fn check(h: f64, samples: &[RangeSample]) -> Result<(), FitError> {
    if samples.len() < MIN_SAMPLES {
        return Err(FitError::TooFewPoints {
            got: samples.len(),
            need: MIN_SAMPLES,
        });
    }
    if !(h.is_finite() && h > 0.0) {
        return Err(FitError::Baseline);
    }
    for (index, s) in samples.iter().enumerate() {
        if !(s.pfc.is_finite() && s.distance.is_finite() && s.distance > 0.0) {
            return Err(FitError::BadSample { index });
        }
    }
    let x0 = samples[0].pfc;
    if samples.iter().all(|s| s.pfc == x0) {
        return Err(FitError::NoSpread);
    }
    Ok(())
}

/// The paper's fit: ordinary least squares of the angle `atan(h/D)` on
/// `pfc`, i.e. `atan(h/D) ≈ rpc·pfc + ro`.
pub fn fit_angle(h: f64, samples: &[RangeSample]) -> Result<RangeFit, FitError> {
    check(h, samples)?;
    let n = samples.len() as f64;
    let mx = samples.iter().map(|s| s.pfc).sum::<f64>() / n;
    let my = samples
        .iter()
        .map(|s| libm::atan(h / s.distance))
        .sum::<f64>()
        / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for s in samples {
        let (dx, dy) = (s.pfc - mx, libm::atan(h / s.distance) - my);
        sxy += dx * dy;
        sxx += dx * dx;
    }
    let rpc = sxy / sxx;
    Ok(RangeFit {
        rpc,
        ro: my - rpc * mx,
    })
}

/// The band of angles that keeps sample `s` within relative error `e`.
fn angle_band(h: f64, s: &RangeSample, e: f64) -> (f64, f64) {
    let lo = libm::atan(h / (s.distance * (1.0 + e)));
    let hi = if e < 1.0 {
        libm::atan(h / (s.distance * (1.0 - e)))
    } else {
        core::f64::consts::FRAC_PI_2
    };
    (lo, hi)
}

/// For relative error `e`, the best `(rpc, ro, slack)`: every sample's
/// predicted angle `rpc·pfc + ro` must lie in its band, and `slack` is the
/// room left (≥ 0 when `e` is achievable).
///
/// For a fixed `rpc = a` the offsets that work form the interval
/// `[max(lo − a·x), min(hi − a·x)]`; its length `g(a)` is concave and
/// piecewise linear, so its maximum lies between the extreme pairwise
/// slopes of the band edges, and a bisection on the sign of a supergradient
/// finds it.
fn best_slack(h: f64, samples: &[RangeSample], e: f64) -> (f64, f64, f64) {
    let band = |i: usize| angle_band(h, &samples[i], e);
    // Bracket: the breakpoints of g are crossings of two lower or two upper
    // edges.
    let (mut a_lo, mut a_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..samples.len() {
        let (li, hi_i) = band(i);
        for j in i + 1..samples.len() {
            let dx = samples[i].pfc - samples[j].pfc;
            if dx == 0.0 {
                continue;
            }
            let (lj, hj) = band(j);
            for a in [(li - lj) / dx, (hi_i - hj) / dx] {
                a_lo = a_lo.min(a);
                a_hi = a_hi.max(a);
            }
        }
    }
    // Evaluate g and a supergradient at `a`.
    let eval = |a: f64| {
        let (mut top, mut top_x) = (f64::INFINITY, 0.0);
        let (mut bot, mut bot_x) = (f64::NEG_INFINITY, 0.0);
        for (i, s) in samples.iter().enumerate() {
            let (lo, hi) = band(i);
            let (u, l) = (hi - a * s.pfc, lo - a * s.pfc);
            if u < top {
                top = u;
                top_x = s.pfc;
            }
            if l > bot {
                bot = l;
                bot_x = s.pfc;
            }
        }
        (top - bot, bot_x - top_x, 0.5 * (top + bot))
    };
    let mut best = {
        let (g, _, b) = eval(a_lo);
        (a_lo, b, g)
    };
    let (mut l, mut r) = (a_lo, a_hi);
    for _ in 0..200 {
        let m = 0.5 * (l + r);
        if m <= l || m >= r {
            break;
        }
        let (g, slope, b) = eval(m);
        if g > best.2 {
            best = (m, b, g);
        }
        if slope > 0.0 {
            l = m;
        } else if slope < 0.0 {
            r = m;
        } else {
            break;
        }
    }
    let (g, _, b) = eval(a_hi);
    if g > best.2 {
        best = (a_hi, b, g);
    }
    best
}

/// The fit that minimises the worst relative distance error
/// `max |predicted − D| / D` over the samples.
///
/// Keeping every sample within relative error `e` confines its angle
/// `rpc·pfc + ro` to a band, so the problem is quasi-convex: a bisection on
/// `e` with an exact feasibility test (see `best_slack`) converges to the
/// optimum. Deterministic, no allocation; cost O(n²) per step for n samples,
/// about 60 steps.
pub fn fit_minimax(h: f64, samples: &[RangeSample]) -> Result<RangeFit, FitError> {
    check(h, samples)?;
    let start = fit_angle(h, samples)?;
    let mut best = start;
    let mut best_err = start.max_rel_error(h, samples);
    // An upper bound that is known to be achievable.
    let mut hi = if best_err.is_finite() { best_err } else { 1.0 };
    let mut lo = 0.0;
    for _ in 0..64 {
        if hi - lo <= 1e-12 * hi.max(1e-9) {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let (rpc, ro, slack) = best_slack(h, samples, mid);
        if slack >= 0.0 {
            hi = mid;
            let fit = RangeFit { rpc, ro };
            let err = fit.max_rel_error(h, samples);
            if err < best_err {
                best = fit;
                best_err = err;
            }
        } else {
            lo = mid;
        }
    }
    Ok(best)
}

/// A laser pitched down at the floor, seen by a pinhole camera.
///
/// Coordinates: forward distance `z` from the camera (the laser is at the
/// same forward position), height above the floor `y`. The laser plane is
/// tilted down by `pitch` about the camera's horizontal axis, so it meets
/// the floor along a line at `z = laser_height / tan(pitch)` and a surface at
/// distance `z` at height `laser_height − z·tan(pitch)`. The camera looks
/// forward, pitched down by `camera_pitch`; a point seen at angle `α` below
/// the horizon lands on row `centre_row + focal_px·tan(α − camera_pitch)`.
/// Because the plane contains the camera's horizontal axis, the floor row
/// is the same in every column of an ideal camera; a real one's per-column
/// floor row comes from `laserline calibrate stripe`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FloorGeometry {
    /// Camera height above the floor (mm).
    pub camera_height_mm: f32,
    /// Laser height above the floor (mm); must differ from the camera's.
    pub laser_height_mm: f32,
    /// Laser pitch below the horizontal, radians, in (0, π/2).
    pub pitch: f32,
    /// Camera pitch below the horizontal, radians.
    pub camera_pitch: f32,
    /// Focal length in pixels.
    pub focal_px: f32,
    /// Row of the optical axis.
    pub centre_row: f32,
}

/// A [`FloorGeometry`] field that cannot work.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum GeometryError {
    /// A height is not a positive finite number.
    Height,
    /// Camera and laser at the same height: the line never moves.
    NoBaseline,
    /// `pitch` is not in (0, π/2): the laser never meets the floor.
    Pitch,
    /// `focal_px` is not a positive finite number.
    Focal,
}

impl core::fmt::Display for GeometryError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            GeometryError::Height => "camera_height_mm/laser_height_mm: must be positive",
            GeometryError::NoBaseline => {
                "laser_height_mm: equals camera_height_mm, so the line never moves with distance"
            }
            GeometryError::Pitch => "pitch: must be in (0, pi/2) radians",
            GeometryError::Focal => "focal_px: must be positive",
        })
    }
}

impl core::error::Error for GeometryError {}

impl FloorGeometry {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), GeometryError> {
        let pos = |v: f32| v.is_finite() && v > 0.0;
        if !(pos(self.camera_height_mm) && pos(self.laser_height_mm)) {
            return Err(GeometryError::Height);
        }
        if self.camera_height_mm == self.laser_height_mm {
            return Err(GeometryError::NoBaseline);
        }
        if !(self.pitch > 0.0 && self.pitch < core::f32::consts::FRAC_PI_2) {
            return Err(GeometryError::Pitch);
        }
        if !pos(self.focal_px) || !self.camera_pitch.is_finite() || !self.centre_row.is_finite() {
            return Err(GeometryError::Focal);
        }
        Ok(())
    }

    /// The geometry from what a robot's builder measures with a tape —
    /// camera and laser heights, and how far ahead the laser meets a level
    /// floor — plus the camera's focal length and centre row, and the row
    /// the line takes on that floor in the middle column (a calibration,
    /// `laserline calibrate stripe`), which fixes the camera's pitch.
    pub fn from_floor_row(
        camera_height_mm: f32,
        laser_height_mm: f32,
        floor_distance_mm: f32,
        focal_px: f32,
        centre_row: f32,
        floor_row: f32,
    ) -> Result<FloorGeometry, GeometryError> {
        if !(floor_distance_mm.is_finite() && floor_distance_mm > 0.0) {
            return Err(GeometryError::Pitch);
        }
        if !(focal_px.is_finite() && focal_px > 0.0 && floor_row.is_finite()) {
            return Err(GeometryError::Focal);
        }
        let g = FloorGeometry {
            camera_height_mm,
            laser_height_mm,
            pitch: libm::atan2f(laser_height_mm, floor_distance_mm),
            camera_pitch: libm::atan2f(camera_height_mm, floor_distance_mm)
                - libm::atanf((floor_row - centre_row) / focal_px),
            focal_px,
            centre_row,
        };
        g.validate()?;
        Ok(g)
    }

    /// Where the laser meets the floor (mm ahead).
    pub fn floor_distance(&self) -> f32 {
        self.laser_height_mm / libm::tanf(self.pitch)
    }

    /// Height above the floor of the laser at distance `z` (negative below
    /// the floor: inside a hole).
    pub fn hit_height_at(&self, z: f32) -> f32 {
        self.laser_height_mm - z * libm::tanf(self.pitch)
    }

    /// The row of the line on a surface at distance `z`; `None` when it
    /// would be behind the camera or beyond the image plane's reach.
    pub fn row_at(&self, z: f32) -> Option<f32> {
        if z.is_nan() || z <= 0.0 {
            return None;
        }
        let below = libm::atan2f(self.camera_height_mm - self.hit_height_at(z), z);
        let t = below - self.camera_pitch;
        if !(t > -core::f32::consts::FRAC_PI_2 && t < core::f32::consts::FRAC_PI_2) {
            return None;
        }
        Some(self.centre_row + self.focal_px * libm::tanf(t))
    }

    /// The row of the line on a clear floor.
    pub fn floor_row(&self) -> Option<f32> {
        self.row_at(self.floor_distance())
    }

    /// How many rows the floor line moves (signed, + down the image) when
    /// the robot pitches nose-down by one radian: camera and laser turn
    /// together, so the sheet meets the floor nearer and the line moves as
    /// it would for a wall at that distance. The slope of the floor row
    /// over ±1 mrad; `None` when either side has no floor row (a sheet
    /// near the horizontal).
    pub fn pitch_rows_per_radian(&self) -> Option<f32> {
        const D: f32 = 1e-3;
        let k = (self.pitched_floor_row(D)? - self.pitched_floor_row(-D)?) / (2.0 * D);
        k.is_finite().then_some(k)
    }

    /// The floor row with the robot pitched nose-down by `d` radians more
    /// (camera and laser together); `None` when the sheet would then miss
    /// the floor.
    pub fn pitched_floor_row(&self, d: f32) -> Option<f32> {
        let tilted = FloorGeometry {
            pitch: self.pitch + d,
            camera_pitch: self.camera_pitch + d,
            ..*self
        };
        tilted.validate().ok()?;
        tilted.floor_row().filter(|r| r.is_finite())
    }

    /// Height above the floor of the surface that puts the line on `row`:
    /// positive for an obstacle (it is at least that tall), negative for a
    /// hole or drop (that deep at least). `None` when the row has no
    /// distance.
    pub fn hit_height(&self, row: f32) -> Option<f32> {
        self.distance(row).map(|z| self.hit_height_at(z))
    }
}

impl Ranging for FloorGeometry {
    fn distance(&self, row: f32) -> Option<f32> {
        if self.validate().is_err() {
            return None;
        }
        let below = self.camera_pitch + libm::atanf((row - self.centre_row) / self.focal_px);
        if !(below > -core::f32::consts::FRAC_PI_2 && below < core::f32::consts::FRAC_PI_2) {
            return None;
        }
        // tan(below) = (camera − laser)/z + tan(pitch).
        let denom = libm::tanf(below) - libm::tanf(self.pitch);
        let z = (self.camera_height_mm - self.laser_height_mm) / denom;
        (z.is_finite() && z > 0.0).then_some(z)
    }

    fn parallax(&self) -> Parallax {
        if self.camera_height_mm > self.laser_height_mm {
            Parallax::NearerIsLower
        } else {
            Parallax::NearerIsHigher
        }
    }
}

/// Fills `out[x]` with the distance of column `x`'s line (`None` where the
/// column has no line or the row has no distance), for every column of the
/// profile that fits in `out`. Returns the number of columns written.
pub fn column_distances<const W: usize, M: Ranging + ?Sized>(
    profile: &LineProfile<W>,
    model: &M,
    out: &mut [Option<f32>],
) -> usize {
    let mut n = 0;
    for ((_, p), slot) in profile.iter().zip(out.iter_mut()) {
        *slot = p.and_then(|p| model.distance(p.row));
        n += 1;
    }
    n
}

/// Where one column's line is, relative to the floor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum RowClass {
    /// Within the tolerance of the floor row.
    Floor,
    /// Nearer than the floor: something stands in the way.
    Nearer,
    /// Farther than the floor: a hole or a drop.
    Farther,
    /// No line in this column.
    Missing,
}

/// Classifies one column's line row against its floor row: displaced by
/// more than `tolerance_px` towards "nearer" or "farther", else floor.
#[inline]
pub fn classify_row(
    floor_row: f32,
    line_row: Option<f32>,
    parallax: Parallax,
    tolerance_px: f32,
) -> RowClass {
    match line_row {
        None => RowClass::Missing,
        Some(r) => {
            let d = parallax.nearer_by(floor_row, r);
            if d > tolerance_px {
                RowClass::Nearer
            } else if d < -tolerance_px {
                RowClass::Farther
            } else {
                RowClass::Floor
            }
        }
    }
}

/// What a stretch of columns is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum GapClass {
    /// The line is nearer than the floor: something stands in the way.
    Obstacle,
    /// The line is farther than the floor, or it vanished: a hole or drop.
    Hole,
    /// Nothing displaced or missing in the stretch.
    Unknown,
}

impl GapClass {
    /// The word used in JSON output.
    pub const fn as_str(&self) -> &'static str {
        match self {
            GapClass::Obstacle => "obstacle",
            GapClass::Hole => "hole",
            GapClass::Unknown => "unknown",
        }
    }
}

/// The classification of a stretch of columns, with the counts behind it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GapRange {
    /// What it is.
    pub class: GapClass,
    /// Columns nearer than the floor.
    pub nearer: u16,
    /// Columns farther than the floor.
    pub farther: u16,
    /// Columns with no line.
    pub missing: u16,
    /// Columns on the floor.
    pub floor: u16,
    /// Mean row of the displaced columns of the winning side (nearer for an
    /// obstacle, farther for a hole), full frame.
    pub row: Option<f32>,
    /// Distance of that mean row, when a model is given and it has one.
    pub distance: Option<f32>,
}

/// Classifies a stretch of columns from `(floor_row, line_row)` pairs, one
/// per column.
///
/// * any nearer column, and at least as many nearer as farther: obstacle
///   (the safe reading: something may be in the way);
/// * else any farther or missing column: hole / drop (farther, or the line
///   vanished — the lead may report an all-missing stretch separately, see
///   [`GapRange::missing`]);
/// * else unknown (every column is within the tolerance of the floor).
///
/// With `model`, the distance of the winning side's mean row is given too.
pub fn classify_gap<I, M>(
    columns: I,
    parallax: Parallax,
    tolerance_px: f32,
    model: Option<&M>,
) -> GapRange
where
    I: IntoIterator<Item = (f32, Option<f32>)>,
    M: Ranging + ?Sized,
{
    let mut g = GapRange {
        class: GapClass::Unknown,
        nearer: 0,
        farther: 0,
        missing: 0,
        floor: 0,
        row: None,
        distance: None,
    };
    let (mut near_sum, mut far_sum) = (0.0f32, 0.0f32);
    for (floor_row, line_row) in columns {
        match classify_row(floor_row, line_row, parallax, tolerance_px) {
            RowClass::Floor => g.floor = g.floor.saturating_add(1),
            RowClass::Missing => g.missing = g.missing.saturating_add(1),
            RowClass::Nearer => {
                g.nearer = g.nearer.saturating_add(1);
                near_sum += line_row.unwrap_or(0.0);
            }
            RowClass::Farther => {
                g.farther = g.farther.saturating_add(1);
                far_sum += line_row.unwrap_or(0.0);
            }
        }
    }
    if g.nearer > 0 && g.nearer >= g.farther {
        g.class = GapClass::Obstacle;
        g.row = Some(near_sum / g.nearer as f32);
    } else if g.farther > 0 {
        g.class = GapClass::Hole;
        g.row = Some(far_sum / g.farther as f32);
    } else if g.missing > 0 {
        g.class = GapClass::Hole;
    }
    if let (Some(m), Some(r)) = (model, g.row) {
        g.distance = m.distance(r);
    }
    g
}

/// [`classify_gap`] over columns `[left, right)` of a profile, against one
/// floor row for every column (`floor_rows = None`) or a per-column floor
/// row (`floor_rows[x]`, e.g. from `calibrate stripe`; a column missing
/// there falls back to `floor_row`).
#[allow(clippy::too_many_arguments)]
pub fn classify_profile_gap<const W: usize, M: Ranging + ?Sized>(
    profile: &LineProfile<W>,
    left: u16,
    right: u16,
    floor_row: f32,
    floor_rows: Option<&[Option<f32>]>,
    tolerance_px: f32,
    model: &M,
) -> GapRange {
    let cols = (left..right.min(profile.width())).map(|x| {
        let f = floor_rows
            .and_then(|f| f.get(x as usize).copied().flatten())
            .unwrap_or(floor_row);
        (f, profile.at(x).map(|p| p.row))
    });
    classify_gap(cols, model.parallax(), tolerance_px, Some(model))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The real calibration record's six points (pfc from centre row 120).
    const REAL: [(f64, f64); 6] = [
        (21.0, 350.0),
        (19.0, 400.0),
        (39.0, 180.0),
        (12.0, 650.0),
        (12.0, 650.0),
        (4.0, 2450.0),
    ];

    /// The source project's own fit.
    const SRC_RPC: f64 = 0.0032974349;
    const SRC_RO: f64 = -0.0049493038;

    fn real() -> [RangeSample; 6] {
        REAL.map(|(pfc, distance)| RangeSample { pfc, distance })
    }

    fn sig6(a: f64, b: f64) -> bool {
        libm::fabs(a - b) <= 5e-7 * libm::fabs(b)
    }

    #[test]
    fn angle_fit_reproduces_the_source_project() {
        let f = fit_angle(22.5, &real()).unwrap();
        assert!(sig6(f.rpc, SRC_RPC), "{}", f.rpc);
        assert!(sig6(f.ro, SRC_RO), "{}", f.ro);
        let e = f.max_rel_error(22.5, &real());
        assert!(e > 0.10 && e < 0.12, "{e}");
    }

    #[test]
    fn minimax_fit_beats_the_angle_fit_on_the_real_record() {
        let f = fit_minimax(22.5, &real()).unwrap();
        let e = f.max_rel_error(22.5, &real());
        assert!(e <= 0.025, "{e}");
        // A grid around the optimum finds nothing better.
        for i in -50..=50 {
            for j in -50..=50 {
                let g = RangeFit {
                    rpc: f.rpc * (1.0 + i as f64 * 2e-4),
                    ro: f.ro + j as f64 * 2e-6,
                };
                assert!(g.max_rel_error(22.5, &real()) >= e - 1e-9);
            }
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let s = real();
        assert_eq!(
            fit_angle(22.5, &s[..2]),
            Err(FitError::TooFewPoints { got: 2, need: 3 })
        );
        assert_eq!(fit_minimax(0.0, &s), Err(FitError::Baseline));
        let mut b = s;
        b[2].distance = -1.0;
        assert_eq!(fit_minimax(22.5, &b), Err(FitError::BadSample { index: 2 }));
        b[2].distance = f64::NAN;
        assert_eq!(fit_angle(22.5, &b), Err(FitError::BadSample { index: 2 }));
        let flat = [RangeSample {
            pfc: 5.0,
            distance: 100.0,
        }; 4];
        assert_eq!(fit_minimax(22.5, &flat), Err(FitError::NoSpread));
    }

    #[test]
    fn model_round_trips_and_refuses_impossible_rows() {
        let m = RangeModel::new(22.5, SRC_RPC as f32, SRC_RO as f32, 120.0);
        assert_eq!(m.parallax(), Parallax::NearerIsHigher);
        let d = m.distance(81.0).unwrap(); // pfc 39
        assert!((d - 181.04).abs() < 0.1, "{d}");
        assert!((m.row_at(d).unwrap() - 81.0).abs() < 1e-3);
        // At or past the centre the angle is not positive: no distance.
        assert_eq!(m.distance(120.0), None);
        assert_eq!(m.distance(200.0), None);
        let below = RangeModel {
            side: LaserSide::Below,
            ..m
        };
        assert_eq!(below.parallax(), Parallax::NearerIsLower);
        assert_eq!(below.distance(159.0), m.distance(81.0));
    }

    fn robot() -> FloorGeometry {
        FloorGeometry {
            camera_height_mm: 120.0,
            laser_height_mm: 60.0,
            pitch: 0.2,
            camera_pitch: 0.15,
            focal_px: 500.0,
            centre_row: 240.0,
        }
    }

    #[test]
    fn floor_geometry() {
        let g = robot();
        g.validate().unwrap();
        let zf = g.floor_distance();
        let fr = g.floor_row().unwrap();
        assert!((g.distance(fr).unwrap() - zf).abs() < 1e-2 * zf);
        assert!(g.hit_height(fr).unwrap().abs() < 0.5);
        // A box at 200 mm: its face is hit at 60 − 200·tan 0.2 mm.
        let r = g.row_at(200.0).unwrap();
        assert_eq!(g.parallax(), Parallax::NearerIsLower);
        assert!(r > fr, "camera above laser: nearer is lower");
        let hh = g.hit_height(r).unwrap();
        assert!((hh - (60.0 - 200.0 * libm::tanf(0.2))).abs() < 0.1, "{hh}");
        assert_eq!(
            classify_row(fr, Some(r), g.parallax(), 2.0),
            RowClass::Nearer
        );
        // A hole: the floor 50 mm lower meets the laser farther away.
        let zh = (60.0 + 50.0) / libm::tanf(0.2);
        let rh = g.row_at(zh).unwrap();
        assert_eq!(
            classify_row(fr, Some(rh), g.parallax(), 2.0),
            RowClass::Farther
        );
        assert!((g.hit_height(rh).unwrap() + 50.0).abs() < 0.5);
        let mut bad = g;
        bad.laser_height_mm = 120.0;
        assert_eq!(bad.validate(), Err(GeometryError::NoBaseline));
        assert_eq!(bad.distance(fr), None);
        bad = g;
        bad.pitch = 0.0;
        assert_eq!(bad.validate(), Err(GeometryError::Pitch));
    }

    #[test]
    fn geometry_from_the_builders_measurements() {
        let g = robot();
        let (zf, fr) = (g.floor_distance(), g.floor_row().unwrap());
        let m = FloorGeometry::from_floor_row(120.0, 60.0, zf, 500.0, 240.0, fr).unwrap();
        assert!((m.pitch - g.pitch).abs() < 1e-5 && (m.camera_pitch - g.camera_pitch).abs() < 1e-5);
        assert!((m.floor_row().unwrap() - fr).abs() < 1e-2);
        let bad =
            |d: f32, f: f32, r: f32| FloorGeometry::from_floor_row(120.0, 60.0, d, f, 240.0, r);
        assert_eq!(bad(0.0, 500.0, fr), Err(GeometryError::Pitch));
        assert_eq!(bad(zf, f32::NAN, fr), Err(GeometryError::Focal));
        assert_eq!(bad(zf, 500.0, f32::INFINITY), Err(GeometryError::Focal));
        let same = FloorGeometry::from_floor_row(60.0, 60.0, zf, 500.0, 240.0, fr);
        assert_eq!(same, Err(GeometryError::NoBaseline));
    }

    #[test]
    fn rows_per_radian_of_pitch() {
        let g = robot();
        let k = g.pitch_rows_per_radian().unwrap();
        // Nose down by 0.01 rad: camera and laser turn together.
        let d = 0.01;
        let tilted = FloorGeometry {
            pitch: g.pitch + d,
            camera_pitch: g.camera_pitch + d,
            ..g
        };
        let moved = tilted.floor_row().unwrap() - g.floor_row().unwrap();
        assert!((moved - k * d).abs() < 0.02 * moved.abs(), "{moved} vs {k}");
        // The sheet meets the floor nearer, and with the camera above the
        // laser nearer is lower: the line moves down.
        assert!(k > 0.0, "{k}");
        let below = FloorGeometry {
            camera_height_mm: 40.0,
            ..g
        };
        assert!(below.pitch_rows_per_radian().unwrap() < 0.0);
        // A sheet that would leave the floor when pitched up: no answer.
        let grazing = FloorGeometry { pitch: 0.0005, ..g };
        assert_eq!(grazing.pitch_rows_per_radian(), None);
    }

    #[test]
    fn gap_classes() {
        let p = Parallax::NearerIsLower;
        let cols = |rows: &[Option<f32>]| {
            let mut v: heapless::Vec<(f32, Option<f32>), 16> = heapless::Vec::new();
            for &r in rows {
                v.push((100.0, r)).unwrap();
            }
            v
        };
        let g = classify_gap(
            cols(&[Some(110.0), Some(111.0), None]),
            p,
            2.0,
            None::<&RangeModel>,
        );
        assert_eq!((g.class, g.nearer, g.missing), (GapClass::Obstacle, 2, 1));
        assert_eq!(g.row, Some(110.5));
        let g = classify_gap(cols(&[Some(90.0), None]), p, 2.0, None::<&RangeModel>);
        assert_eq!(g.class, GapClass::Hole);
        let g = classify_gap(cols(&[None, None]), p, 2.0, None::<&RangeModel>);
        assert_eq!((g.class, g.row), (GapClass::Hole, None));
        let g = classify_gap(
            cols(&[Some(101.0), Some(99.0)]),
            p,
            2.0,
            None::<&RangeModel>,
        );
        assert_eq!((g.class, g.floor), (GapClass::Unknown, 2));
        // The other parallax flips obstacle and hole.
        let g = classify_gap(
            cols(&[Some(110.0)]),
            Parallax::NearerIsHigher,
            2.0,
            None::<&RangeModel>,
        );
        assert_eq!(g.class, GapClass::Hole);
    }

    #[test]
    fn distances_over_a_profile() {
        use crate::runs::Run;
        let m = RangeModel::new(22.5, SRC_RPC as f32, SRC_RO as f32, 120.0);
        let mut p: LineProfile<4> = LineProfile::new();
        p.reset(4, 70, 0);
        p.push_row(81, &[0, 200, 0, 200], &[Run { start: 1, end: 2 }], 10);
        p.push_row(130, &[0, 0, 0, 200], &[Run { start: 3, end: 4 }], 10);
        p.finish();
        let mut out = [Some(-1.0); 4];
        assert_eq!(column_distances(&p, &m, &mut out), 4);
        assert_eq!(out[0], None);
        assert!((out[1].unwrap() - 181.04).abs() < 0.1);
        assert_eq!(out[2], None);
        assert_eq!(out[3], None, "below the centre: no distance");
        let g = classify_profile_gap(&p, 0, 4, 100.0, None, 2.0, &m);
        assert_eq!(g.class, GapClass::Obstacle);
        assert!((g.distance.unwrap() - 181.04).abs() < 0.1);
    }

    proptest! {
        #[test]
        fn fits_recover_exact_parameters(
            rpc in 0.001f64..0.01, ro in -0.05f64..0.05, h in 5.0f64..200.0,
            xs in proptest::collection::vec(1.0f64..200.0, 3..12),
        ) {
            let mut buf = [RangeSample { pfc: 0.0, distance: 1.0 }; 12];
            let mut n = 0;
            for &x in &xs {
                let angle = x * rpc + ro;
                if angle > 0.001 && angle < 1.4 {
                    buf[n] = RangeSample { pfc: x, distance: h / libm::tan(angle) };
                    n += 1;
                }
            }
            let s = &buf[..n];
            prop_assume!(n >= 3 && s.iter().any(|q| (q.pfc - s[0].pfc).abs() > 0.5));
            let a = fit_angle(h, s).unwrap();
            prop_assert!((a.rpc - rpc).abs() <= 1e-9 + 1e-7 * rpc);
            let m = fit_minimax(h, s).unwrap();
            prop_assert!(m.max_rel_error(h, s) < 1e-6, "{}", m.max_rel_error(h, s));
        }

        #[test]
        fn minimax_is_never_worse_than_the_angle_fit(
            rpc in 0.001f64..0.01, ro in -0.02f64..0.02,
            pts in proptest::collection::vec((1.0f64..150.0, -0.1f64..0.1), 3..10),
        ) {
            let h = 22.5;
            let mut buf = [RangeSample { pfc: 0.0, distance: 1.0 }; 10];
            let mut n = 0;
            for &(x, noise) in &pts {
                let angle = x * rpc + ro;
                if angle > 0.001 && angle < 1.4 {
                    buf[n] = RangeSample { pfc: x, distance: h / libm::tan(angle) * (1.0 + noise) };
                    n += 1;
                }
            }
            let s = &buf[..n];
            prop_assume!(n >= 3 && s.iter().any(|q| (q.pfc - s[0].pfc).abs() > 0.5));
            let ea = fit_angle(h, s).unwrap().max_rel_error(h, s);
            let m = fit_minimax(h, s).unwrap();
            let em = m.max_rel_error(h, s);
            prop_assert!(em <= ea + 1e-12, "{em} > {ea}");
            // Optimality: no nearby perturbation does better.
            for (dr, dz) in [(1e-4, 0.0), (-1e-4, 0.0), (0.0, 1e-5), (0.0, -1e-5),
                             (1e-4, 1e-5), (-1e-4, -1e-5), (1e-4, -1e-5), (-1e-4, 1e-5)] {
                let g = RangeFit { rpc: m.rpc * (1.0 + dr), ro: m.ro + dz };
                prop_assert!(g.max_rel_error(h, s) >= em - 1e-9);
            }
        }

        #[test]
        fn model_distance_inverts_row(d in 50.0f32..5000.0) {
            let m = RangeModel::new(22.5, SRC_RPC as f32, SRC_RO as f32, 120.0);
            let r = m.row_at(d).unwrap();
            let back = m.distance(r).unwrap();
            prop_assert!((back - d).abs() <= 2e-3 * d, "{d} -> {r} -> {back}");
        }

        #[test]
        fn floor_geometry_inverts_row(z in 50.0f32..2000.0, hc in 30.0f32..300.0,
                                      hl in 10.0f32..250.0, pitch in 0.05f32..0.8) {
            let g = FloorGeometry { camera_height_mm: hc, laser_height_mm: hl, pitch,
                camera_pitch: 0.1, focal_px: 600.0, centre_row: 240.0 };
            prop_assume!((hc - hl).abs() > 5.0);
            if let Some(r) = g.row_at(z) {
                let back = g.distance(r).unwrap();
                prop_assert!((back - z).abs() <= 1e-2 * z, "{z} -> {r} -> {back}");
            }
            // Nearer than the floor moves the row the way parallax says.
            let zf = g.floor_distance();
            if let (Some(rf), Some(rn)) = (g.row_at(zf), g.row_at(zf * 0.7)) {
                prop_assert!(g.parallax().nearer_by(rf, rn) > 0.0);
            }
        }
    }
}
