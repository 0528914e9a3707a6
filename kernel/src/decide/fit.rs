//! The floor line: a consensus of candidate lines through the frame's own
//! line points ([`fit_floor`]), with or without a calibrated prior, refined
//! by least squares (straight, or with a bounded bow for lens distortion).

use super::{FloorLine, PriorBand, SteeringParams};

/// The last refinements take points this many tolerances away.
const REFINE_NARROW: f32 = 0.5;

/// Whether the points `line` explains (within `tol`) slope as `line` does
/// on either side of the widest break between them: a floor seen on both
/// sides of something in the middle is one tilted line, and each stretch of
/// it slopes with it; a line crossing from one flat line to another a few
/// rows away (a box's face and the floor beyond it) meets each at an angle.
/// A side with fewer than 8 points, or spanning fewer than 16 columns, is
/// not judged.
fn ends_follow(width: u16, tol: f32, rel: &dyn Fn(u16) -> Option<f32>, line: &FloorLine) -> bool {
    let on = |x: u16| rel(x).filter(|r| libm::fabsf(r - line.row(x as f32)) <= tol);
    // The widest break between consecutive points: the sides are the
    // points before `cut` and from it.
    let (mut prev, mut cut, mut widest) = (None::<u16>, 0u16, 0u16);
    for x in (0..width).filter(|&x| on(x).is_some()) {
        if let Some(p) = prev {
            if x - p > widest {
                (widest, cut) = (x - p, x);
            }
        }
        prev = Some(x);
    }
    // The least-squares slope of a side, when there are enough points to
    // judge it.
    let slope = |xs: core::ops::Range<u16>| -> Option<f32> {
        let sums = LineSums::of(xs, rel, line, tol);
        if sums.n < 8.0 || sums.hi - sums.lo < 16 {
            return None;
        }
        sums.fit().map(|(_, b)| b as f32)
    };
    let b = line.b;
    let follows =
        |s: Option<f32>| s.is_none_or(|s| libm::fabsf(s - b) <= 0.5 * libm::fabsf(b) + 0.002);
    follows(slope(0..cut)) && follows(slope(cut..width))
}

/// Without a prior, candidate lines pass through pairs of points these
/// fractions of the width apart (numerator, denominator).
const NO_PRIOR_SPANS: [(u32, u32); 3] = [(1, 6), (1, 3), (2, 3)];

/// With a prior, the support (fraction of the width) a candidate floor line
/// needs to count.
const PRIOR_SUPPORT: f32 = 0.03;

