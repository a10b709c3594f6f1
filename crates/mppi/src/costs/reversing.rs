//! Sailing backwards: `w · max(0, −surge)²`.

use super::{CostTerm, StepContext};
use crate::fastmath::at_least;

#[derive(Debug, Clone, Copy, Default)]
pub struct ReversingCost;

impl CostTerm for ReversingCost {
    fn name(&self) -> &'static str {
        "reversing"
    }
    fn add(&self, ctx: &StepContext<'_>, cost: &mut [f32]) {
        add_lanes(ctx, cost);
    }
}

crate::simd::simd_fn! {
    /// The term's cost at one step for every lane (see the module's documentation), compiled
    /// for AVX2 and AVX-512 (`crate::simd`).
    fn add_lanes(ctx: &StepContext<'_>, cost: &mut [f32]) {
        let w = ctx.config.reversing as f32;
        for a in 0..ctx.system.n_free {
            let su = &ctx.state.surge[ctx.agent(a)];
            // Same length as `cost`, so the loop has no bounds checks and vectorises.
            let su = &su[..cost.len()];
            for l in 0..cost.len() {
                let back = at_least(-su[l], 0.0);
                cost[l] += w * back * back;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::test_support::{Fixture, moving};

    #[test]
    fn hand_computed() {
        // Heading east, moving west at 0.5 m/s: 10 · 0.25 = 2.5. Forward: 0.
        let f = Fixture::new(&[moving(0.0, 0.0, 0.0, -0.5)], &[[9.0, 9.0]]);
        assert!((f.eval(&ReversingCost, 0) - 2.5).abs() < 1e-5);
        let f = Fixture::new(&[moving(0.0, 0.0, 0.0, 0.5)], &[[9.0, 9.0]]);
        assert_eq!(f.eval(&ReversingCost, 0), 0.0);
    }
}
