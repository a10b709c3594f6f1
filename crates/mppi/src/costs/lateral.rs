//! Sideways motion: `w · sway²` (body-frame lateral speed).

use super::{CostTerm, StepContext};

#[derive(Debug, Clone, Copy, Default)]
pub struct LateralCost;

impl CostTerm for LateralCost {
    fn name(&self) -> &'static str {
        "lateral"
    }
    fn add(&self, ctx: &StepContext<'_>, cost: &mut [f32]) {
        add_lanes(ctx, cost);
    }
}

crate::simd::simd_fn! {
    /// The term's cost at one step for every lane (see the module's documentation), compiled
    /// for AVX2 and AVX-512 (`crate::simd`).
    fn add_lanes(ctx: &StepContext<'_>, cost: &mut [f32]) {
        let w = ctx.config.lateral as f32;
        for a in 0..ctx.system.n_free {
            let sw = &ctx.state.sway[ctx.agent(a)];
            // Same length as `cost`, so the loop has no bounds checks and vectorises.
            let sw = &sw[..cost.len()];
            for l in 0..cost.len() {
                cost[l] += w * sw[l] * sw[l];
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
}
