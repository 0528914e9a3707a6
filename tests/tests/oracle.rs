//! The oracle: the kernel's blob statistics must equal those of the plain
//! flood-fill labeller (`laserline_tests::reference`), which shares no code
//! with it, on random images of random sizes and on adversarial shapes, at
//! 4- and 8-connectivity.
//!
//! Two kernel entry points are checked: the bare [`Labeler`] fed with
//! [`runs::extract`] row by row, and the whole [`Detector`] (grey frames,
//! fixed threshold, stripe sub-ranges, area filter). Blobs are compared as
//! multisets (both sides sorted): area, left, top, width and height exactly,
//! the centroid to 1e-9 relative.
//!
//! Capacities: with `R = ⌈W/2⌉` runs and `L = 2R` slots nothing may ever
//! overflow; with smaller capacities a frame is either flagged or exact —
//! never a panic, never a clean-looking truncated result.
//!
//! Case counts follow `PROPTEST_CASES` (default 64 per property).

use laserline_kernel::label::LabelFlags;
use laserline_kernel::runs::{self, Run};
use laserline_kernel::{
    AreaFilter, Blob, Channel, Config, ConfigError, Connectivity, Detector, FrameFlags,
    PixelFormat, Span, Threshold,
};
use laserline_tests::reference::{self, RefBlob};
use proptest::prelude::*;
use std::cmp::Ordering;

/// The widest frame the oracle feeds to the detector.
const MAX_W: usize = 1640;
/// Blobs kept per frame by the detector under test.
const DET_B: usize = 4096;
/// Worst-case capacities for 1640 columns; `B` bounds the blobs kept.
type Det = Detector<MAX_W, { MAX_W / 2 }, MAX_W, DET_B>;
/// Pixels in a random image (keeps debug-build runs fast); at most half of
/// them can be separate blobs, so `BIG_B` never overflows on those (larger
/// adversarial images may overflow it, and must then say so).
const MAX_PIXELS: usize = 16384;
const BIG_B: usize = MAX_PIXELS / 2;
/// Adversarial images above this many pixels get fewer labeller variants.
const HEAVY: usize = 100_000;

// ---------------------------------------------------------------- images

/// A binary image, row-major, `true` = laser.
#[derive(Clone, Debug)]
struct Mask {
    w: usize,
    h: usize,
    px: Vec<bool>,
}

impl Mask {
    fn new(w: usize, h: usize) -> Mask {
        Mask {
            w,
            h,
            px: vec![false; w * h],
        }
    }

    fn from_fn(w: usize, h: usize, f: impl Fn(usize, usize) -> bool) -> Mask {
        let mut m = Mask::new(w, h);
        for y in 0..h {
            for x in 0..w {
                m.px[y * w + x] = f(x, y);
            }
        }
        m
    }

    fn get(&self, x: usize, y: usize) -> bool {
        self.px[y * self.w + x]
    }

    fn set(&mut self, x: usize, y: usize) {
        if x < self.w && y < self.h {
            self.px[y * self.w + x] = true;
        }
    }

    /// The mask as a grey frame: laser pixels get varied scores above 127,
    /// background varied scores at or below it (so threshold 127 recovers
    /// the mask and the run extractor's fast skip sees mixed bytes).
    fn to_frame(&self) -> Vec<u8> {
        let mut f = vec![0u8; self.w * self.h];
        for y in 0..self.h {
            for x in 0..self.w {
                let v = ((x * 7 + y * 13) % 128) as u8;
                f[y * self.w + x] = if self.get(x, y) { 128 + v } else { v };
            }
        }
        f
    }

    fn max_runs_per_row(&self) -> usize {
        (0..self.h)
            .map(|y| {
                (0..self.w)
                    .filter(|&x| self.get(x, y) && (x == 0 || !self.get(x - 1, y)))
                    .count()
            })
            .max()
            .unwrap_or(0)
    }
}

/// splitmix64: small, seedable, good enough for pictures.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// True with probability `percent` / 100.
    fn chance(&mut self, percent: u32) -> bool {
        (self.next() % 100) < percent as u64
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}

/// How a random image is drawn.
#[derive(Clone, Copy, Debug)]
enum Texture {
    /// Every pixel independent.
    Noise,
    /// Each pixel copies the one above most of the time: vertical streaks,
    /// combs and long merges.
    Streaks,
    /// Runs of random lengths: long horizontal pieces that overlap in
    /// every way.
    Runs,
}

fn random_mask(w: usize, h: usize, seed: u64, texture: Texture, density: u32) -> Mask {
    let mut rng = Rng(seed);
    let mut m = Mask::new(w, h);
    for y in 0..h {
        match texture {
            Texture::Noise => {
                for x in 0..w {
                    m.px[y * w + x] = rng.chance(density);
                }
            }
            Texture::Streaks => {
                for x in 0..w {
                    m.px[y * w + x] = if y > 0 && rng.chance(85) {
                        m.px[(y - 1) * w + x]
                    } else {
                        rng.chance(density)
                    };
                }
            }
            Texture::Runs => {
                let mut x = 0;
                let mut on = rng.chance(density);
                while x < w {
                    let mean = if on { density + 1 } else { 101 - density } as u64;
                    let len = 1 + rng.below(mean / 4 + 1) as usize;
                    for i in x..(x + len).min(w) {
                        m.px[y * w + i] = on;
                    }
                    x += len;
                    on = !on;
                }
            }
        }
    }
    m
}

