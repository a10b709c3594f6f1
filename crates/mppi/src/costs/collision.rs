//! Vessel–vessel collision, for every unordered pair: `collision` per step when the two footprints
//! are closer than `collision_margin_m` (hull shape, not centre distance), plus a graded
//! `proximity · (1 − gap/proximity_m)²` when closer than `proximity_m`, which keeps a safe berth.

use crate::fastmath::{at_least, exact_reciprocal};

super::cost_term! {
    CollisionCost, "collision", simd |ctx, cost| {
        let margin = ctx.config.collision_margin_m as f32;
        let hit = ctx.config.collision as f32;
        let w = ctx.config.proximity as f32;
        let reach = ctx.config.proximity_m as f32;
        for p in 0..ctx.system.pairs.len() {
            if ctx.system.pair_until.get(p).is_some_and(|&u| ctx.t >= u) {
                continue;
            }
            let gap = &ctx.pairs.gap[ctx.pair(p)];
            // Same length as `cost`, so the loop has no bounds checks and vectorises.
            let gap = &gap[..cost.len()];
            // No lane of the block within reach: the pair adds nothing (a NaN gap adds nothing
            // either). A branch-free OR over the lanes, which vectorises.
            if !gap
                .iter()
                .fold(false, |any, &g| any | (g < margin) | (g < reach))
            {
                continue;
            }
            // `g / reach` as a multiplication where that is exact (the default 4 m).
            match exact_reciprocal(reach) {
                Some(inv) => add_pair(gap, cost, margin, hit, w, reach, |g| g * inv),
                None => add_pair(gap, cost, margin, hit, w, reach, |g| g / reach),
            }
        }
    }
}

