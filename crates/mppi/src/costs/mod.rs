//! Cost terms ("critics"). Each term lives in its own file behind [`CostTerm`] (the three that
//! square one quantity share `squared.rs`; [`cost_term!`] writes a stateless term's impl): at every horizon
//! step it *adds* its cost for every sample of a block into a shared per-sample vector, reading
//! only the read-only [`StepContext`]. One dynamic call per term per block and step, never per
//! sample; inner loops run over contiguous lanes.
//!
//! Agent-centric terms apply to every planned vessel with its own local goal (the sampled ones:
//! the first `n_free`; the fixed vessels of decoupled planning cost the same in every sample);
//! system-wide terms to every pair (collision) or ordered pair (navigation rules), fixed vessels
//! included.

use crate::config::CostConfig;
use crate::fastmath::at_most;
use crate::inland::InlandField;
use crate::system::{AgentLanes, Lanes, PairLanes, PlannerField, SystemInfo};

mod collision;
mod crossing;
mod give_way;
mod head_on;
mod heading;
mod keep_starboard;
mod overtaking;
mod speed;
mod speed_limit;
mod squared;
mod stand_on;
mod static_obstacle;
mod tracking;

pub use collision::CollisionCost;
pub use crossing::CrossingCost;
pub use give_way::GiveWayCost;
pub use head_on::HeadOnCost;
pub use heading::{CourseCost, HeadingCost};
pub use keep_starboard::KeepStarboardCost;
pub use overtaking::OvertakingCost;
pub use speed::SpeedCost;
pub use speed_limit::SpeedLimitCost;
pub use squared::{LateralCost, ReversingCost, YawRateCost};
pub use stand_on::StandOnCost;
pub use static_obstacle::StaticObstacleCost;
pub use tracking::TrackingCost;

/// Everything a term may read at one horizon step.
#[derive(Clone, Copy, Debug)]
pub struct StepContext<'a> {
    /// Step index: the states are those after `t + 1` model steps.
    pub t: usize,
    /// Time of these states from the start of the horizon, s: `(t + 1)·dt`.
    pub time_s: f32,
    pub state: &'a Lanes,
    pub agents: &'a AgentLanes,
    pub pairs: &'a PairLanes,
    pub system: &'a SystemInfo,
    pub field: &'a PlannerField,
    /// The map as the inland rules read it (`None` without them).
    pub inland: Option<&'a InlandField>,
    pub config: &'a CostConfig,
}

impl StepContext<'_> {
    pub fn lanes(&self) -> usize {
        self.state.lanes
    }
    /// Lane range of agent `a` in the state vectors.
    pub fn agent(&self, a: usize) -> std::ops::Range<usize> {
        a * self.state.lanes..(a + 1) * self.state.lanes
    }
    /// Lane range of pair `p` in the pair vectors.
    pub fn pair(&self, p: usize) -> std::ops::Range<usize> {
        p * self.state.lanes..(p + 1) * self.state.lanes
    }
}

