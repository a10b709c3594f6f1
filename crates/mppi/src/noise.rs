//! Standard normal noise for the sampler, fast: each sample's uniform bits come from its own
//! Xoshiro256++ stream (so results do not depend on how samples are split over threads), and the
//! Box–Muller transform then runs over whole buffers in straight-line f32 code that vectorises,
//! with polynomial `ln` and `sin_cos`. Accuracy ≈ 1e-6 relative — far below what sampling needs.

use crate::fastmath::sin_cos;
use rand::{Rng, SeedableRng};
use rand_xoshiro::SplitMix64;

/// Lanes of [`XoshiroLanes`] and of one [`fill_lanes`] call.
pub const MAX_LANES: usize = 16;

/// Xoshiro256++ for up to 16 streams at once, its state in structure-of-arrays form so that one
/// step of all 16 streams is a few vector instructions: lane l, seeded with [`Self::seed_lane`],
/// draws exactly the values of `Xoshiro256PlusPlus::seed_from_u64(seed)` (tested against
/// `rand_xoshiro`).
#[derive(Clone, Debug, Default)]
pub struct XoshiroLanes {
    s: [[u64; MAX_LANES]; 4],
}

impl XoshiroLanes {
    /// Starts lane `l` on the stream of `Xoshiro256PlusPlus::seed_from_u64(seed)`: its state is
    /// the first 32 bytes of SplitMix64 from `seed` (as `rand_xoshiro` seeds it), and, were they
    /// all zero, those of SplitMix64 from 0 (its fallback for the all-zero seed).
    pub fn seed_lane(&mut self, l: usize, seed: u64) {
        // SplitMix64 fills the 32 seed bytes with four `next_u64` in little-endian order, so
        // its words are the state's words.
        let words = |seed: u64| {
            let mut sm = SplitMix64::seed_from_u64(seed);
            [sm.next_u64(), sm.next_u64(), sm.next_u64(), sm.next_u64()]
        };
        let mut state = words(seed);
        if state == [0; 4] {
            state = words(0);
        }
        for (word, v) in self.s.iter_mut().zip(state) {
            word[l] = v;
        }
    }
}

/// [`fill_lanes`] for streams seeded in `rngs` ([`XoshiroLanes::seed_lane`] for lanes
/// `0..lanes`): the same values, with the random bits of all lanes drawn together.
pub fn fill_lanes_xoshiro(
    rngs: &mut XoshiroLanes,
    lanes: usize,
    sigma: &[f32],
    out: &mut [f32],
    stride: usize,
    bits: &mut Vec<u32>,
) {
    fill_some_lanes_xoshiro(rngs, lanes, sigma, &[], out, stride, bits);
}

/// Per Box–Muller pair of `n` values (values i and i + ⌈n/2⌉, see [`fill_lanes`]): whether the
/// caller reads either of them, value v being read where `read(v)` — the `needed` of
/// [`fill_some_lanes_xoshiro`].
pub fn pairs_needed(n: usize, read: impl Fn(usize) -> bool) -> Vec<bool> {
    let mut out = Vec::new();
    pairs_needed_into(n, read, &mut out);
    out
}

/// [`pairs_needed`] appended to `out` (a buffer kept between calls).
pub fn pairs_needed_into(n: usize, read: impl Fn(usize) -> bool, out: &mut Vec<bool>) {
    let half = n.div_ceil(2);
    let reads = |v: usize| v < n && read(v);
    out.extend((0..half).map(|i| reads(i) || reads(i + half)));
}

/// [`fill_lanes_xoshiro`] for a caller that reads only some of the values: pair i (values i and
/// i + ⌈n/2⌉, see [`fill_lanes`]) is transformed only where `needed[i]`, and both its values are
/// 0 elsewhere; an empty `needed` is every pair. Every pair's bits are drawn all the same, so the
/// streams end where they would, and the values that are computed are the same bits.
pub fn fill_some_lanes_xoshiro(
    rngs: &mut XoshiroLanes,
    lanes: usize,
    sigma: &[f32],
    needed: &[bool],
    out: &mut [f32],
    stride: usize,
    bits: &mut Vec<u32>,
) {
    let lanes = lanes.min(MAX_LANES);
    let half = sigma.len().div_ceil(2);
    bits.resize(2 * half * MAX_LANES, 0);
    let (b1, b2) = bits.split_at_mut(half * MAX_LANES);
    draw_bits(&mut rngs.s, b1, b2);
    gaussians(b1, b2, sigma, needed, out, stride, lanes);
}