#[inline(always)]
fn add_pair(
    gap: &[f32],
    cost: &mut [f32],
    margin: f32,
    hit: f32,
    w: f32,
    reach: f32,
    per_reach: impl Fn(f32) -> f32,
) {
    let gap = &gap[..cost.len()];
    // Selects, not branches: `if … { cost[l] += … }` compiles to masked loads and stores of
    // `cost`, the second waiting on the first (slow on AMD). Where a condition is false the
    // select adds +0, which leaves a cost as it is: c + 0 is c for every c but −0, and a cost is
    // never −0 (it starts at +0, and a sum is −0 only where both terms are), so the sums are the
    // same bits (a NaN stays NaN).
    for l in 0..cost.len() {
        let g = gap[l];
        let z = 1.0 - per_reach(at_least(g, 0.0));
        let c = cost[l] + if g < margin { hit } else { 0.0 };
        cost[l] = c + if g < reach { w * z * z } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::test_support::{Fixture, moving};

    #[test]
    fn hand_computed() {
        // Side by side, both heading east, centres 5 m apart across: footprint gap 5 − 2·1.2019.
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(0.0, 5.0, 0.0, 1.0)],
            &[[9.0, 0.0], [9.0, 5.0]],
        );
        let gap = 5.0 - 2.0 * f.system.agents[0].footprint.radius;
        assert!((f.pairs.gap[0] - gap).abs() < 1e-5);
        let z = 1.0 - gap / 4.0;
        assert!((f.eval(&CollisionCost, 0) - 10.0 * z * z).abs() < 1e-4);
        // Bow to bow, 4.5 m between centres on one axis: gap 4.5 − 2·(4/3) − 2·1.2019 < 0.5.
        let f = Fixture::new(
            &[
                moving(0.0, 0.0, 0.0, 1.0),
                moving(4.5, 0.0, std::f64::consts::PI, 1.0),
            ],
            &[[9.0, 0.0], [0.0, 0.0]],
        );
        assert!(f.pairs.gap[0] < 0.5);
        assert!(f.eval(&CollisionCost, 0) > 1000.0);
        // Far apart: nothing.
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(40.0, 0.0, 0.0, 1.0)],
            &[[9.0, 0.0], [50.0, 0.0]],
        );
        assert_eq!(f.eval(&CollisionCost, 0), 0.0);
    }

    #[test]
    fn a_pair_counts_only_before_its_step() {
        // Bow to bow as above; the pair counted before step 40 (a stand-on vessel and a fixed
        // give-way vessel, `stand_on_react_s` = 4 at 0.1 s).
        let mut f = Fixture::new(
            &[
                moving(0.0, 0.0, 0.0, 1.0),
                moving(4.5, 0.0, std::f64::consts::PI, 1.0),
            ],
            &[[9.0, 0.0], [0.0, 0.0]],
        );
        let whole = f.eval(&CollisionCost, 39);
        assert!(whole > 1000.0);
        f.system.pair_until = vec![40];
        assert_eq!(f.eval(&CollisionCost, 39), whole);
        assert_eq!(f.eval(&CollisionCost, 40), 0.0);
        f.system.pair_until = vec![usize::MAX];
        assert_eq!(f.eval(&CollisionCost, 99), whole);
    }

    /// Each vessel is planned with its own hull: a 12 m × 3.5 m cruiser 10.5 m ahead on the
    /// Roboat's axis is 10.5 − (4/3 + 1.2019) − (4 + 2.6575) = 1.31 m away (its circles 4 m
    /// apart, radius √(2² + 1.75²)); planned with the Roboat's hull it would look
    /// 10.5 − 2·(4/3 + 1.2019) = 5.43 m away, beyond the proximity cost. Side by side, 6 m apart
    /// across: 6 − 1.2019 − 2.6575.
    #[test]
    fn a_large_vessel_is_planned_with_its_own_hull() {
        let mut f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(10.5, 0.0, 0.0, 1.0)],
            &[[9.0, 0.0], [50.0, 0.0]],
        );
        let small = f.system.agents[0].footprint;
        assert!((f.pairs.gap[0] - (10.5 - 2.0 * small.reach())).abs() < 1e-5);
        let as_small = f.eval(&CollisionCost, 0);
        let cruiser = crate::system::Footprint::of_hull(12.0, 3.5);
        assert!((cruiser.offset - 4.0).abs() < 1e-6);
        assert!((cruiser.radius - 2.0f32.hypot(1.75)).abs() < 1e-6);
        f.system.agents[1].footprint = cruiser;
        crate::costs::compute_pairs(&f.system, &f.state, &mut f.pairs);
        let gap = 10.5 - small.reach() - cruiser.reach();
        assert!((gap - 1.307).abs() < 1e-3, "{gap}");
        assert!(
            (f.pairs.gap[0] - gap).abs() < 1e-5,
            "{} {gap}",
            f.pairs.gap[0]
        );
        let z = 1.0 - gap / 4.0;
        assert!((f.eval(&CollisionCost, 0) - 10.0 * z * z).abs() < 1e-4);
        assert_eq!(as_small, 0.0);
        // Side by side (the exact three-circle gap, not the bounding circles').
        f.state.x[1] = 0.0;
        f.state.y[1] = 6.0;
        crate::costs::compute_pairs(&f.system, &f.state, &mut f.pairs);
        let gap = 6.0 - small.radius - cruiser.radius;
        assert!(
            (f.pairs.gap[0] - gap).abs() < 1e-5,
            "{} {gap}",
            f.pairs.gap[0]
        );
    }

    /// The select form adds what the branches `if g < margin { c += hit }` and
    /// `if g < reach { c += w·z² }` added, bit for bit, for every cost a lane can hold before
    /// the term (+0, tiny negative ones from the polynomial sin/cos of the heading and stand-on
    /// terms, positive, infinite, NaN; never −0) and gaps on both sides of both bounds.
    #[test]
    fn selects_add_what_the_branches_added() {
        let (margin, hit, w, reach) = (0.5f32, 1000.0f32, 10.0f32, 4.0f32);
        let gaps = [
            f32::NAN,
            f32::NEG_INFINITY,
            -3.0,
            -0.0,
            0.0,
            0.25,
            0.5,
            0.500_001,
            1.7,
            3.999_999,
            4.0,
            4.5,
            f32::INFINITY,
        ];
        let starts = [
            0.0f32,
            -3e-7,
            1e-30,
            0.3,
            17.25,
            1e30,
            f32::INFINITY,
            f32::NAN,
        ];
        for per_reach in [|g: f32| g * 0.25, |g: f32| g / 4.0] {
            let mut cost = Vec::new();
            let mut expected = Vec::new();
            for &c0 in &starts {
                for &g in &gaps {
                    let mut c = c0;
                    if g < margin {
                        c += hit;
                    }
                    if g < reach {
                        let z = 1.0 - per_reach(at_least(g, 0.0));
                        c += w * z * z;
                    }
                    expected.push(c.to_bits());
                    cost.push(c0);
                }
            }
            let gap: Vec<f32> = starts.iter().flat_map(|_| gaps).collect();
            add_pair(&gap, &mut cost, margin, hit, w, reach, per_reach);
            let got: Vec<u32> = cost.iter().map(|c| c.to_bits()).collect();
            assert_eq!(got, expected);
        }
    }
}
