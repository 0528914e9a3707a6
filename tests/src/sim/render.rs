//! The camera, the laser, and the renderer.
//!
//! Per pixel, in linear light:
//! * **ambient**: `lux × colour × albedo × shade(normal)`, with vignetting;
//! * **laser**: the sheet's irradiance is `P(r) · cos(incidence) · g(s)`, where
//!   `P(r) ∝ 1/r` (a fan spreads in one direction), `s` is the distance from
//!   the sheet's centre plane and `g` a Gaussian of width `σ0 + δ·r`. `g` is
//!   integrated over the pixel's footprint from rays through the pixel's top
//!   edge, centre and bottom edge (erf differences), so a line thinner than a
//!   pixel keeps its energy and one seen at grazing incidence spreads over
//!   the rows it really covers. Points the laser cannot see (shadow) get
//!   none. The laser's camera response is mostly red with some blue/green.
//!
//! Then the sensor: auto exposure (capped gain in the dark), optical blur,
//! saturation bloom (overflowing red spills into green and blue: the
//! pinkish-white core of real laser photos), shot + read noise (noise grows
//! with gain), clipping, gamma, 8-bit rounding.

use super::rng::Rng;
use super::scenes::Scene;
use super::world::{Hit, World};
use super::{Frame, V3};
use laserline_kernel::PixelFormat;

/// The robot's camera and laser mounting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rig {
    /// Camera centre height above the floor, metres.
    pub camera_height: f64,
    /// Laser exit height, metres (below the camera).
    pub laser_height: f64,
    /// Where the laser sheet meets a flat floor, metres ahead.
    pub nominal_distance: f64,
    /// Image row (fraction of the height) where the floor line appears at
    /// the centre column; sets the camera's pitch.
    pub line_row: f64,
    /// Horizontal field of view, degrees (Pi camera v2: 62.2).
    pub hfov_deg: f64,
    /// Vertical field of view, degrees (Pi camera v2: 48.8).
    pub vfov_deg: f64,
    /// Laser fan angle, degrees.
    pub fan_deg: f64,
    /// Whole-rig roll relative to the floor, radians (floor tilted sideways).
    pub roll: f64,
    /// Whole-rig extra pitch relative to the floor, radians (positive looks
    /// up: the line lands farther).
    pub pitch: f64,
}

impl Default for Rig {
    fn default() -> Rig {
        Rig {
            camera_height: 0.14,
            laser_height: 0.045,
            nominal_distance: 0.40,
            line_row: 0.80,
            hfov_deg: 62.2,
            vfov_deg: 48.8,
            fan_deg: 110.0,
            roll: 0.0,
            pitch: 0.0,
        }
    }
}

/// A pinhole camera.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Centre.
    pub pos: V3,
    /// Optical axis.
    pub fwd: V3,
    /// Image +u.
    pub right: V3,
    /// Image +v.
    pub down: V3,
    /// Focal lengths, pixels.
    pub fx: f64,
    /// Focal lengths, pixels.
    pub fy: f64,
    /// Principal point.
    pub cx: f64,
    /// Principal point.
    pub cy: f64,
}

impl Camera {
    /// Unit ray through image point `(u, v)` (pixel `(i, j)` spans
    /// `[i, i+1) × [j, j+1)`).
    pub fn ray(&self, u: f64, v: f64) -> V3 {
        (self.fwd + self.right * ((u - self.cx) / self.fx) + self.down * ((v - self.cy) / self.fy))
            .unit()
    }

    /// Image point of `p`, if it is in front of the camera.
    pub fn project(&self, p: V3) -> Option<(f64, f64)> {
        let q = p - self.pos;
        let z = q.dot(self.fwd);
        if z <= 1e-6 {
            return None;
        }
        Some((
            self.cx + self.fx * q.dot(self.right) / z,
            self.cy + self.fy * q.dot(self.down) / z,
        ))
    }
}