crate::simd::simd_fn! {
    /// `b1.len() / 16` steps of all 16 streams: step i's 64 bits of lane l go to `b1[16i + l]`
    /// (low half) and `b2[16i + l]` (high half), as `fill_lanes` splits `next_u64`.
    fn draw_bits(s: &mut [[u64; MAX_LANES]; 4], b1: &mut [u32], b2: &mut [u32]) {
        let [s0, s1, s2, s3] = s;
        for (o1, o2) in b1.chunks_exact_mut(MAX_LANES).zip(b2.chunks_exact_mut(MAX_LANES)) {
            for l in 0..MAX_LANES {
                // Xoshiro256++ (`rand_xoshiro`'s `next_u64`), lane by lane.
                let (a, b, c, d) = (s0[l], s1[l], s2[l], s3[l]);
                let r = a.wrapping_add(d).rotate_left(23).wrapping_add(a);
                let t = b << 17;
                let c = c ^ a;
                let d = d ^ b;
                let b = b ^ c;
                let a = a ^ d;
                s0[l] = a;
                s1[l] = b;
                s2[l] = c ^ t;
                s3[l] = d.rotate_left(45);
                o1[l] = r as u32;
                o2[l] = (r >> 32) as u32;
            }
        }
    }
}

/// The reference form, for any RNG per lane (the planner draws the same values with
/// [`fill_lanes_xoshiro`], which steps its 16 Xoshiro256++ streams together; a test holds the
/// two equal). Writes noise for up to 16 samples ("lanes") at once: value i of lane l, drawn from N(0, σ_i²),
/// goes to `out[i * stride + l]`, so that the rollout finds the lanes of one value contiguous.
/// Lane l's random bits come from `rngs[l]` alone. The bits are gathered per lane (scalar), then
/// Box–Muller runs across lanes: pair i fills value i with its cosine and value i + ⌈n/2⌉ with its
/// sine (dropped for the last pair when n is odd).
pub fn fill_lanes<R: Rng>(
    rngs: &mut [R],
    sigma: &[f32],
    out: &mut [f32],
    stride: usize,
    bits: &mut Vec<u32>,
) {
    let lanes = rngs.len().min(MAX_LANES);
    let n = sigma.len();
    let half = n.div_ceil(2);
    bits.resize(2 * half * MAX_LANES, 0);
    let (b1, b2) = bits.split_at_mut(half * MAX_LANES);
    for (l, rng) in rngs.iter_mut().take(lanes).enumerate() {
        for i in 0..half {
            let r = rng.next_u64();
            b1[i * MAX_LANES + l] = r as u32;
            b2[i * MAX_LANES + l] = (r >> 32) as u32;
        }
    }
    gaussians(b1, b2, sigma, &[], out, stride, lanes);
}

