//! Turning: `w · r²`.

use super::{CostTerm, StepContext};

#[derive(Debug, Clone, Copy, Default)]
pub struct YawRateCost;

impl CostTerm for YawRateCost {
    fn name(&self) -> &'static str {
        "yaw_rate"
    }
    fn add(&self, ctx: &StepContext<'_>, cost: &mut [f32]) {
        add_lanes(ctx, cost);
    }
}

crate::simd::simd_fn! {
    /// The term's cost at one step for every lane (see the module's documentation), compiled
    /// for AVX2 and AVX-512 (`crate::simd`).
    fn add_lanes(ctx: &StepContext<'_>, cost: &mut [f32]) {
        let w = ctx.config.yaw_rate as f32;
        for a in 0..ctx.system.n_free {
            let r = &ctx.state.r[ctx.agent(a)];
            // Same length as `cost`, so the loop has no bounds checks and vectorises.
            let r = &r[..cost.len()];
            for l in 0..cost.len() {
                cost[l] += w * r[l] * r[l];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::test_support::Fixture;
    use gracht_world::VesselState;

    #[test]
    fn hand_computed() {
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
}
