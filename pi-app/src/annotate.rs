//! Annotated PNGs: the frame with the stripe, corridor, blobs, line profile,
//! gaps and the decision drawn on it, so a camera mount can be tuned by
//! looking.
//!
//! Layout: the frame (dimmed outside the stripe) with the stripe outlined in
//! yellow, the corridor in cyan, each blob boxed in its own colour and the
//! line profile as green dots, the floor line it was judged against as
//! magenta dots; the decision in large letters at the top
//! left. Below the frame a panel: a coverage band (green = line found in
//! that column, dark red = missing), the gaps coloured by kind (obstacle
//! orange, hole blue, line gone grey), the line strength per column, and the
//! decision in words.

use crate::pipeline::{AppDetector, FrameRef};
use anyhow::{Context, Result};
use image::{Rgb, RgbImage};
use laserline_kernel::decide::{Decision, Gap, GapKind, Reason, Verdict};
use laserline_kernel::PixelFormat;
use std::path::Path;

const PANEL: u32 = 112;
const YELLOW: Rgb<u8> = Rgb([255, 220, 0]);
const CYAN: Rgb<u8> = Rgb([0, 220, 255]);
const GREEN: Rgb<u8> = Rgb([40, 255, 60]);
const DARK_RED: Rgb<u8> = Rgb([120, 0, 0]);
const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
const GREY: Rgb<u8> = Rgb([150, 150, 150]);
const MAGENTA: Rgb<u8> = Rgb([255, 0, 255]);
const BLOB_COLOURS: [Rgb<u8>; 8] = [
    Rgb([255, 80, 80]),
    Rgb([80, 160, 255]),
    Rgb([255, 160, 0]),
    Rgb([200, 80, 255]),
    Rgb([0, 255, 200]),
    Rgb([255, 255, 120]),
    Rgb([255, 120, 200]),
    Rgb([140, 255, 80]),
];

/// The colour a gap is drawn in: obstacles orange, holes blue, and grey
/// where the line is gone over the whole gap.
pub fn gap_colour(g: &Gap) -> Rgb<u8> {
    match (g.kind, g.row) {
        (_, None) => GREY,
        (GapKind::Obstacle, _) => Rgb([255, 120, 0]),
        (GapKind::Hole, _) => Rgb([40, 90, 255]),
    }
}

/// The decision in words.
pub fn words(v: &Verdict) -> String {
    let d = v.decision.as_str().to_uppercase();
    let why = match v.reason {
        Reason::Clear => "corridor clear".to_string(),
        Reason::Blocked => match v.decision {
            Decision::Left => "corridor blocked, more floor on the left".to_string(),
            Decision::Right => "corridor blocked, more floor on the right".to_string(),
            _ => "corridor blocked".to_string(),
        },
        Reason::BothSidesBlocked => "blocked on both sides".to_string(),
        Reason::NoLine => "no laser line found".to_string(),
        Reason::Overflow => "overflow: frame not trusted".to_string(),
        Reason::Holding => "holding the previous decision".to_string(),
        _ => v.reason.as_str().replace('_', " "),
    };
    format!("{d}: {why}")
}

pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--annotate {}: cannot create folder", dir.display()))
}

/// Writes `img` as `DIR/<stem of name>.png`.
pub fn save(dir: &Path, name: &str, img: &RgbImage) -> Result<()> {
    let stem = Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| name.replace('/', "_"));
    let path = dir.join(format!("{stem}.png"));
    img.save(&path)
        .with_context(|| format!("{}: cannot write annotated PNG", path.display()))
}

/// The frame's pixels as RGB.
pub fn to_rgb(f: &FrameRef) -> RgbImage {
    let (w, h) = (f.width, f.height);
    let mut img = RgbImage::new(w, h);
    for y in 0..h {
        let row = f.data.get(y as usize * f.stride..).unwrap_or(&[]);
        for x in 0..w {
            let px = pixel(f.format, row, x as usize).unwrap_or([0, 0, 0]);
            img.put_pixel(x, y, Rgb(px));
        }
    }
    img
}

