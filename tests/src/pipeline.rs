//! The two pipelines the accuracy suites compare, on the same frames.
//!
//! * [`thesis_decision`]: the 2022 thesis as its listing has it — red
//!   channel, fixed threshold 80, stripe rows 70 %..90 % of the height,
//!   8-connected components, blobs kept when `100 < area < 0.1 × stripe
//!   area` (strictly), then [`decide::thesis`] (sum of line widths left and
//!   right of the centre, turn when more than 30 % of the width is missing).
//! * [`product_decision`]: the product — the detector with its defaults
//!   (redness, automatic threshold, same stripe) and
//!   [`decide::Steering`], configured for the robot's build (corridor, and
//!   whether an obstacle moves the line up or down the image).

use crate::sim::{Frame, Scene};
use laserline_kernel::decide::{
    self, Decision, PriorBand, Reason, Steering, SteeringParams, Verdict,
};
use laserline_kernel::range::FloorGeometry;
use laserline_kernel::{Channel, Config, Connectivity, Detector, PixelFormat, Span, Threshold};

/// The detector the simulator suites use: frames up to 1024 columns, every
/// capacity at its worst case (`R = W/2`, `L = 2R`), room for 1024 blobs.
pub type SimDetector = Detector<1024, 512, 1024, 1024>;

/// The steering rule for up to 1024 columns.
pub type SimSteering = Steering<1024>;

/// The largest `max_area_fraction` whose inclusive bound keeps only areas
/// strictly below `fraction × stripe area` (the thesis's `area < 0.1 · A`).
pub fn strict_fraction(fraction: f64, stripe_area: u32) -> f32 {
    let limit = fraction * stripe_area as f64;
    // Largest integer area strictly below the limit.
    let keep = (limit.ceil() as u32).saturating_sub(1).max(1);
    (((keep as f64) + 0.5) / stripe_area as f64) as f32
}

/// The thesis's detector configuration for a frame.
pub fn thesis_config(frame: &Frame) -> Config {
    let (w, h) = (frame.width as u16, frame.height as u16);
    let mut c = Config::new(w, h, frame.format);
    c.channel = Channel::Red;
    c.threshold = Threshold::Fixed(80);
    c.stripe = Span::from_fractions(0.7, 0.9, h).unwrap_or(Span::new(0, h));
    c.connectivity = Connectivity::Eight;
    c.min_area = 101;
    c.max_area_fraction = strict_fraction(0.1, c.stripe_area());
    // The listing thresholds each pixel as it is.
    c.smooth = 1;
    c.ridge = 0;
    c
}

/// The thesis's decision on one frame. A frame the detector cannot take
/// (wrong size) is `Stop`.
pub fn thesis_decision(frame: &Frame) -> Decision {
    let cfg = thesis_config(frame);
    let Ok(det) = SimDetector::new(cfg) else {
        return Decision::Stop;
    };
    let mut det = Box::new(det);
    match det.process_frame(&frame.data, frame.stride(), false) {
        Ok(_) => decide::thesis(det.blobs(), cfg.width).0,
        Err(_) => Decision::Stop,
    }
}

/// Largest pitch (radians) of the robot on uneven ground that the
/// calibrated product takes for floor: what the "tilted" scenes draw (the
/// others draw a normal pitch of a quarter of it, σ, and a roll of a third
/// of [`TILT_ROLL`]). The product's tilt limits are
/// the robot's specification, not a fit: a frame tilted further is an
/// obstacle, which is safe.
pub const TILT_PITCH: f32 = 0.02;
/// Largest roll (radians), likewise.
pub const TILT_ROLL: f32 = 0.03;