/// Consensus fit of the floor. `rel_rows` holds each column's usable row
/// (NaN where there is none), relative to the calibrated floor when there
/// is a prior (`prior`: its band). Without a prior it returns the floor
/// line; with one, the straight correction to add to the calibrated floor.
pub(super) fn fit_floor(
    p: &SteeringParams,
    width: u16,
    tol: f32,
    max_sag: f32,
    n_usable: usize,
    rel_rows: &[f32],
    prior: Option<PriorBand>,
) -> Option<FloorLine> {
    let rel_rows = &rel_rows[..rel_rows.len().min(width as usize)];
    // Candidates and fits are of these rows, so without a prior the
    // correction is the line.
    let rel = |x: u16| -> Option<f32> { rel_rows.get(x as usize).copied().filter(|r| !r.is_nan()) };
    // Candidate lines through pairs of usable points a fixed fraction of
    // the width apart, at evenly spread positions: deterministic.
    const CANDIDATES: u16 = 48;
    let step = (width / CANDIDATES).max(1);
    let span = (width / 3).max(1);
    // The points within `tol` of `line`: every candidate is counted, so
    // this is the fit's inner loop, one pass over the row slice without a
    // branch (a missing point is NaN, which no comparison admits), the
    // column from an `i32` so that it vectorises.
    // Every candidate is straight (`through` and `FloorLine::straight`
    // make them all): `a + b·x` is the row `row` gives (`a + (b + 0·x)·x`,
    // the same number but for the sign of a zero, which no distance sees),
    // a multiply and an add fewer per column.
    let count = |line: &FloorLine| -> usize {
        debug_assert!(line.c == 0.0, "a candidate is straight");
        let (a, b) = (line.a, line.b);
        (0i32..)
            .zip(rel_rows)
            .map(|(x, &r)| ((r - (a + b * x as f32)).abs() <= tol) as u32)
            .sum::<u32>() as usize
    };
    // With a prior, a correction stays within the band ([`within_band`]).
    let band_ok = |corr: &FloorLine| prior.is_none_or(|band| within_band(corr, width, band));
    // With a prior: two pairs and one pitch line per sample position, and
    // the calibrated floor itself. Without one: six pairs per position
    // ([`NO_PRIOR_SPANS`], from either end).
    let mut cands: heapless::Vec<(usize, FloorLine), { CANDIDATES as usize * 6 + 1 }> =
        heapless::Vec::new();
    // With a prior: lines through pairs two thirds of the width apart, so
    // that the floor on both sides of a box a third of the view or wider is
    // a candidate of its own. Mostly they are the floor *around* something
    // the best line explains, not that best line: at that span a line
    // within the roll's band also bridges a box's flat line and the floor
    // beyond it, a few rows apart, and takes both for floor. A bridge is
    // the best line only when it explains a quarter more than any shorter
    // one and each stretch of its points slopes with it ([`ends_follow`]):
    // a rolled floor on both sides of a box too wide for a shorter pair.
    let mut bridges: heapless::Vec<(usize, FloorLine), { CANDIDATES as usize / 2 }> =
        heapless::Vec::new();
    let mut best = 0usize;
    let mut consider = |corr: FloorLine, bridge: bool| {
        if band_ok(&corr) {
            let n = count(&corr);
            if bridge {
                let _ = bridges.push((n, corr));
            } else {
                best = best.max(n);
                let _ = cands.push((n, corr));
            }
        }
    };
    // The first and the last usable point of the columns `lo..hi`.
    let first = |lo: u16, hi: u16| (lo..hi.min(width)).find_map(|x| rel(x).map(|r| (x, r)));
    let last = |lo: u16, hi: u16| {
        (lo..hi.min(width))
            .rev()
            .find_map(|x| rel(x).map(|r| (x, r)))
    };
    // With a prior: the first point of the window of `step` columns from
    // `from`.
    let find = |from: u16| first(from, from.saturating_add(step));
    // The line through two points, unless it is steeper than any floor
    // line a level camera sees.
    let through = |(xa, ra): (u16, f32), (xb, rb): (u16, f32)| {
        let b = (rb - ra) / (xb as f32 - xa as f32);
        (xa != xb && libm::fabsf(b) <= 0.35).then(|| FloorLine::straight(ra - b * xa as f32, b))
    };
    if prior.is_none() {
        // Without a prior: pairs at a sixth, a third and two thirds of the
        // width, so that the floor seen in two stretches on either side of
        // something in the middle is a candidate whatever the stretches'
        // lengths (a real photograph's floor in two stretches of 200
        // columns at 640, either side of a block, 248 apart, had none at a
        // third alone). Sampled from the left and, mirrored, from the
        // right (the last point of each window), so that a mirrored frame
        // has the mirrored candidates and the same floor.
        let step = width.div_ceil(CANDIDATES).max(1);
        for k in 0..CANDIDATES {
            let lo = k * step;
            if lo >= width {
                break;
            }
            let hi = lo.saturating_add(step).min(width);
            for (num, den) in NO_PRIOR_SPANS {
                let s = ((width as u32 * num / den) as u16).max(1);
                let pair = first(lo, hi).zip(first(lo.saturating_add(s), hi.saturating_add(s)));
                if let Some(line) = pair.and_then(|(a, b)| through(a, b)) {
                    consider(line, false);
                }
                // The mirror of that pair: the windows counted from the
                // right, the last point of each.
                let (mlo, mhi) = (width - hi, width - lo);
                if mhi > s {
                    let pair = last(mlo, mhi).zip(last(mlo.saturating_sub(s), mhi - s));
                    if let Some(line) = pair.and_then(|(a, b)| through(a, b)) {
                        consider(line, false);
                    }
                }
            }
        }
    }
    let mut x0 = 0u16;
    while prior.is_some() && x0 < width {
        let Some(a) = find(x0) else {
            x0 = x0.saturating_add(step);
            continue;
        };
        for dir in [1i32, -1] {
            let x1 = x0 as i32 + dir * span as i32;
            if x1 < 0 || x1 >= width as i32 {
                continue;
            }
            if let Some(line) = find(x1 as u16).and_then(|b| through(a, b)) {
                consider(line, false);
            }
        }
        // With a prior: the calibrated floor moved up or down through one
        // point (pitch alone), so that a short stretch of floor suffices;
        // and the bridges.
        if prior.is_some() {
            consider(FloorLine::straight(a.1, 0.0), false);
            let x1 = x0 as u32 + 2 * span as u32;
            if x1 < width as u32 {
                if let Some(line) = find(x1 as u16).and_then(|b| through(a, b)) {
                    consider(line, true);
                }
            }
        }
        x0 = x0.saturating_add(step);
    }
    if prior.is_some() {
        consider(FloorLine::straight(0.0, 0.0), false);
    }
    let min_floor = ((p.min_line * width as f32) as usize).max(2).min(n_usable);
    // Without a prior, the floor is what most of the line agrees on: lines
    // with at least half the best support compete. With one, any stretch of
    // line near the calibrated floor is floor seen between obstacles (a box
    // wider than the view leaves only a little floor at the ends): a few
    // percent of the width is enough.
    let good = match prior {
        None => (best / 2).max(min_floor),
        Some(_) => ((PRIOR_SUPPORT * width as f32) as usize)
            .max(2)
            .min(best.max(2)),
    };
    // "Farther" compares the lines' rows at the middle column.
    let mid = width as f32 / 2.0;
    let farther = |a: &FloorLine, b: &FloorLine| {
        let d = a.row(mid) - b.row(mid);
        if p.nearer_is_up {
            d > tol
        } else {
            d < -tol
        }
    };
    if prior.is_some() {
        // The best-supported correction is the floor, unless a farther one
        // that is also closer to the calibrated floor has enough support:
        // then the best one is an obstacle as wide as most of the view.
        let dev = |c: &FloorLine| {
            let w = width as f32 - 1.0;
            (libm::fabsf(c.row(0.0)) + libm::fabsf(c.row(mid)) + libm::fabsf(c.row(w))) / 3.0
        };
        let mut top: Option<(usize, FloorLine)> = None;
        for &(n, c) in cands.iter() {
            top = match top {
                Some((tn, tc)) if tn > n || (tn == n && dev(&tc) <= dev(&c)) => Some((tn, tc)),
                _ => Some((n, c)),
            };
        }
        let (main_n, mut main) = top?;
        // A bridge with a quarter more support than any shorter line, whose
        // points on either side slope with it: the floor on both sides of
        // something in the middle of the view, rolled. Over seeds 1–6
        // (3600 scenes, 640×480) 34 more of the 961 blocked scenes with
        // neither side clearly freer stop (837 → 871), and no forward
        // decision changes. Without the slope test 39 more, but a bright
        // face over most of the view and the floor beside it, a few rows
        // apart, become one line (`a_bright_face_taken_…`).
        let mut most = main_n;
        for &(n, c) in bridges.iter() {
            if 4 * n >= 5 * main_n && n > most && ends_follow(width, tol, &rel, &c) {
                (most, main) = (n, c);
            }
        }
        // Support of `c` among the columns `main` does not explain, on the
        // side of `main` that `c` takes in the middle: the floor beside a
        // wide obstacle (farther than the obstacle's line where it is
        // seen) or around a hole (nearer), not a piece of a tilted floor
        // line, nor an obstacle beside the floor that a line crossing the
        // floor's happens to meet (nearer than the floor there).
        let own = |c: &FloorLine| {
            let up = c.row(mid) < main.row(mid);
            (0..width)
                .filter(|&x| {
                    rel(x).is_some_and(|r| {
                        let d = r - main.row(x as f32);
                        libm::fabsf(r - c.row(x as f32)) <= tol
                            && libm::fabsf(d) > tol
                            && (d < 0.0) == up
                    })
                })
                .count()
        };
        // Of those, the one with the most floor of its own: a short red
        // mark that happens to lie nearer the calibrated row must not
        // outvote the floor beside a box (it did when the closest won).
        let mut pick = main;
        let mut pick_n = 0usize;
        for &(n, c) in cands.iter().chain(&bridges) {
            if n >= good && farther(&c, &main) && dev(&c) < dev(&main) {
                let o = own(&c);
                if o >= good && (o > pick_n || (o == pick_n && dev(&c) < dev(&pick))) {
                    (pick, pick_n) = (c, o);
                }
            }
        }
        if pick == main {
            // The columns `main` explains, first to last.
            let explained =
                |x: u16| rel(x).is_some_and(|r| libm::fabsf(r - main.row(x as f32)) <= tol);
            let first = (0..width).find(|&x| explained(x)).unwrap_or(0);
            let last = (0..width).rev().find(|&x| explained(x)).unwrap_or(width);
            // Whether `c` has support of its own on both sides of everything
            // `main` explains: a line on either side of a stretch is the
            // floor around something in it, box or hole (a robot does not
            // stand on a bridge between two holes, nor between two boxes
            // as level as a floor).
            let brackets = |c: &FloorLine| {
                let on =
                    |x: &u16| rel(*x).is_some_and(|r| libm::fabsf(r - c.row(*x as f32)) <= tol);
                (0..first).filter(on).count() >= good
                    && (last.saturating_add(1)..width).filter(on).count() >= good
            };
            let mut most = 0usize;
            for &(n, c) in cands.iter().chain(&bridges) {
                // Farther: the floor around a box. Nearer and closer to the
                // calibration: the floor around a hole.
                let side = farther(&c, &main) || dev(&c) + tol < dev(&main);
                if n > most && side && brackets(&c) && own(&c) >= good {
                    (most, pick) = (n, c);
                }
            }
        }
        // On the tolerance from the candidate, which sits on floor points:
        // a wider first pass would take in a box face a little off the
        // floor and lift the fit toward it. A tilted floor's inliers grow
        // from pass to pass instead. Then on a narrower band, for the
        // offset.
        return Some(refine_passes(pick, width, tol, &rel));
    }
    // The farthest line with that support is the floor's depth (a box
    // stands nearer than the floor beyond it); of the lines at that depth,
    // the best supported, then the least tilted. No order of the
    // candidates matters, so a mirrored frame picks the mirrored line.
    let depth = |l: &FloorLine| {
        let r = l.row(mid);
        if p.nearer_is_up {
            r
        } else {
            -r
        }
    };
    let candidates = || cands.iter().filter(|(n, _)| *n >= good);
    let deepest = candidates()
        .map(|(_, l)| depth(l))
        .fold(f32::NEG_INFINITY, f32::max);
    let mut pick: Option<(usize, FloorLine)> = None;
    for &(n, line) in candidates().filter(|(_, l)| depth(l) >= deepest - tol) {
        pick = match pick {
            Some((pn, pl)) if pn > n || (pn == n && libm::fabsf(pl.b) <= libm::fabsf(line.b)) => {
                Some((pn, pl))
            }
            _ => Some((n, line)),
        };
    }
    let (_, line) = pick?;
    // Straight consensus, then a bounded bow for lens distortion: first on
    // a wider band (the bow moves the ends), then on the tolerance.
    let once = refine(line, width, 2.0 * tol, max_sag, &rel);
    Some(refine(once, width, tol, max_sag, &rel))
}