fn yuv(y: u8, u: u8, v: u8) -> [u8; 3] {
    let c = (y as f32 - 16.0) * 1.164;
    let (d, e) = (u as f32 - 128.0, v as f32 - 128.0);
    let q = |x: f32| x.round().clamp(0.0, 255.0) as u8;
    [
        q(c + 1.596 * e),
        q(c - 0.392 * d - 0.813 * e),
        q(c + 2.017 * d),
    ]
}

fn pixel(format: PixelFormat, row: &[u8], x: usize) -> Option<[u8; 3]> {
    let at = |i: usize| row.get(i).copied();
    Some(match format {
        PixelFormat::Gray8 => {
            let g = at(x)?;
            [g, g, g]
        }
        PixelFormat::Rgb24 => [at(3 * x)?, at(3 * x + 1)?, at(3 * x + 2)?],
        PixelFormat::Bgr24 => [at(3 * x + 2)?, at(3 * x + 1)?, at(3 * x)?],
        PixelFormat::Rgba32 => [at(4 * x)?, at(4 * x + 1)?, at(4 * x + 2)?],
        PixelFormat::Bgra32 => [at(4 * x + 2)?, at(4 * x + 1)?, at(4 * x)?],
        PixelFormat::Yuyv => {
            let p = (x / 2) * 4;
            yuv(at(p + (x % 2) * 2)?, at(p + 1)?, at(p + 3)?)
        }
        PixelFormat::Uyvy => {
            let p = (x / 2) * 4;
            yuv(at(p + 1 + (x % 2) * 2)?, at(p)?, at(p + 2)?)
        }
        _ => return None,
    })
}

fn put(img: &mut RgbImage, x: i64, y: i64, c: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, c);
    }
}

fn hline(img: &mut RgbImage, x0: i64, x1: i64, y: i64, c: Rgb<u8>) {
    for x in x0..=x1 {
        put(img, x, y, c);
    }
}

fn vline(img: &mut RgbImage, x: i64, y0: i64, y1: i64, c: Rgb<u8>) {
    for y in y0..=y1 {
        put(img, x, y, c);
    }
}

fn rect(img: &mut RgbImage, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb<u8>) {
    hline(img, x0, x1, y0, c);
    hline(img, x0, x1, y1, c);
    vline(img, x0, y0, y1, c);
    vline(img, x1, y0, y1, c);
}

fn fill(img: &mut RgbImage, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb<u8>) {
    for y in y0..=y1 {
        hline(img, x0, x1, y, c);
    }
}