/// A stateless cost term: the unit struct `$name`, reported as `$label`, whose
/// [`CostTerm::add`] is `$add` (a `fn(&StepContext, &mut [f32])`, or a closure calling one) or,
/// with `simd |ctx, cost| { … }`, that loop over the lanes itself.
macro_rules! cost_term {
    // The term's lane loop written in place, compiled for AVX2 and AVX-512 (`crate::simd`).
    ($(#[$meta:meta])* $name:ident, $label:literal, simd |$ctx:ident, $cost:ident| $body:block) => {
        $crate::costs::cost_term! {
            $(#[$meta])* $name, $label, {
                $crate::simd::simd_fn! {
                    fn lanes($ctx: &$crate::costs::StepContext<'_>, $cost: &mut [f32]) $body
                }
                lanes
            }
        }
    };
    ($(#[$meta:meta])* $name:ident, $label:literal, $add:expr) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, Default)]
        pub struct $name;

        impl $crate::costs::CostTerm for $name {
            fn name(&self) -> &'static str {
                $label
            }
            fn add(&self, ctx: &$crate::costs::StepContext<'_>, cost: &mut [f32]) {
                ($add)(ctx, cost)
            }
        }
    };
}
pub(crate) use cost_term;

/// For every lane of `ctx`, where vessel `i` is in the frame of vessel `j` at this step: `(a, b)`
/// with `a` how far i's centre is ahead of j's along j's heading and `b` how far to j's left,
/// handed to `f` with the lane's index (the inland rules' pair terms).
#[inline(always)]
fn in_frame_of(
    ctx: &StepContext<'_>,
    i: usize,
    j: usize,
    n: usize,
    mut f: impl FnMut(usize, f32, f32),
) {
    let (ri, rj) = (ctx.agent(i), ctx.agent(j));
    let (xi, yi) = (&ctx.state.x[ri.clone()][..n], &ctx.state.y[ri][..n]);
    let (xj, yj) = (&ctx.state.x[rj.clone()][..n], &ctx.state.y[rj.clone()][..n]);
    let (cj, sj) = (&ctx.state.cos[rj.clone()][..n], &ctx.state.sin[rj][..n]);
    for l in 0..n {
        let (ex, ey) = (xi[l] - xj[l], yi[l] - yj[l]);
        f(l, cj[l] * ex + sj[l] * ey, cj[l] * ey - sj[l] * ex);
    }
}

/// One cost term.
pub trait CostTerm: Send + Sync + std::fmt::Debug {
    /// Short name used in cost breakdowns (`tracking`, `head_on`, …).
    fn name(&self) -> &'static str;
    /// Adds this term's cost at step `ctx.t` for every lane into `cost` (`cost.len() == lanes`).
    fn add(&self, ctx: &StepContext<'_>, cost: &mut [f32]);
}

/// All terms, in breakdown order. Terms whose weight is 0 are left out.
pub fn all_terms(config: &CostConfig) -> Vec<Box<dyn CostTerm>> {
    let mut v: Vec<Box<dyn CostTerm>> = Vec::new();
    let mut push = |w: f64, t: Box<dyn CostTerm>| {
        if w > 0.0 {
            v.push(t);
        }
    };
    push(config.tracking, Box::new(TrackingCost));
    push(config.speed, Box::new(SpeedCost));
    push(
        config.reversing.max(config.reversing_narrow.unwrap_or(0.0)),
        Box::new(ReversingCost),
    );
    push(config.lateral, Box::new(LateralCost));
    push(config.yaw_rate, Box::new(YawRateCost));
    push(config.heading, Box::new(HeadingCost));
    push(config.course, Box::new(CourseCost));
    push(
        config.static_collision.max(config.static_graded),
        Box::new(StaticObstacleCost),
    );
    push(
        config.collision.max(config.proximity),
        Box::new(CollisionCost),
    );
    push(config.head_on, Box::new(HeadOnCost));
    push(config.crossing, Box::new(CrossingCost));
    push(config.stand_on, Box::new(StandOnCost));
    let inland = &config.inland;
    push(inland.weight(inland.give_way), Box::new(GiveWayCost));
    push(inland.weight(inland.overtaking), Box::new(OvertakingCost));
    push(inland.weight(inland.speed_limit), Box::new(SpeedLimitCost));
    push(
        inland.weight(inland.keep_starboard),
        Box::new(KeepStarboardCost),
    );
    v
}

/// Lanes that share a decision (defined with the block layout it constrains).
pub use crate::config::LANE_GROUP;

crate::simd::simd_fn! {
    /// Fills the agent intermediates for the current state.
    pub fn compute_agents(system: &SystemInfo, st: &Lanes, out: &mut AgentLanes) {
        let n = st.lanes;
        for (a, info) in system.agents.iter().enumerate() {
            let r = a * n..(a + 1) * n;
            let (vx, vy, s2) = (&st.vx[r.clone()], &st.vy[r.clone()], &mut out.speed2[r.clone()]);
            let (vx, vy, s2) = (&vx[..n], &vy[..n], &mut s2[..n]);
            for l in 0..n {
                s2[l] = vx[l] * vx[l] + vy[l] * vy[l];
            }
            if a >= system.n_free {
                continue;
            }
            let (x, y) = (&st.x[r.clone()], &st.y[r.clone()]);
            let (gx, gy, gd) = (
                &mut out.goal_dx[r.clone()],
                &mut out.goal_dy[r.clone()],
                &mut out.goal_dist[r],
            );
            let (x, y, gx, gy, gd) = (&x[..n], &y[..n], &mut gx[..n], &mut gy[..n], &mut gd[..n]);
            for l in 0..n {
                let dx = info.goal[0] - x[l];
                let dy = info.goal[1] - y[l];
                gx[l] = dx;
                gy[l] = dy;
                gd[l] = (dx * dx + dy * dy).sqrt();
            }
        }
    }
}

crate::simd::simd_fn! {
    /// Fills the pair intermediates for the current state (see [`LANE_GROUP`]).
    pub fn compute_pairs(system: &SystemInfo, st: &Lanes, out: &mut PairLanes) {
        let n = st.lanes;
        for (p, &(i, j)) in system.pairs.iter().enumerate() {
            // Each vessel with its own hull: for two equal hulls these are 2·reach, 2·offset and
            // 2·radius bit for bit (a + a is 2a exactly), so a fleet of one size plans as before.
            let (fi, fj) = match (system.agents.get(i), system.agents.get(j)) {
                (Some(a), Some(b)) => (a.footprint, b.footprint),
                _ => continue,
            };
            let reach2 = fi.reach() + fj.reach();
            let offsets = fi.offset + fj.offset;
            let radii = fi.radius + fj.radius;
            let (ri, rj, rp) = (i * n..(i + 1) * n, j * n..(j + 1) * n, p * n..(p + 1) * n);
            let (xi, yi, ci, si) = (
                &st.x[ri.clone()],
                &st.y[ri.clone()],
                &st.cos[ri.clone()],
                &st.sin[ri],
            );
            let (xj, yj, cj, sj) = (
                &st.x[rj.clone()],
                &st.y[rj.clone()],
                &st.cos[rj.clone()],
                &st.sin[rj],
            );
            let (odx, ody, odist, ogap) = (
                &mut out.dx[rp.clone()],
                &mut out.dy[rp.clone()],
                &mut out.dist[rp.clone()],
                &mut out.gap[rp],
            );
            // Re-sliced to exactly n: the loops then have no bounds checks and vectorise.
            let (xi, yi, ci, si) = (&xi[..n], &yi[..n], &ci[..n], &si[..n]);
            let (xj, yj, cj, sj) = (&xj[..n], &yj[..n], &cj[..n], &sj[..n]);
            let (odx, ody, odist, ogap) = (
                &mut odx[..n],
                &mut ody[..n],
                &mut odist[..n],
                &mut ogap[..n],
            );
            for g0 in (0..n).step_by(LANE_GROUP) {
                let g = g0..(g0 + LANE_GROUP).min(n);
                let mut any_close = false;
                for l in g.clone() {
                    let dx = xj[l] - xi[l];
                    let dy = yj[l] - yi[l];
                    let d = (dx * dx + dy * dy).sqrt();
                    odx[l] = dx;
                    ody[l] = dy;
                    odist[l] = d;
                    ogap[l] = d - reach2;
                    any_close |= d - reach2 < offsets;
                }
                if !any_close {
                    continue;
                }
                // Where the bounding circles come close, the exact gap between the two
                // three-circle footprints, branch-free over the group: the smallest of the nine
                // distances from circle a of i (a = −1, 0, 1: stern, middle, bow) to circle b of
                // j, offset (dx, dy) + b·(bx, by) − a·(ax, ay), minus two radii. The offsets are
                // formed by adding and subtracting: ±1·v is exact and a 0·v term only adds a zero
                // (at most the sign of a zero that is then squared), so the squared distances are
                // those of the multiplied form, bit for bit, with 20 operations fewer per lane.
                for l in g {
                    let (ax, ay) = (fi.offset * ci[l], fi.offset * si[l]);
                    let (bx, by) = (fj.offset * cj[l], fj.offset * sj[l]);
                    let (dx, dy) = (odx[l], ody[l]);
                    let mut best = f32::INFINITY;
                    for (px, py) in [(dx - bx, dy - by), (dx, dy), (dx + bx, dy + by)] {
                        for (ex, ey) in [(px + ax, py + ay), (px, py), (px - ax, py - ay)] {
                            best = at_most(ex * ex + ey * ey, best);
                        }
                    }
                    ogap[l] = best.sqrt() - radii;
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    //! A hand-made two-vessel system for the unit tests of the terms.
    use super::*;
    use crate::system::{AgentInfo, Footprint};
    use gracht_world::{VesselParams, VesselState};

    pub struct Fixture {
        pub system: SystemInfo,
        pub state: Lanes,
        pub pairs: PairLanes,
        pub field: PlannerField,
        pub inland: Option<crate::inland::InlandField>,
        pub config: CostConfig,
    }

    impl Fixture {
        /// Agents at the given states (one lane each), goals as given, open water 200 × 200 m.
        pub fn new(states: &[VesselState], goals: &[[f32; 2]]) -> Self {
            let p = VesselParams::preset("roboat-full").unwrap();
            let agents = states
                .iter()
                .zip(goals)
                .enumerate()
                .map(|(i, (q, g))| AgentInfo {
                    id: i as u32,
                    goal: *g,
                    start: [q.x as f32, q.y as f32],
                    start_heading: [q.heading.cos() as f32, q.heading.sin() as f32],
                    start_velocity: [q.vx as f32, q.vy as f32],
                    goal_distance0: ((g[0] - q.x as f32).hypot(g[1] - q.y as f32)).max(1.0),
                    priority: 0,
                    half_length: 0.5 * p.length_m as f32,
                    half_beam: 0.5 * p.beam_m as f32,
                    footprint: Footprint::new(&p),
                    passing: false,
                    fairway: None,
                    reversing: CostConfig::default().reversing as f32,
                })
                .collect();
            let n = states.len();
            let pairs: Vec<(usize, usize)> = (0..n)
                .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
                .collect();
            let system = SystemInfo {
                agents,
                pairs: pairs.clone(),
                crossings: Vec::new(),
                yields: Vec::new(),
                overtakes: Vec::new(),
                head_on: vec![false; pairs.len()],
                v_ref: 1.5,
                dt: 0.1,
                n_free: n,
                fixed: Vec::new(),
                pair_until: Vec::new(),
            };
            let mut state = Lanes::new(n, 1);
            state.reset(states);
            let mut pl = PairLanes::new(pairs.len(), 1);
            compute_pairs(&system, &state, &mut pl);
            let field =
                PlannerField::from_values([-100.0, -100.0], 1.0, 200, 200, &vec![50.0; 200 * 200]);
            Self {
                system,
                state,
                pairs: pl,
                field,
                inland: None,
                config: CostConfig::default(),
            }
        }

        /// The term's cost at step `t` (the agent intermediates from the current `state`).
        pub fn eval(&self, term: &dyn CostTerm, t: usize) -> f32 {
            let mut agents = AgentLanes::new(self.system.agents.len(), 1);
            compute_agents(&self.system, &self.state, &mut agents);
            let ctx = StepContext {
                t,
                time_s: (t + 1) as f32 * 0.1,
                state: &self.state,
                agents: &agents,
                pairs: &self.pairs,
                system: &self.system,
                field: &self.field,
                inland: self.inland.as_ref(),
                config: &self.config,
            };
            let mut c = [0.0f32];
            term.add(&ctx, &mut c);
            c[0]
        }
    }

    pub fn moving(x: f64, y: f64, heading: f64, speed: f64) -> VesselState {
        VesselState {
            x,
            y,
            heading,
            vx: speed * heading.cos(),
            vy: speed * heading.sin(),
            yaw_rate: 0.0,
        }
    }
}
