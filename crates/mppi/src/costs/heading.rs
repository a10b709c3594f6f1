//! Heading towards the goal: `w · (1 − ĥ · (p_g − p)/‖p_g − p‖)`, zero when aligned, 2w when facing
//! away; only farther than `heading_min_distance_m` from the goal (where the direction is defined).

use crate::fastmath::at_least;

super::cost_term! {
    HeadingCost, "heading", simd |ctx, cost| {
        let w = ctx.config.heading as f32;
        let dmin = ctx.config.heading_min_distance_m as f32;
        for a in 0..ctx.system.n_free {
            let r = ctx.agent(a);
            // The vector to the goal and its length: `AgentLanes`, shared with the tracking term.
            let (gx, gy, gd, c, s) = (
                &ctx.agents.goal_dx[r.clone()],
                &ctx.agents.goal_dy[r.clone()],
                &ctx.agents.goal_dist[r.clone()],
                &ctx.state.cos[r.clone()],
                &ctx.state.sin[r],
            );
            // Same length as `cost`, so the loop has no bounds checks and vectorises.
            let n = cost.len();
            let (gx, gy, gd, c, s) = (&gx[..n], &gy[..n], &gd[..n], &c[..n], &s[..n]);
            for l in 0..n {
                let (dx, dy, d) = (gx[l], gy[l], gd[l]);
                let h = w * (1.0 - (c[l] * dx + s[l] * dy) / at_least(d, 1e-6));
                cost[l] += if d > dmin { h } else { 0.0 };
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
        // Goal due north, heading east: 1 − 0 = 1 → 0.3. Facing it: 0. Within 3 m: 0.
        let f = Fixture::new(&[moving(0.0, 0.0, 0.0, 1.0)], &[[0.0, 10.0]]);
        assert!((f.eval(&HeadingCost, 0) - 0.3).abs() < 1e-6);
        let f = Fixture::new(
            &[moving(0.0, 0.0, std::f64::consts::FRAC_PI_2, 1.0)],
            &[[0.0, 10.0]],
        );
        assert!(f.eval(&HeadingCost, 0).abs() < 1e-6);
        let f = Fixture::new(&[moving(0.0, 0.0, 3.0, 1.0)], &[[0.0, 2.0]]);
        assert_eq!(f.eval(&HeadingCost, 0), 0.0);
    }
}