/// Draws the frame, the detector's last result and the verdict.
pub fn render(f: &FrameRef, det: &AppDetector, v: &Verdict, title: &str) -> RgbImage {
    let base = to_rgb(f);
    let (w, h) = (f.width, f.height);
    let cfg = det.config();
    let (st, sb) = (cfg.stripe.start as i64, cfg.stripe.end as i64 - 1);
    let (cl, cr) = (cfg.corridor.start as i64, cfg.corridor.end as i64 - 1);
    let mut img = RgbImage::new(w, h + PANEL);
    for (x, y, p) in base.enumerate_pixels() {
        let inside = (y as i64) >= st && (y as i64) <= sb;
        let p = if inside { *p } else { Rgb(p.0.map(|c| c / 2)) };
        img.put_pixel(x, y, p);
    }
    let wi = w as i64;
    // The decision in large letters first, so the overlays stay visible
    // when the stripe reaches the top of a small frame.
    let verdict_colour = match v.decision {
        Decision::Forward => GREEN,
        Decision::Stop => Rgb([255, 60, 60]),
        _ => YELLOW,
    };
    let big = v.decision.as_str().to_uppercase();
    let bw = big.len() as i64 * 6 * 3 + 6;
    fill(&mut img, 0, 0, bw, 28, Rgb([0, 0, 0]));
    text(&mut img, 4, 4, 3, &big, verdict_colour);
    // Stripe and corridor.
    rect(&mut img, 0, st - 1, wi - 1, sb + 1, YELLOW);
    vline(&mut img, cl, st, sb, CYAN);
    vline(&mut img, cr, st, sb, CYAN);
    // The floor line the frame was judged against, dotted so the profile
    // and the blob boxes stay
    // visible on it.
    if let Some(fl) = v.floor {
        for x in (0..wi).step_by(3) {
            put(&mut img, x, fl.row(x as f32).round() as i64, MAGENTA);
        }
    }
    // Blobs, each in its own colour.
    for (i, b) in det.blobs().iter().enumerate() {
        let c = BLOB_COLOURS[i % BLOB_COLOURS.len()];
        rect(
            &mut img,
            b.left as i64 - 1,
            b.top as i64 - 1,
            b.right as i64 + 1,
            b.bottom as i64 + 1,
            c,
        );
    }
    // Line profile on the frame.
    let profile = det.profile();
    let mut max_strength = 1u32;
    for (x, p) in profile.iter() {
        if let Some(p) = p {
            put(&mut img, x as i64, p.row.round() as i64, GREEN);
            max_strength = max_strength.max(p.strength);
        }
    }
    // Panel below the frame.
    let top = h as i64;
    fill(
        &mut img,
        0,
        top,
        wi - 1,
        top + PANEL as i64 - 1,
        Rgb([16, 16, 16]),
    );
    for (x, p) in profile.iter() {
        let c = if p.is_some() { GREEN } else { DARK_RED };
        vline(&mut img, x as i64, top + 2, top + 7, c);
    }
    for g in &v.gaps {
        fill(
            &mut img,
            g.left as i64,
            top + 10,
            g.right as i64 - 1,
            top + 19,
            gap_colour(g),
        );
    }
    let (bar_top, bar_bottom) = (top + 24, top + 70);
    for (x, p) in profile.iter() {
        if let Some(p) = p {
            let hgt = (p.strength as f64 / max_strength as f64 * (bar_bottom - bar_top) as f64)
                .round() as i64;
            vline(&mut img, x as i64, bar_bottom - hgt, bar_bottom, GREY);
        }
    }
    vline(&mut img, cl, bar_top, bar_bottom, CYAN);
    vline(&mut img, cr, bar_top, bar_bottom, CYAN);
    // Words.
    text(&mut img, 4, top + 76, 2, &words(v), verdict_colour);
    let detail = format!(
        "{title}  thr {}  blobs {}  line {:.0}%",
        det.threshold(),
        det.blobs().len(),
        v.line_coverage * 100.0
    );
    text(&mut img, 4, top + 98, 1, &detail, WHITE);
    img
}

/// Draws `s` with the 5×7 font at `scale`, clipped to the image.
pub fn text(img: &mut RgbImage, x: i64, y: i64, scale: i64, s: &str, c: Rgb<u8>) {
    let mut cx = x;
    for ch in s.chars() {
        let g = glyph(ch);
        for (r, bits) in g.iter().enumerate() {
            for col in 0..5 {
                if bits & (0x10 >> col) != 0 {
                    fill(
                        img,
                        cx + col * scale,
                        y + r as i64 * scale,
                        cx + (col + 1) * scale - 1,
                        y + (r as i64 + 1) * scale - 1,
                        c,
                    );
                }
            }
        }
        cx += 6 * scale;
    }
}

