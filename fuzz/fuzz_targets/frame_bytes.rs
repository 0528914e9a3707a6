//! Target 2: arbitrary bytes as frames of every pixel format and of odd
//! shapes: width 1, odd YUYV/UYVY widths, a stride larger than the row (or
//! smaller: an error), a truncated last row, tall narrow frames.
//!
//! * `process_frame` succeeds exactly when the buffer holds every stripe row
//!   (`stride × (bottom − 1) + row bytes`), and otherwise returns an error;
//!   never a panic, never a verdict for bytes that are not there.
//! * The result does not depend on the stride padding: the same rows packed
//!   tightly give the same summary, blobs and profile.
//! * Row by row, an arbitrary sequence of rows (out of order, repeated,
//!   short) is accepted or refused exactly as the documented protocol says.
//!
//! Input layout (see `corpus/README.md`): format, channel, width (u16 LE),
//! height (u16 LE), stripe top and bottom as fractions of 255, stride delta
//! (i8), threshold (255 = auto), mode, then the frame bytes. Mode bit 0
//! cycles the bytes to fill the whole frame (so a short input makes a tall
//! frame), bit 1 primes the automatic threshold, bit 2 uses a laser-off
//! frame, bit 3 replays the rest as a row protocol script instead.
#![no_main]

use laserline_fuzz::*;
use laserline_kernel::band::BandFinder;
use laserline_kernel::decide::{Decision, Steering, SteeringParams};
use laserline_kernel::detector::FrameError;
use laserline_kernel::{Config, Detector, FrameSummary, Span, Threshold};
use libfuzzer_sys::fuzz_target;

const W: usize = 512;
type Det = Detector<W, 256, 512, 64>;

/// Largest frame built by cycling (bytes), to keep one run fast.
const MAX_CYCLED: usize = 1 << 16;

/// What one frame gave: its summary, its blobs and each column's line
/// point (row bits, strength, thickness).
type Outcome = (FrameSummary, Vec<BlobKey>, Vec<Option<(u32, u32, u16)>>);

fn outcome(d: &Det, s: &FrameSummary) -> Outcome {
    let prof = d
        .profile()
        .iter()
        .map(|(_, p)| p.map(|p| (p.row.to_bits(), p.strength, p.thickness)))
        .collect();
    (*s, kernel_keys(d.blobs()), prof)
}

/// `--stripe auto`'s band finder on the same bytes: an error when the frame
/// does not fit, otherwise a band inside the frame.
fn band(cfg: &Config, frame: &[u8], stride: usize, margin: u8) {
    let Ok(mut f) = BandFinder::<W, 2048>::new(cfg.width, cfg.height, cfg.format, cfg.channel)
    else {
        return;
    };
    let rb = cfg.format.row_bytes(cfg.width as usize);
    let fits = stride >= rb && frame.len() >= stride * (cfg.height as usize - 1) + rb;
    assert_eq!(f.add_frame(frame, stride).is_ok(), fits);
    let margin = match margin {
        255 => f32::NAN,
        254 => f32::INFINITY,
        m => m as f32 / 100.0 - 0.5,
    };
    if let Ok(b) = f.band(margin) {
        assert!(
            b.start < b.end && b.end <= cfg.height,
            "band {b:?} of {}",
            cfg.height
        );
    }
}

