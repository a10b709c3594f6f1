//! The planned system — the ego and its neighbours — in the form the hot loop reads it: per-agent
//! constants of the iteration, per-block state lanes (structure of arrays, f32, samples contiguous),
//! and the distance field.

use crate::fastmath::{at_least, at_most};
use gracht_world::{Fairway, Map, Vec2, VesselClass, VesselParams, VesselState};

/// A vessel handed to the planner: its state and its local goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanAgent {
    pub id: gracht_world::AgentId,
    pub state: VesselState,
    /// The local goal p_g this vessel is assumed to steer to, m.
    pub goal: Vec2,
    /// Whether `goal` is an estimate (extracted from a forecast) rather than the vessel's own or a
    /// communicated goal: its tracking cost is then normalised by at least r_pg (see
    /// [`crate::costs::TrackingCost`]).
    pub goal_estimated: bool,
    /// Its class for the inland rules (kind and hull; [`VesselClass::default`], a 4 m motor boat,
    /// when unknown).
    pub class: VesselClass,
    /// Overtaking a slow vessel on its port side ([`crate::overtake`]): its keep-to-starboard
    /// cost is waived meanwhile (CEVNI / BPR art. 6.10: the overtaker passes to port).
    pub passing: bool,
}

/// Model constants in f32 for the rollout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelF32 {
    pub m11: f32,
    pub m22: f32,
    pub m33: f32,
    pub d11: f32,
    pub d22: f32,
    pub d33: f32,
    pub half_aa: f32,
    pub half_bb: f32,
    pub max_thrust: f32,
}

impl ModelF32 {
    pub fn new(p: &VesselParams) -> Self {
        Self {
            m11: p.m11 as f32,
            m22: p.m22 as f32,
            m33: p.m33 as f32,
            d11: p.d11 as f32,
            d22: p.d22 as f32,
            d33: p.d33 as f32,
            half_aa: 0.5 * p.aa_m as f32,
            half_bb: 0.5 * p.bb_m as f32,
            max_thrust: p.max_thrust_n as f32,
        }
    }
}

/// The planner's conservative hull footprint: three circles on the hull's axis, at −L/3, 0 and
/// +L/3, each of radius √((L/6)² + (B/2)²), which together cover the L × B rectangle exactly at
/// its corners. Cheaper than rectangles in the hot loop and never optimistic.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Footprint {
    /// Offset of the outer circles from the centre along the axis, m.
    pub offset: f32,
    /// Circle radius, m.
    pub radius: f32,
}

impl Footprint {
    pub fn new(p: &VesselParams) -> Self {
        Self::of_hull(p.length_m, p.beam_m)
    }
    /// The footprint of a `length_m` × `beam_m` hull.
    pub fn of_hull(length_m: f64, beam_m: f64) -> Self {
        let l = length_m as f32;
        let b = beam_m as f32;
        Self {
            offset: l / 3.0,
            radius: ((l / 6.0).powi(2) + (b / 2.0).powi(2)).sqrt(),
        }
    }
    /// Radius of a circle around the centre that contains the whole footprint.
    pub fn reach(&self) -> f32 {
        self.offset + self.radius
    }
}

/// Constants of one agent for one iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentInfo {
    pub id: gracht_world::AgentId,
    /// Local goal, m.
    pub goal: [f32; 2],
    /// Position at the start of the horizon, m.
    pub start: [f32; 2],
    /// Unit heading at the start of the horizon.
    pub start_heading: [f32; 2],
    /// World velocity at the start of the horizon, m/s.
    pub start_velocity: [f32; 2],
    /// ‖p_g − p_t0‖, at least 1 m, and at least r_pg for an estimated goal (the denominator of
    /// paper eq. 5).
    pub goal_distance0: f32,
    /// Its right of way by class ([`VesselClass::priority`]).
    pub priority: u8,
    /// Half its hull's length and beam, m.
    pub half_length: f32,
    pub half_beam: f32,
    /// Its own hull's footprint (the collision and static-obstacle terms): a 12 m cruiser is
    /// planned as 12 m, not with the ego's hull.
    pub footprint: Footprint,
    /// Overtaking ([`PlanAgent::passing`]): no keep-to-starboard cost.
    pub passing: bool,
    /// The fairway it is on at t0 (the inland rules; `None` without them or untagged water).
    pub fairway: Option<Fairway>,
    /// The weight of its sailing backwards: `reversing`, or `reversing_narrow` when it is moving
    /// astern at t0 with no room to turn ([`crate::config::CostConfig::reversing_narrow`]).
    pub reversing: f32,
}

