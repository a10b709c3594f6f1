//! Keep to the starboard side of the fairway (CEVNI / BPR art. 6.04 — vessels meeting pass port
//! to port — and the Dutch practice of small craft keeping to the starboard side; `[cost.inland]`):
//! the routes' lanes ([`gracht_world::RoutePlanner`]) as a planner cost, so that a vessel pushed
//! to port returns. Per step and planned vessel, with `o` its offset to starboard of the canal's
//! centre line for its heading, `t` the lane's offset (`keep_starboard_offset_m`, beam + 2 m by
//! default) and `t'` that offset or, where the canal is narrower, as far to starboard as there
//! is room (its half-width less half the beam and 1 m), and `a` = |sin| of the angle between its
//! heading and the direction across the canal (1 sailing along it, 0 crossing it — at a junction
//! there is no side of the canal being crossed to keep): `keep_starboard · a · clamp((t' − o)/t,
//! 0, 2)` — 0 in its lane, 1 on the centre line of a wide canal, 2 from `t` to port on. Nothing in open
//! water (15 m or more from every quay) or on land. At any speed: a vessel that could escape the
//! cost by creeping below `rule_min_speed_mps` did (in a canal too narrow for the lane).
//!
//! Waived for a vessel while it overtakes ([`crate::overtake`], `AgentInfo::passing`).
//!
//! It is scored every [`EVERY`]-th step with [`EVERY`] times the weight (a vessel's side of the
//! canal changes slowly, and a lookup per sample and step added half to the planner's time).

/// Every how many horizon steps the term is scored.
pub const EVERY: usize = 5;

super::cost_term! {
    KeepStarboardCost, "keep_starboard", |ctx: &super::StepContext<'_>, cost: &mut [f32]| {
        let Some(field) = ctx.inland else {
            return;
        };
        if ctx.t % EVERY != EVERY - 1 {
            return;
        }
        let w = EVERY as f32 * ctx.config.inland.keep_starboard as f32;
        let target = field.offset_m.max(1e-3);
        let n = cost.len();
        for a in 0..ctx.system.n_free {
            // Overtaking to port (art. 6.10): no side to keep meanwhile.
            if ctx.system.agents.get(a).is_none_or(|info| info.passing) {
                continue;
            }
            let r = ctx.agent(a);
            let (x, y) = (&ctx.state.x[r.clone()][..n], &ctx.state.y[r.clone()][..n]);
            let (c, s) = (&ctx.state.cos[r.clone()][..n], &ctx.state.sin[r][..n]);
            for l in 0..n {
                // No lane: an offset far to starboard, which costs nothing. Where the canal is too
                // narrow for the full offset, the lane is as far to starboard as there is room.
                // Weighted by how much it sails along the canal: crossing it (at a junction, to a
                // berth) there is no side to keep.
                let (o, room, along) = field.starboard_offset(x[l], y[l], c[l], s[l]);
                let lane = target.min(room.max(0.0));
                cost[l] += w * along * ((lane - o) / target).clamp(0.0, 2.0);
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
    fn hand_computed() {
        // A canal along x, 20 m wide (y in [0, 20]); lane offset 4 m.
        let mut f = Fixture::new(&[moving(10.0, 6.0, 0.0, 1.0)], &[[40.0, 6.0]]);
        f.config.inland = crate::config::InlandConfig::on();
        f.config.inland.keep_starboard = 1.0;
        f.inland = Some(crate::inland::InlandField::straight_canal(20.0, 4.0));
        // Heading east at y = 6: 4 m to starboard of the centre line (y = 10): in its lane.
        assert!((f.eval(&KeepStarboardCost, 4) / EVERY as f32).abs() < 0.2);
        // At y = 10 (the centre): 1; at y = 12 (2 m to port): clamp((4 + 2)/4) = 1.5.
        f.state.y[0] = 10.25;
        assert!((f.eval(&KeepStarboardCost, 4) / EVERY as f32 - 1.0).abs() < 0.15);
        f.state.y[0] = 12.25;
        assert!((f.eval(&KeepStarboardCost, 4) / EVERY as f32 - 1.5).abs() < 0.15);
        // Crossing the canal (heading north): no side to keep.
        f.state.cos[0] = 0.0;
        f.state.sin[0] = 1.0;
        assert!(f.eval(&KeepStarboardCost, 4).abs() < 1e-6);
        // Heading west at y = 12.25, that is its starboard side: 2.25 m of the 4 → 0.44.
        f.state.cos[0] = PI.cos() as f32;
        f.state.sin[0] = PI.sin() as f32;
        assert!((f.eval(&KeepStarboardCost, 4) / EVERY as f32 - (4.0 - 2.25) / 4.0).abs() < 0.15);
        // At rest the same: creeping is no way out of the rule.
        f.state.vx[0] = 0.0;
        assert!((f.eval(&KeepStarboardCost, 4) / EVERY as f32 - (4.0 - 2.25) / 4.0).abs() < 0.15);
    }
}
