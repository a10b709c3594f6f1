//! Static obstacles: the hull footprint against the map's distance field. A footprint circle in an
//! obstacle costs `static_collision` per step; within `static_margin_m` of one,
//! `static_graded · (1 − gap/margin)²`. The centre is looked up first; the three circles only
//! when the whole footprint might be within the margin.

use super::{CostTerm, StepContext};

#[derive(Debug, Clone, Copy, Default)]
pub struct StaticObstacleCost;

impl CostTerm for StaticObstacleCost {
    fn name(&self) -> &'static str {
        "static_obstacle"
    }
    fn add(&self, ctx: &StepContext<'_>, cost: &mut [f32]) {
        let fp = ctx.system.footprint;
        let margin = ctx.config.static_margin_m as f32;
        let hit = ctx.config.static_collision as f32;
        let graded = ctx.config.static_graded as f32;
        let near = fp.reach() + margin;
        for a in 0..ctx.system.n_agents() {
            let r = ctx.agent(a);
            let (x, y, c, s) = (
                &ctx.state.x[r.clone()],
                &ctx.state.y[r.clone()],
                &ctx.state.cos[r.clone()],
                &ctx.state.sin[r],
            );
            for l in 0..cost.len() {
                if ctx.field.at(x[l], y[l]) >= near {
                    continue;
                }
                let (ox, oy) = (fp.offset * c[l], fp.offset * s[l]);
                let gap = ctx
                    .field
                    .at(x[l] + ox, y[l] + oy)
                    .min(ctx.field.at(x[l], y[l]))
                    .min(ctx.field.at(x[l] - ox, y[l] - oy))
                    - fp.radius;
                if gap < 0.0 {
                    cost[l] += hit;
                } else if gap < margin {
                    let z = 1.0 - gap / margin;
                    cost[l] += graded * z * z;
                }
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
        let mut f = Fixture::new(&[moving(0.0, 0.0, 0.0, 1.0)], &[[9.0, 9.0]]);
        assert_eq!(f.eval(&StaticObstacleCost, 0), 0.0);
        // A quay along x = 3 (field = 3 − x at cell centres, 1 m cells): the bow circle sits at
        // x = 4/3 with radius 1.2019 → gap = (3 − 1.5) − 1.2019 = 0.298 (its cell centre is 1.5).
        for j in 0..200 {
            for i in 0..200 {
                let xc = -100.0 + i as f32 + 0.5;
                f.field.values[j * 200 + i] = 3.0 - xc;
            }
        }
        let fp = f.system.footprint;
        let gap = (3.0 - 1.5) - fp.radius;
        let z = 1.0 - gap / 1.5;
        assert!((f.eval(&StaticObstacleCost, 0) - 20.0 * z * z).abs() < 1e-4);
        // Moved 1 m east the bow circle overlaps: the collision constant.
        f.state.x[0] = 1.0;
        assert_eq!(f.eval(&StaticObstacleCost, 0), 1000.0);
    }
}