// ----------------------------------------------------------- comparisons

/// One blob's statistics, whichever side computed them.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Stat {
    area: u32,
    left: u32,
    top: u32,
    width: u32,
    height: u32,
    cx: f64,
    cy: f64,
}

impl Stat {
    fn key(&self) -> (u32, u32, u32, u32, u32) {
        (self.area, self.left, self.top, self.width, self.height)
    }

    fn order(&self, o: &Stat) -> Ordering {
        self.key()
            .cmp(&o.key())
            .then(self.cx.total_cmp(&o.cx))
            .then(self.cy.total_cmp(&o.cy))
    }

    fn same(&self, o: &Stat) -> bool {
        self.key() == o.key() && close(self.cx, o.cx) && close(self.cy, o.cy)
    }
}

impl From<&Blob> for Stat {
    fn from(b: &Blob) -> Stat {
        Stat {
            area: b.area,
            left: b.left as u32,
            top: b.top as u32,
            width: b.width() as u32,
            height: b.height() as u32,
            cx: b.cx(),
            cy: b.cy(),
        }
    }
}

impl From<&RefBlob> for Stat {
    fn from(b: &RefBlob) -> Stat {
        Stat {
            area: b.area,
            left: b.left,
            top: b.top,
            width: b.width,
            height: b.height,
            cx: b.cx,
            cy: b.cy,
        }
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

fn sorted(mut v: Vec<Stat>) -> Vec<Stat> {
    v.sort_by(Stat::order);
    v
}

/// Equal as multisets, or a message naming the first difference.
fn same_multiset(what: &str, got: Vec<Stat>, want: Vec<Stat>) -> Result<(), String> {
    let (got, want) = (sorted(got), sorted(want));
    if got.len() != want.len() {
        let missing = want.iter().find(|w| !got.iter().any(|g| g.same(w)));
        let extra = got.iter().find(|g| !want.iter().any(|w| w.same(g)));
        return Err(format!(
            "{what}: {} blobs, reference has {}; first missing {missing:?}, first extra {extra:?}",
            got.len(),
            want.len()
        ));
    }
    for (g, w) in got.iter().zip(&want) {
        if !g.same(w) {
            return Err(format!("{what}: kernel {g:?} != reference {w:?}"));
        }
    }
    Ok(())
}

/// Every blob of `got` is in `want` (multiset inclusion), or a message.
fn sub_multiset(what: &str, got: Vec<Stat>, want: Vec<Stat>) -> Result<(), String> {
    let (got, want) = (sorted(got), sorted(want));
    let mut j = 0;
    for g in &got {
        while j < want.len() && want[j].order(g) == Ordering::Less && !want[j].same(g) {
            j += 1;
        }
        if j == want.len() || !want[j].same(g) {
            return Err(format!("{what}: kernel blob {g:?} is not in the reference"));
        }
        j += 1;
    }
    Ok(())
}

fn eight(c: Connectivity) -> bool {
    c == Connectivity::Eight
}

/// The reference's blobs of `m`, rows offset by `y0`.
fn reference(m: &Mask, c: Connectivity, y0: u32) -> Vec<Stat> {
    reference::label(&m.px, m.w, m.h, eight(c), y0)
        .iter()
        .map(Stat::from)
        .collect()
}

// ------------------------------------------------------------- the kernel

/// Runs `f` on a thread with a large stack: the worst-case capacities are a
/// few hundred KiB inline, and debug builds copy them more than once on the
/// way into a `Box`, which a test thread's 2 MiB does not survive.
fn on_big_stack<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .stack_size(64 << 20)
            .spawn_scoped(s, f)
            .expect("spawn a labelling thread")
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e))
    })
}

/// What the bare labeller made of a mask.
struct Labelled {
    blobs: Vec<Stat>,
    runs_overflow: bool,
    flags: LabelFlags,
    total: u32,
}

/// Labels `m` with `Labeler<R, L, B>`, rows `y0..`, runs from
/// [`runs::extract`]. With `skip_empty`, rows without laser are not pushed at
/// all (the labeller's gap path).
fn label_kernel<const R: usize, const L: usize, const B: usize>(
    m: &Mask,
    c: Connectivity,
    y0: u16,
    filter: AreaFilter,
    skip_empty: bool,
) -> Labelled {
    on_big_stack(|| label_kernel_here::<R, L, B>(m, c, y0, filter, skip_empty))
}

fn label_kernel_here<const R: usize, const L: usize, const B: usize>(
    m: &Mask,
    c: Connectivity,
    y0: u16,
    filter: AreaFilter,
    skip_empty: bool,
) -> Labelled {
    let mut l = Box::new(laserline_kernel::Labeler::<R, L, B>::new(
        m.w as u16, c, filter,
    ));
    let frame = m.to_frame();
    let mut runs: heapless::Vec<Run, R> = heapless::Vec::new();
    let mut runs_overflow = false;
    for y in 0..m.h {
        let row = &frame[y * m.w..(y + 1) * m.w];
        if runs::extract(row, 127, &mut runs).is_err() {
            runs_overflow = true;
        }
        if skip_empty && runs.is_empty() {
            continue;
        }
        l.push_row(y0 + y as u16, &runs)
            .expect("runs from runs::extract, rows in order");
    }
    let blobs = l.finish().iter().map(Stat::from).collect();
    Labelled {
        blobs,
        runs_overflow,
        flags: l.flags(),
        total: l.blobs_total(),
    }
}