/// The line laser: a sheet through `pos` with unit normal `normal`.
#[derive(Clone, Copy, Debug)]
pub struct Laser {
    /// Exit point.
    pub pos: V3,
    /// Sheet normal.
    pub normal: V3,
    /// Centre direction of the fan (in the sheet).
    pub axis: V3,
    /// Sideways direction in the sheet.
    pub side: V3,
    /// Half fan angle, radians.
    pub half_fan: f64,
}

impl Laser {
    /// The fan ray at in-sheet angle `phi` (0 = centre, positive = right).
    pub fn ray(&self, phi: f64) -> V3 {
        (self.axis * phi.cos() + self.side * phi.sin()).unit()
    }
}

impl Rig {
    /// Camera pitch below the horizon that puts the nominal line at
    /// `line_row`.
    fn camera_pitch(&self) -> f64 {
        let depression = (self.camera_height / self.nominal_distance).atan();
        let half = (self.vfov_deg.to_radians() / 2.0).tan();
        depression - ((self.line_row - 0.5) * 2.0 * half).atan()
    }

    /// Applies the rig's roll and pitch (about the robot origin on the floor).
    fn tilt(&self, v: V3) -> V3 {
        v.rot_x(self.pitch).rot_y(self.roll)
    }

    /// The camera for `width × height` frames.
    pub fn camera(&self, width: u32, height: u32) -> Camera {
        let th = self.camera_pitch();
        let fwd = V3::new(0.0, th.cos(), -th.sin());
        let right = V3::new(1.0, 0.0, 0.0);
        let down = V3::new(0.0, -th.sin(), -th.cos());
        let fx = width as f64 / 2.0 / (self.hfov_deg.to_radians() / 2.0).tan();
        let fy = height as f64 / 2.0 / (self.vfov_deg.to_radians() / 2.0).tan();
        Camera {
            pos: self.tilt(V3::new(0.0, 0.0, self.camera_height)),
            fwd: self.tilt(fwd),
            right: self.tilt(right),
            down: self.tilt(down),
            fx,
            fy,
            cx: width as f64 / 2.0,
            cy: height as f64 / 2.0,
        }
    }

    /// The laser.
    pub fn laser(&self) -> Laser {
        let th = (self.laser_height / self.nominal_distance).atan();
        let axis = V3::new(0.0, th.cos(), -th.sin());
        let normal = V3::new(0.0, th.sin(), th.cos());
        Laser {
            pos: self.tilt(V3::new(0.0, 0.0, self.laser_height)),
            normal: self.tilt(normal),
            axis: self.tilt(axis),
            side: self.tilt(V3::new(1.0, 0.0, 0.0)),
            half_fan: self.fan_deg.to_radians() / 2.0,
        }
    }
}

/// The line laser's optics and power.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    /// Line power relative to the nominal 5 mW module (1.0).
    pub power: f64,
    /// Sheet half-thickness (Gaussian σ) at the exit, metres.
    pub sigma0: f64,
    /// Growth of σ per metre of range, radians.
    pub divergence: f64,
    /// Camera response to 650 nm light, linear RGB.
    pub response: [f64; 3],
}

impl Default for Beam {
    fn default() -> Beam {
        Beam {
            power: 1.0,
            sigma0: 0.25e-3,
            divergence: 0.4e-3,
            response: [1.0, 0.07, 0.16],
        }
    }
}

/// Laser irradiance scale: at 0.4 m and full power, `P(r)` in lux·m. Chosen
/// so that in a lit room (~100 lux) the line looks like the real photos
/// (`../shared/data/real/floor-blocks`): redness 60-120 over a floor of 10-40.
const LASER_LUX_M: f64 = 3.0;

