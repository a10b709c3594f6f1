//! Head-on rule: oncoming vessels pass port to port. For every ordered pair (i, j) that is
//! oncoming — in a head-on encounter at t0 ([`crate::rules::find_head_on`], with
//! `head_on_from_t0`), or, in the sampled
//! state, both moving faster than `rule_min_speed_mps` with headings at least `head_on_angle_deg`
//! apart — with j ahead of i (`ĥ_i · (p_j − p_i) > 0`) and within `head_on_radius_m`, vessel i pays
//! `head_on · (1 − d/radius)` when j is on its starboard side (`ĥ_i × (p_j − p_i) < 0`).
//! An encounter open at t0 holds whatever a sample does with headings and speeds, as the
//! violation metric judges it when j comes abeam however the vessels turned or slowed meanwhile.
//! Vector algebra only: no angles, nothing to wrap.

super::cost_term! {
    HeadOnCost, "head_on", simd |ctx, cost| {
        let w = ctx.config.head_on as f32;
        let radius = ctx.config.head_on_radius_m as f32;
        let inv_radius = 1.0 / radius;
        let cos_max = (ctx.config.head_on_angle_deg as f32).to_radians().cos();
        let vmin2 = (ctx.config.rule_min_speed_mps as f32).powi(2);
        let st = ctx.state;
        for (p, &(i, j)) in ctx.system.pairs.iter().enumerate() {
            let (ri, rj, rp) = (ctx.agent(i), ctx.agent(j), ctx.pair(p));
            let (ci, si, cj, sj) = (
                &st.cos[ri.clone()],
                &st.sin[ri.clone()],
                &st.cos[rj.clone()],
                &st.sin[rj.clone()],
            );
            // Squared speeds (`AgentLanes`, shared with the speed term).
            let (v2i, v2j) = (&ctx.agents.speed2[ri], &ctx.agents.speed2[rj]);
            let (dx, dy, d) = (
                &ctx.pairs.dx[rp.clone()],
                &ctx.pairs.dy[rp.clone()],
                &ctx.pairs.dist[rp],
            );
            let n = cost.len();
            let at_t0 = ctx.system.head_on.get(p).copied().unwrap_or(false);
            let (ci, si, cj, sj) = (&ci[..n], &si[..n], &cj[..n], &sj[..n]);
            let (v2i, v2j) = (&v2i[..n], &v2j[..n]);
            let (dx, dy, d) = (&dx[..n], &dy[..n], &d[..n]);
            // No lane of the block within range: the pair adds nothing (the loop below would add
            // 0 · w · (1 − d/r) = ±0 to every lane, which leaves the costs as they are; a NaN or
            // infinite distance would add NaN, so it is not skipped). A branch-free OR over the
            // lanes: it vectorises, where an early-exit `all` costs more than it saves for pairs
            // in range.
            if !d
                .iter()
                .fold(false, |any, &x| any | (x < radius) | x.is_nan() | (x == f32::INFINITY))
            {
                continue;
            }
            // Conditions as 0/1 factors in f32 lanes, combined by products (exact for 0 and 1):
            // bool masks would be packed to bytes and back on every combination.
            let one = |c: bool| if c { 1.0f32 } else { 0.0 };
            for l in 0..n {
                // Computed in every lane, then chosen: reads under the condition would compile
                // to masked loads.
                let sampled = one(ci[l] * cj[l] + si[l] * sj[l] <= cos_max)
                    * one(v2i[l] >= vmin2)
                    * one(v2j[l] >= vmin2);
                let rule = if at_t0 { 1.0 } else { sampled };
                let oncoming = one(d[l] < radius) * rule;
                // i's view of j: relative position (dx, dy); j's view of i: (−dx, −dy).
                let i_sees = one(ci[l] * dx[l] + si[l] * dy[l] > 0.0)
                    * one(ci[l] * dy[l] - si[l] * dx[l] < 0.0);
                let j_sees = one(cj[l] * dx[l] + sj[l] * dy[l] < 0.0)
                    * one(cj[l] * dy[l] - sj[l] * dx[l] > 0.0);
                // 0, 1 or 2: how many of the two see the other on their starboard side.
                let count = oncoming * i_sees + oncoming * j_sees;
                cost[l] += count * w * (1.0 - d[l] * inv_radius);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::test_support::{Fixture, moving};
    use std::f64::consts::PI;

    #[test]
    fn starboard_to_starboard_costs_port_to_port_does_not() {
        // 0 heads east at the origin; 1 heads west 10 m ahead, 2 m to the SOUTH (0's starboard):
        // a starboard-to-starboard pass. Both see the other on starboard: 2 · 20 · (1 − d/15).
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(10.0, -2.0, PI, 1.0)],
            &[[30.0, 0.0], [-20.0, -2.0]],
        );
        let d = (100.0f32 + 4.0).sqrt();
        assert!((f.eval(&HeadOnCost, 0) - 2.0 * 20.0 * (1.0 - d / 15.0)).abs() < 1e-4);
        // Mirror: 1 is 2 m to the NORTH (port side): port to port, no cost.
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(10.0, 2.0, PI, 1.0)],
            &[[30.0, 0.0], [-20.0, 2.0]],
        );
        assert_eq!(f.eval(&HeadOnCost, 0), 0.0);
        // Crossing at 90°: not head-on.
        let f = Fixture::new(
            &[
                moving(0.0, 0.0, 0.0, 1.0),
                moving(10.0, -2.0, PI / 2.0, 1.0),
            ],
            &[[30.0, 0.0], [10.0, 20.0]],
        );
        assert_eq!(f.eval(&HeadOnCost, 0), 0.0);
        // Already passed (j behind i): no cost. Heading west-ish works too (no angle wrapping).
        let f = Fixture::new(
            &[
                moving(0.0, 0.0, PI - 0.01, 1.0),
                moving(-10.0, 2.0, -0.01, 1.0),
            ],
            &[[-30.0, 0.0], [20.0, 2.0]],
        );
        assert!(
            f.eval(&HeadOnCost, 0) > 0.0,
            "west-heading i sees j on starboard"
        );
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(-10.0, -2.0, PI, 1.0)],
            &[[30.0, 0.0], [-20.0, -2.0]],
        );
        assert_eq!(f.eval(&HeadOnCost, 0), 0.0);
        // Oncoming at t0, then in the sample 1 has stopped and turned 90°, still on 0's
        // starboard bow: the encounter holds (only 0 sees the other on its starboard side).
        let mut f = Fixture::new(
            &[
                moving(0.0, 0.0, 0.0, 1.0),
                moving(10.0, -2.0, PI / 2.0, 0.0),
            ],
            &[[30.0, 0.0], [-20.0, -2.0]],
        );
        assert_eq!(f.eval(&HeadOnCost, 0), 0.0);
        f.system.head_on = vec![true];
        assert!((f.eval(&HeadOnCost, 0) - 20.0 * (1.0 - d / 15.0)).abs() < 1e-4);
    }

    /// The range skip changes nothing: a distance that overflows f32 (a vessel 1e39 m away) adds
    /// 0 · (1 − ∞) = NaN in the loop, and so the pair is not skipped (the sample's cost then
    /// counts as infinite, as it did before the skip).
    #[test]
    fn the_range_skip_keeps_an_infinite_distance() {
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(1e39, 0.0, PI, 1.0)],
            &[[30.0, 0.0], [-20.0, 0.0]],
        );
        assert_eq!(f.pairs.dist[0], f32::INFINITY);
        assert!(f.eval(&HeadOnCost, 0).is_nan());
    }
}