/// The labeller with room for everything agrees exactly with the reference
/// (rows pushed all, and without the empty ones).
fn check_labeler(name: &str, m: &Mask, y0: u16) -> Result<usize, String> {
    check_labeler_with(name, m, y0, &[false, true])
}

fn check_labeler_with(name: &str, m: &Mask, y0: u16, skips: &[bool]) -> Result<usize, String> {
    let mut compared = 0;
    for c in [Connectivity::Four, Connectivity::Eight] {
        let want = reference(m, c, y0 as u32);
        for &skip in skips {
            let what = format!("{name} {}x{} {c:?} labeler skip_empty={skip}", m.w, m.h);
            let got = label_kernel::<{ MAX_W / 2 }, MAX_W, BIG_B>(m, c, y0, AreaFilter::ALL, skip);
            if got.runs_overflow || got.flags.slots_overflow {
                return Err(format!("{what}: overflow flagged at worst-case capacities"));
            }
            if got.total as usize != want.len() {
                return Err(format!(
                    "{what}: blobs_total {} != {}",
                    got.total,
                    want.len()
                ));
            }
            // Only more blobs than the output holds may overflow, and then
            // the output is full of the reference's blobs.
            if got.flags.blobs_overflow != (want.len() > BIG_B) {
                return Err(format!(
                    "{what}: blobs_overflow {} with {} blobs (B = {BIG_B})",
                    got.flags.blobs_overflow,
                    want.len()
                ));
            }
            compared += got.blobs.len();
            if got.flags.blobs_overflow {
                if got.blobs.len() != BIG_B {
                    return Err(format!("{what}: {} blobs kept", got.blobs.len()));
                }
                sub_multiset(&what, got.blobs, want.clone())?;
            } else {
                same_multiset(&what, got.blobs, want.clone())?;
            }
        }
    }
    Ok(compared)
}

/// One detector run on a grey frame.
#[derive(Clone, Copy, Debug)]
struct DetCase {
    threshold: u8,
    stripe: (usize, usize),
    connectivity: Connectivity,
    min_area: u32,
    max_area_fraction: f32,
    /// `Config::smooth` (1 = the frame's scores as they are).
    smooth: u8,
    /// `Config::ridge` (0 = off).
    ridge: u8,
}

/// The score image of the stripe as the kernel's documentation defines it,
/// written out plainly: each row's grey values averaged over `smooth`
/// columns (clipped at the ends, rounded half up), then each pixel minus the
/// higher of the pixels `ridge` rows above and below it inside the stripe
/// (saturating; a missing neighbour is left out).
fn reference_scores(
    frame: &[u8],
    w: usize,
    (top, bottom): (usize, usize),
    smooth: u8,
    ridge: u8,
) -> Vec<u8> {
    let half = (smooth / 2) as usize;
    let mut sm = vec![0u8; (bottom - top) * w];
    for y in top..bottom {
        for x in 0..w {
            let lo = x.saturating_sub(half);
            let hi = (x + half).min(w - 1);
            let sum: u32 = frame[y * w + lo..=y * w + hi]
                .iter()
                .map(|&v| v as u32)
                .sum();
            let n = (hi - lo + 1) as u32;
            sm[(y - top) * w + x] = ((sum as f64) / n as f64).round() as u8;
        }
    }
    if ridge == 0 {
        return sm;
    }
    let d = ridge as usize;
    let rows = bottom - top;
    let mut out = vec![0u8; rows * w];
    for y in 0..rows {
        for x in 0..w {
            let c = sm[y * w + x];
            let above = (y >= d).then(|| sm[(y - d) * w + x]);
            let below = (y + d < rows).then(|| sm[(y + d) * w + x]);
            out[y * w + x] = match (above, below) {
                (None, None) => c,
                (a, b) => c.saturating_sub(a.unwrap_or(0).max(b.unwrap_or(0))),
            };
        }
    }
    out
}

/// Runs `Det` on `frame` and compares with the reference on the thresholded
/// stripe. Unflagged means exact; the only overflow allowed at these
/// capacities is more than `DET_B` blobs kept, and then the blobs kept are
/// exactly `DET_B` of the reference's.
fn check_detector(
    name: &str,
    frame: &[u8],
    w: usize,
    h: usize,
    k: DetCase,
) -> Result<usize, String> {
    on_big_stack(|| check_detector_here(name, frame, w, h, k))
}

