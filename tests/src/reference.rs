//! A plain flood-fill labeller: the oracle the streaming kernel is checked
//! against. Slow, obvious, and written without sharing any code with it.

use std::collections::VecDeque;

/// One component with OpenCV's statistics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefBlob {
    /// Pixel count.
    pub area: u32,
    /// Leftmost column.
    pub left: u32,
    /// Top row (with the row offset).
    pub top: u32,
    /// Bounding-box width.
    pub width: u32,
    /// Bounding-box height.
    pub height: u32,
    /// Centroid column.
    pub cx: f64,
    /// Centroid row.
    pub cy: f64,
}

/// Labels a binary `width × height` mask (row-major, `true` = foreground)
/// and returns every component, in raster order of its first pixel.
/// `eight` selects 8-connectivity. `y0` is added to every row coordinate.
pub fn label(mask: &[bool], width: usize, height: usize, eight: bool, y0: u32) -> Vec<RefBlob> {
    assert_eq!(mask.len(), width * height);
    let mut seen = vec![false; mask.len()];
    let mut out = Vec::new();
    let mut queue = VecDeque::new();
    for start in 0..mask.len() {
        if !mask[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        queue.push_back(start);
        let (mut area, mut sx, mut sy) = (0u64, 0u64, 0u64);
        let (mut l, mut r, mut t, mut b) = (usize::MAX, 0, usize::MAX, 0);
        while let Some(i) = queue.pop_front() {
            let (x, y) = (i % width, i / width);
            area += 1;
            sx += x as u64;
            sy += y as u64 + y0 as u64;
            l = l.min(x);
            r = r.max(x);
            t = t.min(y);
            b = b.max(y);
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    if (dx == 0 && dy == 0) || (!eight && dx != 0 && dy != 0) {
                        continue;
                    }
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= width as i64 || ny >= height as i64 {
                        continue;
                    }
                    let j = ny as usize * width + nx as usize;
                    if mask[j] && !seen[j] {
                        seen[j] = true;
                        queue.push_back(j);
                    }
                }
            }
        }
        out.push(RefBlob {
            area: area as u32,
            left: l as u32,
            top: t as u32 + y0,
            width: (r - l + 1) as u32,
            height: (b - t + 1) as u32,
            cx: sx as f64 / area as f64,
            cy: sy as f64 / area as f64,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_sanity() {
        let m = [true, false, false, true];
        assert_eq!(label(&m, 2, 2, true, 0).len(), 1);
        assert_eq!(label(&m, 2, 2, false, 0).len(), 2);
        let b = label(&[true, true, true], 3, 1, true, 7)[0];
        assert_eq!(
            (b.area, b.left, b.top, b.width, b.height, b.cx, b.cy),
            (3, 0, 7, 3, 1, 1.0, 7.0)
        );
    }
}
