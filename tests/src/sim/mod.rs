//! The scene simulator: physically plausible frames of a line laser on a
//! floor, with ground truth.
//!
//! A scene ([`Scene`]) is a world (floor or pipe, boxes, holes, decals, a back
//! wall — [`world`]), a rig (a Pi camera v2 and a red line laser on the robot —
//! [`render::Rig`]), light and a sensor ([`render::Sensor`]). [`render()`] ray
//! casts it per pixel in linear light: ambient shading and the laser sheet's
//! irradiance (a Gaussian across the sheet, integrated over each pixel's
//! footprint, 1/distance, albedo, incidence, shadows), then optical blur,
//! saturation bloom (the red core spills into green and blue, pinkish white
//! as on real sensors), shot and read noise, gamma, and 8-bit quantisation.
//! [`truth`] casts the laser fan itself and says, per image column, what the
//! laser hits, where, and what the robot should do. [`scenes`] makes random
//! scenes from a seed and the named sample scenes.
//!
//! Everything is deterministic: one seed, one frame, on every platform (own
//! PRNG, no platform-dependent maths beyond IEEE `f64` operations and the
//! standard library's `sin`/`cos`/`exp`, which the frames are not sensitive to
//! at the 8-bit level in practice).

pub mod render;
pub mod rng;
pub mod scenes;
pub mod truth;
pub mod world;

pub use render::{render, Rig, Sensor};
pub use rng::Rng;
pub use scenes::{random_scene, sample_scenes, Light, Scene};
pub use truth::{ColumnTruth, Truth};
pub use world::{HitKind, World};

use laserline_kernel::PixelFormat;

/// A frame as a camera would deliver it: packed rows, no padding.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Byte layout.
    pub format: PixelFormat,
    /// `height × format.row_bytes(width)` bytes.
    pub data: Vec<u8>,
}

impl Frame {
    /// Bytes per row.
    pub fn stride(&self) -> usize {
        self.format.row_bytes(self.width as usize)
    }

    /// The same RGB24 frame as YUYV (BT.601 full range, the JPEG/`V4L2`
    /// "JPEG colourspace" the kernel's chroma scores assume), chroma averaged
    /// over each pixel pair. Non-RGB frames are returned unchanged.
    pub fn to_yuyv(&self) -> Frame {
        if self.format != PixelFormat::Rgb24 {
            return self.clone();
        }
        let (w, h) = (self.width as usize, self.height as usize);
        let out_stride = PixelFormat::Yuyv.row_bytes(w);
        let mut data = vec![0u8; out_stride * h];
        for y in 0..h {
            let src = &self.data[y * w * 3..(y + 1) * w * 3];
            let dst = &mut data[y * out_stride..(y + 1) * out_stride];
            for pair in 0..w.div_ceil(2) {
                let x0 = 2 * pair;
                let x1 = (x0 + 1).min(w - 1);
                let p = |x: usize| {
                    let (r, g, b) = (
                        src[3 * x] as f64,
                        src[3 * x + 1] as f64,
                        src[3 * x + 2] as f64,
                    );
                    let yy = 0.299 * r + 0.587 * g + 0.114 * b;
                    let u = -0.168_736 * r - 0.331_264 * g + 0.5 * b;
                    let v = 0.5 * r - 0.418_688 * g - 0.081_312 * b;
                    (yy, u, v)
                };
                let (y0, u0, v0) = p(x0);
                let (y1, u1, v1) = p(x1);
                let q = |v: f64| v.round().clamp(0.0, 255.0) as u8;
                dst[4 * pair] = q(y0);
                dst[4 * pair + 1] = q(128.0 + (u0 + u1) / 2.0);
                dst[4 * pair + 2] = q(y1);
                dst[4 * pair + 3] = q(128.0 + (v0 + v1) / 2.0);
            }
        }
        Frame {
            width: self.width,
            height: self.height,
            format: PixelFormat::Yuyv,
            data,
        }
    }
}

/// A rendered scene: the frame and what is really there.
#[derive(Clone, Debug)]
pub struct Shot {
    /// The RGB24 frame.
    pub frame: Frame,
    /// Ground truth.
    pub truth: Truth,
}

/// Renders a scene and computes its truth.
pub fn shoot(scene: &Scene) -> Shot {
    Shot {
        frame: render(scene),
        truth: truth::compute(scene),
    }
}

/// A small 3-vector of `f64`, enough for ray casting.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct V3 {
    /// Right.
    pub x: f64,
    /// Forward.
    pub y: f64,
    /// Up.
    pub z: f64,
}

impl V3 {
    /// `(x, y, z)`.
    pub const fn new(x: f64, y: f64, z: f64) -> V3 {
        V3 { x, y, z }
    }
    /// Dot product.
    pub fn dot(self, o: V3) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product.
    pub fn cross(self, o: V3) -> V3 {
        V3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    /// Length.
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }
    /// Unit vector (zero stays zero).
    pub fn unit(self) -> V3 {
        let n = self.norm();
        if n > 0.0 {
            self * (1.0 / n)
        } else {
            self
        }
    }
    /// Rotation about the x axis (pitch; positive turns +y toward +z).
    pub fn rot_x(self, a: f64) -> V3 {
        let (s, c) = a.sin_cos();
        V3::new(self.x, c * self.y - s * self.z, s * self.y + c * self.z)
    }
    /// Rotation about the y axis (roll; positive turns +z toward +x).
    pub fn rot_y(self, a: f64) -> V3 {
        let (s, c) = a.sin_cos();
        V3::new(c * self.x + s * self.z, self.y, -s * self.x + c * self.z)
    }
}

impl std::ops::Add for V3 {
    type Output = V3;
    fn add(self, o: V3) -> V3 {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl std::ops::Sub for V3 {
    type Output = V3;
    fn sub(self, o: V3) -> V3 {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl std::ops::Mul<f64> for V3 {
    type Output = V3;
    fn mul(self, k: f64) -> V3 {
        V3::new(self.x * k, self.y * k, self.z * k)
    }
}

impl std::ops::Neg for V3 {
    type Output = V3;
    fn neg(self) -> V3 {
        V3::new(-self.x, -self.y, -self.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yuyv_of_grey_is_neutral_and_of_red_has_high_v() {
        let f = Frame {
            width: 3,
            height: 1,
            format: PixelFormat::Rgb24,
            data: vec![100, 100, 100, 100, 100, 100, 255, 0, 0],
        };
        let y = f.to_yuyv();
        assert_eq!(y.data.len(), 8);
        assert_eq!(&y.data[..4], &[100, 128, 100, 128]);
        // Last pair is pixel 2 twice (odd width).
        assert_eq!(y.data[4], 76);
        assert!(y.data[7] > 240, "{}", y.data[7]);
    }

    #[test]
    fn rotations_keep_length_and_turn_the_right_way() {
        let v = V3::new(0.0, 1.0, 0.0).rot_x(std::f64::consts::FRAC_PI_2);
        assert!((v.z - 1.0).abs() < 1e-12 && v.y.abs() < 1e-12);
        let v = V3::new(0.0, 0.0, 1.0).rot_y(std::f64::consts::FRAC_PI_2);
        assert!((v.x - 1.0).abs() < 1e-12);
    }
}