/// An inland-rules encounter decided at t0 ([`crate::inland::find_yields`]): `give_way` keeps
/// out of the box `stand_on` needs — its hull plus `clearance` beside and astern, its lane
/// `ahead_m` ahead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Yield {
    pub give_way: usize,
    pub stand_on: usize,
    pub ahead_m: f32,
    pub clearance_m: f32,
}

/// An overtaking decided at t0 ([`crate::inland::find_overtakes`]): `overtaker` comes up from
/// astern of `overtaken`; `allowed` when the fairway there is wide enough for both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overtake {
    pub overtaker: usize,
    pub overtaken: usize,
    pub allowed: bool,
}

/// A crossing encounter decided at the start of the horizon: `give_way` has `stand_on` on its
/// starboard side and must keep out of its way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crossing {
    pub give_way: usize,
    pub stand_on: usize,
}

/// Everything about the planned system that is constant during one iteration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SystemInfo {
    pub agents: Vec<AgentInfo>,
    /// Unordered pairs (i < j), in a fixed order; pair-lane index p refers to `pairs[p]`.
    pub pairs: Vec<(usize, usize)>,
    pub crossings: Vec<Crossing>,
    /// The inland rules' give-way encounters at t0 (empty without them).
    pub yields: Vec<Yield>,
    /// The inland rules' overtakings at t0 (empty without them).
    pub overtakes: Vec<Overtake>,
    /// Per pair of `pairs`: a head-on encounter at t0 ([`crate::rules::find_head_on`]).
    pub head_on: Vec<bool>,
    pub v_ref: f32,
    pub dt: f32,
    /// Decoupled planning: agents from `n_free` on are not sampled; their states over the horizon
    /// are given, `fixed[a − n_free][t]` being the state after t steps (the last one held), as a
    /// lane holds it. Interaction-aware planning has `n_free = n_agents` and no fixed tracks.
    pub n_free: usize,
    pub fixed: Vec<Vec<LaneState>>,
    /// Per pair of `pairs`: collision and proximity count only before this step (empty, or
    /// `usize::MAX`: the whole horizon) — a stand-on vessel and a fixed give-way vessel
    /// ([`crate::config::CostConfig::stand_on_react_s`]).
    pub pair_until: Vec<usize>,
}

impl SystemInfo {
    pub fn n_agents(&self) -> usize {
        self.agents.len()
    }

    /// The given state of fixed agent `a` after `t` steps.
    pub fn fixed_state(&self, a: usize, t: usize) -> Option<&LaneState> {
        let track = self.fixed.get(a.checked_sub(self.n_free)?)?;
        track.get(t.min(track.len().saturating_sub(1)))
    }
}

/// The map's signed distance field in f32 with nearest-cell lookups: the rollout samples it
/// millions of times per iteration, and the footprint margin absorbs the ≤ ½√2 cell error.
/// The grid is padded with a border of obstacle cells and queries are clamped into it, so a lookup
/// is branch-free and anything outside the map reads as an obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerField {
    /// World position of the padded grid's south-west corner, m.
    pub origin: [f32; 2],
    pub inv_res: f32,
    /// Padded size, cells.
    pub width: usize,
    pub height: usize,
    pub values: Vec<f32>,
}

/// Value of the border cells, m: deep enough that any footprint there is in collision.
const BORDER_M: f32 = -10.0;

