//! The 2022 thesis's rule, kept as the baseline the product is measured
//! against: the kept blobs' widths left and right of the centre.

use super::Decision;
use crate::label::Blob;

/// Line width on each side of the image centre, as the thesis sums it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ThesisWidths {
    /// Columns covered by blobs left of the centre.
    pub left: u32,
    /// Columns covered by blobs right of the centre.
    pub right: u32,
}

/// The 2022 thesis's rule: sum the kept blobs' widths left and right of the
/// centre column; when more than 30 % of the frame width is missing, turn
/// toward the side with more line, else go forward. (It never stops, which is
/// one of the faults the product fixes.)
pub fn thesis(blobs: &[Blob], width: u16) -> (Decision, ThesisWidths) {
    let centre = width as u32 / 2;
    let mut w = ThesisWidths::default();
    for b in blobs {
        let (l, r) = (b.left as u32, b.right as u32 + 1);
        w.left += r.min(centre).saturating_sub(l);
        w.right += r.saturating_sub(l.max(centre));
    }
    let covered = (w.left + w.right).min(width as u32);
    let missing = width as u32 - covered;
    let d = if missing * 10 > width as u32 * 3 {
        if w.left > w.right {
            Decision::Left
        } else {
            Decision::Right
        }
    } else {
        Decision::Forward
    };
    (d, w)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(left: u16, right: u16) -> Blob {
        Blob {
            area: (right - left + 1) as u32,
            left,
            right,
            top: 10,
            bottom: 10,
            sum_x: 0,
            sum_y: 0,
        }
    }

    #[test]
    fn thesis_rule() {
        assert_eq!(thesis(&[blob(0, 99)], 100).0, Decision::Forward);
        let (d, w) = thesis(&[blob(0, 39)], 100);
        assert_eq!((d, w.left, w.right), (Decision::Left, 40, 0));
        assert_eq!(thesis(&[blob(60, 99)], 100).0, Decision::Right);
        assert_eq!(
            thesis(&[blob(0, 29), blob(60, 99)], 100).0,
            Decision::Forward
        );
        assert_eq!(thesis(&[blob(0, 19), blob(60, 99)], 100).0, Decision::Right);
        assert_eq!(thesis(&[blob(0, 75)], 100).0, Decision::Forward);
    }
}