/// The camera's sensor and processing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensor {
    /// Auto exposure target: mean floor level in linear units.
    pub target: f64,
    /// Ambient level (lux) below which exposure cannot rise further.
    pub min_lux: f64,
    /// Ambient level (lux) at which the analog gain is 1 (noise lowest).
    pub base_lux: f64,
    /// Full-well electrons at gain 1 (shot noise: σ² = v / (well / gain)).
    pub full_well: f64,
    /// Noise left after the camera's processing (read noise, demosaic and
    /// denoise residue), σ in 8-bit output levels at analog gain 4 (a lit
    /// room); scales with √gain. Spatially correlated over ~2 pixels, like
    /// the blotchy chroma noise of real frames.
    pub output_noise: f64,
    /// Optical blur, Gaussian σ in pixels.
    pub blur: f64,
    /// Bloom: fraction of the overflow spread to neighbours.
    pub bloom: f64,
    /// Bloom spread, Gaussian σ in pixels.
    pub bloom_sigma: f64,
    /// Red overflow spilled into green and blue at the same pixel.
    pub spill: [f64; 2],
    /// Display gamma.
    pub gamma: f64,
    /// Vignetting: fractional fall-off at the corners.
    pub vignette: f64,
    /// Exposure and gain locked where auto exposure set them in this
    /// ambient light (lux), as `laserline run` locks them (its default;
    /// `--auto-exposure` leaves them free): the frame is then exposed as the
    /// calibration was, whatever its own light. `None`: auto exposure at
    /// the scene's own light.
    pub locked_at: Option<f64>,
}

impl Default for Sensor {
    fn default() -> Sensor {
        Sensor {
            target: 0.16,
            min_lux: 8.0,
            base_lux: 400.0,
            full_well: 3000.0,
            output_noise: 11.0,
            blur: 0.6,
            bloom: 0.025,
            bloom_sigma: 2.0,
            spill: [0.30, 0.40],
            gamma: 2.2,
            vignette: 0.25,
            locked_at: None,
        }
    }
}

fn phi(x: f64) -> f64 {
    // Standard normal CDF via erf (Abramowitz–Stegun 7.1.26, |err| < 1.5e-7).
    0.5 * (1.0 + erf(x / std::f64::consts::SQRT_2))
}

fn erf(x: f64) -> f64 {
    let s = x.signum();
    let x = x.abs();
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let y = 1.0
        - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t
            + 0.254_829_592)
            * t
            * (-x * x).exp();
    s * y
}

fn density(s: f64, sigma: f64) -> f64 {
    (-0.5 * (s / sigma) * (s / sigma)).exp() / (sigma * (std::f64::consts::TAU).sqrt())
}

#[derive(Clone, Copy)]
struct Sample {
    hit: Option<Hit>,
    /// Signed distance from the sheet's centre plane.
    s: f64,
}

fn sample(world: &World, cam: &Camera, laser: &Laser, u: f64, v: f64) -> Sample {
    let hit = world.cast(cam.pos, cam.ray(u, v), 50.0);
    let s = hit.map_or(f64::INFINITY, |h| (h.p - laser.pos).dot(laser.normal));
    Sample { hit, s }
}

