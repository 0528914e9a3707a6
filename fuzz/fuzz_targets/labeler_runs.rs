//! Target 4: the labeller's own checked entry, `Labeler::push_row`, with
//! arbitrary run lists and row numbers (unsorted, touching, empty, beyond
//! the width, too many for the buffer, rows repeated or going back, rows
//! near `u16::MAX`).
//!
//! * A run list or row the documented contract refuses must be an error;
//!   one it allows must be accepted.
//! * The accepted rows, labelled by the reference, give exactly the
//!   labeller's blobs unless the labeller flagged an overflow.
//!
//! Input layout (see `corpus/README.md`): width, flags (bit 0: 4-connected,
//! bit 1: small capacities), min-area, max-area, first row (u16 LE), then
//! per row: row step, run count, and per run: gap before it, length.
#![no_main]

use laserline_fuzz::*;
use laserline_kernel::label::{AreaFilter, LabelError};
use laserline_kernel::{Connectivity, Labeler, Run};
use libfuzzer_sys::fuzz_target;

struct Row {
    y: u32,
    runs: Vec<Run>,
}

fn run<const R: usize, const L: usize, const B: usize>(
    width: u16,
    conn: Connectivity,
    filter: AreaFilter,
    rows: &[Row],
) {
    let mut l: Labeler<R, L, B> = Labeler::new(width, conn, filter);
    let mut last: Option<u32> = None;
    let mut accepted: Vec<(u32, &[Run])> = Vec::new();
    for row in rows {
        if row.y > u16::MAX as u32 {
            continue;
        }
        let y = row.y as u16;
        // The contract: runs non-empty, sorted, separated by a background
        // pixel, inside the width, at most R of them; rows strictly
        // increasing (row u16::MAX included, once).
        let mut ok_runs = row.runs.len() <= R;
        let mut min_start = 0u32;
        for r in &row.runs {
            if (r.start as u32) < min_start || r.end <= r.start || r.end > width {
                ok_runs = false;
            }
            min_start = r.end as u32 + 1;
        }
        let in_order = last.is_none_or(|p| row.y > p);
        let res = l.push_row(y, &row.runs);
        match res {
            Ok(()) => {
                assert!(in_order, "row {y} accepted after row {last:?}");
                assert!(
                    ok_runs,
                    "bad runs accepted at row {y}: {:?} (R = {R})",
                    row.runs
                );
                last = Some(row.y);
                accepted.push((row.y, &row.runs));
            }
            Err(LabelError::RowOrder { .. }) => {
                assert!(!in_order, "row {y} refused after {last:?}")
            }
            Err(e) => assert!(
                !ok_runs || !in_order,
                "good runs refused at row {y}: {e:?} {:?}",
                row.runs
            ),
        }
        assert!(l.live() <= L);
    }
    let got = kernel_keys(l.finish());
    let flags = l.flags();
    if flags.slots_overflow {
        return;
    }
    let Some(&(y0, _)) = accepted.first() else {
        assert!(got.is_empty());
        return;
    };
    let y1 = accepted.last().map_or(y0, |a| a.0);
    let (w, h) = (width as usize, (y1 - y0 + 1) as usize);
    let mut mask = vec![false; w * h];
    for (y, runs) in &accepted {
        for r in runs.iter() {
            let at = (*y - y0) as usize * w;
            mask[at + r.start as usize..at + r.end as usize].fill(true);
        }
    }
    let all = reference_keys(&mask, w, h, conn == Connectivity::Eight, y0);
    let kept: Vec<BlobKey> = all.iter().copied().filter(|k| filter.keeps(k.0)).collect();
    assert_eq!(
        l.blobs_total() as usize,
        all.len(),
        "blobs before the filter"
    );
    assert_eq!(flags.blobs_overflow, kept.len() > B, "blobs flag");
    if L >= 2 * R {
        assert!(!flags.slots_overflow);
    }
    if flags.blobs_overflow {
        assert_eq!(got.len(), B);
        for k in &got {
            assert!(
                kept.binary_search(k).is_ok(),
                "kept blob {k:?} not in the reference"
            );
        }
    } else {
        assert_eq!(got, kept, "blobs differ from the reference");
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let width = (b.u8() % 72) as u16;
    let flags = b.u8();
    let min_area = b.u8() as u32;
    let max_area = match b.u8() {
        0 => u32::MAX,
        m => m as u32,
    };
    let mut y = b.u16() as u32;
    let mut rows = Vec::new();
    // At most 64 rows, each within 3 of the last: the reference's mask stays small.
    while !b.0.is_empty() && rows.len() < 64 {
        let step = b.u8();
        y = match step {
            0..=199 => y + (step % 4) as u32,
            200..=249 => y.saturating_sub((step - 199) as u32),
            _ => y + 1,
        };
        let n = (b.u8() % 48) as usize;
        let mut runs = Vec::with_capacity(n);
        let mut x = 0u32;
        for _ in 0..n {
            let gap = b.u8() as u32;
            let len = b.u8() as u32;
            // gap 255 goes back (overlap); otherwise gaps and lengths as given.
            let start = if gap == 255 {
                x.saturating_sub(2)
            } else {
                x + gap
            };
            let end = start + len;
            runs.push(Run {
                start: start.min(u16::MAX as u32) as u16,
                end: end.min(u16::MAX as u32) as u16,
            });
            x = end;
        }
        rows.push(Row { y, runs });
    }
    // Keep the reference's mask small however the rows went back and forth.
    let lo = rows.iter().map(|r| r.y).min().unwrap_or(0);
    if rows.iter().any(|r| r.y - lo > 4096) {
        return;
    }
    let conn = if flags & 1 != 0 {
        Connectivity::Four
    } else {
        Connectivity::Eight
    };
    let filter = AreaFilter { min_area, max_area };
    if flags & 2 != 0 {
        run::<4, 5, 3>(width, conn, filter, &rows);
    } else {
        run::<36, 72, 64>(width, conn, filter, &rows);
    }
});