fn check_detector_here(
    name: &str,
    frame: &[u8],
    w: usize,
    h: usize,
    k: DetCase,
) -> Result<usize, String> {
    let what = format!("{name} {w}x{h} {k:?} detector");
    let (top, bottom) = k.stripe;
    let mut cfg = Config::new(w as u16, h as u16, PixelFormat::Gray8);
    cfg.channel = Channel::Luma;
    cfg.threshold = Threshold::Fixed(k.threshold);
    cfg.stripe = Span::new(top as u16, bottom as u16);
    cfg.corridor = Span::new(0, w as u16);
    cfg.connectivity = k.connectivity;
    cfg.min_area = k.min_area;
    cfg.max_area_fraction = k.max_area_fraction;
    cfg.smooth = k.smooth;
    cfg.ridge = k.ridge;
    // Written out, not taken from Config: floor(F × stripe area), inclusive.
    let max_px = (k.max_area_fraction as f64 * ((bottom - top) * w) as f64).floor() as u32;
    let mut det = match Det::new(cfg) {
        Ok(d) => Box::new(d),
        Err(ConfigError::MinArea) if k.min_area > max_px => return Ok(0),
        Err(e) => return Err(format!("{what}: config refused: {e}")),
    };
    let s = det
        .process_frame(frame, w, false)
        .map_err(|e| format!("{what}: {e}"))?;
    let mask = Mask {
        w,
        h: bottom - top,
        px: reference_scores(frame, w, (top, bottom), k.smooth, k.ridge)
            .iter()
            .map(|&v| v > k.threshold)
            .collect(),
    };
    let all = reference(&mask, k.connectivity, top as u32);
    let want: Vec<Stat> = all
        .iter()
        .copied()
        .filter(|b| k.min_area <= b.area && b.area <= max_px)
        .collect();
    let got: Vec<Stat> = det.blobs().iter().map(Stat::from).collect();
    let f: FrameFlags = s.flags;
    if f.runs_overflow || f.slots_overflow {
        return Err(format!("{what}: {f:?} at worst-case capacities"));
    }
    if s.blobs_total as usize != all.len() {
        return Err(format!(
            "{what}: blobs_total {} != {}",
            s.blobs_total,
            all.len()
        ));
    }
    if s.blobs_kept as usize != got.len() {
        return Err(format!(
            "{what}: blobs_kept {} but {} blobs",
            s.blobs_kept,
            got.len()
        ));
    }
    if f.blobs_overflow != (want.len() > DET_B) {
        return Err(format!(
            "{what}: blobs_overflow {} with {} blobs to keep (B = {DET_B})",
            f.blobs_overflow,
            want.len()
        ));
    }
    let n = got.len();
    if f.blobs_overflow {
        if n != DET_B || s.blobs_dropped as usize != want.len() - DET_B {
            return Err(format!(
                "{what}: kept {n}, dropped {} of {}",
                s.blobs_dropped,
                want.len()
            ));
        }
        sub_multiset(&what, got, want)?;
    } else {
        same_multiset(&what, got, want)?;
    }
    Ok(n)
}

/// Every check on one mask: the labeller at both connectivities (rows at 0
/// and offset), the detector on the whole frame and on a middle stripe.
fn check_mask(name: &str, m: &Mask) -> usize {
    let run = || -> Result<usize, String> {
        // Row offsets and the gap path are also covered by the random
        // properties; on big frames (debug builds) they are checked small.
        let mut n = if m.px.len() <= HEAVY {
            check_labeler(name, m, 0)? + check_labeler(name, m, 1000)?
        } else {
            check_labeler_with(name, m, 0, &[false])?
        };
        if m.w <= MAX_W {
            let frame = m.to_frame();
            let mut stripes = vec![(0, m.h)];
            if m.h >= 3 {
                stripes.push((m.h / 3, m.h - m.h / 3));
            }
            for stripe in stripes {
                for connectivity in [Connectivity::Four, Connectivity::Eight] {
                    let k = DetCase {
                        threshold: 127,
                        stripe,
                        connectivity,
                        min_area: 1,
                        max_area_fraction: 1.0,
                        // The shapes as drawn.
                        smooth: 1,
                        ridge: 0,
                    };
                    n += check_detector(name, &frame, m.w, m.h, k)?;
                }
            }
        }
        Ok(n)
    };
    match run() {
        Ok(n) => n,
        Err(e) => panic!("{e}"),
    }
}

// ------------------------------------------------------ adversarial shapes

fn checkerboard(w: usize, h: usize, cell: usize, phase: usize) -> Mask {
    Mask::from_fn(w, h, |x, y| (x / cell + y / cell + phase).is_multiple_of(2))
}

/// Teeth (`tooth` wide, `gap` apart) that meet only on the last row (`down`)
/// or only on the first. `bridge` says how the joining row looks: full, or
/// only under the gaps (so teeth meet diagonally: one blob at 8, none at 4).
fn comb(w: usize, h: usize, tooth: usize, gap: usize, down: bool, diagonal_only: bool) -> Mask {
    let join = if down { h - 1 } else { 0 };
    Mask::from_fn(w, h, |x, y| {
        let in_tooth = x % (tooth + gap) < tooth;
        if y == join && h > 1 {
            if diagonal_only {
                !in_tooth
            } else {
                true
            }
        } else {
            in_tooth
        }
    })
}

/// Vertical teeth at even columns joined pairwise by one pixel; the join of
/// teeth `i` and `i + 1` is at row `row(i)`, so unions happen in any order.
fn ladder(w: usize, h: usize, row: impl Fn(usize) -> usize) -> Mask {
    let mut m = Mask::from_fn(w, h, |x, _| x.is_multiple_of(2));
    for i in 0..w / 2 {
        m.set(2 * i + 1, row(i) % h);
    }
    m
}

