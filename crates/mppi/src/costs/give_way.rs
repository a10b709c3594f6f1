//! Give way by class and fairway (CEVNI / BPR art. 6.02 and 6.16; `[cost.inland]`): in an
//! encounter decided at t0 ([`crate::inland::find_yields`]) the give-way vessel i keeps out of
//! the box the stand-on vessel j needs at the same step — j's hull plus `clearance` beside and
//! astern of it, and its lane `ahead_m` ahead of its bow. With `a` how far i's centre is ahead of
//! j's along j's heading and `b` how far beside it, i pays `give_way` while it is in the box
//! beside or astern of j's bow (`a ≤ L_j/2`), ramping down to 0 at the box's front:
//! `give_way · (1 − (a − L_j/2)/ahead_m)`. With `r_i = max(L_i, B_i)/2` the give-way vessel's
//! reach either way (it may be crossing j's line), the box's half-width is `r_i + B_j/2 +
//! clearance` and its back `r_i + L_j/2 + clearance` astern of j's centre.
//!
//! The collision terms keep the two hulls apart (each planned with its own footprint); this box,
//! sized from the stand-on vessel's hull, keeps a small craft out of the room it needs besides.

super::cost_term! {
    GiveWayCost, "give_way", |ctx: &super::StepContext<'_>, cost: &mut [f32]| {
        let w = ctx.config.inland.give_way as f32;
        for y in &ctx.system.yields {
            let (gi, sj) = (&ctx.system.agents[y.give_way], &ctx.system.agents[y.stand_on]);
            // The give-way vessel's reach either way (it may be crossing the other's line).
            let reach = gi.half_length.max(gi.half_beam);
            let back = reach + sj.half_length + y.clearance_m;
            let half_width = reach + sj.half_beam + y.clearance_m;
            let (bow, ahead) = (sj.half_length, y.ahead_m.max(1e-3));
            super::in_frame_of(ctx, y.give_way, y.stand_on, cost.len(), |l, a, b| {
                let inside = (a > -back) & (a < bow + ahead) & (b.abs() < half_width);
                cost[l] += if inside {
                    w * (1.0 - (a - bow).max(0.0) / ahead)
                } else {
                    0.0
                };
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::test_support::{Fixture, moving};
    use crate::system::Yield;
    use std::f64::consts::PI;

    #[test]
    fn hand_computed() {
        // Stand-on 1, 20 m long, heads west from (20, 0); give-way 0 (4 m) at (0, 0).
        let mut f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(20.0, 0.0, PI, 1.0)],
            &[[40.0, 0.0], [-20.0, 0.0]],
        );
        f.config.inland = crate::config::InlandConfig::on();
        f.system.agents[1].half_length = 10.0;
        f.system.yields = vec![Yield {
            give_way: 0,
            stand_on: 1,
            ahead_m: 13.0,
            clearance_m: 3.0,
        }];
        // 0 is 20 m ahead of 1's centre, 10 m ahead of its bow: 30 · (1 − 10/13).
        assert!((f.eval(&GiveWayCost, 0) - 30.0 * (1.0 - 10.0 / 13.0)).abs() < 1e-3);
        // Beside it (2 m ahead of its centre, 4 m off its line: half-width 2 + 1 + 3 = 6): 30.
        f.state.x[0] = 18.0;
        f.state.y[0] = -4.0;
        assert!((f.eval(&GiveWayCost, 0) - 30.0).abs() < 1e-4);
        // 6 m off its line: clear.
        f.state.y[0] = -6.0;
        assert_eq!(f.eval(&GiveWayCost, 0), 0.0);
        // Astern of it by more than 2 + 10 + 3 = 15 m: clear; by 14 m: in the box.
        f.state.y[0] = 0.0;
        f.state.x[0] = 35.5;
        assert_eq!(f.eval(&GiveWayCost, 0), 0.0);
        f.state.x[0] = 34.0;
        assert!((f.eval(&GiveWayCost, 0) - 30.0).abs() < 1e-4);
        // 24 m ahead of its bow: past the box's front.
        f.state.x[0] = -14.5;
        assert_eq!(f.eval(&GiveWayCost, 0), 0.0);
    }
}
