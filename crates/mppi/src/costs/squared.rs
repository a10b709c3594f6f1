//! The three terms that are a weight times a squared quantity of every planned vessel, summed:
//! sideways motion `lateral · sway²` (body-frame lateral speed), turning `yaw_rate · r²`, and
//! sailing backwards `reversing · max(0, −surge)²`. One loop computes them all.

use super::StepContext;
use crate::fastmath::at_least;

super::cost_term! {
    /// `lateral · sway²`: sideways motion.
    LateralCost, "lateral", |ctx, cost| add_squares(ctx, cost, ctx.config.lateral as f32, Squared::Sway)
}

super::cost_term! {
    /// `yaw_rate · r²`: turning.
    YawRateCost, "yaw_rate", |ctx, cost| add_squares(ctx, cost, ctx.config.yaw_rate as f32, Squared::YawRate)
}

super::cost_term! {
    /// `reversing · max(0, −surge)²`: sailing backwards, with each vessel's own weight
    /// ([`crate::system::AgentInfo::reversing`]: `reversing_narrow` astern where it cannot turn).
    ReversingCost, "reversing", |ctx, cost| add_squares(ctx, cost, ctx.config.reversing as f32, Squared::Backwards)
}

/// The quantity a term squares.
#[derive(Clone, Copy, Debug)]
enum Squared {
    Sway,
    YawRate,
    /// The backward part of the surge speed, `max(0, −surge)`.
    Backwards,
}

crate::simd::simd_fn! {
    /// `w ·` the square of `which` of every planned vessel, added for every lane, compiled for
    /// AVX2 and AVX-512 (`crate::simd`).
    fn add_squares(ctx: &StepContext<'_>, cost: &mut [f32], w: f32, which: Squared) {
        for a in 0..ctx.system.n_free {
            let lanes = match which {
                Squared::Sway => &ctx.state.sway,
                Squared::YawRate => &ctx.state.r,
                Squared::Backwards => &ctx.state.surge,
            };
            // Same length as `cost`, so the loops have no bounds checks and vectorise.
            let x = &lanes[ctx.agent(a)][..cost.len()];
            if let Squared::Backwards = which {
                let w = ctx.system.agents.get(a).map_or(w, |i| i.reversing);
                for l in 0..cost.len() {
                    let back = at_least(-x[l], 0.0);
                    cost[l] += w * back * back;
                }
            } else {
                for l in 0..cost.len() {
                    cost[l] += w * x[l] * x[l];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::test_support::{Fixture, moving};
    use gracht_world::VesselState;

    #[test]
    fn lateral_hand_computed() {
        // Heading north, drifting east at 0.3 m/s: sway −0.3 → 2 · 0.09 = 0.18.
        let q = VesselState {
            x: 0.0,
            y: 0.0,
            heading: std::f64::consts::FRAC_PI_2,
            vx: 0.3,
            vy: 1.0,
            yaw_rate: 0.0,
        };
        let f = Fixture::new(&[q], &[[9.0, 9.0]]);
        assert!((f.eval(&LateralCost, 0) - 0.18).abs() < 1e-5);
    }

    #[test]
    fn yaw_rate_hand_computed() {
        let q = VesselState {
            yaw_rate: -0.3,
            ..Default::default()
        };
        let f = Fixture::new(
            &[
                q,
                VesselState {
                    x: 30.0,
                    yaw_rate: 0.1,
                    ..Default::default()
                },
            ],
            &[[9.0, 9.0], [0.0, 0.0]],
        );
        // 2 · (0.09 + 0.01) = 0.2
        assert!((f.eval(&YawRateCost, 0) - 0.2).abs() < 1e-6);
    }

    #[test]
    fn reversing_hand_computed() {
        // Heading east, moving west at 0.5 m/s: 10 · 0.25 = 2.5. Forward: 0.
        let f = Fixture::new(&[moving(0.0, 0.0, 0.0, -0.5)], &[[9.0, 9.0]]);
        assert!((f.eval(&ReversingCost, 0) - 2.5).abs() < 1e-5);
        let f = Fixture::new(&[moving(0.0, 0.0, 0.0, 0.5)], &[[9.0, 9.0]]);
        assert_eq!(f.eval(&ReversingCost, 0), 0.0);
    }

    #[test]
    fn each_vessel_reverses_at_its_own_weight() {
        // Both moving west at 0.5 m/s heading east; vessel 1 astern where it cannot turn, with
        // `reversing_narrow` = 2: 10 · 0.25 + 2 · 0.25 = 3.
        let mut f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, -0.5), moving(30.0, 0.0, 0.0, -0.5)],
            &[[9.0, 9.0], [40.0, 9.0]],
        );
        f.system.agents[1].reversing = 2.0;
        assert!((f.eval(&ReversingCost, 0) - 3.0).abs() < 1e-5);
    }
}