/// Draws a square spiral into `m`: an `arm`-wide brush walks right, down,
/// left, up, ... from `(off, off)` inside the box shrunk by `off` on every
/// side, each loop `step` pixels inside the last (so arms are `step - arm`
/// apart).
fn spiral_into(m: &mut Mask, arm: usize, step: usize, off: usize) {
    let (w, h) = (m.w as i64 - 2 * off as i64, m.h as i64 - 2 * off as i64);
    if w < arm as i64 || h < arm as i64 {
        return;
    }
    let (mut hl, mut vl) = (w - arm as i64, h - arm as i64);
    let (mut x, mut y) = (off as i64, off as i64);
    let paint = |m: &mut Mask, x: i64, y: i64| {
        for dy in 0..arm {
            for dx in 0..arm {
                m.set(x as usize + dx, y as usize + dy);
            }
        }
    };
    paint(m, x, y);
    for seg in 0usize.. {
        let len = if seg.is_multiple_of(2) { hl } else { vl };
        if len <= 0 || (seg >= 2 && len < step as i64 / 2) {
            break;
        }
        let (dx, dy) = [(1, 0), (0, 1), (-1, 0), (0, -1)][seg % 4];
        for _ in 0..len {
            x += dx;
            y += dy;
            paint(m, x, y);
        }
        if seg >= 2 {
            if seg.is_multiple_of(2) {
                vl -= step as i64;
            } else {
                hl -= step as i64;
            }
        }
    }
}

fn spiral(w: usize, h: usize, arm: usize, gap: usize) -> Mask {
    let mut m = Mask::new(w, h);
    spiral_into(&mut m, arm, arm + gap, 0);
    m
}

/// Two spirals wound into each other's gaps.
fn twin_spiral(w: usize, h: usize, arm: usize, gap: usize) -> Mask {
    let mut m = Mask::new(w, h);
    let step = 2 * (arm + gap);
    spiral_into(&mut m, arm, step, 0);
    spiral_into(&mut m, arm, step, arm + gap);
    m
}

/// Something like a camera's view: a wavy, broken laser line a few pixels
/// thick across the whole width, plus scattered boxes and specks.
fn laser_scene(w: usize, h: usize, seed: u64) -> Mask {
    let mut rng = Rng(seed);
    let mut m = Mask::new(w, h);
    let base = h as f64 * 0.75;
    for x in 0..w {
        if (x / 37) % 9 == 4 {
            continue; // a gap in the line
        }
        let c = base + 0.1 * h as f64 * (x as f64 / 53.0).sin();
        let thick = 2 + (x / 61) % 5;
        for d in 0..thick {
            m.set(x, c as usize + d);
        }
    }
    for _ in 0..60 {
        let (x0, y0) = (rng.below(w as u64) as usize, rng.below(h as u64) as usize);
        let (bw, bh) = (1 + rng.below(40) as usize, 1 + rng.below(30) as usize);
        for y in y0..y0 + bh {
            for x in x0..x0 + bw {
                m.set(x, y);
            }
        }
    }
    for _ in 0..800 {
        let (x, y) = (rng.below(w as u64) as usize, rng.below(h as u64) as usize);
        m.set(x, y);
    }
    m
}

/// Concentric square rings, `gap` apart; with `corner_bridges` each ring
/// touches the next only through one diagonal pixel step at a corner.
fn rings(w: usize, h: usize, gap: usize, corner_bridges: bool) -> Mask {
    let mut m = Mask::new(w, h);
    let step = gap + 1;
    let mut k = 0;
    while 2 * k * step < w.min(h) {
        let (l, t) = (k * step, k * step);
        let (r, b) = (w - 1 - k * step, h - 1 - k * step);
        for x in l..=r {
            m.set(x, t);
            m.set(x, b);
        }
        for y in t..=b {
            m.set(l, y);
            m.set(r, y);
        }
        if corner_bridges && gap >= 1 && k > 0 {
            // A diagonal chain from the outer ring's corner to this one's.
            for d in 1..step {
                m.set(l - step + d, t - step + d);
            }
        }
        k += 1;
    }
    m
}

/// Single pixels on every border: every other pixel along all four edges,
/// which includes the four corners when the sizes allow.
fn border_dots(w: usize, h: usize) -> Mask {
    Mask::from_fn(w, h, |x, y| {
        let edge = x == 0 || y == 0 || x == w - 1 || y == h - 1;
        edge && (x + y).is_multiple_of(2)
    })
}

fn corners(w: usize, h: usize) -> Mask {
    Mask::from_fn(w, h, |x, y| {
        (x == 0 || x == w - 1) && (y == 0 || y == h - 1)
    })
}

/// Diagonal strokes `step` apart, `thick` pixels per row, slope one column
/// per row (`anti` mirrors them).
fn staircase(w: usize, h: usize, step: usize, thick: usize, anti: bool) -> Mask {
    Mask::from_fn(w, h, |x, y| {
        let xx = if anti { w - 1 - x } else { x };
        (xx + 4 * w - y) % step < thick
    })
}

/// Wide steps: row `y` holds `[run·y, run·y + len)`, so rows overlap by
/// `len - run` pixels (4-connected when positive, 8-connected when zero).
fn wide_steps(w: usize, h: usize, run: usize, len: usize) -> Mask {
    Mask::from_fn(w, h, |x, y| x >= run * y && x < run * y + len)
}

#[test]
fn checkerboards() {
    let mut n = 0;
    for (w, h) in [
        (1, 1),
        (2, 2),
        (3, 3),
        (33, 17),
        (64, 64),
        (1640, 8),
        (1639, 3),
    ] {
        for cell in [1, 2, 3] {
            for phase in [0, 1] {
                n += check_mask("checkerboard", &checkerboard(w, h, cell, phase));
            }
        }
    }
    println!("checkerboards: {n} blobs compared");
}