/// The calibrated floor's band for `scene`'s build: [`TILT_PITCH`] and
/// [`TILT_ROLL`] in rows of the geometry its builder measured (camera and
/// laser heights, where the laser meets a level floor, the camera's focal
/// length) and `floor_row`, the calibrated floor's row in the middle
/// column ([`PriorBand::for_geometry`]). `None` when the geometry does not
/// work (the laser at the camera's height).
///
/// A fixed band in rows (4 % of the height, 19 rows, before) covered from
/// 0.008 to 0.09 rad of pitch across the simulated builds, whose line
/// moves 215 to 2330 rows per radian: walls were taken for a pitched floor
/// on the builds whose line hardly moves, tilted floors for obstacles on
/// the others. Over seeds 1–3 (600 scenes each) this band cut the false
/// forwards from 32 to 19 and the false turns from 33 to 29.
pub fn tilt_band(scene: &Scene, floor_row: f32) -> Option<PriorBand> {
    let r = &scene.rig;
    let cam = r.camera(scene.width, scene.height);
    let mm = |m: f64| (m * 1000.0) as f32;
    let g = FloorGeometry::from_floor_row(
        mm(r.camera_height),
        mm(r.laser_height),
        mm(r.nominal_distance),
        cam.fy as f32,
        cam.cy as f32,
        floor_row,
    )
    .ok()?;
    let (w, h) = (scene.width as u16, scene.height as u16);
    Some(PriorBand::for_geometry(&g, w, h, TILT_PITCH, TILT_ROLL))
}

/// The product pipeline's state: detector and steering for a robot build.
pub struct Product {
    params: SteeringParams,
    corridor: (f32, f32),
    /// Stripe rows as fractions of the height; `None`: the kernel's default.
    stripe: Option<(f32, f32)>,
    detector: Option<(Box<SimDetector>, (u32, u32, PixelFormat))>,
    steering: Box<SimSteering>,
}

impl Product {
    /// A product pipeline with steering `params` and the corridor as
    /// fractions of the width.
    pub fn new(params: SteeringParams, corridor: (f32, f32)) -> Product {
        Product {
            params,
            corridor,
            stripe: None,
            detector: None,
            steering: Box::new(SimSteering::new(params)),
        }
    }

    /// Configured for the robot of `scene`, as its owner would set it up:
    /// the corridor its body covers, and the build (a camera above the laser
    /// sees obstacles lower in the image, below it higher). Independent
    /// frames: no hysteresis.
    pub fn for_scene(scene: &Scene) -> Product {
        Product::new(scene_params(scene), scene_corridor(scene))
    }

    /// As [`for_scene`](Self::for_scene), calibrated: the robot's floor is
    /// measured once, by the product itself, on a clear level floor (the
    /// same rig and room, nothing on the floor, no tilt), and given to the
    /// steering as its prior, per column, with the band of the robot's tilt
    /// limits ([`tilt_band`]); and the stripe set to the band `laserline
    /// calibrate stripe` prints for that frame (the line's rows on the whole
    /// frame, 5 % of the height either side), as docs/DEPLOY.md has the
    /// owner do: the kernel's default 70–90 % cuts off the ends of a pipe's
    /// curved line. That stripe is widened, as `replay --floor` widens it,
    /// to every row the band lets the floor take
    /// ([`PriorBand::floor_rows`]).
    /// Returns `None` when the calibration frame shows too little line,
    /// even after darkening a room too bright for it.
    pub fn calibrated_for_scene(scene: &Scene) -> Option<Product> {
        Product::calibrated_with(scene, scene_params(scene))
    }

