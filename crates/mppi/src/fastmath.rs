//! A branch-free polynomial `sin_cos` for the rollout's hot loop (std's is ~4× slower and does not
//! vectorise). Max abs error ≈ 4e-6 for |a| ≤ 20 rad (f32 argument reduction included).

use std::f32::consts::{FRAC_PI_2, PI};

/// `x.max(lo)` for a bound `lo` that is not NaN, in one vector instruction: `f32::max` must
/// also handle a NaN bound, which costs x86 a compare and a blend besides the `max` (three
/// instructions). The same value for every `x`, NaN included (NaN gives `lo`, as `f32::max`);
/// where `x` and `lo` are zeros of opposite signs it is `lo`, where `f32::max` leaves the sign
/// unspecified — every caller squares, adds or offsets the result, which makes the two equal.
#[inline(always)]
pub fn at_least(x: f32, lo: f32) -> f32 {
    if x > lo { x } else { lo }
}

/// `x.min(hi)` for a bound `hi` that is not NaN, in one vector instruction (see [`at_least`]).
#[inline(always)]
pub fn at_most(x: f32, hi: f32) -> f32 {
    if x < hi { x } else { hi }
}

/// `1 / x` when multiplying by it is dividing by `x`, bit for bit, for every dividend: when `x`
/// is a power of two with a normal reciprocal (both are then the same scaling by 2ᵏ, rounded
/// once). A division costs a vector unit several times a multiplication.
pub fn exact_reciprocal(x: f32) -> Option<f32> {
    let inv = 1.0 / x;
    let power_of_two = |v: f32| v.is_normal() && v.to_bits() & 0x007F_FFFF == 0;
    (power_of_two(x) && power_of_two(inv)).then_some(inv)
}

/// `(sin a, cos a)`.
#[inline(always)]
pub fn sin_cos(a: f32) -> (f32, f32) {
    // Reduce to [−π, π], then to [−π/2, π/2] using sin(π − x) = sin x, cos(π − x) = −cos x.
    let k = (a * (1.0 / (2.0 * PI))).round_ties_even();
    let x = a - k * (2.0 * PI);
    let flip = x.abs() > FRAC_PI_2;
    let r = if flip { PI.copysign(x) - x } else { x };
    let x2 = r * r;
    // Taylor polynomials to degree 9/10 on [−π/2, π/2]: truncation error ≤ 3.6e-6 at ±π/2, far
    // below what matters over a horizon, and two multiplies shorter than degree 11/12.
    let s = r
        * (1.0
            + x2 * (-1.0 / 6.0
                + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0)))));
    let c = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0 + x2 * (-1.0 / 3_628_800.0)))));
    (s, if flip { -c } else { c })
}

#[cfg(test)]
mod tests {
    #[test]
    fn exact_reciprocals_divide() {
        use super::exact_reciprocal;
        let ys = [
            0.0f32,
            -0.0,
            1.0,
            -3.7,
            1e-39,
            7e-45,
            3.3e38,
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
            0.1,
            123.456,
        ];
        for x in [4.0f32, 0.5, 1.0, -2.0, 1024.0, 2f32.powi(-100)] {
            let inv = exact_reciprocal(x).unwrap_or_else(|| panic!("{x}"));
            for y in ys {
                assert_eq!((y * inv).to_bits(), (y / x).to_bits(), "{y} / {x}");
            }
        }
        for x in [
            3.0f32,
            0.3,
            0.0,
            f32::INFINITY,
            f32::NAN,
            1e-40,
            2f32.powi(127),
        ] {
            assert_eq!(exact_reciprocal(x), None, "{x}");
        }
    }

    #[test]
    fn bounds_are_std_max_and_min() {
        use super::{at_least, at_most};
        let xs = [
            f32::NAN,
            f32::NEG_INFINITY,
            -1e30,
            -3.5,
            -1e-40,
            0.0,
            1e-40,
            2.0,
            7.25,
            f32::INFINITY,
        ];
        for &b in &[
            -3.5f32,
            -1e-6,
            1e-6,
            2.0,
            1e9,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ] {
            for &x in &xs {
                assert_eq!(at_least(x, b).to_bits(), x.max(b).to_bits(), "{x} {b}");
                assert_eq!(at_most(x, b).to_bits(), x.min(b).to_bits(), "{x} {b}");
            }
        }
        // Zeros: the value is the same (only the sign of a zero may differ from std's choice).
        for (x, b) in [(0.0f32, -0.0f32), (-0.0, 0.0), (0.0, 0.0)] {
            assert_eq!(at_least(x, b), x.max(b));
            assert_eq!(at_most(x, b), x.min(b));
        }
    }

    #[test]
    fn matches_std() {
        let mut worst = 0f32;
        for i in -200_000..200_000 {
            let a = i as f32 * 1e-4;
            let (s, c) = super::sin_cos(a);
            let (s0, c0) = (a as f64).sin_cos();
            worst = worst
                .max((s as f64 - s0).abs() as f32)
                .max((c as f64 - c0).abs() as f32);
        }
        assert!(worst < 5e-6, "{worst}");
    }
}