#[test]
fn combs_merge_on_the_last_row() {
    let mut n = 0;
    for (w, h) in [(2, 2), (9, 5), (64, 40), (1640, 6), (1640, 2)] {
        for (tooth, gap) in [(1, 1), (2, 1), (1, 3), (5, 2)] {
            for down in [true, false] {
                for diag in [false, true] {
                    let m = comb(w, h, tooth, gap, down, diag);
                    n += check_mask("comb", &m);
                    // Mirrored: teeth ending flush with the right border.
                    let mirrored = Mask::from_fn(w, h, |x, y| m.get(w - 1 - x, y));
                    n += check_mask("comb-mirrored", &mirrored);
                }
            }
        }
    }
    // Joins in every order: top down, bottom up, scattered.
    for (w, h) in [(41, 20), (1640, 12)] {
        n += check_mask("ladder-down", &ladder(w, h, |i| i));
        n += check_mask("ladder-up", &ladder(w, h, |i| h - 1 - i % h));
        n += check_mask("ladder-scattered", &ladder(w, h, |i| i * 7 + i / 3));
    }
    println!("combs: {n} blobs compared");
}

#[test]
fn spirals() {
    let mut n = 0;
    for (w, h) in [(1, 1), (5, 5), (16, 9), (101, 77), (640, 120)] {
        for (arm, gap) in [(1, 1), (2, 1), (1, 2), (3, 2)] {
            n += check_mask("spiral", &spiral(w, h, arm, gap));
            n += check_mask("twin-spiral", &twin_spiral(w, h, arm, gap));
        }
    }
    println!("spirals: {n} blobs compared");
}

#[test]
fn single_pixels_at_the_borders() {
    let mut n = 0;
    for (w, h) in [
        (1, 1),
        (1, 2),
        (2, 1),
        (1, 9),
        (9, 1),
        (2, 2),
        (7, 5),
        (1640, 4),
        (1640, 1),
    ] {
        n += check_mask("border-dots", &border_dots(w, h));
        n += check_mask("corners", &corners(w, h));
        for (x, y) in [
            (0, 0),
            (w - 1, 0),
            (0, h - 1),
            (w - 1, h - 1),
            (w / 2, 0),
            (0, h / 2),
        ] {
            let mut m = Mask::new(w, h);
            m.set(x, y);
            n += check_mask("one-pixel", &m);
        }
    }
    println!("borders: {n} blobs compared");
}

#[test]
fn all_laser_and_no_laser_frames() {
    let mut n = 0;
    for (w, h) in [
        (1, 1),
        (1640, 1),
        (1, 1232),
        (2, 3),
        (640, 480),
        (1640, 1232),
    ] {
        for on in [true, false] {
            let m = Mask::from_fn(w, h, |_, _| on);
            n += check_mask(if on { "all-laser" } else { "no-laser" }, &m);
        }
    }
    println!("all/none: {n} blobs compared");
}

#[test]
fn density_sweep() {
    let mut n = 0;
    for density in (0..=100).step_by(5) {
        for (i, texture) in [Texture::Noise, Texture::Streaks, Texture::Runs]
            .into_iter()
            .enumerate()
        {
            let m = random_mask(
                160,
                40,
                1000 + density as u64 * 3 + i as u64,
                texture,
                density,
            );
            n += check_mask("density", &m);
        }
    }
    // Full-size frames: a scene (exact), and dense noise (more blobs than
    // B: flagged, and what is kept is the reference's).
    for density in [0, 50] {
        let m = if density == 0 {
            laser_scene(1640, 1232, 99)
        } else {
            random_mask(1640, 1232, 7 + density as u64, Texture::Noise, density)
        };
        let frame = m.to_frame();
        for connectivity in [Connectivity::Four, Connectivity::Eight] {
            let k = DetCase {
                threshold: 127,
                stripe: (0, 1232),
                connectivity,
                min_area: 1,
                max_area_fraction: 1.0,
                smooth: 1,
                ridge: 0,
            };
            n += check_detector("full-frame-noise", &frame, 1640, 1232, k).unwrap();
        }
    }
    println!("density: {n} blobs compared");
}

#[test]
fn diagonal_staircases() {
    let mut n = 0;
    for (w, h) in [(3, 3), (50, 50), (1640, 24)] {
        for (step, thick) in [(w + h, 1), (2, 1), (3, 1), (4, 2), (5, 2)] {
            for anti in [false, true] {
                n += check_mask("staircase", &staircase(w, h, step, thick, anti));
            }
        }
    }
    // Long staircases across the widest frame: 8-connected only, and
    // 4-connected, 820 rows deep.
    for (run, len) in [(2, 2), (2, 3), (1, 1), (1, 2)] {
        n += check_mask("wide-steps", &wide_steps(1640, 820, run, len));
    }
    println!("staircases: {n} blobs compared");
}

#[test]
fn nested_rings() {
    let mut n = 0;
    for (w, h) in [(1, 1), (3, 3), (4, 4), (21, 21), (40, 25), (300, 200)] {
        for gap in [1, 2] {
            for bridges in [false, true] {
                n += check_mask("rings", &rings(w, h, gap, bridges));
            }
        }
        // A ring around a single centre pixel.
        let mut m = rings(w, h, 1, false);
        m.set(w / 2, h / 2);
        n += check_mask("ring-dot", &m);
    }
    println!("rings: {n} blobs compared");
}

// ------------------------------------------------------- random properties

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(64)
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        // Integration tests have no lib.rs for proptest to sit next to.
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(
                "proptest-regressions/oracle.txt",
            ),
        )),
        ..ProptestConfig::default()
    }
}

