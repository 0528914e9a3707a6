//! Target 1: an arbitrary configuration and arbitrary rows through the
//! kernel's `Detector`, checked against the flood-fill reference labeller
//! and a per-column line-profile reference.
//!
//! * Invalid configurations must be refused by `Detector::new` (never a
//!   panic), with an error naming the field; valid ones must be accepted.
//! * For a valid one, every frame is either flagged as overflowed, or its
//!   blobs and line profile equal the reference exactly: a capacity may
//!   truncate a frame, but never silently.
//!
//! Input layout (one byte each, see `corpus/README.md`): format, channel,
//! width, height, stripe top, stripe bottom, corridor left, corridor right,
//! threshold, mode, min-area, max-area, stride extra, then the pixel bytes of
//! every frame (cycled when short).
#![no_main]

use laserline_fuzz::*;
use laserline_kernel::decide::{
    Decision, Hysteresis, PriorBand, Steering, SteeringParams, Verdict,
};
use laserline_kernel::{
    Config, ConfigError, Connectivity, Detector, FrameSummary, Span, Threshold,
};
use libfuzzer_sys::fuzz_target;

const W: usize = 64;

struct Input {
    cfg: Config,
    mode: u8,
    stride_extra: usize,
    data: Vec<u8>,
}

fn parse(data: &[u8]) -> Input {
    let mut b = Bytes::new(data);
    let format = FORMATS[b.u8() as usize % FORMATS.len()];
    let channel = CHANNELS[b.u8() as usize % CHANNELS.len()];
    // Ranges reach just past every bound so invalid values are common.
    let width = (b.u8() % 80) as u16;
    let height = (b.u8() % 40) as u16;
    let stripe = Span::new((b.u8() % 41) as u16, (b.u8() % 41) as u16);
    let corridor = Span::new((b.u8() % 81) as u16, (b.u8() % 81) as u16);
    let t = b.u8();
    let mode = b.u8();
    let min_area = match b.u8() {
        250..=255 => u32::MAX - 3,
        a => a as u32,
    };
    let max_area_fraction = match b.u8() {
        255 => f32::NAN,
        254 => f32::INFINITY,
        253 => -0.5,
        m => m as f32 / 200.0,
    };
    // One byte: stride extra (bits 0-2), ridge distance (3-4), smoothing
    // window (5-6: 1, 3, 5, 7 columns), line gap (7: 0 or 5 rows).
    let packed = b.u8();
    let stride_extra = (packed % 8) as usize;
    let mut cfg = Config::new(width, height, format);
    cfg.channel = channel;
    cfg.stripe = stripe;
    cfg.corridor = corridor;
    cfg.threshold = if mode & 1 != 0 {
        Threshold::Auto
    } else {
        Threshold::Fixed(t)
    };
    cfg.connectivity = if mode & 2 != 0 {
        Connectivity::Four
    } else {
        Connectivity::Eight
    };
    cfg.min_area = min_area;
    cfg.max_area_fraction = max_area_fraction;
    cfg.ridge = (packed >> 3) % 4;
    cfg.smooth = 1 + 2 * ((packed >> 5) % 4);
    cfg.line_gap = if packed >> 7 != 0 { 5 } else { 0 };
    Input {
        cfg,
        mode,
        stride_extra,
        data: b.rest().to_vec(),
    }
}

/// The configuration rules of DESIGN.md §3, written independently.
fn valid(c: &Config) -> bool {
    let f = c.max_area_fraction;
    let stripe_area = c.stripe.len() as u64 * c.width as u64;
    c.width >= 1
        && c.width as usize <= W
        && c.height >= 1
        && c.height < u16::MAX
        && c.stripe.start < c.stripe.end
        && c.stripe.end <= c.height
        && c.corridor.start < c.corridor.end
        && c.corridor.end <= c.width
        && supports(c.format, c.channel)
        && f.is_finite()
        && f > 0.0
        && f <= 1.0
        && c.min_area as f64 <= (f as f64 * stripe_area as f64).floor()
}

fn frame_bytes(data: &[u8], k: usize, len: usize) -> Vec<u8> {
    if data.is_empty() {
        return vec![0; len];
    }
    (0..len).map(|i| data[(k * len + i) % data.len()]).collect()
}

/// A row averaged over `k` columns, clipped at the ends, rounded half up.
fn smooth_ref(row: &[u8], k: u8) -> Vec<u8> {
    let half = (k / 2) as usize;
    (0..row.len())
        .map(|x| {
            let (lo, hi) = (x.saturating_sub(half), (x + half).min(row.len() - 1));
            let sum: u32 = row[lo..=hi].iter().map(|&v| v as u32).sum();
            ((sum as f64) / (hi - lo + 1) as f64).round() as u8
        })
        .collect()
}