/// Laser irradiance (lux, before albedo) reaching the centre sample's point,
/// averaged over the pixel footprint spanned by `top`, `mid`, `bottom`.
fn laser_irradiance(
    world: &World,
    laser: &Laser,
    beam: &Beam,
    top: &Sample,
    mid: &Sample,
    bottom: &Sample,
) -> f64 {
    let Some(h) = mid.hit else { return 0.0 };
    let to = h.p - laser.pos;
    let r = to.norm();
    if r < 1e-4 {
        return 0.0;
    }
    let sigma = beam.sigma0 + beam.divergence * r;
    let near = |s: &Sample| s.s.abs() < 6.0 * sigma;
    let crosses = |a: &Sample| a.hit.is_some() && a.s.signum() != mid.s.signum();
    if !(near(top) || near(mid) || near(bottom) || crosses(top) || crosses(bottom)) {
        return 0.0;
    }
    let dir = to * (1.0 / r);
    let cos_inc = -dir.dot(h.n);
    if cos_inc <= 0.0 {
        return 0.0;
    }
    let along = dir.dot(laser.side).atan2(dir.dot(laser.axis));
    if along.abs() > laser.half_fan {
        return 0.0;
    }
    let half = |edge: &Sample| -> f64 {
        let same = edge.hit.is_some_and(|e| e.surface == h.surface);
        let ds = edge.s - mid.s;
        if same && ds.abs() > 1e-4 * sigma {
            (phi(edge.s / sigma) - phi(mid.s / sigma)).abs() / ds.abs()
        } else {
            density(mid.s, sigma)
        }
    };
    let g = 0.5 * (half(top) + half(bottom));
    if g < 1e-3 {
        return 0.0;
    }
    // Shadow: is the point the first thing the laser meets on this ray?
    if let Some(first) = world.cast(laser.pos, dir, r * (1.0 - 1e-6)) {
        if first.t < r - 1e-5 {
            return 0.0;
        }
    }
    LASER_LUX_M * beam.power * (0.4 / r) * cos_inc * g
}

fn shade(h: &Hit) -> f64 {
    // Light mostly from above, some from everywhere.
    0.55 + 0.45 * h.n.z.max(0.0)
}

/// Auto exposure gain for a scene: the floor at `target` in lit scenes,
/// capped in the dark; for the light it was locked at, if it was
/// ([`Sensor::locked_at`]).
pub fn exposure_gain(scene: &Scene) -> f64 {
    let floor = scene.world.floor_material.albedo;
    let mean = (floor[0] + floor[1] + floor[2]) / 3.0;
    scene.sensor.target / (exposure_lux(scene).max(scene.sensor.min_lux) * mean.max(0.05))
}

/// The ambient light the exposure and gain were set for: the scene's own,
/// or the one they were locked at ([`Sensor::locked_at`]).
fn exposure_lux(scene: &Scene) -> f64 {
    scene.sensor.locked_at.unwrap_or(scene.lux)
}

fn blur_gaussian(img: &mut [[f32; 3]], w: usize, h: usize, sigma: f64) {
    if sigma < 0.05 {
        return;
    }
    let r = (3.0 * sigma).ceil() as isize;
    let k: Vec<f32> = (-r..=r)
        .map(|i| (-(i as f64 * i as f64) / (2.0 * sigma * sigma)).exp() as f32)
        .collect();
    let sum: f32 = k.iter().sum();
    let k: Vec<f32> = k.iter().map(|v| v / sum).collect();
    // Horizontal pass, row by row.
    let mut tmp = vec![[0f32; 3]; w];
    for y in 0..h {
        let row = &mut img[y * w..(y + 1) * w];
        for (x, t) in tmp.iter_mut().enumerate() {
            let mut acc = [0f32; 3];
            for (j, kv) in k.iter().enumerate() {
                let xx = (x as isize + j as isize - r).clamp(0, w as isize - 1) as usize;
                for c in 0..3 {
                    acc[c] += kv * row[xx][c];
                }
            }
            *t = acc;
        }
        row.copy_from_slice(&tmp);
    }
    // Vertical pass: whole source rows at a time, for the cache.
    let src = img.to_vec();
    for y in 0..h {
        let out = &mut img[y * w..(y + 1) * w];
        out.fill([0.0; 3]);
        for (j, kv) in k.iter().enumerate() {
            let yy = (y as isize + j as isize - r).clamp(0, h as isize - 1) as usize;
            for (o, s) in out.iter_mut().zip(&src[yy * w..(yy + 1) * w]) {
                for c in 0..3 {
                    o[c] += kv * s[c];
                }
            }
        }
    }
}