impl PlannerField {
    /// The map's field, coarsened by an integer factor to about `resolution_m` (conservatively:
    /// each coarse cell holds the smallest clearance of the fine cells it covers, less the largest
    /// offset of a point in the cell from their centres).
    pub fn from_map(map: &Map, resolution_m: f64) -> Self {
        let d = &map.distance;
        let mut f = ((resolution_m / d.resolution_m).round() as usize).max(1);
        // Lookups index with 32-bit arithmetic: coarsen further if a grid would not fit.
        while (d.width.div_ceil(f) + 2) * (d.height.div_ceil(f) + 2) >= u32::MAX as usize {
            f += 1;
        }
        if f == 1 {
            return Self::from_values(
                [d.origin.x as f32, d.origin.y as f32],
                d.resolution_m as f32,
                d.width,
                d.height,
                &d.values,
            );
        }
        let (w, h) = (d.width.div_ceil(f), d.height.div_ceil(f));
        let slack = (0.5 * (f - 1) as f64 * d.resolution_m * std::f64::consts::SQRT_2) as f32;
        let mut v = vec![f32::INFINITY; w * h];
        for j in 0..d.height {
            for i in 0..d.width {
                let c = &mut v[(j / f) * w + i / f];
                *c = c.min(d.values[j * d.width + i]);
            }
        }
        v.iter_mut().for_each(|c| *c -= slack);
        Self::from_values(
            [d.origin.x as f32, d.origin.y as f32],
            (d.resolution_m * f as f64) as f32,
            w,
            h,
            &v,
        )
    }

    /// From an unpadded row-major grid (row 0 = south) of clearances.
    pub fn from_values(
        origin: [f32; 2],
        resolution_m: f32,
        width: usize,
        height: usize,
        values: &[f32],
    ) -> Self {
        let (w, h) = (width + 2, height + 2);
        let mut v = vec![BORDER_M; w * h];
        for j in 0..height {
            v[(j + 1) * w + 1..(j + 1) * w + 1 + width]
                .copy_from_slice(&values[j * width..(j + 1) * width]);
        }
        // An unknown (NaN) clearance reads as an obstacle: the lookups' bounds would otherwise
        // carry the NaN into a footprint's gap, which costs nothing.
        for c in v.iter_mut().filter(|c| c.is_nan()) {
            *c = BORDER_M;
        }
        Self {
            origin: [origin[0] - resolution_m, origin[1] - resolution_m],
            inv_res: 1.0 / resolution_m,
            width: w,
            height: h,
            values: v,
        }
    }

    /// Index into `values` of the cell nearest to (x, y), clamped into the padded grid.
    #[inline(always)]
    pub fn index(&self, x: f32, y: f32) -> u32 {
        // Clamped into [0, n − 1.5] (NaN becomes 0, a border cell), then floored with the 2²³
        // trick: adding 2²³ leaves round(v) in the mantissa bits. Unlike `as i32` (saturating,
        // NaN-checking) this vectorises. round(v − 0.5) = floor(v) for the cell index.
        const MAGIC: f32 = 8_388_608.0;
        let fx = at_most(
            at_least((x - self.origin[0]) * self.inv_res - 0.5, 0.0),
            self.width as f32 - 1.5,
        );
        let fy = at_most(
            at_least((y - self.origin[1]) * self.inv_res - 0.5, 0.0),
            self.height as f32 - 1.5,
        );
        // 32-bit index arithmetic (the grid has < 2³² cells): it vectorises as 8 lanes, not 4.
        let i = (fx + MAGIC).to_bits() & 0x7F_FFFF;
        let j = (fy + MAGIC).to_bits() & 0x7F_FFFF;
        j.wrapping_mul(self.width as u32).wrapping_add(i)
    }

    /// Clearance at (x, y), m (nearest cell; the border value outside the map).
    #[inline(always)]
    pub fn at(&self, x: f32, y: f32) -> f32 {
        // The clamps keep the index in bounds; `get` avoids a panic path all the same.
        self.values
            .get(self.index(x, y) as usize)
            .copied()
            .unwrap_or(BORDER_M)
    }
}

/// One vessel's state as a lane of [`Lanes`] holds it, in f32 (heading's cos and sin and the body
/// velocities included).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneState {
    pub x: f32,
    pub y: f32,
    pub psi: f32,
    pub cos: f32,
    pub sin: f32,
    pub vx: f32,
    pub vy: f32,
    pub r: f32,
    pub surge: f32,
    pub sway: f32,
}

impl LaneState {
    pub fn of(q: &VesselState) -> Self {
        let (s, c) = q.heading.sin_cos();
        let (su, sw) = q.body_velocity();
        Self {
            x: q.x as f32,
            y: q.y as f32,
            psi: q.heading as f32,
            cos: c as f32,
            sin: s as f32,
            vx: q.vx as f32,
            vy: q.vy as f32,
            r: q.yaw_rate as f32,
            surge: su as f32,
            sway: sw as f32,
        }
    }