/// Each score minus the higher of the scores `d` rows above and below it
/// (inside the stripe; a missing neighbour is left out), saturating.
fn ridge_ref(rows: &[Vec<u8>], d: usize) -> Vec<Vec<u8>> {
    if d == 0 {
        return rows.to_vec();
    }
    (0..rows.len())
        .map(|y| {
            (0..rows[y].len())
                .map(|x| {
                    let c = rows[y][x];
                    let a = (y >= d).then(|| rows[y - d][x]);
                    let b = rows.get(y + d).map(|r| r[x]);
                    match (a, b) {
                        (None, None) => c,
                        (a, b) => c.saturating_sub(a.unwrap_or(0).max(b.unwrap_or(0))),
                    }
                })
                .collect()
        })
        .collect()
}

/// Checks one finished frame against the reference.
fn check_frame<const R: usize, const L: usize, const B: usize>(
    det: &Detector<W, R, L, B>,
    s: &FrameSummary,
    frame: &[u8],
    off: Option<&[u8]>,
    stride: usize,
) {
    let c = *det.config();
    let (w, top) = (c.width as usize, c.stripe.start);
    let rows = c.stripe.len() as usize;
    let t = s.threshold;
    let Some(scores) = (0..rows)
        .map(|r| {
            let at = (top as usize + r) * stride;
            let mut sc = score_row(c.format, c.channel, &frame[at..], w)?;
            if let Some(off) = off {
                let a = score_row(c.format, c.channel, &off[at..], w)?;
                for (s, a) in sc.iter_mut().zip(a) {
                    *s = s.saturating_sub(a);
                }
            }
            Some(smooth_ref(&sc, c.smooth))
        })
        .collect::<Option<Vec<Vec<u8>>>>()
    else {
        return; // a format the reference does not know
    };
    let scores = ridge_ref(&scores, c.ridge as usize);
    let mask: Vec<bool> = scores.iter().flatten().map(|&v| v > t).collect();
    let f = s.flags;

    // runs: flagged exactly when some row has more than R.
    let max_runs = mask.chunks(w).map(runs_in).max().unwrap_or(0);
    assert_eq!(
        f.runs_overflow,
        max_runs > R,
        "runs flag, max runs {max_runs}, R {R}"
    );
    if f.runs_overflow {
        return;
    }
    let total_runs: usize = mask.chunks(w).map(runs_in).sum();
    assert_eq!(s.runs as usize, total_runs, "run count");
    if L >= 2 * R {
        assert!(!f.slots_overflow, "2R slots must never overflow");
    }

    // The line profile comes from the same runs: exact.
    let mut cols = 0u16;
    let auto = matches!(c.threshold, Threshold::Auto);
    for x in 0..w {
        let col: Vec<u8> = scores.iter().map(|r| r[x]).collect();
        let want = reference_column(&col, t, top, c.line_gap);
        let got = det.profile().at(x as u16);
        match (want, got) {
            (None, None) => {}
            (Some((row, strength, thick)), Some(p)) => {
                cols += 1;
                assert_eq!(
                    p.row.to_bits(),
                    row.to_bits(),
                    "column {x} row {} vs {row}",
                    p.row
                );
                assert_eq!(p.strength as u64, strength, "column {x} strength");
                assert_eq!(p.thickness, thick, "column {x} thickness");
            }
            (a, b) => panic!("column {x}: reference {a:?}, kernel {b:?}"),
        }
        // The peaks are taken with the automatic threshold only.
        let peak = det.profile().peak(x as u16).map(|k| (k.row, k.score));
        let want_peak = auto.then(|| reference_peak(&col, top)).flatten();
        assert_eq!(peak, want_peak, "column {x} peak");
    }
    assert_eq!(s.line_columns, cols, "line columns");

    if f.slots_overflow {
        return; // runs were dropped, flagged: the frame means Stop
    }
    let eight = c.connectivity == Connectivity::Eight;
    let all = reference_keys(&mask, w, rows, eight, top as u32);
    let filter = c.area_filter();
    let kept: Vec<BlobKey> = all.iter().copied().filter(|k| filter.keeps(k.0)).collect();
    let got = kernel_keys(det.blobs());
    assert_eq!(s.blobs_total as usize, all.len(), "blobs before the filter");
    assert_eq!(f.blobs_overflow, kept.len() > B, "blobs flag");
    if f.blobs_overflow {
        assert_eq!(got.len(), B);
        assert_eq!(s.blobs_dropped as usize, kept.len() - B);
        for k in &got {
            assert!(
                kept.binary_search(k).is_ok(),
                "kept blob {k:?} not in the reference"
            );
        }
    } else {
        assert_eq!(got, kept, "blobs differ from the reference");
        assert_eq!(s.blobs_kept as usize, kept.len());
    }
}

