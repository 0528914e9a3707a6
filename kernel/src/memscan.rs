//! The memory floor: one plain read of every byte, for benchmarks.
//!
//! Every speed figure of this project is a ratio to the time this takes on
//! the same stripe bytes (`laserline bench`, `laserline-compare`), so both
//! take it from here. It is not part of detection.

/// Reads every byte of `bytes` once (as little-endian u64 words, the last
/// partial word byte by byte) and returns their wrapping sum, which the
/// caller keeps with `black_box`.
///
/// Four sums indexed by the unrolled loop's constant, not by `i & 3`: with
/// the running index LLVM kept the array on the stack and every word was
/// an add to memory, a chain through store forwarding that read 4–6 bytes
/// a cycle, a fifth of what the caches give (2026-12-20: 640x480 RGB24
/// stripes in cache 12.2 µs against 2.3 µs). Here the four sums are two
/// 128-bit registers on x86-64, unrolled to 128 bytes a step (named locals,
/// or the words after the blocks added into the first sum, left it scalar
/// adds of 8 bytes: 4.3–4.6 µs).
#[inline(never)]
pub fn memscan(bytes: &[u8]) -> u64 {
    let mut blocks = bytes.chunks_exact(32);
    let mut acc = [0u64; 4];
    let word = |w: &[u8]| {
        let mut b = [0u8; 8];
        b.copy_from_slice(w);
        u64::from_le_bytes(b)
    };
    for blk in &mut blocks {
        for (k, a) in acc.iter_mut().enumerate() {
            *a = a.wrapping_add(word(&blk[8 * k..8 * k + 8]));
        }
    }
    // The words after the blocks: a sum of their own (see above).
    let mut words = blocks.remainder().chunks_exact(8);
    let mut rest: u64 = words.remainder().iter().map(|&b| b as u64).sum();
    for w in &mut words {
        rest = rest.wrapping_add(word(w));
    }
    acc.iter().fold(rest, |s, &a| s.wrapping_add(a))
}

#[cfg(test)]
mod tests {
    use super::memscan;

    /// Every length through the 32-byte blocks, the words after them and
    /// the tail: the sum of the little-endian words, the last partial word
    /// byte by byte.
    #[test]
    fn memscan_sums_every_byte() {
        let v: [u8; 200] = core::array::from_fn(|i| (i as u32 * 37 + 11) as u8);
        for n in 0..=v.len() {
            let want = v[..n].chunks(8).fold(0u64, |a, c| {
                if c.len() == 8 {
                    let mut b = [0u8; 8];
                    b.copy_from_slice(c);
                    a.wrapping_add(u64::from_le_bytes(b))
                } else {
                    a.wrapping_add(c.iter().map(|&b| b as u64).sum::<u64>())
                }
            });
            assert_eq!(memscan(&v[..n]), want, "length {n}");
        }
    }
}
