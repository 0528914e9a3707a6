//! Byte rows on a cache line's start.
//!
//! The per-row passes (scores, smoothing, ridge, the line profile's peaks)
//! read and write 16 columns at a time. In an array that starts anywhere,
//! every fourth 16-byte access straddles two cache lines; the plain
//! pipeline at 640x480 took 26.7 µs a frame with its peak arrays two bytes
//! off a line and 21.8 µs aligned (`laserline-compare`, side by side).

use core::ops::{Deref, DerefMut};

/// `W` bytes, 64-byte aligned. Derefs to the array.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
pub(crate) struct Lanes<const W: usize>(pub(crate) [u8; W]);

impl<const W: usize> Lanes<W> {
    /// All zero.
    pub(crate) const ZERO: Self = Lanes([0; W]);
}

impl<const W: usize> Deref for Lanes<W> {
    type Target = [u8; W];
    fn deref(&self) -> &[u8; W] {
        &self.0
    }
}

impl<const W: usize> DerefMut for Lanes<W> {
    fn deref_mut(&mut self) -> &mut [u8; W] {
        &mut self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_start_on_a_line() {
        let rows = [Lanes::<100>::ZERO; 3];
        for r in &rows {
            assert_eq!(r.as_ptr() as usize % 64, 0);
        }
    }
}