/// The refinement of a calibrated fit's pick: three passes on the
/// tolerance, then two on a narrower band (see [`fit_floor`]).
fn refine_passes(
    pick: FloorLine,
    width: u16,
    tol: f32,
    rel: &dyn Fn(u16) -> Option<f32>,
) -> FloorLine {
    let mut line = pick;
    for _ in 0..3 {
        line = refine_straight(line, width, tol, rel);
    }
    for _ in 0..2 {
        line = refine_straight(line, width, REFINE_NARROW * tol, rel);
    }
    line
}

/// A correction of the calibrated floor from `start`, refined as the fit's
/// pick is, when it stays within `band` (pitch in the middle, roll at the
/// ends).
pub(super) fn refine_correction(
    start: FloorLine,
    width: u16,
    tol: f32,
    rel: &dyn Fn(u16) -> Option<f32>,
    band: PriorBand,
) -> Option<FloorLine> {
    let line = refine_passes(start, width, tol, rel);
    within_band(&line, width, band).then_some(line)
}

/// Whether a correction `corr` of the calibrated floor moves the middle of
/// the floor by at most the band's `middle` (pitch) and either end by at
/// most its `ends` relative to the middle (roll).
fn within_band(corr: &FloorLine, width: u16, band: PriorBand) -> bool {
    let w = width as f32 - 1.0;
    let m = corr.row(w / 2.0);
    libm::fabsf(m) <= band.middle
        && libm::fabsf(corr.row(0.0) - m) <= band.ends
        && libm::fabsf(corr.row(w) - m) <= band.ends
}

