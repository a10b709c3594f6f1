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

super::cost_term! {
    /// The hull along its course over the ground: `w · (|v| − surge)/max(|v|, v0)` — 0 sailing
    /// bow first (or stopped), 1 sideways, 2 stern first above v0, ramping in with the speed
    /// below it, so that a vessel crawling sideways through a bridge arch pays for it where the
    /// squared sway and reversing terms, at 0.3 m/s, hardly do.
    CourseCost, "course", simd |ctx, cost| {
        let w = ctx.config.course as f32;
        let v0 = (ctx.config.course_speed_mps as f32).max(1e-3);
        let n = cost.len();
        for a in 0..ctx.system.n_free {
            let r = ctx.agent(a);
            let (u, v) = (&ctx.state.surge[r.clone()][..n], &ctx.state.sway[r][..n]);
            for l in 0..n {
                let speed = (u[l] * u[l] + v[l] * v[l]).sqrt();
                cost[l] += w * (speed - u[l]) / at_least(speed, v0);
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

    #[test]
    fn the_course_term_by_hand() {
        let mut f = Fixture::new(&[moving(0.0, 0.0, 0.0, 1.0)], &[[10.0, 0.0]]);
        f.config.course = 2.0;
        let at = |f: &mut Fixture, surge: f32, sway: f32| {
            f.state.surge[0] = surge;
            f.state.sway[0] = sway;
            f.eval(&CourseCost, 0)
        };
        // Bow first: 0; sideways at 1 m/s: 2 · 1; stern first: 2 · 2; stopped: 0.
        assert!(at(&mut f, 1.0, 0.0).abs() < 1e-6);
        assert!((at(&mut f, 0.0, 1.0) - 2.0).abs() < 1e-6);
        assert!((at(&mut f, -1.0, 0.0) - 4.0).abs() < 1e-6);
        assert_eq!(at(&mut f, 0.0, 0.0), 0.0);
        // 130° off the course at 0.15 m/s, half of v0: 2 · (0.15 − 0.15 cos 130°)/0.3.
        let (c, s) = (130f32.to_radians().cos(), 130f32.to_radians().sin());
        let want = 2.0 * (0.15 - 0.15 * c) / 0.3;
        assert!((at(&mut f, 0.15 * c, 0.15 * s) - want).abs() < 1e-5);
    }
}
