//! Speed above the cruise speed: `w · max(0, |v| − v_ref − margin)²`. One-sided: a limit, not a
//! target (the reference's two-sided version also punishes slowing down for others).

use crate::fastmath::at_least;

super::cost_term! {
    SpeedCost, "speed", simd |ctx, cost| {
        let w = ctx.config.speed as f32;
        let limit = ctx.system.v_ref + ctx.config.speed_margin_mps as f32;
        for a in 0..ctx.system.n_free {
            let r = ctx.agent(a);
            // The squared speed `vx² + vy²`, shared with the head-on term (`AgentLanes`).
            let v2 = &ctx.agents.speed2[r];
            // Same length as `cost`, so the loop has no bounds checks and vectorises.
            let v2 = &v2[..cost.len()];
            for l in 0..cost.len() {
                let over = at_least(v2[l].sqrt() - limit, 0.0);
                cost[l] += w * over * over;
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
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.7, 1.5), moving(20.0, 0.0, 2.0, 2.1)],
            &[[9.0, 9.0], [0.0, 30.0]],
        );
        // Vessel 0 at v_ref: free. Vessel 1: 2.1 − 1.6 = 0.5 over → 20 · 0.25 = 5.
        assert!((f.eval(&SpeedCost, 0) - 5.0).abs() < 1e-4);
    }
}
