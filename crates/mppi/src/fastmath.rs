//! A branch-free polynomial `sin_cos` for the rollout's hot loop (std's is ~4× slower and does not
//! vectorise). Max abs error ≈ 4e-6 for |a| ≤ 20 rad (f32 argument reduction included).

use std::f32::consts::{FRAC_PI_2, PI};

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
