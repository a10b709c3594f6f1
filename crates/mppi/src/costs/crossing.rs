//! Crossing rule, give-way side: in a crossing decided at the start of the horizon
//! (see [`crate::rules::find_crossings`]), the give-way vessel i must not pass ahead of the
//! stand-on vessel j — it crosses j's track behind j. At horizon time τ, j's constant-velocity
//! position is `c = p_j(0) + v_j(0)·τ`; with `a = ĥ_j(0)·(p_i(τ) − c)` (how far ahead of c along
//! j's initial heading) and `b = ĥ_j(0) × (p_i(τ) − c)` (how far beside j's track), i pays
//! `crossing · (1 − a/crossing_ahead_m)` while it is on j's lane ahead of j:
//! `0 < a < crossing_ahead_m` and `|b| < crossing_lane_m`. Position and prediction are taken at
//! the same τ as the scored state.
//!
//! A lane rather than the earlier half-disc of radius 15 m ahead of c: the violation metric counts
//! a give-way vessel that crosses j's track before j does, at any distance ahead, and nothing for
//! one that waits beside the track. The half-disc charged waiting 10 m beside j's bow as much as
//! crossing it, and nothing for crossing 15 m or more ahead; at speed, crossing ahead was then
//! the cheaper way.

super::cost_term! {
    CrossingCost, "crossing", simd |ctx, cost| {
        let w = ctx.config.crossing as f32;
        let ahead_m = ctx.config.crossing_ahead_m as f32;
        let inv_ahead = 1.0 / ahead_m;
        let lane = ctx.config.crossing_lane_m as f32;
        let tau = ctx.time_s;
        for c in &ctx.system.crossings {
            let j = &ctx.system.agents[c.stand_on];
            let cx = j.start[0] + j.start_velocity[0] * tau;
            let cy = j.start[1] + j.start_velocity[1] * tau;
            let [hx, hy] = j.start_heading;
            let r = ctx.agent(c.give_way);
            let (x, y) = (&ctx.state.x[r.clone()], &ctx.state.y[r]);
            // Same length as `cost`, so the loop has no bounds checks and vectorises.
            let (x, y) = (&x[..cost.len()], &y[..cost.len()]);
            for l in 0..cost.len() {
                let (ex, ey) = (x[l] - cx, y[l] - cy);
                let a = hx * ex + hy * ey;
                let b = hx * ey - hy * ex;
                let on_lane = (a > 0.0) & (a < ahead_m) & (b.abs() < lane);
                cost[l] += if on_lane {
                    w * (1.0 - a * inv_ahead)
                } else {
                    0.0
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::test_support::{Fixture, moving};
    use crate::system::Crossing;
    use std::f64::consts::PI;

    #[test]
    fn ahead_of_stand_on_costs_behind_does_not() {
        // Stand-on 1 heads west from (10, 0) at 1 m/s; give-way 0 heads north from (0, −10).
        let mut f = Fixture::new(
            &[
                moving(0.0, -10.0, PI / 2.0, 1.0),
                moving(10.0, 0.0, PI, 1.0),
            ],
            &[[0.0, 20.0], [-20.0, 0.0]],
        );
        f.system.crossings = vec![Crossing {
            give_way: 0,
            stand_on: 1,
        }];
        // At t index 49 (τ = 5 s) j's CV position is (5, 0). Put i at (2, 0): 3 m ahead of it.
        f.state.x[0] = 2.0;
        f.state.y[0] = 0.0;
        assert!((f.eval(&CrossingCost, 49) - 20.0 * (1.0 - 3.0 / 30.0)).abs() < 1e-4);
        // Crossing 20 m ahead still costs; 1 m beside the lane does not.
        f.state.x[0] = -15.0;
        assert!((f.eval(&CrossingCost, 49) - 20.0 * (1.0 - 20.0 / 30.0)).abs() < 1e-4);
        f.state.x[0] = 2.0;
        f.state.y[0] = -6.0;
        assert_eq!(f.eval(&CrossingCost, 49), 0.0);
        // Behind it, at (8, 0): no cost.
        f.state.x[0] = 8.0;
        f.state.y[0] = 0.0;
        assert_eq!(f.eval(&CrossingCost, 49), 0.0);
    }
}