/// Least squares of a straight line on the inliers of `line` (within `tol`
/// rows); an offset only when the inliers span too little of the width to
/// tell a slope; `line` itself when there are too few.
fn refine_straight(
    line: FloorLine,
    width: u16,
    tol: f32,
    rows: &dyn Fn(u16) -> Option<f32>,
) -> FloorLine {
    let sums = LineSums::of(0..width, rows, &line, tol);
    let LineSums { n, sx, sy, sxx, .. } = sums;
    if n < 2.0 {
        return line;
    }
    let spread = libm::sqrt((sxx / n - (sx / n) * (sx / n)).max(0.0));
    match sums.fit() {
        Some((a, b)) if spread >= width as f64 / 8.0 => FloorLine::straight(a as f32, b as f32),
        // One short stretch: an offset only (its slope would be noise).
        _ => FloorLine::straight((sy / n) as f32, 0.0),
    }
}

/// Least-squares sums of the points `rows(x)`, `x` in a range, within
/// `tol` of a line, and the first and last such `x`.
struct LineSums {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    lo: u16,
    hi: u16,
}

impl LineSums {
    fn of(
        xs: core::ops::Range<u16>,
        rows: &dyn Fn(u16) -> Option<f32>,
        line: &FloorLine,
        tol: f32,
    ) -> LineSums {
        let mut s = LineSums {
            n: 0.0,
            sx: 0.0,
            sy: 0.0,
            sxx: 0.0,
            sxy: 0.0,
            lo: u16::MAX,
            hi: 0,
        };
        for x in xs {
            let Some(r) = rows(x) else { continue };
            if libm::fabsf(r - line.row(x as f32)) > tol {
                continue;
            }
            let (xf, d) = (x as f64, r as f64);
            s.n += 1.0;
            s.sx += xf;
            s.sy += d;
            s.sxx += xf * xf;
            s.sxy += xf * d;
            (s.lo, s.hi) = (s.lo.min(x), s.hi.max(x));
        }
        s
    }

