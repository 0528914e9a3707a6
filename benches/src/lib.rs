//! Benchmark support for laserline: simulated frames and the peers the kernel
//! is measured against.
//!
//! * [`render`] draws a frame as a floor camera sees it: a noisy beige or
//!   grey floor and a red laser line 2–4 px thick, slightly tilted, with one
//!   or two gaps (an obstacle's shadow) — or, for the worst case, the same
//!   floor with salt-and-pepper laser-red noise in every row
//!   ([`Scene::Noise`]). Deterministic from a seed, in RGB24 or YUYV.
//! * [`memscan`] is the memory floor: one plain read of every stripe byte.
//! * [`imageproc_peer`] is the way people do it in Rust today: a threshold
//!   image, `imageproc`'s connected components, then a stats pass.
//!
//! The generator is small enough to be replicated bit for bit elsewhere; the
//! OpenCV script reads the PPM files that `laserline-frames` writes instead.

use laserline_kernel::PixelFormat;

/// A frame in memory: packed rows, no padding.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Layout of the bytes.
    pub format: PixelFormat,
    /// `height` rows of `format.row_bytes(width)` bytes.
    pub data: Vec<u8>,
}

impl Frame {
    /// Bytes per row.
    pub fn stride(&self) -> usize {
        self.format.row_bytes(self.width)
    }

    /// The bytes of rows `[top, bottom)`.
    pub fn rows(&self, top: usize, bottom: usize) -> &[u8] {
        &self.data[top * self.stride()..bottom * self.stride()]
    }
}

/// What the frame shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scene {
    /// A floor with a laser line and one or two gaps.
    Line,
    /// The floor with laser-red salt-and-pepper noise in every stripe row
    /// (every pixel red with probability one half): the most runs per row,
    /// the most blobs, the labeller's worst case.
    Noise,
}

/// The frame sizes the benches use.
pub const SIZES: [(usize, usize); 4] = [(320, 240), (640, 480), (1280, 720), (1640, 1232)];

/// A small, fast, reproducible generator (xorshift64*).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed (any value; zero is remapped).
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: u32) -> u32 {
        (((self.next_u64() >> 32) * n as u64) >> 32) as u32
    }

    /// Uniform in `[-a, a]`.
    pub fn spread(&mut self, a: i32) -> i32 {
        self.below(2 * a as u32 + 1) as i32 - a
    }
}

fn clamp(v: i32) -> u8 {
    v.clamp(0, 255) as u8
}

/// Draws a `width × height` RGB24 frame of `scene`; `stripe` (rows
/// `[top, bottom)`) is where noise goes for [`Scene::Noise`] and where the
/// line lies for [`Scene::Line`].
pub fn render_rgb(
    width: usize,
    height: usize,
    stripe: (usize, usize),
    scene: Scene,
    seed: u64,
) -> Vec<u8> {
    let mut rng = Rng::new(seed);
    let mut px = vec![0u8; width * height * 3];
    // Floor: beige or grey, a gentle vertical gradient, per-pixel noise.
    let beige = rng.below(2) == 0;
    let base: [i32; 3] = if beige {
        [190, 172, 150]
    } else {
        [150, 150, 152]
    };
    for y in 0..height {
        let shade = (y as i32 * 30) / height.max(1) as i32 - 15;
        for x in 0..width {
            let n = rng.spread(10);
            let i = (y * width + x) * 3;
            for c in 0..3 {
                px[i + c] = clamp(base[c] + shade + n + rng.spread(4));
            }
        }
    }
    let (top, bottom) = stripe;
    match scene {
        Scene::Line => {
            // The line: centre row inside the stripe, tilted by up to ±3 %,
            // thickness 2–4 px varying along it, one or two gaps.
            let span = (bottom - top).max(1) as f64;
            let centre = top as f64 + span * (0.4 + 0.2 * rng.below(100) as f64 / 100.0);
            let tilt = (rng.below(61) as f64 - 30.0) / 1000.0;
            let mut gaps = vec![];
            for _ in 0..1 + rng.below(2) {
                let g0 = rng.below(width as u32 * 3 / 4) as usize;
                let gw = width / 16 + rng.below(width as u32 / 8) as usize;
                gaps.push((g0, g0 + gw));
            }
            for x in 0..width {
                if gaps.iter().any(|&(a, b)| (a..b).contains(&x)) {
                    continue;
                }
                let thick = 2.0 + 2.0 * (0.5 + 0.5 * (x as f64 / 37.0).sin());
                let yc = centre + tilt * (x as f64 - width as f64 / 2.0);
                let y0 = (yc - thick / 2.0).floor() as i64;
                let y1 = (yc + thick / 2.0).ceil() as i64;
                for y in y0..y1 {
                    if y < 0 || y >= height as i64 {
                        continue;
                    }
                    // Brightest on the centre, falling off to the edges.
                    let d = ((y as f64 + 0.5 - yc).abs() / (thick / 2.0)).min(1.0);
                    let k = 1.0 - 0.6 * d * d;
                    let i = (y as usize * width + x) * 3;
                    px[i] = clamp((255.0 * k + (1.0 - k) * px[i] as f64) as i32);
                    px[i + 1] = clamp((70.0 * k + (1.0 - k) * px[i + 1] as f64) as i32);
                    px[i + 2] = clamp((60.0 * k + (1.0 - k) * px[i + 2] as f64) as i32);
                }
            }
        }
        Scene::Noise => {
            for y in top..bottom.min(height) {
                for x in 0..width {
                    if rng.below(2) == 0 {
                        let i = (y * width + x) * 3;
                        px[i] = 255;
                        px[i + 1] = clamp(40 + rng.spread(20));
                        px[i + 2] = clamp(40 + rng.spread(20));
                    }
                }
            }
        }
    }
    px
}