    /// As [`calibrated_for_scene`](Self::calibrated_for_scene), with
    /// steering `params`.
    pub fn calibrated_with(scene: &Scene, params: SteeringParams) -> Option<Product> {
        let mut cal = scene.clone();
        cal.world = cal.world.floor_only();
        cal.rig.roll = 0.0;
        cal.rig.pitch = 0.0;
        let mut frame = crate::sim::render(&cal);
        let mut p = Product::new(params, scene_corridor(scene));
        // As `calibrate stripe` does: the floor line found on the whole
        // frame (that is the prior), and the band it prints (the line's
        // rows, 2nd to 98th percentile, 5 % of the height either side) as
        // the stripe.
        p.stripe = Some((0.0, 1.0));
        // The band needs the calibrated row: a first pass finds it. When
        // the room is too bright for the laser the calibration is refused
        // (`PriorError::Scattered`), and the owner does what the message
        // says: darkens the room (10 lux) and calibrates again.
        if p.calibrate(&frame, PriorBand::uniform(1.0)).is_err() {
            if cal.lux <= 10.0 {
                return None;
            }
            cal.lux = 10.0;
            frame = crate::sim::render(&cal);
            p.calibrate(&frame, PriorBand::uniform(1.0)).ok()?;
        }
        let mid = p.prior_row(scene.width as u16 / 2)?;
        p.calibrate(&frame, tilt_band(scene, mid)?).ok()?;
        let mut rows: Vec<f32> = (0..scene.width as u16)
            .filter_map(|x| p.prior_row(x))
            .collect();
        rows.sort_by(f32::total_cmp);
        let band = laserline_kernel::band::stripe_around(&rows, scene.height as u16, 0.05)?;
        let h = scene.height as f32;
        // Widened, as `replay --floor` widens it, to every row the tilt
        // band lets the floor take: a tilt the band accepts must not move
        // the line out of view.
        let margin = PriorBand::MARGIN_FRACTION * h;
        let floor = tilt_band(scene, mid)?.floor_rows(
            scene.width as u16,
            scene.height as u16,
            |x| p.prior_row(x),
            margin,
        );
        let (a, b) = match floor {
            Some(f) => (band.start.min(f.start), band.end.max(f.end)),
            None => (band.start, band.end),
        };
        p.stripe = Some((a as f32 / h, b as f32 / h));
        Some(p)
    }

    /// Calibrates on a clear-floor frame (see
    /// [`Steering::calibrate`](laserline_kernel::decide::Steering::calibrate)).
    pub fn calibrate(&mut self, frame: &Frame, band: PriorBand) -> Result<(), String> {
        let cfg = self.config(frame).ok_or("frame size")?;
        let mut det = Box::new(SimDetector::new(cfg).map_err(|e| e.to_string())?);
        let s = det
            .process_frame(&frame.data, frame.stride(), true)
            .map_err(|e| e.to_string())?;
        self.steering
            .calibrate(det.profile(), &s, det.config(), band)
            .map_err(|e| e.to_string())
    }

    /// The calibrated floor row at column `x`, if calibrated.
    pub fn prior_row(&self, x: u16) -> Option<f32> {
        self.steering.prior_row(x)
    }

    /// The calibrated floor line's peak score at column `x`, if calibrated
    /// and known there.
    pub fn prior_peak(&self, x: u16) -> Option<u8> {
        self.steering.prior_peak(x)
    }

    /// The steering parameters in force.
    pub fn params(&self) -> &SteeringParams {
        &self.params
    }

    /// The detector configuration this pipeline uses for `frame` (its
    /// size, the corridor, the stripe); `None` when the frame does not fit.
    pub fn config(&self, frame: &Frame) -> Option<Config> {
        let (w, h) = (
            u16::try_from(frame.width).ok()?,
            u16::try_from(frame.height).ok()?,
        );
        let mut c = Config::new(w, h, frame.format);
        c.corridor = Span::from_fractions(self.corridor.0, self.corridor.1, w)?;
        if let Some((a, b)) = self.stripe {
            c.stripe = Span::from_fractions(a, b, h)?;
        }
        Some(c)
    }
}

/// The steering parameters of `scene`'s robot ([`Product::for_scene`]).
pub fn scene_params(scene: &Scene) -> SteeringParams {
    SteeringParams {
        nearer_is_up: scene.rig.camera_height < scene.rig.laser_height,
        hysteresis: None,
        ..SteeringParams::default()
    }
}