    /// The same bits in every field (NaN included), so that setting one after the other would
    /// write nothing new.
    pub fn same_bits(&self, o: &Self) -> bool {
        let bits = |v: &Self| {
            [
                v.x, v.y, v.psi, v.cos, v.sin, v.vx, v.vy, v.r, v.surge, v.sway,
            ]
            .map(f32::to_bits)
        };
        bits(self) == bits(o)
    }
}

/// Per-block state of every agent, structure of arrays: `x[a * lanes + l]` is agent a in lane l.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lanes {
    pub lanes: usize,
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub psi: Vec<f32>,
    /// cos ψ and sin ψ of the current heading.
    pub cos: Vec<f32>,
    pub sin: Vec<f32>,
    /// World velocity.
    pub vx: Vec<f32>,
    pub vy: Vec<f32>,
    /// Yaw rate, counter-clockwise.
    pub r: Vec<f32>,
    /// Body surge and (port-positive) sway velocity, derived each step.
    pub surge: Vec<f32>,
    pub sway: Vec<f32>,
}

impl Lanes {
    pub fn new(n_agents: usize, lanes: usize) -> Self {
        let z = vec![0.0; n_agents * lanes];
        Self {
            lanes,
            x: z.clone(),
            y: z.clone(),
            psi: z.clone(),
            cos: z.clone(),
            sin: z.clone(),
            vx: z.clone(),
            vy: z.clone(),
            r: z.clone(),
            surge: z.clone(),
            sway: z,
        }
    }

    /// Sets every lane of every agent to the agents' start states.
    pub fn reset(&mut self, starts: &[VesselState]) {
        for (a, q) in starts.iter().enumerate() {
            self.set_agent(a, q);
        }
    }

    /// Sets every lane of agent `a` to state `q`.
    pub fn set_agent(&mut self, a: usize, q: &VesselState) {
        self.set_agent_to(a, &LaneState::of(q));
    }

    /// Sets every lane of agent `a` to `v`.
    pub fn set_agent_to(&mut self, a: usize, v: &LaneState) {
        let n = self.lanes;
        let r = a * n..(a + 1) * n;
        self.x[r.clone()].fill(v.x);
        self.y[r.clone()].fill(v.y);
        self.psi[r.clone()].fill(v.psi);
        self.cos[r.clone()].fill(v.cos);
        self.sin[r.clone()].fill(v.sin);
        self.vx[r.clone()].fill(v.vx);
        self.vy[r.clone()].fill(v.vy);
        self.r[r.clone()].fill(v.r);
        self.surge[r.clone()].fill(v.surge);
        self.sway[r].fill(v.sway);
    }

    pub fn agent(&self, v: &[f32], a: usize) -> std::ops::Range<usize> {
        debug_assert!(v.len() >= (a + 1) * self.lanes);
        a * self.lanes..(a + 1) * self.lanes
    }
}

/// Shared intermediates of the agent terms at one step, computed once per agent and read by
/// several terms: for agent a, the vector to its local goal (`goal_dx = g_x − x`, `goal_dy`) and
/// its length (planned vessels only), and the squared world speed `vx² + vy²` (every vessel).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AgentLanes {
    pub goal_dx: Vec<f32>,
    pub goal_dy: Vec<f32>,
    pub goal_dist: Vec<f32>,
    pub speed2: Vec<f32>,
}

impl AgentLanes {
    pub fn new(n_agents: usize, lanes: usize) -> Self {
        let z = vec![0.0; n_agents * lanes];
        Self {
            goal_dx: z.clone(),
            goal_dy: z.clone(),
            goal_dist: z.clone(),
            speed2: z,
        }
    }
}

/// Shared intermediates of the pair terms at one step, computed once and read by the collision and
/// rule terms: for unordered pair p = (i, j), `dx = x_j − x_i`, `dy`, the centre distance and the
/// gap between the two footprints (negative when they overlap).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairLanes {
    pub dx: Vec<f32>,
    pub dy: Vec<f32>,
    pub dist: Vec<f32>,
    pub gap: Vec<f32>,
}

impl PairLanes {
    pub fn new(n_pairs: usize, lanes: usize) -> Self {
        let z = vec![0.0; n_pairs * lanes];
        Self {
            dx: z.clone(),
            dy: z.clone(),
            dist: z.clone(),
            gap: z,
        }
    }
}