    /// The least-squares line `a + b·x`; `None` when the points do not
    /// determine one.
    fn fit(&self) -> Option<(f64, f64)> {
        let det = self.n * self.sxx - self.sx * self.sx;
        (det.abs() >= 1e-9).then(|| {
            (
                (self.sy * self.sxx - self.sx * self.sxy) / det,
                (self.n * self.sxy - self.sx * self.sy) / det,
            )
        })
    }
}

/// The least-squares quadratic through `rows` (no bound on its bow).
pub(super) fn fit_quadratic(width: u16, rows: impl Fn(u16) -> Option<f32>) -> Option<FloorLine> {
    let (m, v, n, h) = quadratic_sums(width, rows);
    if n < 3 {
        return None;
    }
    let [p0, p1, p2] = solve3(m, v)?;
    Some(from_unit(p0, p1, p2, h))
}

/// The normal equations of a least-squares quadratic through the finite
/// `rows(x)`, in `u = (x − h)/h ∈ [−1, 1]` for conditioning: the matrix,
/// the right-hand side, the number of points and `h`.
fn quadratic_sums(
    width: u16,
    rows: impl Fn(u16) -> Option<f32>,
) -> ([[f64; 3]; 3], [f64; 3], usize, f64) {
    let h = (width as f64 - 1.0).max(1.0) / 2.0;
    let mut m = [[0.0f64; 3]; 3];
    let mut v = [0.0f64; 3];
    let mut n = 0usize;
    for x in 0..width {
        let Some(r) = rows(x).filter(|r| r.is_finite()) else {
            continue;
        };
        let u = (x as f64 - h) / h;
        let basis = [1.0, u, u * u];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += basis[i] * basis[j];
            }
            v[i] += basis[i] * r as f64;
        }
        n += 1;
    }
    (m, v, n, h)
}

/// `row = p0 + p1·u + p2·u²` with `u = (x − h)/h`, as `a + b·x + c·x²`.
fn from_unit(p0: f64, p1: f64, p2: f64, h: f64) -> FloorLine {
    FloorLine {
        a: (p0 - p1 + p2) as f32,
        b: (p1 / h - 2.0 * p2 / h) as f32,
        c: (p2 / (h * h)) as f32,
    }
}