fn protocol(cfg: Config, script: &[u8]) {
    let Ok(mut d) = Det::new(cfg) else { return };
    let rb = cfg.format.row_bytes(cfg.width as usize);
    let row = vec![200u8; rb + 3];
    let (top, bottom) = (cfg.stripe.start, cfg.stripe.end);
    // The protocol of `Detector::push_row` / `finish`, as documented.
    let (mut in_frame, mut next) = (false, top);
    let mut b = Bytes::new(script);
    for _ in 0..script.len() / 2 {
        let op = b.u8();
        let arg = b.u8();
        if op == 0xff {
            let ok = in_frame && next == bottom;
            let r = d.finish();
            assert_eq!(
                r.is_ok(),
                ok,
                "finish: {r:?}, model in_frame {in_frame} next {next}"
            );
            if ok {
                in_frame = false;
            }
            continue;
        }
        // Row: near the expected one, or anywhere; full, padded or short.
        let y = match op % 4 {
            0 => next,
            1 => top,
            2 => next.wrapping_add(arg as u16 % 3).wrapping_sub(1),
            _ => u16::from_le_bytes([arg, op]),
        };
        let len = match arg % 5 {
            0 => rb.saturating_sub(1 + arg as usize % 4),
            1 => rb + 3,
            _ => rb,
        };
        let r = d.push_row(y, &row[..len]);
        if !cfg.stripe.contains(y) {
            assert_eq!(r, Ok(false), "row {y} outside the stripe");
            continue;
        }
        if y == top {
            in_frame = true;
            next = top;
        } else if !in_frame || y != next {
            assert!(
                matches!(r, Err(FrameError::RowOrder { .. })),
                "row {y}: {r:?}, next {next}"
            );
            continue;
        }
        if len < rb {
            assert!(
                matches!(r, Err(FrameError::Pixel(_))),
                "short row {y}: {r:?}"
            );
        } else {
            assert_eq!(r, Ok(true), "row {y}");
            next = y + 1;
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let format = FORMATS[b.u8() as usize % FORMATS.len()];
    let channel = CHANNELS[b.u8() as usize % CHANNELS.len()];
    let width = b.u16() % 600;
    let height = b.u16();
    let (fa, fb) = (b.u8() as f32 / 255.0, b.u8() as f32 / 255.0);
    let stride_delta = b.u8() as i8 as isize;
    let t = b.u8();
    let mode = b.u8();
    let bytes = b.rest();

    let mut cfg = Config::new(width, height, format);
    cfg.channel = if supports(format, channel) {
        channel
    } else {
        cfg.channel
    };
    cfg.stripe = Span::from_fractions(fa, fb, height).unwrap_or(Span::new(0, height));
    cfg.threshold = if t == 255 {
        Threshold::Auto
    } else {
        Threshold::Fixed(t)
    };
    cfg.min_area = 1;
    if mode & 8 != 0 {
        return protocol(cfg, bytes);
    }
    let Ok(mut d) = Det::new(cfg) else {
        // Only a width beyond the capacity, a zero size, the largest
        // height or a stripe taller than the line profile takes may be
        // refused here.
        assert!(
            width == 0
                || width as usize > W
                || height == 0
                || height == u16::MAX
                || cfg.stripe.len() > laserline_kernel::line::MAX_ROWS
        );
        return;
    };
    let rb = row_bytes(format, width as usize);
    let stride = (rb as isize + stride_delta).max(0) as usize;
    let needed = stride * (cfg.stripe.end as usize - 1) + rb;
    let frame: Vec<u8> = if mode & 1 != 0 && !bytes.is_empty() {
        let len = (stride * height as usize).min(MAX_CYCLED);
        bytes.iter().copied().cycle().take(len).collect()
    } else {
        bytes.to_vec()
    };
    let off: Option<Vec<u8>> = (mode & 4 != 0).then(|| frame.iter().map(|v| v / 2).collect());
    let prime = mode & 2 != 0;
    let r = match &off {
        Some(off) => d.process_frame_minus(&frame, off, stride, prime),
        None => d.process_frame(&frame, stride, prime),
    };
    let fits = stride >= rb && frame.len() >= needed;
    let s = match r {
        Ok(s) => {
            assert!(
                fits,
                "verdict for a frame of {} bytes, {needed} needed",
                frame.len()
            );
            s
        }
        Err(e) => {
            assert!(!fits, "frame that fits refused: {e}");
            assert!(
                matches!(e, FrameError::ShortFrame { .. } | FrameError::Pixel(_)),
                "{e:?}"
            );
            return;
        }
    };
    assert_eq!(s.rows, cfg.stripe.len());
    assert!(s.line_columns <= width);
    let v = Steering::<W>::new(SteeringParams::default()).decide(d.profile(), &s, &cfg);
    if s.flags.overflow() || s.line_columns == 0 {
        assert_eq!(v.decision, Decision::Stop, "{v:?}");
    }
    band(&cfg, &frame, stride, t);

    // Stride independence: the stripe rows packed tightly.
    let mut packed = vec![0u8; rb * cfg.stripe.end as usize];
    let mut packed_off = off.as_ref().map(|_| packed.clone());
    for y in cfg.stripe.start as usize..cfg.stripe.end as usize {
        packed[y * rb..(y + 1) * rb].copy_from_slice(&frame[y * stride..y * stride + rb]);
        if let (Some(po), Some(o)) = (packed_off.as_mut(), off.as_ref()) {
            po[y * rb..(y + 1) * rb].copy_from_slice(&o[y * stride..y * stride + rb]);
        }
    }
    let mut d2 = Det::new(cfg).expect("same config");
    let s2 = match &packed_off {
        Some(po) => d2.process_frame_minus(&packed, po, rb, prime),
        None => d2.process_frame(&packed, rb, prime),
    }
    .expect("packed frame");
    assert_eq!(
        outcome(&d, &s),
        outcome(&d2, &s2),
        "stride {stride} vs packed {rb}"
    );
});
