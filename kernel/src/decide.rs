//! Steering decisions.
//!
//! [`thesis`] is the 2022 thesis's rule, kept as the baseline the product is
//! measured against. The product's own rule is [`Steering`] (see its docs).

use crate::label::Blob;

/// Where to go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Decision {
    /// The corridor is clear.
    Forward,
    /// Turn left: the left side has more free floor.
    Left,
    /// Turn right: the right side has more free floor.
    Right,
    /// Do not move: blocked both sides, no line, overflow or fault.
    #[default]
    Stop,
}

impl Decision {
    /// The word used in JSON output.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Decision::Forward => "forward",
            Decision::Left => "left",
            Decision::Right => "right",
            Decision::Stop => "stop",
        }
    }
}

impl core::fmt::Display for Decision {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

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

/// What a stretch of non-floor columns is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum GapKind {
    /// The line is nearer than the floor (higher in the image for a camera
    /// above the laser): something stands in the way.
    Obstacle,
    /// The line is farther than the floor, or gone: a hole or a drop.
    Hole,
    /// No line at all in these columns (could be a hole, a dark or
    /// absorbing obstacle, or glare): never driven into.
    Missing,
}

impl GapKind {
    /// The word used in JSON output.
    pub const fn as_str(&self) -> &'static str {
        match self {
            GapKind::Obstacle => "obstacle",
            GapKind::Hole => "hole",
            GapKind::Missing => "missing",
        }
    }
}

/// A stretch of columns `[left, right)` where the line is not on the floor.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Gap {
    /// First column.
    pub left: u16,
    /// One past the last column.
    pub right: u16,
    /// What it is.
    pub kind: GapKind,
    /// Mean line row over the gap's columns that have one (full frame).
    pub row: Option<f32>,
}

/// Why the decision is what it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Reason {
    /// The corridor's line is on the floor.
    #[default]
    Clear,
    /// The corridor is blocked and one side has more free floor.
    Blocked,
    /// The corridor and both sides are blocked.
    BothSidesBlocked,
    /// No laser line anywhere in the stripe.
    NoLine,
    /// A buffer overflowed; the frame cannot be trusted.
    Overflow,
    /// Hysteresis is holding the previous decision.
    Holding,
}

impl Reason {
    /// The word used in JSON output.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Reason::Clear => "clear",
            Reason::Blocked => "blocked",
            Reason::BothSidesBlocked => "both_sides_blocked",
            Reason::NoLine => "no_line",
            Reason::Overflow => "overflow",
            Reason::Holding => "holding",
        }
    }
}

/// Most gaps reported per frame.
pub const MAX_GAPS: usize = 16;

/// The decision with everything that explains it.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Verdict {
    /// Where to go.
    pub decision: Decision,
    /// Why.
    pub reason: Reason,
    /// Whether the corridor holds non-floor columns beyond the tolerance.
    pub corridor_blocked: bool,
    /// Fraction of all columns whose line is on the floor.
    pub line_coverage: f32,
    /// Non-floor stretches, left to right (at most [`MAX_GAPS`]; more are
    /// merged into the last).
    pub gaps: heapless::Vec<Gap, MAX_GAPS>,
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