/// The corridor `scene`'s robot body covers, as fractions of the width.
fn scene_corridor(scene: &Scene) -> (f32, f32) {
    (scene.corridor.0 as f32, scene.corridor.1 as f32)
}

fn fault() -> Verdict {
    Verdict {
        decision: Decision::Stop,
        reason: Reason::NoLine,
        corridor_blocked: true,
        line_coverage: 0.0,
        free_left: 0.0,
        free_right: 0.0,
        floor: None,
        gaps: heapless::Vec::new(),
    }
}

/// The product's verdict on one frame (frames are independent: the
/// automatic threshold is primed from the frame itself). Any fault is
/// `Stop`.
pub fn product_decision(frame: &Frame, state: &mut Product) -> Verdict {
    let key = (frame.width, frame.height, frame.format);
    if state.detector.as_ref().map(|d| d.1) != Some(key) {
        let Some(cfg) = state.config(frame) else {
            return fault();
        };
        let Ok(d) = SimDetector::new(cfg) else {
            return fault();
        };
        state.detector = Some((Box::new(d), key));
    }
    let Some((det, _)) = state.detector.as_mut() else {
        return fault();
    };
    let Ok(summary) = det.process_frame(&frame.data, frame.stride(), true) else {
        return fault();
    };
    let cfg = *det.config();
    state.steering.decide(det.profile(), &summary, &cfg)
}

/// One scene of a simulated suite judged by the calibrated product (the
/// debugging examples' loop, [`calibrated_runs`]).
pub struct CalibratedRun {
    /// The suite's seed.
    pub seed: u64,
    /// The scene's index in the suite.
    pub index: u64,
    /// The scene.
    pub scene: Scene,
    /// Its frame and truth.
    pub shot: crate::sim::Shot,
    /// The product calibrated on the scene's clear floor; `None` when that
    /// calibration was refused (the suites count the scene as a stop).
    pub product: Option<Product>,
    /// The product's verdict on the frame; `None` without a calibration.
    pub verdict: Option<Verdict>,
}

/// Scenes `0..n` of each suite in `seeds`, 640×480, in order: each
/// rendered, calibrated on its clear floor and judged.
pub fn calibrated_runs(seeds: Vec<u64>, n: u64) -> impl Iterator<Item = CalibratedRun> {
    seeds.into_iter().flat_map(move |seed| {
        (0..n).map(move |index| {
            let scene = crate::sim::random_scene(seed, index, 640, 480);
            let shot = crate::sim::shoot(&scene);
            let mut product = Product::calibrated_for_scene(&scene);
            let verdict = product.as_mut().map(|p| product_decision(&shot.frame, p));
            CalibratedRun {
                seed,
                index,
                scene,
                shot,
                product,
                verdict,
            }
        })
    })
}

/// The examples' seeds: the integer command-line arguments, or seed 1.
pub fn seed_args() -> Vec<u64> {
    let seeds: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    if seeds.is_empty() {
        std::vec![1]
    } else {
        seeds
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_fraction_keeps_only_areas_below_the_limit() {
        // (width, height) → stripe area → the largest area kept must be the
        // largest integer strictly below 0.1 × stripe area.
        for (w, h) in [
            (640u16, 480u16),
            (320, 240),
            (1024, 768),
            (100, 10),
            (33, 7),
        ] {
            let mut c = Config::new(w, h, laserline_kernel::PixelFormat::Rgb24);
            c.max_area_fraction = strict_fraction(0.1, c.stripe_area());
            let limit = 0.1 * c.stripe_area() as f64;
            let max = c.area_filter().max_area as f64;
            assert!(
                max < limit && max + 1.0 >= limit,
                "{w}x{h}: {max} vs {limit}"
            );
        }
        let mut c = Config::new(640, 480, laserline_kernel::PixelFormat::Rgb24);
        c.max_area_fraction = strict_fraction(0.1, c.stripe_area());
        assert_eq!(c.area_filter().max_area, 6143);
    }
}