crate::simd::simd_fn! {
    /// Box–Muller over the lanes of `fill_lanes`: pair i's bits (`b1`, `b2`, 16 lanes per pair)
    /// into values i and i + ⌈n/2⌉, scaled by σ (zeros for a pair that `needed` leaves out).
    fn gaussians(
        b1: &[u32],
        b2: &[u32],
        sigma: &[f32],
        needed: &[bool],
        out: &mut [f32],
        stride: usize,
        lanes: usize,
    ) {
        // (≤ 16 lanes, and slices of exactly that many: the loops have no bounds checks and
        // vectorise.)
        let lanes = lanes.min(MAX_LANES);
        let n = sigma.len();
        let half = n.div_ceil(2);
        for i in 0..half {
            if !needed.get(i).copied().unwrap_or(true) {
                out[i * stride..i * stride + lanes].fill(0.0);
                if i + half < n {
                    out[(i + half) * stride..(i + half) * stride + lanes].fill(0.0);
                }
                continue;
            }
            let (x1, x2) = (
                &b1[i * MAX_LANES..i * MAX_LANES + lanes],
                &b2[i * MAX_LANES..i * MAX_LANES + lanes],
            );
            let s_lo = sigma[i];
            if i + half < n {
                let s_hi = sigma[i + half];
                // Value i + ⌈n/2⌉'s lanes come after value i's: two disjoint slices.
                let (before, after) = out.split_at_mut((i + half) * stride);
                let (lo, hi) = (
                    &mut before[i * stride..i * stride + lanes],
                    &mut after[..lanes],
                );
                for l in 0..lanes {
                    let (c, s) = box_muller(x1[l], x2[l]);
                    lo[l] = s_lo * c;
                    hi[l] = s_hi * s;
                }
            } else {
                let lo = &mut out[i * stride..i * stride + lanes];
                for l in 0..lanes {
                    lo[l] = s_lo * box_muller(x1[l], x2[l]).0;
                }
            }
        }
    }
}

/// Two independent N(0, 1) values from 2 × 24 random bits.
#[inline(always)]
fn box_muller(a: u32, b: u32) -> (f32, f32) {
    // u1 in (0, 1], u2 in [0, 1).
    let u1 = ((a >> 8) as f32 + 1.0) * (1.0 / 16_777_216.0);
    let u2 = (b >> 8) as f32 * (1.0 / 16_777_216.0);
    let r = (-2.0 * ln(u1)).sqrt();
    let (s, c) = sin_cos(std::f32::consts::TAU * u2);
    (r * c, r * s)
}

/// Natural logarithm for positive normal f32, branch-free: x = m·2^e with m in [√½, √2),
/// ln x = e·ln 2 + ln m, ln m from the series of atanh((m − 1)/(m + 1)).
#[inline(always)]
pub fn ln(x: f32) -> f32 {
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xFF) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007F_FFFF) | 0x3F80_0000);
    // Move m from [1, 2) to [√½, √2).
    let big = m > std::f32::consts::SQRT_2;
    m = if big { m * 0.5 } else { m };
    e += big as i32;
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series =
        2.0 * t * (1.0 + t2 * (1.0 / 3.0 + t2 * (1.0 / 5.0 + t2 * (1.0 / 7.0 + t2 * (1.0 / 9.0)))));
    e as f32 * std::f32::consts::LN_2 + series
}

/// A block's noise on knots, `values[(knot · channels + channel) · lanes + lane]`, and what
/// draws it: the RNG streams of a group of 16 lanes and the random bits they drew.
#[derive(Debug, Default)]
pub struct NoiseScratch {
    pub values: Vec<f32>,
    pub rngs: XoshiroLanes,
    pub bits: Vec<u32>,
}

/// Where the sampling noise comes from: sample k's stream is seeded from the iteration's seed and
/// k alone, so any sample's noise can be drawn again, by any thread, bit for bit.
#[derive(Debug)]
pub struct NoiseSource<'a> {
    pub iter_seed: u64,
    /// σ per noise value (knot-major, channel-minor), already scaled by √ν.
    pub sigma: &'a [f32],
    /// Per Box–Muller pair of a block's noise (values i and i + ⌈n/2⌉): whether the rollout
    /// reads either value — it reads only the sampled vessels' channels; empty: every pair.
    pub needed: &'a [bool],
    pub k_total: usize,
}