/// Sizes from 1×1 to 1640 wide; heights keep the image under
/// `MAX_PIXELS`.
fn size() -> impl Strategy<Value = (usize, usize)> {
    prop_oneof![
        (1usize..=8, 1usize..=8),
        (1usize..=64, 1usize..=64),
        (1usize..=MAX_W).prop_flat_map(|w| (Just(w), 1..=(MAX_PIXELS / w).clamp(1, 64))),
        (MAX_W - 8..=MAX_W, 1usize..=9),
    ]
}

fn texture() -> impl Strategy<Value = Texture> {
    prop_oneof![
        Just(Texture::Noise),
        Just(Texture::Streaks),
        Just(Texture::Runs)
    ]
}

/// A grey frame whose values crowd around the threshold `t` (at, just
/// below, just above) with some anywhere, so strictness is exercised.
fn grey_frame(w: usize, h: usize, seed: u64, t: u8, mask: &Mask) -> Vec<u8> {
    let mut rng = Rng(seed ^ 0x5eed);
    let mut f = vec![0u8; w * h];
    for (i, v) in f.iter_mut().enumerate() {
        let on = mask.px[i];
        *v = match (rng.below(4), on) {
            (0, _) => rng.below(256) as u8,
            (1, true) => t.saturating_add(1),
            (1, false) => t,
            (_, true) => t.saturating_add(1 + rng.below(3) as u8),
            (_, false) => t.saturating_sub(rng.below(3) as u8),
        };
    }
    f
}

proptest! {
    #![proptest_config(config(cases()))]

    /// The labeller at worst-case capacities equals the reference exactly,
    /// at 4 and 8, rows at 0 or offset, with and without empty rows pushed.
    #[test]
    fn labeler_equals_reference(
        (w, h) in size(),
        seed in any::<u64>(),
        tex in texture(),
        density in 0u32..=100,
        y0 in prop_oneof![Just(0u16), 0u16..2000],
    ) {
        let m = random_mask(w, h, seed, tex, density);
        check_labeler("random", &m, y0).map_err(TestCaseError::fail)?;
    }

    /// The whole detector on grey frames: fixed threshold, any stripe, any
    /// area filter, equals the reference on the thresholded stripe.
    #[test]
    fn detector_equals_reference(
        (w, h) in size(),
        seed in any::<u64>(),
        tex in texture(),
        density in 0u32..=100,
        t in prop_oneof![1 => Just(0u8), 2 => Just(127u8), 1 => Just(254u8), 1 => Just(255u8), 6 => any::<u8>()],
        (a, b) in (0.0f64..1.0, 0.0f64..1.0),
        eight in any::<bool>(),
        min_area in prop_oneof![3 => Just(1u32), 1 => Just(0u32), 3 => 0u32..8, 1 => 0u32..200],
        frac in prop_oneof![2 => Just(1.0f32), 1 => 0.001f32..0.05, 2 => 0.05f32..1.0],
        smooth in prop_oneof![3 => Just(1u8), 2 => (1u8..=15).prop_map(|k| 2 * k + 1)],
        ridge in prop_oneof![3 => Just(0u8), 2 => 1u8..=15],
    ) {
        let m = random_mask(w, h, seed, tex, density);
        let frame = grey_frame(w, h, seed, t, &m);
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        let top = ((lo * h as f64) as usize).min(h - 1);
        let bottom = ((hi * h as f64).ceil() as usize).clamp(top + 1, h);
        let k = DetCase {
            threshold: t,
            stripe: (top, bottom),
            connectivity: if eight { Connectivity::Eight } else { Connectivity::Four },
            min_area,
            max_area_fraction: frac,
            smooth,
            ridge,
        };
        check_detector("random-grey", &frame, w, h, k).map_err(TestCaseError::fail)?;
    }

    /// Capacities smaller than needed: never a panic; flagged, or exact.
    /// A row with more runs than `R` is always flagged; without run or slot
    /// overflow, `B` overflows exactly when more blobs pass than it holds.
    #[test]
    fn small_capacities_flag_or_are_exact(
        (w, h) in (1usize..=64, 1usize..=32),
        seed in any::<u64>(),
        tex in texture(),
        density in 0u32..=100,
        eight in any::<bool>(),
    ) {
        let m = random_mask(w, h, seed, tex, density);
        let c = if eight { Connectivity::Eight } else { Connectivity::Four };
        let want = reference(&m, c, 0);
        // The bare labeller.
        let got = label_kernel::<4, 6, 5>(&m, c, 0, AreaFilter::ALL, false);
        prop_assert_eq!(got.runs_overflow, m.max_runs_per_row() > 4);
        if !got.runs_overflow && !got.flags.slots_overflow {
            prop_assert_eq!(got.flags.blobs_overflow, want.len() > 5);
        }
        if got.runs_overflow || got.flags.any() {
            prop_assert!(got.runs_overflow || got.flags.slots_overflow || got.blobs.len() == 5);
        } else {
            same_multiset("small labeler", got.blobs, want.clone()).map_err(TestCaseError::fail)?;
        }
        // The detector.
        let mut cfg = Config::new(w as u16, h as u16, PixelFormat::Gray8);
        cfg.channel = Channel::Luma;
        cfg.threshold = Threshold::Fixed(127);
        cfg.stripe = Span::new(0, h as u16);
        cfg.corridor = Span::new(0, w as u16);
        cfg.connectivity = c;
        cfg.min_area = 1;
        (cfg.smooth, cfg.ridge) = (1, 0); // the mask as drawn
        let mut d = Box::new(Detector::<64, 3, 5, 4>::new(cfg).unwrap());
        let s = d.process_frame(&m.to_frame(), w, false).unwrap();
        let f = s.flags;
        prop_assert_eq!(f.runs_overflow, m.max_runs_per_row() > 3);
        if !f.runs_overflow && !f.slots_overflow {
            prop_assert_eq!(f.blobs_overflow, want.len() > 4);
        }
        if !f.overflow() {
            let got = d.blobs().iter().map(Stat::from).collect();
            same_multiset("small detector", got, want).map_err(TestCaseError::fail)?;
        }
    }
}

