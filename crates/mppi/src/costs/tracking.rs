//! Tracking (paper eq. 5): `k_tracking · ‖p_g − p_t‖ / ‖p_g − p_t0‖` for every planned vessel,
//! the denominator floored at 1 m — and at the local-goal radius r_pg for a goal that is an
//! *estimate* (extracted from a forecast, [`crate::system::PlanAgent::goal_estimated`]).
//!
//! The second floor departs from the paper's literal eq. 5 on purpose. A constant-velocity
//! forecast of a vessel at rest puts its goal at its own position; with the paper's denominator
//! every metre that neighbour moves in a sample then costs r_pg times more than a metre of the
//! ego's progress earns, the unperturbed prior wins every sample and all vessels stay at their
//! starts: IA-MPPI-CVM deadlocked in 6 of 6 high-interaction PG experiments (K = 1000); with the
//! floor it succeeded in 5 of 6. An estimated goal on a moving vessel's forecast lies about r_pg
//! away, so there the floor changes little; own and communicated goals keep eq. 5 as written.

super::cost_term! {
    TrackingCost, "tracking", simd |ctx, cost| {
        let k = ctx.config.tracking as f32;
        for (a, info) in ctx.system.agents[..ctx.system.n_free].iter().enumerate() {
            let r = ctx.agent(a);
            let w = k / info.goal_distance0;
            let d = &ctx.agents.goal_dist[r];
            let d = &d[..cost.len()];
            for l in 0..cost.len() {
                cost[l] += w * d[l];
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
        // Started at (0, 0), 10 m from its goal (10, 0); then moved to (4, 3).
        let mut f = Fixture::new(&[moving(0.0, 0.0, 0.0, 1.0)], &[[10.0, 0.0]]);
        f.config.tracking = 1.0;
        assert!((f.eval(&TrackingCost, 0) - 1.0).abs() < 1e-6);
        f.state.x[0] = 4.0;
        f.state.y[0] = 3.0;
        // ‖(10,0) − (4,3)‖ = √45 = 6.708; / 10.
        assert!((f.eval(&TrackingCost, 0) - 0.670_82).abs() < 1e-5);
        f.config.tracking = 2.0;
        assert!((f.eval(&TrackingCost, 0) - 1.341_64).abs() < 1e-5);
    }
}