/// Least squares on the inliers of `line` (within `tol` rows), fitting a
/// quadratic whose bow is at most `max_sag` rows across the width; falls
/// back to a straight line when the bow would exceed it.
fn refine(
    line: FloorLine,
    width: u16,
    tol: f32,
    max_sag: f32,
    usable: &dyn Fn(u16) -> Option<f32>,
) -> FloorLine {
    let inlier = |x: u16| usable(x).filter(|&r| libm::fabsf(r - line.row(x as f32)) <= tol);
    let (m, v, n, h) = quadratic_sums(width, inlier);
    if n < 3 {
        return line;
    }
    let quad = solve3(m, v).filter(|q| libm::fabs(q[2]) <= max_sag as f64);
    let [p0, p1, p2] = match quad {
        Some(q) => q,
        None => {
            // straight: 2x2 system on [1, u]
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            if libm::fabs(det) < 1e-12 {
                return line;
            }
            [
                (v[0] * m[1][1] - v[1] * m[0][1]) / det,
                (m[0][0] * v[1] - m[1][0] * v[0]) / det,
                0.0,
            ]
        }
    };
    from_unit(p0, p1, p2, h)
}

/// Solves a 3×3 system by Cramer's rule; `None` when singular.
fn solve3(m: [[f64; 3]; 3], v: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if libm::fabs(d) < 1e-9 {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut mk = m;
        for (row, &vv) in mk.iter_mut().zip(&v) {
            row[k] = vv;
        }
        *o = det(mk) / d;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;

    /// The line points of a real photograph, as lines (the drive's
    /// img0048, 640×480, `--stripe auto`): the floor in two stretches of
    /// about 200 columns, tilted and bowed by the lens (rows 251.5 to 265
    /// and 274.9 to 278), either side of a block's face 15 rows nearer (up)
    /// in the middle.
    fn img0048(x: u16) -> Option<f32> {
        let x = x as f32;
        match x as u16 {
            0..206 | 448..640 => Some(251.5 + 0.078 * x - 5.8e-5 * x * x),
            288..372 => Some(246.8 + 0.055 * (x - 288.0)),
            _ => None,
        }
    }

    #[test]
    fn the_floor_in_two_short_stretches_is_found_from_either_side() {
        // Without a prior. Lines through points a third of the width apart
        // joined the face to one stretch or the other, never the stretches
        // to each other (248 columns or more apart): the floor was a steep
        // line through the face and the right-hand stretch, and the same
        // frame mirrored found another.
        let p = SteeringParams::default();
        let (w, tol, sag) = (640u16, 3.36, 480.0 * p.max_bow);
        let rows: std::vec::Vec<f32> = (0..w).map(|x| img0048(x).unwrap_or(f32::NAN)).collect();
        let n = rows.iter().filter(|r| !r.is_nan()).count();
        let mirrored: std::vec::Vec<f32> = rows.iter().rev().copied().collect();
        let fit = fit_floor(&p, w, tol, sag, n, &rows, None).unwrap();
        let m = fit_floor(&p, w, tol, sag, n, &mirrored, None).unwrap();
        for x in [0u16, 100, 205, 448, 540, 639] {
            let r = img0048(x).unwrap();
            assert!(libm::fabsf(fit.row(x as f32) - r) <= tol, "{x}: {fit:?}");
            let mr = m.row((w - 1 - x) as f32);
            assert!(
                libm::fabsf(mr - fit.row(x as f32)) < 0.01,
                "{x}: {fit:?} {m:?}"
            );
        }
        // The face is nearer than that floor: not floor.
        assert!(fit.row(330.0) - img0048(330).unwrap() > tol, "{fit:?}");
    }

    #[test]
    fn the_widest_row_a_profile_can_hold_is_fitted_without_overflow() {
        // 65535 columns: the sample windows' ends pass u16::MAX.
        let p = SteeringParams::default();
        let w = u16::MAX;
        // Rows relative to a prior are its corrections: a few tenths.
        for (base, prior) in [(100.0, None), (0.0, Some(PriorBand::uniform(8.0)))] {
            let rows: std::vec::Vec<f32> = (0..w).map(|x| base + (x % 7) as f32 * 0.1).collect();
            let fit = fit_floor(&p, w, 2.0, 10.0, w as usize, &rows, prior).unwrap();
            assert!(libm::fabsf(fit.row(30000.0) - base - 0.3) < 1.0, "{fit:?}");
        }
    }
}
