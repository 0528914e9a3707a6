//! Ambient rejection by strobing the laser: pair each lit frame with the
//! dark frame before it, and throw away pairs where the laser switched
//! during an exposure.
//!
//! The laser is commanded on for odd sequence numbers. Which frames really
//! are lit depends on the driver's queue depth, so the phase is learned: a
//! "lit" frame darker than its dark partner three pairs running flips it.
//! A switch that lands mid-exposure (or a rolling shutter catching it half
//! way) gives a frame with part of the laser energy; such a pair's
//! lit-minus-dark energy falls well below the previous good pairs' and the
//! pair is discarded. If the scene really changed (the line fell on a dark
//! obstacle), the low level persists and is accepted after a few discards.

/// What to do with a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Step {
    /// A dark frame: keep its stripe as the reference for the next one.
    Dark,
    /// A lit frame whose dark partner is good: score it minus the dark one.
    Score,
    /// Do not score this frame.
    Discard(Why),
}

/// Why a frame was discarded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Why {
    /// The dark partner is missing (first frame, or a dropped frame).
    NoDark,
    /// Part of the laser energy is missing: switched mid-exposure.
    MidExposure,
    /// Darker than its dark partner: the phase is being relearned.
    Inverted,
}

/// The pairing state.
#[derive(Clone, Debug)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Strobe {
    /// Sequence parity of lit frames (1 = odd).
    lit_parity: u32,
    /// The last dark frame: (sequence, energy).
    dark: Option<(u32, u64)>,
    /// Running lit-minus-dark energy of accepted pairs.
    reference: Option<f64>,
    inverted_run: u32,
    low_run: u32,
    /// Pairs discarded so far.
    pub discarded: u64,
}

/// A pair is mixed when its energy difference is below this fraction of
/// the running reference.
const MIXED_FRACTION: f64 = 0.6;
/// After this many low pairs in a row the low level is taken as real.
const ACCEPT_AFTER: u32 = 3;

impl Default for Strobe {
    fn default() -> Self {
        Strobe {
            lit_parity: 1,
            dark: None,
            reference: None,
            inverted_run: 0,
            low_run: 0,
            discarded: 0,
        }
    }
}

impl Strobe {
    /// Whether the laser should be on for the exposure of frame `seq`.
    pub fn laser_for(&self, seq: u32) -> bool {
        seq % 2 == 1
    }

    /// Forgets the dark frame and the reference (after a reconnect).
    pub fn reset(&mut self) {
        self.dark = None;
        self.reference = None;
        self.inverted_run = 0;
        self.low_run = 0;
    }