/// RGB24 to packed YUYV (BT.601, full range, chroma averaged per pair).
pub fn rgb_to_yuyv(rgb: &[u8], width: usize, height: usize) -> Vec<u8> {
    let stride = PixelFormat::Yuyv.row_bytes(width);
    let mut out = vec![0u8; stride * height];
    for y in 0..height {
        for p in 0..width.div_ceil(2) {
            let mut yy = [0i32; 2];
            let (mut us, mut vs) = (0i32, 0i32);
            for (k, yk) in yy.iter_mut().enumerate() {
                let x = (2 * p + k).min(width - 1);
                let i = (y * width + x) * 3;
                let (r, g, b) = (rgb[i] as i32, rgb[i + 1] as i32, rgb[i + 2] as i32);
                let l = (77 * r + 150 * g + 29 * b) >> 8;
                *yk = l;
                us += ((b - l) * 144) >> 8; // 1/1.772
                vs += ((r - l) * 183) >> 8; // 1/1.402
            }
            let o = y * stride + 4 * p;
            out[o] = clamp(yy[0]);
            out[o + 1] = clamp(128 + us / 2);
            out[o + 2] = clamp(yy[1]);
            out[o + 3] = clamp(128 + vs / 2);
        }
    }
    out
}

/// Stripe rows `[top, bottom)` for fractions of the height, as the app's
/// `--stripe A:B` computes them.
pub fn stripe_rows(height: usize, a: f32, b: f32) -> (usize, usize) {
    let s =
        laserline_kernel::Span::from_fractions(a, b, height as u16).expect("fractions in range");
    (s.start as usize, s.end as usize)
}

/// Renders a frame of `scene` in `format` (RGB24 or YUYV).
pub fn render(
    width: usize,
    height: usize,
    format: PixelFormat,
    stripe: (usize, usize),
    scene: Scene,
    seed: u64,
) -> Frame {
    let rgb = render_rgb(width, height, stripe, scene, seed);
    let data = match format {
        PixelFormat::Rgb24 => rgb,
        PixelFormat::Yuyv => rgb_to_yuyv(&rgb, width, height),
        other => panic!("render: format {other:?} not simulated (RGB24 or YUYV)"),
    };
    Frame {
        width,
        height,
        format,
        data,
    }
}

pub use laserline_kernel::memscan::memscan;

/// One blob as the peers report it: OpenCV's statistics.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PeerBlob {
    /// Pixel count.
    pub area: u32,
    /// Leftmost column.
    pub left: u32,
    /// Top row (stripe coordinates).
    pub top: u32,
    /// Rightmost column.
    pub right: u32,
    /// Bottom row.
    pub bottom: u32,
    /// Σ x.
    pub sum_x: u64,
    /// Σ y.
    pub sum_y: u64,
}

/// The usual Rust way: redness scores into an image, threshold it,
/// `imageproc::region_labelling::connected_components` (8-connected), then
/// one stats pass over the label image. Returns the blobs (label order).
pub fn imageproc_peer(
    frame: &Frame,
    stripe: (usize, usize),
    threshold: u8,
    scores: &mut Vec<u8>,
) -> Vec<PeerBlob> {
    use imageproc::region_labelling::{connected_components, Connectivity};
    let (top, bottom) = stripe;
    let w = frame.width;
    let h = bottom - top;
    scores.clear();
    scores.resize(w * h, 0);
    let stride = frame.stride();
    for y in 0..h {
        let src = &frame.data[(top + y) * stride..(top + y + 1) * stride];
        let out = &mut scores[y * w..(y + 1) * w];
        laserline_kernel::pixel::score_row(
            frame.format,
            laserline_kernel::Channel::Redness,
            src,
            out,
        )
        .expect("row fits");
        for s in out.iter_mut() {
            *s = if *s > threshold { 255 } else { 0 };
        }
    }
    let img = image::GrayImage::from_raw(w as u32, h as u32, std::mem::take(scores))
        .expect("buffer size");
    let labels = connected_components(&img, Connectivity::Eight, image::Luma([0u8]));
    *scores = img.into_raw();
    let mut blobs: Vec<PeerBlob> = Vec::new();
    for (x, y, l) in labels.enumerate_pixels() {
        let l = l.0[0] as usize;
        if l == 0 {
            continue;
        }
        if blobs.len() < l {
            blobs.resize(
                l,
                PeerBlob {
                    left: u32::MAX,
                    top: u32::MAX,
                    ..PeerBlob::default()
                },
            );
        }
        let b = &mut blobs[l - 1];
        b.area += 1;
        b.left = b.left.min(x);
        b.right = b.right.max(x);
        b.top = b.top.min(y);
        b.bottom = b.bottom.max(y);
        b.sum_x += x as u64;
        b.sum_y += y as u64;
    }
    blobs
}

