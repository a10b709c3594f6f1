//! Static obstacles: the hull footprint against the map's distance field. A footprint circle in an
//! obstacle costs `static_collision` per step; within `static_margin_m` of one,
//! `static_graded · (1 − gap/margin)²`.

use crate::fastmath::{at_least, at_most};

super::cost_term! {
    StaticObstacleCost, "static_obstacle", simd |ctx, cost| {
        let margin = ctx.config.static_margin_m as f32;
        let hit = ctx.config.static_collision as f32;
        let graded = ctx.config.static_graded as f32;
        let inv_margin = 1.0 / margin;
        let field = ctx.field;
        // In chunks, passes over lanes: cell indices (vector arithmetic), loads (scalar, in cache),
        // cost (vector arithmetic, branch-free). Per-lane branches here mispredict on every other
        // sample near a quay; a per-chunk early exit does not.
        // Groups of `LANE_GROUP` lanes: the early exit is a decision per group.
        const CHUNK: usize = super::LANE_GROUP;
        let mut idx = [0u32; 3 * CHUNK];
        let mut val = [0f32; 3 * CHUNK];
        // `PlannerField::index` clamps into the grid, so `min(last)` never changes an index; it
        // lets the compiler drop the bounds check (and its branch) of every load.
        let values = &field.values[..];
        let Some(last) = values.len().checked_sub(1) else {
            return;
        };
        let load = |k: u32| values[(k as usize).min(last)];
        for a in 0..ctx.system.n_free {
            // Each vessel with its own hull.
            let Some(fp) = ctx.system.agents.get(a).map(|info| info.footprint) else {
                continue;
            };
            // A centre this clear puts the whole footprint beyond the margin.
            let far = fp.reach() + margin;
            let r = ctx.agent(a);
            let (x, y, c, s) = (
                &ctx.state.x[r.clone()],
                &ctx.state.y[r.clone()],
                &ctx.state.cos[r.clone()],
                &ctx.state.sin[r],
            );
            for base in (0..cost.len()).step_by(CHUNK) {
                let m = CHUNK.min(cost.len() - base);
                let (x, y, c, s) = (
                    &x[base..base + m],
                    &y[base..base + m],
                    &c[base..base + m],
                    &s[base..base + m],
                );
                let cost = &mut cost[base..base + m];
                // Centres first; a chunk whose centres are all clear of `far` is done.
                for l in 0..m {
                    idx[l] = field.index(x[l], y[l]);
                }
                for l in 0..m {
                    val[l] = load(idx[l]);
                }
                if val[..m].iter().fold(true, |all, &v| all & (v >= far)) {
                    continue;
                }
                for l in 0..m {
                    let (ox, oy) = (fp.offset * c[l], fp.offset * s[l]);
                    idx[CHUNK + l] = field.index(x[l] + ox, y[l] + oy);
                    idx[2 * CHUNK + l] = field.index(x[l] - ox, y[l] - oy);
                }
                for l in 0..m {
                    val[CHUNK + l] = load(idx[CHUNK + l]);
                    val[2 * CHUNK + l] = load(idx[2 * CHUNK + l]);
                }
                for l in 0..m {
                    let gap =
                        at_most(at_most(val[l], val[CHUNK + l]), val[2 * CHUNK + l]) - fp.radius;
                    let z = at_least(1.0 - gap * inv_margin, 0.0);
                    cost[l] += if gap < 0.0 { hit } else { graded * z * z };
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
        let quay: Vec<f32> = (0..200 * 200)
            .map(|k| 3.0 - (-100.0 + (k % 200) as f32 + 0.5))
            .collect();
        f.field = crate::system::PlannerField::from_values([-100.0, -100.0], 1.0, 200, 200, &quay);
        let fp = f.system.agents[0].footprint;
        let gap = (3.0 - 1.5) - fp.radius;
        let z = 1.0 - gap / 1.5;
        assert!((f.eval(&StaticObstacleCost, 0) - 20.0 * z * z).abs() < 1e-4);
        // Moved 1 m east the bow circle overlaps: the collision constant.
        f.state.x[0] = 1.0;
        assert_eq!(f.eval(&StaticObstacleCost, 0), 1000.0);
    }

    /// Field cells with an unknown (NaN) clearance under the hull's centre read as an obstacle,
    /// not as a gap that costs nothing.
    #[test]
    fn unknown_clearance_is_an_obstacle() {
        let mut f = Fixture::new(&[moving(0.0, 0.0, 0.0, 1.0)], &[[9.0, 9.0]]);
        let mut open = vec![50.0f32; 200 * 200];
        // The four 1 m cells around the centre (0, 0), on the grid from −100.
        for (i, j) in [(99, 99), (99, 100), (100, 99), (100, 100)] {
            open[j * 200 + i] = f32::NAN;
        }
        f.field = crate::system::PlannerField::from_values([-100.0, -100.0], 1.0, 200, 200, &open);
        assert_eq!(f.eval(&StaticObstacleCost, 0), 1000.0);
    }
}