    /// Classifies frame `seq` whose stripe holds `energy` (Σ laser score).
    pub fn push(&mut self, seq: u32, energy: u64) -> Step {
        if seq % 2 != self.lit_parity {
            self.dark = Some((seq, energy));
            return Step::Dark;
        }
        let dark = self.dark.take();
        let Some((dseq, dark_e)) = dark.filter(|(s, _)| s.wrapping_add(1) == seq) else {
            self.discarded += 1;
            return Step::Discard(Why::NoDark);
        };
        let _ = dseq;
        let diff = energy as f64 - dark_e as f64;
        if diff <= 0.0 {
            self.inverted_run += 1;
            if self.inverted_run >= ACCEPT_AFTER {
                // The lit frames are the other parity: this frame is dark.
                self.lit_parity ^= 1;
                self.inverted_run = 0;
                self.reference = None;
                self.dark = Some((seq, energy));
            }
            self.discarded += 1;
            return Step::Discard(Why::Inverted);
        }
        self.inverted_run = 0;
        if let Some(r) = self.reference {
            if diff < MIXED_FRACTION * r {
                self.low_run += 1;
                if self.low_run < ACCEPT_AFTER {
                    self.discarded += 1;
                    return Step::Discard(Why::MidExposure);
                }
                // Persistently lower: the scene changed, start again.
                self.reference = None;
            }
        }
        self.low_run = 0;
        self.reference = Some(match self.reference {
            Some(r) => 0.75 * r + 0.25 * diff,
            None => diff,
        });
        Step::Score
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    /// Dark energy 1000, lit 5000 unless overridden.
    fn run(s: &mut Strobe, frames: &[(u32, u64)]) -> Vec<Step> {
        frames.iter().map(|&(q, e)| s.push(q, e)).collect()
    }

    #[test]
    fn clean_pairs_score_every_odd_frame() {
        let mut s = Strobe::default();
        let steps = run(
            &mut s,
            &[
                (0, 1000),
                (1, 5000),
                (2, 1000),
                (3, 5100),
                (4, 990),
                (5, 4900),
            ],
        );
        use Step::*;
        assert_eq!(steps, vec![Dark, Score, Dark, Score, Dark, Score]);
        assert_eq!(s.discarded, 0);
        assert!(s.laser_for(1) && !s.laser_for(2));
    }

    #[test]
    fn a_half_lit_frame_is_discarded_and_counted() {
        let mut s = Strobe::default();
        let steps = run(
            &mut s,
            &[
                (0, 1000),
                (1, 5000),
                (2, 1000),
                (3, 2500),
                (4, 1000),
                (5, 5000),
            ],
        );
        assert_eq!(steps[3], Step::Discard(Why::MidExposure));
        assert_eq!(steps[5], Step::Score);
        assert_eq!(s.discarded, 1);
        // A dark frame caught half lit lowers the difference just the same.
        let steps = run(&mut s, &[(6, 3500), (7, 5000)]);
        assert_eq!(steps[1], Step::Discard(Why::MidExposure));
        assert_eq!(s.discarded, 2);
    }

    #[test]
    fn a_dropped_frame_breaks_the_pair() {
        let mut s = Strobe::default();
        let steps = run(
            &mut s,
            &[
                (0, 1000),
                (1, 5000),
                (2, 1000),
                (5, 5000),
                (6, 1000),
                (7, 5000),
            ],
        );
        assert_eq!(steps[3], Step::Discard(Why::NoDark));
        assert_eq!(steps[5], Step::Score);
        // The very first frame being lit has no partner either.
        let mut s = Strobe::default();
        assert_eq!(s.push(1, 5000), Step::Discard(Why::NoDark));
    }

    #[test]
    fn a_lasting_change_is_accepted_after_a_few_pairs() {
        let mut s = Strobe::default();
        run(&mut s, &[(0, 1000), (1, 5000)]);
        let steps = run(
            &mut s,
            &[
                (2, 1000),
                (3, 2000),
                (4, 1000),
                (5, 2000),
                (6, 1000),
                (7, 2000),
                (8, 1000),
                (9, 2000),
            ],
        );
        let scored: Vec<bool> = steps.iter().map(|s| *s == Step::Score).collect();
        assert_eq!(
            scored,
            vec![false, false, false, false, false, true, false, true]
        );
        assert_eq!(s.discarded, 2);
    }

    #[test]
    fn the_phase_is_learned_when_the_laser_lags_a_frame() {
        // Lit frames are the even ones (the driver queue delays the switch).
        let mut s = Strobe::default();
        let frames: Vec<(u32, u64)> = (0..16)
            .map(|q| (q, if q % 2 == 0 { 5000 } else { 1000 }))
            .collect();
        let steps = run(&mut s, &frames);
        let first_score = steps.iter().position(|s| *s == Step::Score).unwrap();
        assert!(first_score <= 8, "{steps:?}");
        // From then on, every even frame is scored and every odd is dark.
        for (q, st) in steps.iter().enumerate().skip(first_score) {
            let want = if q % 2 == 0 { Step::Score } else { Step::Dark };
            assert_eq!(*st, want, "frame {q}: {steps:?}");
        }
    }
}