// ------------------------------------------------- tight capacity bounds

/// With `R = ⌈W/2⌉` and `L = 2R` nothing overflows, for images exactly
/// `W` wide (random and the worst cases: 4-connected checkerboards, which
/// fill every slot, and alternating columns).
macro_rules! tight_bound {
    ($name:ident, $w:expr) => {
        proptest! {
            #![proptest_config(config((cases() / 4).max(8)))]
            #[test]
            fn $name(
                h in 1usize..=(MAX_PIXELS / $w).clamp(1, 48),
                seed in any::<u64>(),
                tex in texture(),
                density in 0u32..=100,
            ) {
                const R: usize = ($w as usize).div_ceil(2);
                let mut masks = vec![random_mask($w, h, seed, tex, density)];
                masks.push(checkerboard($w, h, 1, 0));
                masks.push(checkerboard($w, h, 1, 1));
                masks.push(Mask::from_fn($w, h, |x, _| x.is_multiple_of(2)));
                for m in &masks {
                    for c in [Connectivity::Four, Connectivity::Eight] {
                        let got = label_kernel::<R, { 2 * R }, BIG_B>(m, c, 0, AreaFilter::ALL, false);
                        prop_assert!(!got.runs_overflow && !got.flags.any(), "{:?} {}x{}", c, $w, h);
                        same_multiset("tight", got.blobs, reference(m, c, 0))
                            .map_err(TestCaseError::fail)?;
                    }
                }
            }
        }
    };
}

tight_bound!(tight_bound_w1, 1);
tight_bound!(tight_bound_w2, 2);
tight_bound!(tight_bound_w3, 3);
tight_bound!(tight_bound_w5, 5);
tight_bound!(tight_bound_w8, 8);
tight_bound!(tight_bound_w17, 17);
tight_bound!(tight_bound_w64, 64);
tight_bound!(tight_bound_w1640, 1640);

/// The `2R` slot bound is tight: a 4-connected checkerboard of even width
/// keeps every run of the row above alive while opening one slot per run of
/// the current row. One slot fewer overflows — flagged, not wrong.
#[test]
fn slot_bound_is_tight_and_its_overflow_is_flagged() {
    let m = checkerboard(8, 4, 1, 0);
    let ok = label_kernel::<4, 8, 64>(&m, Connectivity::Four, 0, AreaFilter::ALL, false);
    assert!(!ok.flags.any() && !ok.runs_overflow);
    assert_eq!(ok.blobs.len(), 16);
    let short = label_kernel::<4, 7, 64>(&m, Connectivity::Four, 0, AreaFilter::ALL, false);
    assert!(short.flags.slots_overflow);
    assert!(short.blobs.len() < 16);
    // At 8-connectivity the same board is one blob and needs few slots.
    let one = label_kernel::<4, 7, 64>(&m, Connectivity::Eight, 0, AreaFilter::ALL, false);
    assert!(!one.flags.any());
    assert_eq!(one.blobs.len(), 1);
}

/// Too few runs per row and too few blobs out are flagged by the detector.
#[test]
fn detector_overflows_are_flagged() {
    let m = checkerboard(16, 4, 1, 0);
    let mut cfg = Config::new(16, 4, PixelFormat::Gray8);
    cfg.channel = Channel::Luma;
    cfg.threshold = Threshold::Fixed(127);
    cfg.stripe = Span::new(0, 4);
    cfg.corridor = Span::new(0, 16);
    cfg.connectivity = Connectivity::Four;
    cfg.min_area = 1;
    (cfg.smooth, cfg.ridge) = (1, 0); // the checkerboard as drawn
    let frame = m.to_frame();
    let s = Detector::<16, 7, 14, 64>::new(cfg)
        .unwrap()
        .process_frame(&frame, 16, false)
        .unwrap();
    assert!(s.flags.runs_overflow && s.flags.overflow());
    let s = Detector::<16, 8, 15, 64>::new(cfg)
        .unwrap()
        .process_frame(&frame, 16, false)
        .unwrap();
    assert!(s.flags.slots_overflow && !s.flags.runs_overflow);
    let mut d = Detector::<16, 8, 16, 31>::new(cfg).unwrap();
    let s = d.process_frame(&frame, 16, false).unwrap();
    assert!(s.flags.blobs_overflow && !s.flags.slots_overflow);
    assert_eq!((d.blobs().len(), s.blobs_dropped), (31, 1));
    let s = Detector::<16, 8, 16, 32>::new(cfg)
        .unwrap()
        .process_frame(&frame, 16, false)
        .unwrap();
    assert!(!s.flags.overflow());
}