/// The steering rule's safety contract (DESIGN.md §3): `Stop` on overflow
/// and when there is no line; `Forward` only with a clear corridor; every
/// number in range and every gap inside the frame, in order.
fn check_verdict(v: &Verdict, s: &FrameSummary, c: &Config) {
    if s.flags.overflow() {
        assert_eq!(v.decision, Decision::Stop, "overflow must stop: {v:?}");
    }
    if s.line_columns == 0 {
        assert_eq!(v.decision, Decision::Stop, "no line must stop: {v:?}");
    }
    if v.decision == Decision::Forward {
        assert!(
            !v.corridor_blocked,
            "forward with a blocked corridor: {v:?}"
        );
    }
    for f in [v.line_coverage, v.free_left, v.free_right] {
        assert!((0.0..=1.0).contains(&f), "fraction out of range: {v:?}");
    }
    let mut last = 0u16;
    for g in &v.gaps {
        assert!(
            g.left >= last && g.left < g.right && g.right <= c.width,
            "gaps: {v:?}"
        );
        last = g.right;
    }
}

fn run<const R: usize, const L: usize, const B: usize>(inp: &Input) {
    let cfg = inp.cfg;
    let should = valid(&cfg);
    let mut det = match Detector::<W, R, L, B>::new(cfg) {
        Ok(d) => d,
        Err(e) => {
            assert!(!should, "valid config refused: {e} ({cfg:?})");
            let msg = e.to_string();
            assert!(
                msg.starts_with(e.field()),
                "error {msg:?} does not name {}",
                e.field()
            );
            if let ConfigError::Width { width, .. } = e {
                assert_eq!(width, cfg.width);
            }
            return;
        }
    };
    assert!(should, "invalid config accepted: {cfg:?}");
    let (w, h) = (cfg.width as usize, cfg.height as usize);
    let rb = cfg.format.row_bytes(w);
    assert_eq!(rb, row_bytes(cfg.format, w));
    let stride = rb + inp.stride_extra;
    let len = stride * h;
    let frames = 1 + (inp.mode >> 5) as usize % 3;
    // Hysteresis over the frames of a stream when there are several.
    let mut steering = Steering::<W>::new(SteeringParams {
        hysteresis: (frames > 1).then(Hysteresis::default),
        nearer_is_up: inp.stride_extra.is_multiple_of(2),
        // Both readings of a clipped line (`run` and `run --auto-exposure`).
        locked_exposure: inp.data.len().is_multiple_of(2),
        ..SteeringParams::default()
    });
    for k in 0..frames {
        let frame = frame_bytes(&inp.data, 2 * k, len);
        let off = (inp.mode & 4 != 0).then(|| frame_bytes(&inp.data, 2 * k + 1, len));
        let prime = inp.mode & 8 != 0;
        let s = if inp.mode & 16 != 0 && off.is_none() {
            // Row by row, rows outside the stripe included (ignored).
            for y in 0..h {
                let row = &frame[y * stride..(y + 1) * stride];
                let used = det.push_row(y as u16, row).expect("row of a valid frame");
                assert_eq!(used, cfg.stripe.contains(y as u16));
            }
            det.finish().expect("finish after every row")
        } else if let Some(off) = &off {
            det.process_frame_minus(&frame, off, stride, prime)
                .expect("valid frame")
        } else {
            det.process_frame(&frame, stride, prime)
                .expect("valid frame")
        };
        check_frame(&det, &s, &frame, off.as_deref(), stride);
        check_verdict(&steering.decide(det.profile(), &s, &cfg), &s, &cfg);
        // Some streams calibrate on their first frame (refused or not):
        // the later frames are judged against its rows and peaks.
        if k == 0 && frames > 1 && inp.stride_extra.is_multiple_of(3) {
            let band = PriorBand::uniform(0.04 * cfg.height as f32 + 1.0);
            let _ = steering.calibrate(det.profile(), &s, &cfg, band);
        }
        let _ = laserline_kernel::decide::thesis(det.blobs(), cfg.width);
    }
}

fuzz_target!(|data: &[u8]| {
    let inp = parse(data);
    // Full capacities (nothing can overflow but the blob list) and tiny
    // ones (everything can), chosen by the mode byte.
    if inp.mode & 0x80 != 0 {
        run::<4, 5, 3>(&inp);
    } else {
        run::<32, 64, 64>(&inp);
    }
});