/// Turns off the kernel's score filters (smoothing along the row, ridge
/// across rows), so that it labels exactly `redness > threshold`, as the
/// peers do: the like-for-like comparison.
pub fn plain(mut c: laserline_kernel::Config) -> laserline_kernel::Config {
    c.smooth = 1;
    c.ridge = 0;
    c
}

/// Writes `frame` (RGB24) as a binary PPM.
pub fn write_ppm(path: &std::path::Path, frame: &Frame) -> std::io::Result<()> {
    assert_eq!(frame.format, PixelFormat::Rgb24, "PPM holds RGB24");
    let mut bytes = format!("P6\n{} {}\n255\n", frame.width, frame.height).into_bytes();
    bytes.extend_from_slice(&frame.data);
    std::fs::write(path, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use laserline_kernel::{Config, Detector, Span, Threshold};

    /// The widest test frame is 640; worst-case runs and slots for it (a
    /// wider detector overflows a test thread's stack in debug builds,
    /// where `Box::new` builds the value on the stack first).
    type Det = Detector<640, 320, 640, 4096>;

    fn detect(f: &Frame, stripe: (usize, usize)) -> (Box<Det>, laserline_kernel::FrameSummary) {
        let mut c = Config::new(f.width as u16, f.height as u16, f.format);
        c.stripe = Span::new(stripe.0 as u16, stripe.1 as u16);
        c.threshold = Threshold::Fixed(60);
        c.min_area = 1;
        // Plain scores (no smoothing along the row, no ridge across rows):
        // the mask the imageproc peer labels.
        c.smooth = 1;
        c.ridge = 0;
        let mut d = Box::new(Det::new(c).unwrap());
        let s = d.process_frame(&f.data, f.stride(), false).unwrap();
        (d, s)
    }

    #[test]
    fn line_frames_show_a_line_with_gaps_in_both_formats() {
        for &format in &[PixelFormat::Rgb24, PixelFormat::Yuyv] {
            for seed in 0..4 {
                let stripe = stripe_rows(480, 0.7, 0.9);
                let f = render(640, 480, format, stripe, Scene::Line, seed);
                assert_eq!(f.data.len(), f.stride() * 480);
                let (d, s) = detect(&f, stripe);
                assert!(!s.flags.overflow());
                // Most columns carry the line, the gaps do not.
                let cover = s.line_columns as f32 / 640.0;
                assert!(cover > 0.55 && cover < 0.95, "{format:?} {seed}: {cover}");
                let pieces = d.blobs().iter().filter(|b| b.area > 50).count();
                assert!((2..=3).contains(&pieces), "{format:?} {seed}: {pieces}");
                for b in d.blobs().iter().filter(|b| b.area > 50) {
                    assert!(b.height() >= 2 && b.height() <= 30, "{b:?}");
                }
            }
        }
    }

    #[test]
    fn noise_frames_fill_every_stripe_row_with_runs() {
        let stripe = stripe_rows(240, 0.7, 0.9);
        let f = render(320, 240, PixelFormat::Rgb24, stripe, Scene::Noise, 7);
        let (_, s) = detect(&f, stripe);
        let rows = (stripe.1 - stripe.0) as u32;
        // About w/4 runs per row: half the pixels, alternating at random.
        assert!(s.runs > rows * 60, "{} runs in {rows} rows", s.runs);
        assert!(!s.flags.overflow());
    }

    #[test]
    fn imageproc_peer_agrees_with_the_kernel() {
        let stripe = stripe_rows(240, 0.6, 0.95);
        for scene in [Scene::Line, Scene::Noise] {
            let f = render(320, 240, PixelFormat::Rgb24, stripe, scene, 3);
            let (d, _) = detect(&f, stripe);
            let mut scratch = Vec::new();
            let peer = imageproc_peer(&f, stripe, 60, &mut scratch);
            let mut a: Vec<_> = d
                .blobs()
                .iter()
                .map(|b| {
                    (
                        b.area,
                        b.left as u32,
                        b.top as u32 - stripe.0 as u32,
                        b.sum_x,
                    )
                })
                .collect();
            let mut b: Vec<_> = peer
                .iter()
                .map(|b| (b.area, b.left, b.top, b.sum_x))
                .collect();
            a.sort();
            b.sort();
            assert_eq!(a, b, "{scene:?}");
        }
    }

    #[test]
    fn generator_is_deterministic() {
        let a = render_rgb(64, 48, (30, 40), Scene::Line, 5);
        let b = render_rgb(64, 48, (30, 40), Scene::Line, 5);
        let c = render_rgb(64, 48, (30, 40), Scene::Line, 6);
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