/// A 5×7 glyph, one byte per row, bit 4 = leftmost column. Lower case is
/// drawn as upper case; anything unknown as `?`.
fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        ' ' => [0; 7],
        '.' => [0, 0, 0, 0, 0, 0x0C, 0x0C],
        ',' => [0, 0, 0, 0, 0x0C, 0x04, 0x08],
        ':' => [0, 0x0C, 0x0C, 0, 0x0C, 0x0C, 0],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        '-' => [0, 0, 0, 0x1F, 0, 0, 0],
        '+' => [0, 0x04, 0x04, 0x1F, 0x04, 0x04, 0],
        '=' => [0, 0, 0x1F, 0, 0x1F, 0, 0],
        '/' => [0, 0x01, 0x02, 0x04, 0x08, 0x10, 0],
        '_' => [0, 0, 0, 0, 0, 0, 0x1F],
        '#' => [0x0A, 0x0A, 0x1F, 0x0A, 0x1F, 0x0A, 0x0A],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '<' => [0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02],
        '>' => [0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08],
        _ => [0x0E, 0x11, 0x01, 0x02, 0x04, 0, 0x04],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::test_args;
    use crate::pipeline::Pipeline;

    /// A grey frame with a bright line across the stripe and a gap in it.
    fn frame() -> (Vec<u8>, u32, u32) {
        let (w, h) = (64u32, 40u32);
        let mut f = vec![20u8; (w * h) as usize];
        for x in 0..w {
            if !(28..40).contains(&x) {
                f[(32 * w + x) as usize] = 220;
            }
        }
        (f, w, h)
    }

    #[test]
    fn draws_stripe_corridor_blobs_profile_and_words() {
        let (data, w, h) = frame();
        let d = test_args(&["--threshold", "100", "--channel", "luma", "--min-area", "1"]);
        let mut p = Pipeline::new(d).unwrap();
        let f = FrameRef {
            data: &data,
            stride: w as usize,
            width: w,
            height: h,
            format: PixelFormat::Gray8,
        };
        let o = p.process("t", &f, None, true).unwrap();
        let det = p.detector().unwrap();
        assert_eq!(det.blobs().len(), 2);
        let img = render(&f, det, &o.verdict, "t");
        assert_eq!(img.dimensions(), (w, h + PANEL));
        let cfg = det.config();
        // Stripe outline in yellow, corridor edges in cyan, profile in green.
        assert_eq!(*img.get_pixel(0, cfg.stripe.start as u32 - 1), YELLOW);
        assert_eq!(
            *img.get_pixel(cfg.corridor.start as u32, cfg.stripe.start as u32 + 1),
            CYAN
        );
        assert_eq!(*img.get_pixel(5, 32), GREEN);
        // Two blobs, two different box colours.
        let mut b = det.blobs().to_vec();
        b.sort_by_key(|b| b.left);
        assert_eq!((b[0].right, b[1].left), (27, 40));
        let c0 = *img.get_pixel(b[0].right as u32 + 1, b[0].top as u32);
        let c1 = *img.get_pixel(b[1].left as u32 - 1, b[1].top as u32);
        assert!(BLOB_COLOURS.contains(&c0) && BLOB_COLOURS.contains(&c1) && c0 != c1);
        // Coverage band: present columns green, the gap's columns dark red.
        assert_eq!(*img.get_pixel(5, h + 4), GREEN);
        assert_eq!(*img.get_pixel(33, h + 4), DARK_RED);
        // Outside the stripe the frame is dimmed.
        assert_eq!(img.get_pixel(30, 38).0[0], 10);
        assert!(words(&o.verdict).contains(':'));
    }

    #[test]
    fn yuyv_and_bgr_convert() {
        assert_eq!(pixel(PixelFormat::Bgr24, &[1, 2, 3], 0), Some([3, 2, 1]));
        // White and black in YUYV.
        assert_eq!(
            pixel(PixelFormat::Yuyv, &[235, 128, 16, 128], 0),
            Some([255, 255, 255])
        );
        assert_eq!(
            pixel(PixelFormat::Yuyv, &[235, 128, 16, 128], 1),
            Some([0, 0, 0])
        );
        assert_eq!(
            pixel(PixelFormat::Uyvy, &[128, 235, 128, 16], 0),
            Some([255, 255, 255])
        );
        assert_eq!(pixel(PixelFormat::Rgb24, &[1, 2], 0), None);
    }
}