/// Unit-variance noise per channel, smoothed by a 3×3 binomial kernel.
fn correlated_noise(rng: &mut Rng, w: usize, h: usize) -> Vec<[f32; 3]> {
    let white: Vec<[f32; 3]> = (0..w * h)
        .map(|_| [rng.normal_fast(), rng.normal_fast(), rng.normal_fast()])
        .collect();
    let k = [1.0f32, 2.0, 1.0];
    // σ of the smoothed field is 0.375 of the white one; undo that.
    let norm = 1.0 / (16.0 * 0.375);
    let mut out = vec![[0f32; 3]; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut acc = [0f32; 3];
            for (dy, ky) in k.iter().enumerate() {
                let yy = (y + dy).saturating_sub(1).min(h - 1);
                for (dx, kx) in k.iter().enumerate() {
                    let xx = (x + dx).saturating_sub(1).min(w - 1);
                    let n = &white[yy * w + xx];
                    for c in 0..3 {
                        acc[c] += ky * kx * n[c];
                    }
                }
            }
            out[y * w + x] = acc.map(|a| a * norm);
        }
    }
    out
}

/// Linear radiance image (before exposure), row-major.
pub fn radiance(scene: &Scene) -> Vec<[f32; 3]> {
    let (w, h) = (scene.width as usize, scene.height as usize);
    let cam = scene.rig.camera(scene.width, scene.height);
    let laser = scene.rig.laser();
    let world = &scene.world;
    let mut img = vec![[0f32; 3]; w * h];
    let centre_row = |j: usize| -> Vec<Sample> {
        (0..w)
            .map(|i| sample(world, &cam, &laser, i as f64 + 0.5, j as f64 + 0.5))
            .collect()
    };
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    let diag2 = cx * cx + cy * cy;
    // Centres of rows j-1, j, j+1: the laser is worth integrating only where
    // the sheet passes near (or between) them; only there are the pixel's
    // edge rays cast.
    let mut prev: Vec<Sample> = centre_row(0);
    let mut mid: Vec<Sample> = prev.clone();
    for j in 0..h {
        let next = if j + 1 < h {
            centre_row(j + 1)
        } else {
            mid.clone()
        };
        for i in 0..w {
            let m = &mid[i];
            let Some(hit) = m.hit else { continue };
            let alb = world.albedo(&hit);
            let amb = scene.lux * shade(&hit);
            let r = (hit.p - laser.pos).norm();
            let reach = 6.0 * (scene.beam.sigma0 + scene.beam.divergence * r);
            let (a, b) = (&prev[i], &next[i]);
            let near = m.s.abs() < reach
                || a.s.abs() < reach
                || b.s.abs() < reach
                || (a.hit.is_some() && a.s.signum() != m.s.signum())
                || (b.hit.is_some() && b.s.signum() != m.s.signum());
            let las = if near {
                let top = sample(world, &cam, &laser, i as f64 + 0.5, j as f64);
                let bottom = sample(world, &cam, &laser, i as f64 + 0.5, j as f64 + 1.0);
                laser_irradiance(world, &laser, &scene.beam, &top, m, &bottom)
            } else {
                0.0
            };
            let (dx, dy) = (i as f64 + 0.5 - cx, j as f64 + 0.5 - cy);
            let vig = 1.0 - scene.sensor.vignette * (dx * dx + dy * dy) / diag2;
            let px = &mut img[j * w + i];
            for c in 0..3 {
                // The laser's light stays 650 nm: it reflects with the red
                // albedo and the camera sees it through its own response.
                let l = alb[c] * amb * scene.ambient[c] + las * scene.beam.response[c] * alb[0];
                px[c] = (l * vig) as f32;
            }
        }
        prev = std::mem::replace(&mut mid, next);
    }
    img
}