impl NoiseSource<'_> {
    /// The seed of sample k's stream (Xoshiro256++ seeded from it with SplitMix64).
    pub fn seed(&self, k: usize) -> u64 {
        self.iter_seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
    }

    /// Noise of the block of `b` lanes whose first lane is sample `first` into `sc.values`, lanes
    /// in groups of 16.
    pub fn block(&self, first: usize, b: usize, sc: &mut NoiseScratch) {
        const GROUP: usize = 16;
        let per_sample = self.sigma.len();
        sc.values.resize(per_sample * b, 0.0);
        for g0 in (0..b).step_by(GROUP) {
            let gn = GROUP.min(b - g0);
            for gl in 0..gn {
                sc.rngs.seed_lane(gl, self.seed(first + g0 + gl));
            }
            fill_some_lanes_xoshiro(
                &mut sc.rngs,
                gn,
                self.sigma,
                self.needed,
                &mut sc.values[g0..],
                b,
                &mut sc.bits,
            );
        }
        self.zero_unperturbed((0..b).map(|l| (l, first + l)), &mut sc.values, b);
    }

    /// Zeroes the noise of lane l, for each `(l, k)`, where sample k is not perturbed: the prior
    /// (sample 0) and the padding past K. Value i of lane l is at `i · stride + l`.
    fn zero_unperturbed(
        &self,
        lanes: impl Iterator<Item = (usize, usize)>,
        noise: &mut [f32],
        stride: usize,
    ) {
        for (l, k) in lanes {
            if k == 0 || k >= self.k_total {
                for i in 0..self.sigma.len() {
                    noise[i * stride + l] = 0.0;
                }
            }
        }
    }

    /// Noise of up to 16 samples `ks` (every value of each, the fixed vessels' channels too) into
    /// `sc.values`: value i of `ks[l]` at `i · 16 + l`.
    pub fn samples(&self, ks: &[usize], sc: &mut NoiseScratch) {
        const LANES: usize = MAX_LANES;
        let ks = &ks[..ks.len().min(LANES)];
        let per_sample = self.sigma.len();
        sc.values.resize(per_sample * LANES, 0.0);
        for (l, &k) in ks.iter().enumerate() {
            sc.rngs.seed_lane(l, self.seed(k));
        }
        fill_lanes_xoshiro(
            &mut sc.rngs,
            ks.len(),
            self.sigma,
            &mut sc.values,
            LANES,
            &mut sc.bits,
        );
        self.zero_unperturbed(ks.iter().copied().enumerate(), &mut sc.values, LANES);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn lanes_are_independent_of_their_neighbours() {
        // Lane 1's values do not depend on how many lanes are drawn with it.
        let mk = |seed| rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let sigma = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
        let (mut a, mut b) = (vec![0f32; 7 * 3], vec![0f32; 7]);
        let mut bits = Vec::new();
        fill_lanes(&mut [mk(1), mk(2), mk(3)], &sigma, &mut a, 3, &mut bits);
        fill_lanes(&mut [mk(2)], &sigma, &mut b, 1, &mut bits);
        for i in 0..7 {
            assert_eq!(a[i * 3 + 1], b[i]);
        }
    }

    /// A pair is needed where either of its two values is read: values i and i + ⌈n/2⌉.
    #[test]
    fn pairs_needed_pairs_value_i_with_i_plus_half() {
        // n = 5: pairs (0, 3), (1, 4) and (2, —).
        assert_eq!(pairs_needed(5, |v| v == 4), [false, true, false]);
        assert_eq!(pairs_needed(5, |v| v == 3), [true, false, false]);
        assert_eq!(pairs_needed(5, |v| v == 2), [false, false, true]);
        assert_eq!(pairs_needed(6, |v| v == 5), [false, false, true]);
        assert_eq!(pairs_needed(4, |_| false), [false, false]);
    }

    /// Leaving pairs out zeroes exactly their two values, and changes no other value and no
    /// stream: a second draw after it is what a second full draw gives.
    #[test]
    fn pairs_left_out_are_zero_and_the_rest_unchanged() {
        let (n, lanes) = (21usize, 16usize);
        let half = n.div_ceil(2);
        let sigma: Vec<f32> = (0..n).map(|i| 0.25 + i as f32).collect();
        let needed: Vec<bool> = (0..half).map(|i| i % 3 != 1).collect();
        let seed = |xo: &mut XoshiroLanes| {
            for l in 0..lanes {
                xo.seed_lane(l, 1000 + l as u64);
            }
        };
        let (mut full, mut some) = (XoshiroLanes::default(), XoshiroLanes::default());
        seed(&mut full);
        seed(&mut some);
        let mut bits = Vec::new();
        for round in 0..2 {
            let (mut want, mut got) = (vec![0f32; n * lanes], vec![7f32; n * lanes]);
            fill_lanes_xoshiro(&mut full, lanes, &sigma, &mut want, lanes, &mut bits);
            let mask: &[bool] = if round == 0 { &needed } else { &[] };
            fill_some_lanes_xoshiro(&mut some, lanes, &sigma, mask, &mut got, lanes, &mut bits);
            for i in 0..n {
                let pair = if i < half { i } else { i - half };
                for l in 0..lanes {
                    let (w, g) = (want[i * lanes + l], got[i * lanes + l]);
                    if mask.get(pair).copied().unwrap_or(true) {
                        assert_eq!(w.to_bits(), g.to_bits(), "round {round}, value {i}");
                    } else {
                        assert_eq!(g.to_bits(), 0f32.to_bits(), "value {i} left out");
                    }
                }
            }
        }
    }

    #[test]
    fn xoshiro_lanes_draw_what_rand_xoshiro_draws() {
        // Seeds of every kind, the all-zero-state fallback's neighbourhood included; noise
        // vectors of odd and even length; fewer lanes than 16.
        let seeds: Vec<u64> = (0..40u64)
            .map(|i| i.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (i << 59))
            .chain([0, 1, u64::MAX, 0x9E37_79B9_7F4A_7C15u64.wrapping_neg()])
            .collect();
        let mut bits = Vec::new();
        let mut xo = XoshiroLanes::default();
        for (n, lanes) in [(7usize, 16usize), (336, 16), (336, 5), (1, 1)] {
            let sigma: Vec<f32> = (0..n).map(|i| 0.5 + i as f32).collect();
            for group in seeds.chunks(lanes) {
                let mut rngs: Vec<_> = group
                    .iter()
                    .map(|&s| rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(s))
                    .collect();
                let mut want = vec![0f32; n * lanes];
                fill_lanes(&mut rngs, &sigma, &mut want, lanes, &mut bits);
                for (l, &s) in group.iter().enumerate() {
                    xo.seed_lane(l, s);
                }
                let mut got = vec![0f32; n * lanes];
                fill_lanes_xoshiro(&mut xo, group.len(), &sigma, &mut got, lanes, &mut bits);
                let m = group.len();
                for i in 0..n {
                    for l in 0..m {
                        assert_eq!(
                            got[i * lanes + l].to_bits(),
                            want[i * lanes + l].to_bits(),
                            "value {i} lane {l} (n {n})"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn ln_matches_std() {
        let mut worst = 0f32;
        let mut x = 1e-7f32;
        while x <= 1.0 {
            worst = worst.max((ln(x) - x.ln()).abs() / x.ln().abs().max(1.0));
            x *= 1.001;
        }
        assert!(worst < 2e-6, "{worst}");
    }

    #[test]
    fn moments_of_the_normals() {
        let mut rng = [rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1)];
        let mut out = vec![0f32; 400_001];
        let mut bits = Vec::new();
        fill_lanes(&mut rng, &vec![1.0; out.len()], &mut out, 1, &mut bits);
        let n = out.len() as f64;
        let mean = out.iter().map(|v| *v as f64).sum::<f64>() / n;
        let var = out.iter().map(|v| (*v as f64 - mean).powi(2)).sum::<f64>() / n;
        let kurt = out.iter().map(|v| (*v as f64 - mean).powi(4)).sum::<f64>() / n / (var * var);
        let tail = out.iter().filter(|v| v.abs() > 3.0).count() as f64 / n;
        assert!(mean.abs() < 0.005, "{mean}");
        assert!((var - 1.0).abs() < 0.01, "{var}");
        assert!((kurt - 3.0).abs() < 0.05, "{kurt}");
        // P(|z| > 3) = 0.0027.
        assert!((tail - 0.0027).abs() < 0.0004, "{tail}");
        // The two halves of one Box–Muller pair (k and k + ⌈n/2⌉) are uncorrelated.
        let half = out.len().div_ceil(2);
        let cov = (0..out.len() - half)
            .map(|k| out[k] as f64 * out[k + half] as f64)
            .sum::<f64>()
            / (n / 2.0);
        assert!(cov.abs() < 0.01, "{cov}");
    }
}
