//! The planned system — the ego and its neighbours — in the form the hot loop reads it: per-agent
//! constants of the iteration, per-block state lanes (structure of arrays, f32, samples contiguous),
//! and the distance field.

use gracht_world::{Map, Vec2, VesselParams, VesselState};

/// A vessel handed to the planner: its state and its local goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanAgent {
    pub id: gracht_world::AgentId,
    pub state: VesselState,
    /// The local goal p_g this vessel is assumed to steer to, m.
    pub goal: Vec2,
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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// Offset of the outer circles from the centre along the axis, m.
    pub offset: f32,
    /// Circle radius, m.
    pub radius: f32,
}

impl Footprint {
    pub fn new(p: &VesselParams) -> Self {
        let l = p.length_m as f32;
        let b = p.beam_m as f32;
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
    /// ‖p_g − p_t0‖, at least 1 m (the denominator of paper eq. 5).
    pub goal_distance0: f32,
}

/// A crossing encounter decided at the start of the horizon: `give_way` has `stand_on` on its
/// starboard side and must keep out of its way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crossing {
    pub give_way: usize,
    pub stand_on: usize,
}

/// Everything about the planned system that is constant during one iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct SystemInfo {
    pub agents: Vec<AgentInfo>,
    /// Unordered pairs (i < j), in a fixed order; pair-lane index p refers to `pairs[p]`.
    pub pairs: Vec<(usize, usize)>,
    pub crossings: Vec<Crossing>,
    pub footprint: Footprint,
    pub v_ref: f32,
    pub dt: f32,
}

impl SystemInfo {
    pub fn n_agents(&self) -> usize {
        self.agents.len()
    }
}

/// The map's signed distance field in f32 with nearest-cell lookups: the rollout samples it
/// millions of times per iteration, and the footprint margin absorbs the ≤ ½√2 cell error.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerField {
    pub origin: [f32; 2],
    pub inv_res: f32,
    pub width: usize,
    pub height: usize,
    pub values: Vec<f32>,
}

impl PlannerField {
    pub fn from_map(map: &Map) -> Self {
        let d = &map.distance;
        Self {
            origin: [d.origin.x as f32, d.origin.y as f32],
            inv_res: (1.0 / d.resolution_m) as f32,
            width: d.width,
            height: d.height,
            values: d.values.clone(),
        }
    }

    /// Clearance at (x, y), m; outside the map the border value, which is ≈ 0 (obstacle).
    #[inline(always)]
    pub fn at(&self, x: f32, y: f32) -> f32 {
        let fx = (x - self.origin[0]) * self.inv_res;
        let fy = (y - self.origin[1]) * self.inv_res;
        // NaN clamps to 0 through the `as` cast.
        let i = (fx.max(0.0) as usize).min(self.width - 1);
        let j = (fy.max(0.0) as usize).min(self.height - 1);
        let inside = fx >= 0.0 && fy >= 0.0 && fx < self.width as f32 && fy < self.height as f32;
        let v = self.values[j * self.width + i];
        if inside { v } else { v.min(0.0) - 1.0 }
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
        let n = self.lanes;
        for (a, q) in starts.iter().enumerate() {
            let (s, c) = q.heading.sin_cos();
            let (su, sw) = q.body_velocity();
            let r = a * n..(a + 1) * n;
            self.x[r.clone()].fill(q.x as f32);
            self.y[r.clone()].fill(q.y as f32);
            self.psi[r.clone()].fill(q.heading as f32);
            self.cos[r.clone()].fill(c as f32);
            self.sin[r.clone()].fill(s as f32);
            self.vx[r.clone()].fill(q.vx as f32);
            self.vy[r.clone()].fill(q.vy as f32);
            self.r[r.clone()].fill(q.yaw_rate as f32);
            self.surge[r.clone()].fill(su as f32);
            self.sway[r].fill(sw as f32);
        }
    }

    pub fn agent(&self, v: &[f32], a: usize) -> std::ops::Range<usize> {
        debug_assert!(v.len() >= (a + 1) * self.lanes);
        a * self.lanes..(a + 1) * self.lanes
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