/// Renders the scene to an RGB24 frame.
pub fn render(scene: &Scene) -> Frame {
    let (w, h) = (scene.width as usize, scene.height as usize);
    let mut img = radiance(scene);
    let gain = exposure_gain(scene) as f32;
    for px in img.iter_mut() {
        for v in px.iter_mut() {
            *v *= gain;
        }
    }
    let s = &scene.sensor;
    blur_gaussian(&mut img, w, h, s.blur);
    // Bloom: what overflows a pixel spreads, red's overflow also into green
    // and blue (charge spilling into the neighbouring Bayer sites).
    let mut over: Vec<[f32; 3]> = img
        .iter()
        .map(|p| {
            [
                (p[0] - 1.0).max(0.0),
                (p[1] - 1.0).max(0.0),
                (p[2] - 1.0).max(0.0),
            ]
        })
        .collect();
    if over.iter().any(|o| o[0] > 0.0 || o[1] > 0.0 || o[2] > 0.0) {
        for (p, o) in img.iter_mut().zip(&over) {
            p[1] += s.spill[0] as f32 * o[0];
            p[2] += s.spill[1] as f32 * o[0];
        }
        blur_gaussian(&mut over, w, h, s.bloom_sigma);
        let k = s.bloom as f32;
        for (p, o) in img.iter_mut().zip(&over) {
            p[0] += k * o[0];
            p[1] += k * (o[1] + s.spill[0] as f32 * o[0]);
            p[2] += k * (o[2] + s.spill[1] as f32 * o[0]);
        }
    }
    // Noise grows with analog gain: high in the dark, low in bright light.
    // Shot noise in linear light; the rest after gamma, as the camera's
    // processing leaves it.
    let analog = (s.base_lux / exposure_lux(scene).max(1e-3)).clamp(1.0, 8.0);
    let electrons = s.full_well / analog;
    let out_sd = s.output_noise * (analog / 4.0).sqrt();
    let mut rng = Rng::new(scene.seed, 0x6e6f_6973);
    let grain = correlated_noise(&mut rng, w, h);
    // Gamma through a table (linear interpolation over 4096 steps).
    const STEPS: usize = 4096;
    let lut: Vec<f64> = (0..=STEPS + 1)
        .map(|i| 255.0 * (i.min(STEPS) as f64 / STEPS as f64).powf(1.0 / s.gamma))
        .collect();
    let encode = |lin: f64| {
        let x = lin * STEPS as f64;
        let i = x as usize;
        lut[i] + (lut[i + 1] - lut[i]) * (x - i as f64)
    };
    let mut data = Vec::with_capacity(w * h * 3);
    for (p, g) in img.iter().zip(&grain) {
        for c in 0..3 {
            let v = p[c] as f64;
            let clean = v.clamp(0.0, 1.0);
            let shot = (clean / electrons).sqrt() * rng.normal_fast() as f64;
            let lin = (v + shot).clamp(0.0, 1.0);
            let out = encode(lin) + out_sd * g[c] as f64;
            data.push(out.round().clamp(0.0, 255.0) as u8);
        }
    }
    Frame {
        width: scene.width,
        height: scene.height,
        format: PixelFormat::Rgb24,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::scenes::Scene;
    use crate::sim::truth;

    /// Without noise and blur, a dim clear floor: the line's intensity
    /// centroid in each column sits on the truth row.
    #[test]
    fn line_centroid_matches_truth_row() {
        let mut s = Scene::plain(640, 480);
        s.lux = 0.0;
        s.sensor.output_noise = 0.0;
        s.sensor.full_well = 1e12;
        s.sensor.blur = 0.0;
        s.beam.power = 0.05;
        let img = radiance(&s);
        let t = truth::compute(&s);
        for x in [40usize, 320, 600] {
            let want = t.columns[x].row.unwrap() as f64;
            let (mut sw, mut swy) = (0.0, 0.0);
            for y in 0..480 {
                let v = img[y * 640 + x][0] as f64;
                sw += v;
                swy += v * (y as f64 + 0.5);
            }
            let got = swy / sw;
            assert!(
                (got - want).abs() < 0.5,
                "column {x}: centroid {got:.2}, truth {want:.2}"
            );
        }
    }
}
