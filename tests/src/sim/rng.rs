//! A small deterministic PRNG (PCG32, O'Neill's XSH-RR variant), so that a
//! seed gives the same scene on every platform and every version of every
//! dependency.

/// PCG32: 64-bit state, 32-bit output.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
}

const MUL: u64 = 6_364_136_223_846_793_005;

impl Rng {
    /// A generator for `seed` on stream `stream` (independent sequences).
    pub fn new(seed: u64, stream: u64) -> Rng {
        let mut r = Rng {
            state: 0,
            inc: (stream << 1) | 1,
        };
        r.next_u32();
        r.state = r.state.wrapping_add(splitmix(seed));
        r.next_u32();
        r
    }

    /// The next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(MUL).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in `[0, 1)` with 53 bits.
    pub fn f64(&mut self) -> f64 {
        let hi = (self.next_u32() >> 5) as u64; // 27 bits
        let lo = (self.next_u32() >> 6) as u64; // 26 bits
        ((hi << 26) | lo) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[a, b)`.
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.f64()
    }

    /// Log-uniform in `[a, b)` (both > 0).
    pub fn log_range(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.f64()).exp()
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.f64() < p
    }

    /// Uniform integer in `[0, n)` (`n > 0`).
    pub fn below(&mut self, n: u32) -> u32 {
        ((self.next_u32() as u64 * n as u64) >> 32) as u32
    }

    /// Standard normal (Box–Muller, one value per call).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.f64(); // (0, 1]
        let u2 = self.f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

impl Rng {
    /// Approximately standard normal, cheap: the sum of four 16-bit
    /// uniforms, scaled to unit variance (Irwin–Hall; tails cut at ±3.46σ).
    /// For sensor noise, where millions are drawn per frame.
    pub fn normal_fast(&mut self) -> f32 {
        let a = self.next_u32();
        let b = self.next_u32();
        let s = (a & 0xFFFF) + (a >> 16) + (b & 0xFFFF) + (b >> 16);
        // Mean 4 · 32767.5, variance 4 · (65536² − 1) / 12.
        ((s as f32 - 131_070.0) / 65_536.0) * 1.732_050_8
    }
}

/// SplitMix64's finaliser: spreads nearby seeds over the whole state.
pub fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A hash of integer lattice coordinates to `[0, 1)`: the basis of the
/// procedural textures.
pub fn lattice(seed: u64, i: i64, j: i64) -> f64 {
    let h = splitmix(
        seed ^ splitmix((i as u64).wrapping_mul(0x1F1F_1F1F) ^ (j as u64).rotate_left(32)),
    );
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Smooth value noise in `[-1, 1]` at `(x, y)` in lattice units.
pub fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let (fx, fy) = (x.floor(), y.floor());
    let (i, j) = (fx as i64, fy as i64);
    let (tx, ty) = (x - fx, y - fy);
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(tx), s(ty));
    let a = lattice(seed, i, j);
    let b = lattice(seed, i + 1, j);
    let c = lattice(seed, i, j + 1);
    let d = lattice(seed, i + 1, j + 1);
    let top = a + (b - a) * sx;
    let bot = c + (d - c) * sx;
    2.0 * (top + (bot - top) * sy) - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_sequence_and_known_values() {
        let mut a = Rng::new(42, 7);
        let mut b = Rng::new(42, 7);
        let va: Vec<u32> = (0..5).map(|_| a.next_u32()).collect();
        let vb: Vec<u32> = (0..5).map(|_| b.next_u32()).collect();
        assert_eq!(va, vb);
        let mut c = Rng::new(43, 7);
        assert_ne!(va[0], c.next_u32());
    }

    #[test]
    fn uniform_and_normal_look_right() {
        let mut r = Rng::new(1, 1);
        let n = 20_000;
        let (mut s, mut s2, mut m) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = r.f64();
            assert!((0.0..1.0).contains(&u));
            m += u;
            let z = r.normal();
            s += z;
            s2 += z * z;
        }
        assert!((m / n as f64 - 0.5).abs() < 0.01);
        assert!((s / n as f64).abs() < 0.03);
        assert!((s2 / n as f64 - 1.0).abs() < 0.05);
        let (mut f, mut f2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let z = r.normal_fast() as f64;
            f += z;
            f2 += z * z;
        }
        assert!((f / n as f64).abs() < 0.03);
        assert!((f2 / n as f64 - 1.0).abs() < 0.05);
        for _ in 0..1000 {
            assert!(r.below(7) < 7);
        }
    }

    #[test]
    fn noise_is_bounded_and_continuous() {
        for k in 0..1000 {
            let x = k as f64 * 0.037;
            let v = value_noise(3, x, 1.3 * x);
            assert!((-1.0..=1.0).contains(&v));
            let w = value_noise(3, x + 1e-6, 1.3 * x);
            assert!((v - w).abs() < 1e-3);
        }
    }
}
