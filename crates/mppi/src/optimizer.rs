//! The IA-MPPI iteration: sample K input sequences for the whole planned system around the
//! warm-started prior U, roll them out for T steps, score them, weight them with
//! `w_k = exp(−(S_k − S_min)/λ)/η`, average `U* = Σ w_k Ũ_k`, and shift U* by one step as the
//! next prior.
//!
//! Layout: samples are processed in blocks of lanes (`PlannerConfig::block_lanes`; one rayon task
//! per block). In a block every quantity is a contiguous run of lanes per agent, so the inner
//! loops vectorise. The noise of sample k comes from its own RNG stream (seeded from the iteration
//! and k), a sample's cost depends on its own lanes and its group of 64 (`costs::LANE_GROUP`)
//! alone, and the weighted average sums the samples in index order: the result is bit-identical
//! for any number of threads and any block size from 64 lanes up. Noise is drawn on knots every
//! `noise_knot_interval` steps and interpolated linearly.

use crate::config::{CostConfig, PlannerConfig};
use crate::costs::{CostTerm, StepContext, all_terms, compute_agents, compute_pairs};
use crate::dynamics::{
    InputLanes, KnotInputs, sampled_input, step_first_lanes, step_first_lanes_sampled,
};
use crate::error::PlanError;
use crate::inland::{InlandField, find_overtakes, find_yields, override_crossings};
use crate::noise::{NoiseScratch, NoiseSource, pairs_needed_into};
use crate::plan::{MovingObstacle, Plan, PlanTimings, TermCost};
use crate::rules::{find_crossings, find_head_on_into};
use crate::system::{
    AgentInfo, AgentLanes, Footprint, LaneState, Lanes, ModelF32, PairLanes, PlanAgent,
    PlannerField, SystemInfo,
};
use gracht_world::seed::splitmix;
use gracht_world::{AgentId, Map, VesselParams, VesselState, holding_thrust};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// A planner's warm starts at one moment ([`Planner::warm_start`]).
#[derive(Clone, Debug)]
pub struct WarmStart {
    priors: Vec<(AgentId, Vec<[f32; 4]>)>,
    iteration: u64,
}

#[derive(Debug)]
struct BlockScratch {
    lanes: Lanes,
    agents: AgentLanes,
    pairs: PairLanes,
    inputs: InputLanes,
    /// The block's noise on knots and what draws it.
    noise: NoiseScratch,
}

impl BlockScratch {
    fn new(n_agents: usize, n_pairs: usize, lanes: usize) -> Self {
        Self {
            lanes: Lanes::new(n_agents, lanes),
            agents: AgentLanes::new(n_agents, lanes),
            pairs: PairLanes::new(n_pairs, lanes),
            // One lane's: only the single-lane rollout of U* reads inputs from here
            // (`optimal_rollout`); the blocks compute theirs in the model's loop.
            inputs: std::array::from_fn(|_| vec![0.0; n_agents]),
            noise: NoiseScratch::default(),
        }
    }
}

/// An IA-MPPI planner for one ego (or, centralized, for everyone). Keeps the warm-start prior of
/// each planned vessel between calls.
#[derive(Debug)]
pub struct Planner {
    config: PlannerConfig,
    cost_config: CostConfig,
    model: ModelF32,
    v_ref: f32,
    /// The planned vessels' parameters (for the first guess of a new vessel's inputs).
    params: VesselParams,
    /// The least denominator of the tracking cost for an estimated goal, m: the local-goal radius
    /// r_pg (see [`crate::costs::TrackingCost`]).
    tracking_floor_m: f32,
    terms: Vec<Box<dyn CostTerm>>,
    field: Arc<PlannerField>,
    /// The map as the inland rules read it (only with `[cost.inland]` on and a map to read).
    inland: Option<Arc<InlandField>>,
    pool: Option<rayon::ThreadPool>,
    /// Warm-start prior per vessel: T inputs, already shifted for the next call.
    priors: Vec<(AgentId, Vec<[f32; 4]>)>,
    iteration: u64,
    /// Set while a plan counts every obstacle over the whole horizon
    /// ([`Planner::plan_among_full_horizon`]).
    full_horizon: bool,
    // Buffers, sized for `n_agents` and reused across calls.
    n_agents: usize,
    costs: Vec<f32>,
    weights: Vec<f64>,
    /// The samples whose weight counts in the update (index order).
    weighted: Vec<usize>,
    /// The planned vessels' current states (`try_plan`).
    starts: Vec<VesselState>,
    /// The planned system (`plan_with_fixed`) and its description (`try_plan`).
    agents: Vec<PlanAgent>,
    system: SystemInfo,
    /// Each term's cost of the optimal sequence (`optimal_rollout`).
    per_term: Vec<f64>,
    /// σ per noise value and the Box–Muller pairs the rollouts read (`noise_scales`).
    sigma: Vec<f32>,
    needed: Vec<bool>,
    /// One sample's noise values in the update.
    sample_noise: Vec<f32>,
    partial: Vec<f64>,
    prior_flat: Vec<f32>,
    /// Two scratches per worker thread, behind uncontended locks (blocks reset them): `2i` for
    /// the full blocks, `2i + 1` for the last, shorter one (see `PlannerConfig::sample_lanes`).
    scratch: Vec<Padded<Mutex<BlockScratch>>>,
    single: BlockScratch,
}

impl Planner {
    /// A planner for vessels with parameters `params` on `field` (see [`PlannerField::from_map`]).
    pub fn new(
        config: PlannerConfig,
        cost_config: CostConfig,
        params: &VesselParams,
        field: Arc<PlannerField>,
    ) -> Result<Self, PlanError> {
        config.validate()?;
        cost_config.validate()?;
        // One thread: the calling thread does the work, with no pool. (A one-thread pool would
        // make the caller wait in `install` — and a caller that is itself a rayon worker steals
        // other jobs of its pool meanwhile, nesting episodes on its stack until it overflows.)
        let pool = if config.n_threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(config.n_threads)
                    .build()
                    .map_err(|e| PlanError::Config {
                        key: "planner.n_threads".into(),
                        message: e.to_string(),
                    })?,
            )
        } else {
            None
        };
        Ok(Self {
            terms: all_terms(&cost_config),
            model: ModelF32::new(params),
            v_ref: params.v_ref_mps as f32,
            params: params.clone(),
            tracking_floor_m: params.local_goal_radius_m.max(1.0) as f32,
            config,
            cost_config,
            field,
            inland: None,
            pool,
            priors: Vec::new(),
            full_horizon: false,
            iteration: 0,
            n_agents: 0,
            costs: Vec::new(),
            weights: Vec::new(),
            weighted: Vec::new(),
            starts: Vec::new(),
            agents: Vec::new(),
            system: SystemInfo::default(),
            per_term: Vec::new(),
            sigma: Vec::new(),
            needed: Vec::new(),
            sample_noise: Vec::new(),
            partial: Vec::new(),
            prior_flat: Vec::new(),
            scratch: Vec::new(),
            single: BlockScratch::new(0, 0, 1),
        })
    }

    /// Convenience: a planner on `map`.
    pub fn for_map(
        config: PlannerConfig,
        cost_config: CostConfig,
        params: &VesselParams,
        map: &Map,
    ) -> Result<Self, PlanError> {
        let field = PlannerField::from_map(map, config.field_resolution_m);
        let inland = cost_config.inland.enabled.then(|| {
            Arc::new(InlandField::new(
                map,
                params.beam_m,
                cost_config.inland.keep_starboard_offset_m,
            ))
        });
        let mut planner = Self::new(config, cost_config, params, Arc::new(field))?;
        planner.inland = inland;
        Ok(planner)
    }

    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// Forgets all warm starts (the next call starts every vessel from the thrust that holds its
    /// velocity, as a new one), e.g. to reuse one planner for unrelated episodes.
    pub fn reset(&mut self) {
        self.priors.clear();
    }

    /// What the next call starts from (every vessel's warm start and the iteration count that
    /// seeds its noise), to [`Planner::restore`] after a trial plan that was not taken.
    pub fn warm_start(&self) -> WarmStart {
        WarmStart {
            priors: self.priors.clone(),
            iteration: self.iteration,
        }
    }

    /// Puts back what [`Planner::warm_start`] saved: the next call plans as if the calls made
    /// since had not been.
    pub fn restore(&mut self, w: WarmStart) {
        self.priors = w.priors;
        self.iteration = w.iteration;
    }

    fn ensure_buffers(&mut self, n_agents: usize) {
        if n_agents == self.n_agents && !self.scratch.is_empty() {
            return;
        }
        let cfg = &self.config;
        let lanes = cfg.sample_lanes();
        let nc = 4 * n_agents;
        let n_pairs = n_agents * n_agents.saturating_sub(1) / 2;
        self.costs = vec![0.0; lanes];
        self.weights = vec![0.0; lanes];
        self.partial = vec![0.0; cfg.n_steps * nc];
        self.prior_flat = vec![0.0; cfg.n_steps * nc];
        self.scratch.clear();
        self.single = BlockScratch::new(n_agents, n_pairs, 1);
        self.n_agents = n_agents;
    }

    /// One IA-MPPI iteration for `agents` (the ego first). Never panics on bad input: a failure is
    /// reported in [`Plan::failure`] with a safe command.
    pub fn plan(&mut self, agents: &[PlanAgent]) -> Plan {
        let mut out = Plan::empty();
        self.plan_into(agents, &mut out);
        out
    }

    /// [`Planner::plan`] into `out`, whose buffers it reuses: once they have grown to the
    /// system's size, a call allocates nothing.
    pub fn plan_into(&mut self, agents: &[PlanAgent], out: &mut Plan) {
        self.plan_with_fixed(agents, &[], out);
    }

    /// Decoupled MPPI (the paper's MPPI-LBM baseline): only `ego` is sampled; every obstacle
    /// moves along its given trajectory whatever the ego does, and the pair terms (collision and
    /// the navigation rules) are evaluated against those trajectories. The plan lists the ego,
    /// then the obstacles with their given trajectories.
    pub fn plan_among(&mut self, ego: &PlanAgent, obstacles: &[MovingObstacle]) -> Plan {
        self.plan_mixed(std::slice::from_ref(ego), obstacles)
    }

    /// [`Planner::plan_among`] counting every obstacle over the whole horizon, whatever
    /// [`CostConfig::stand_on_react_s`] says (the last line of defence's trial plan).
    pub fn plan_among_full_horizon(
        &mut self,
        ego: &PlanAgent,
        obstacles: &[MovingObstacle],
    ) -> Plan {
        self.full_horizon = true;
        let plan = self.plan_among(ego, obstacles);
        self.full_horizon = false;
        plan
    }

    /// IA-MPPI among some fixed vessels: `free` (the ego first, then the neighbours that react)
    /// are sampled and planned jointly, as [`Planner::plan`] does; every obstacle moves along its
    /// given trajectory whatever they do, as in [`Planner::plan_among`]. With no obstacles it is
    /// `plan(free)`, with only the ego free `plan_among`. The plan lists the free vessels, then
    /// the obstacles (those with a trajectory: one without any is left out).
    pub fn plan_mixed(&mut self, free: &[PlanAgent], obstacles: &[MovingObstacle]) -> Plan {
        let mut out = Plan::empty();
        self.plan_mixed_into(free, obstacles, &mut out);
        out
    }

    /// [`Planner::plan_mixed`] into `out`, reusing its buffers as [`Planner::plan_into`] does.
    pub fn plan_mixed_into(
        &mut self,
        free: &[PlanAgent],
        obstacles: &[MovingObstacle],
        out: &mut Plan,
    ) {
        if free.is_empty() {
            // Nothing to sample (an obstacle must not become the ego): no agents.
            return self.plan_with_fixed(&[], &[], out);
        }
        self.plan_with_fixed(free, obstacles, out);
    }

    fn plan_with_fixed(
        &mut self,
        free: &[PlanAgent],
        obstacles: &[MovingObstacle],
        out: &mut Plan,
    ) {
        let t0 = Instant::now();
        // The planned system: the free vessels, then the obstacles that have a trajectory.
        let mut agents = std::mem::take(&mut self.agents);
        agents.clear();
        agents.extend_from_slice(free);
        if !free.is_empty() {
            agents.extend(obstacles.iter().filter_map(|o| {
                o.states.first().map(|first| PlanAgent {
                    id: o.id,
                    state: *first,
                    goal: o.goal,
                    goal_estimated: true,
                    class: o.class,
                    passing: false,
                })
            }));
        }
        if let Err(e) = self.try_plan(&agents, obstacles, t0, out) {
            self.priors.clear();
            out.command = [0.0; 4];
            out.resize_agents(agents.len());
            for (p, a) in out.agents.iter_mut().zip(&agents) {
                p.id = a.id;
                p.goal = a.goal;
                p.inputs.clear();
                p.trajectory.clear();
                p.trajectory.push(a.state);
            }
            out.costs.clear();
            out.total_cost = f64::NAN;
            out.min_sample_cost = f64::NAN;
            out.effective_samples = 0.0;
            out.timings = PlanTimings {
                total_ms: ms(t0),
                ..Default::default()
            };
            out.failure = Some(e);
        }
        self.agents = agents;
    }

    fn try_plan(
        &mut self,
        agents: &[PlanAgent],
        obstacles: &[MovingObstacle],
        t_start: Instant,
        out: &mut Plan,
    ) -> Result<(), PlanError> {
        if agents.is_empty() {
            return Err(PlanError::NoAgents);
        }
        for a in agents {
            if !a.state.is_finite() {
                return Err(PlanError::NonFiniteState {
                    agent: a.id,
                    state: a.state.as_array(),
                });
            }
            if !a.goal.is_finite() {
                return Err(PlanError::NonFiniteGoal { agent: a.id });
            }
        }
        let n = agents.len();
        self.ensure_buffers(n);
        let mut system = std::mem::take(&mut self.system);
        self.system_info(agents, &mut system);
        let n_fixed = obstacles.iter().filter(|o| !o.states.is_empty()).count();
        let n_free = n - n_fixed.min(n - 1);
        let tracks = obstacles.iter().filter(|o| !o.states.is_empty());
        for (o, a) in tracks.clone().zip(&agents[n_free..]) {
            if let Some(q) = o.states.iter().find(|q| !q.is_finite()) {
                self.system = system;
                return Err(PlanError::NonFiniteState {
                    agent: a.id,
                    state: q.as_array(),
                });
            }
        }
        system.n_free = n_free;
        self.stand_on_until(&mut system);
        // Each fixed track rewritten in place (the buffers are reused call after call).
        system.fixed.resize_with(n - n_free, Vec::new);
        for (lanes, o) in system.fixed.iter_mut().zip(tracks) {
            lanes.clear();
            lanes.extend(o.states.iter().map(LaneState::of));
        }
        // Kept between calls (taken out while `iterate` borrows the planner).
        let mut starts = std::mem::take(&mut self.starts);
        starts.clear();
        starts.extend(agents.iter().map(|a| a.state));
        self.load_prior(agents);
        self.iteration += 1;

        let pool = self.pool.take();
        let result = match &pool {
            Some(p) => p.install(|| self.iterate(&system, &starts)),
            None => self.iterate(&system, &starts),
        };
        self.pool = pool;
        let (timings, s_min, ess) = match result {
            Ok(r) => r,
            Err(e) => {
                self.starts = starts;
                self.system = system;
                return Err(e);
            }
        };

        // Warm start for the next call: U* shifted by one step, the last input repeated.
        let (t_steps, nc) = (self.config.n_steps, 4 * n);
        // (Each vessel's sequence rewritten in place: the buffers are reused call after call.)
        self.priors.truncate(n);
        self.priors.resize_with(n, || (0, Vec::new()));
        let prior_flat = &self.prior_flat;
        for (a, (ag, (id, seq))) in agents.iter().zip(self.priors.iter_mut()).enumerate() {
            *id = ag.id;
            seq.clear();
            seq.extend((0..t_steps).map(|t| {
                let ts = (t + 1).min(t_steps - 1);
                std::array::from_fn(|c| prior_flat[ts * nc + a * 4 + c])
            }));
        }
        let t_opt = Instant::now();
        self.optimal_rollout(&system, &starts, agents, out);
        self.starts = starts;
        self.system = system;
        out.total_cost = out.costs.iter().map(|c| c.value).sum();
        let mut timings = timings;
        timings.update_ms += ms(t_opt);
        timings.total_ms = ms(t_start);
        out.command = out.agents[0].inputs[0];
        out.min_sample_cost = s_min;
        out.effective_samples = ess;
        out.timings = timings;
        out.failure = None;
        Ok(())
    }

    /// Fills `system.pair_until`: a planned stand-on vessel under way (at half the reference
    /// speed or more) counts a fixed give-way vessel that is not coming up from astern only
    /// `stand_on_react_s` ahead ([`CostConfig::stand_on_react_s`]; not in a full-horizon plan,
    /// nor with the inland rules).
    fn stand_on_until(&self, system: &mut SystemInfo) {
        system.pair_until.clear();
        let react = self.cost_config.stand_on_react_s;
        // With the inland rules on, who gives way follows class and fairway, and a vessel
        // leaving a side canal would become COLREG's stand-on vessel as it enters the main canal:
        // it counts the whole horizon there.
        if react <= 0.0
            || self.full_horizon
            || self.cost_config.inland.enabled
            || system.n_free == system.agents.len()
        {
            return;
        }
        let cut = (react / self.config.dt_s).round() as usize;
        system.pair_until.resize(system.pairs.len(), usize::MAX);
        // Only a stand-on vessel under way, at half the reference speed or more (one crawling,
        // at a bridge say, has to see the whole horizon to get out of the way in time), and a
        // give-way vessel not more than 22.5° abaft its beam by its course over the ground: one
        // coming up from astern is overtaking it (COLREG rule 13) — a hull moving sideways or a
        // turn can make that look like a crossing by headings, and astern is where a vessel
        // that does not give way runs into it (mixed traffic, seed 2: BG-000, BG-002).
        let sin_abaft = 22.5f32.to_radians().sin();
        let clear_astern = |j: &AgentInfo, i: &AgentInfo| {
            let [vx, vy] = j.start_velocity;
            let v = vx.hypot(vy);
            let (rx, ry) = (i.start[0] - j.start[0], i.start[1] - j.start[1]);
            v >= 0.5 * system.v_ref && vx * rx + vy * ry > -sin_abaft * v * rx.hypot(ry)
        };
        for c in &system.crossings {
            if c.stand_on < system.n_free
                && c.give_way >= system.n_free
                && clear_astern(&system.agents[c.stand_on], &system.agents[c.give_way])
            {
                let key = (c.stand_on.min(c.give_way), c.stand_on.max(c.give_way));
                if let Some(p) = system.pairs.iter().position(|&q| q == key) {
                    system.pair_until[p] = cut;
                }
            }
        }
    }

    /// The weight of sailing backwards of a vessel with `footprint` in state `q`:
    /// `reversing_narrow` when it is moving astern (by more than 0.05 m/s) where its clearance is
    /// less than its footprint's reach plus the static margin, so that it cannot turn;
    /// `reversing` otherwise.
    fn reversing_of(&self, q: &VesselState, footprint: &Footprint) -> f32 {
        let c = &self.cost_config;
        let Some(narrow) = c.reversing_narrow else {
            return c.reversing as f32;
        };
        let surge = q.vx * q.heading.cos() + q.vy * q.heading.sin();
        let room = footprint.reach() + c.static_margin_m as f32;
        if surge < -0.05 && self.field.at(q.x as f32, q.y as f32) < room {
            narrow as f32
        } else {
            c.reversing as f32
        }
    }

    /// The planned system's description, rewritten in `system` (its buffers reused).
    fn system_info(&self, agents: &[PlanAgent], system: &mut SystemInfo) {
        system.agents.clear();
        system.agents.extend(agents.iter().map(|a| {
            let q = a.state;
            let goal = [a.goal.x as f32, a.goal.y as f32];
            let start = [q.x as f32, q.y as f32];
            // Each vessel with its own hull: the collision and static terms, and whether it has
            // room to turn.
            let footprint = Footprint::of_hull(a.class.length_m, a.class.beam_m);
            AgentInfo {
                id: a.id,
                goal,
                start,
                start_heading: [q.heading.cos() as f32, q.heading.sin() as f32],
                start_velocity: [q.vx as f32, q.vy as f32],
                goal_distance0: (goal[0] - start[0]).hypot(goal[1] - start[1]).max(
                    if a.goal_estimated {
                        self.tracking_floor_m
                    } else {
                        1.0
                    },
                ),
                priority: a.class.priority(),
                half_length: 0.5 * a.class.length_m as f32,
                half_beam: 0.5 * a.class.beam_m as f32,
                footprint,
                passing: a.passing,
                fairway: self
                    .inland
                    .as_ref()
                    .and_then(|f| f.fairway(start[0], start[1])),
                reversing: self.reversing_of(&q, &footprint),
            }
        }));
        let n = agents.len();
        system.pairs.clear();
        system
            .pairs
            .extend((0..n).flat_map(|i| ((i + 1)..n).map(move |j| (i, j))));
        system.crossings = find_crossings(&system.agents, &self.cost_config);
        find_yields(&system.agents, &self.cost_config, &mut system.yields);
        override_crossings(&mut system.crossings, &system.yields);
        find_overtakes(
            &system.agents,
            &self.field,
            &self.cost_config,
            &mut system.overtakes,
        );
        find_head_on_into(
            &system.agents,
            &system.pairs,
            &self.cost_config,
            &mut system.head_on,
        );
        system.v_ref = self.v_ref;
        system.dt = self.config.dt_s as f32;
        system.n_free = n;
    }

    /// Fills `prior_flat[t · 4N + 4a + c]` from the stored warm starts; a vessel new to the
    /// planned system starts from the thrust that holds its current velocity (zero at rest), so
    /// that the unperturbed sample of a neighbour met at cruise does not brake.
    fn load_prior(&mut self, agents: &[PlanAgent]) {
        let nc = 4 * agents.len();
        for (a, ag) in agents.iter().enumerate() {
            match self.priors.iter().find(|(id, _)| *id == ag.id) {
                Some((_, seq)) => {
                    for (t, u) in seq.iter().enumerate().take(self.config.n_steps) {
                        self.prior_flat[t * nc + a * 4..t * nc + a * 4 + 4].copy_from_slice(u);
                    }
                }
                None => {
                    let hold = holding_thrust(&self.params, &ag.state).map(|u| u as f32);
                    for t in 0..self.config.n_steps {
                        self.prior_flat[t * nc + a * 4..t * nc + a * 4 + 4].copy_from_slice(&hold);
                    }
                }
            }
        }
    }

    /// Noise, rollouts, weights and the weighted average; leaves U* in `prior_flat`.
    fn iterate(
        &mut self,
        system: &SystemInfo,
        starts: &[VesselState],
    ) -> Result<(PlanTimings, f64, f64), PlanError> {
        let mut timings = PlanTimings::default();
        // 1–2. Per block: its noise on knots, then the rollouts and costs.
        // The scales are kept between calls (taken out while the blocks borrow them).
        let (mut sigma, mut needed) = (
            std::mem::take(&mut self.sigma),
            std::mem::take(&mut self.needed),
        );
        noise_scales(&self.config, system, &mut sigma, &mut needed);
        let noise_for = NoiseSource {
            iter_seed: splitmix(self.config.seed ^ splitmix(self.iteration)),
            sigma: &sigma,
            needed: &needed,
            k_total: self.config.n_samples,
        };
        let t_roll = Instant::now();
        timings.noise_ms = self.rollouts(system, starts, &noise_for);
        timings.rollout_ms = (ms(t_roll) - timings.noise_ms).max(0.0);
        // 3. Weights, in f64.
        let t_upd = Instant::now();
        let (s_min, inv_eta, ess) = self.weigh()?;
        // 4. U* = Σ w_k Ũ_k / η.
        self.weighted_average(system, &noise_for, inv_eta);
        timings.update_ms = ms(t_upd);
        (self.sigma, self.needed) = (sigma, needed);
        Ok((timings, s_min, ess))
    }

    /// Steps 1–2 of an iteration: every block's noise (drawn into the worker thread's scratch,
    /// so it stays in cache: `noise[knot][channel][lane]`), its rollouts and their costs into
    /// `costs`; returns the noise time per thread, ms.
    fn rollouts(
        &mut self,
        system: &SystemInfo,
        starts: &[VesselState],
        noise_for: &NoiseSource<'_>,
    ) -> f64 {
        let cfg = &self.config;
        let (b, n_steps) = (cfg.block_lanes(), cfg.n_steps);
        let k_total = cfg.n_samples;
        let interval = cfg.noise_knot_interval;
        let noise_ns = AtomicU64::new(0);
        let max_u = self.model.max_thrust;
        let dt = cfg.dt_s as f32;
        let sequential = cfg.n_threads == 1;
        let threads = if sequential {
            1
        } else {
            rayon::current_num_threads().max(1)
        };
        let n_pairs = system.pairs.len();
        // The last block holds what is left of the lanes (`PlannerConfig::sample_lanes`).
        let last = cfg.last_block_lanes();
        while self.scratch.len() < 2 * threads {
            let lanes = if self.scratch.len().is_multiple_of(2) {
                b
            } else {
                last
            };
            self.scratch.push(Padded(Mutex::new(BlockScratch::new(
                system.n_agents(),
                n_pairs,
                lanes,
            ))));
        }
        let prior = &self.prior_flat;
        let terms = &self.terms;
        let shared = Shared::of(
            &self.model,
            system,
            &self.field,
            self.inland.as_deref(),
            &self.cost_config,
            dt,
        );
        let scratch = &self.scratch;
        let block = |(blk, cost): (usize, &mut [f32])| {
            // Two scratches per worker thread, one for each block size; the locks are never
            // contended.
            let worker = if sequential {
                0
            } else {
                rayon::current_thread_index().unwrap_or(0) % (scratch.len() / 2)
            };
            let slot = 2 * worker + usize::from(cost.len() != b);
            let mut guard = scratch[slot].0.lock().unwrap_or_else(|e| e.into_inner());
            let sc = &mut *guard;
            let t_n = Instant::now();
            noise_for.block(blk * b, cost.len(), &mut sc.noise);
            noise_ns.fetch_add(t_n.elapsed().as_nanos() as u64, Ordering::Relaxed);
            sc.lanes.reset(starts);
            cost.fill(0.0);
            for t in 0..n_steps {
                shared.advance_sampled(sc, t, prior, interval, max_u, |ctx| {
                    for term in terms.iter() {
                        term.add(ctx, cost);
                    }
                });
            }
            for (l, c) in cost.iter_mut().enumerate() {
                if blk * b + l >= k_total || !c.is_finite() {
                    *c = f32::INFINITY;
                }
            }
        };
        if sequential {
            self.costs.chunks_mut(b).enumerate().for_each(block);
        } else {
            self.costs.par_chunks_mut(b).enumerate().for_each(block);
        }
        noise_ns.load(Ordering::Relaxed) as f64 * 1e-6 / threads as f64
    }

    /// Step 3: the weights `w_k = exp(−(S_k − S_min)/λ)` in f64; returns `S_min`, `1/η` and the
    /// effective sample size.
    fn weigh(&mut self) -> Result<(f64, f64, f64), PlanError> {
        let s_min = self.costs.iter().copied().fold(f32::INFINITY, f32::min) as f64;
        if !s_min.is_finite() {
            return Err(PlanError::NoFiniteSample);
        }
        let inv_lambda = 1.0 / self.config.lambda;
        let mut eta = 0.0;
        for (w, c) in self.weights.iter_mut().zip(&self.costs) {
            *w = if c.is_finite() {
                (-(*c as f64 - s_min) * inv_lambda).exp()
            } else {
                0.0
            };
            eta += *w;
        }
        let inv_eta = 1.0 / eta;
        let ess = 1.0
            / self
                .weights
                .iter()
                .map(|w| (w * inv_eta).powi(2))
                .sum::<f64>();
        Ok((s_min, inv_eta, ess))
    }

    /// Step 4: U* = Σ w_k Ũ_k / η over the clamped sampled inputs, into `prior_flat`. Samples
    /// with w_k < 1e-10 (relative to the best, w = 1) are skipped: together they weigh
    /// < K·1e-10, and with them gone the sum runs over a few hundred samples, sequentially, in
    /// index order (deterministic).
    fn weighted_average(&mut self, system: &SystemInfo, noise_for: &NoiseSource<'_>, inv_eta: f64) {
        let nc = 4 * system.n_agents();
        let (n_steps, interval) = (self.config.n_steps, self.config.noise_knot_interval);
        let max_u = self.model.max_thrust;
        let sum = &mut self.partial[..n_steps * nc];
        sum.fill(0.0);
        // Buffers kept between calls, so that the update allocates nothing once warm.
        let weights = &self.weights;
        let weighted = &mut self.weighted;
        weighted.clear();
        weighted.extend((0..weights.len()).filter(|&k| weights[k] >= 1e-10));
        let per_sample = noise_for.sigma.len();
        let nz = &mut self.sample_noise;
        nz.clear();
        nz.resize(per_sample, 0.0);
        // Their noise again, from their own streams (the same values their rollouts used), 16
        // samples at a time; then each sample's sum in index order.
        for group in weighted.chunks(crate::noise::MAX_LANES) {
            let sc = &mut self.single;
            noise_for.samples(group, &mut sc.noise);
            for (l, &k) in group.iter().enumerate() {
                let w = self.weights[k];
                for (i, v) in nz.iter_mut().enumerate() {
                    *v = sc.noise.values[i * crate::noise::MAX_LANES + l];
                }
                for t in 0..n_steps {
                    let q = t / interval;
                    let alpha = (t % interval) as f32 / interval as f32;
                    // Each step's channels as slices of exactly `nc`: no bounds checks, so the loop
                    // vectorises.
                    let (n0, n1) = (&nz[q * nc..(q + 1) * nc], &nz[(q + 1) * nc..(q + 2) * nc]);
                    let prior = &self.prior_flat[t * nc..(t + 1) * nc];
                    let sum = &mut sum[t * nc..(t + 1) * nc];
                    for ch in 0..nc {
                        let u = sampled_input(prior[ch], n0[ch], n1[ch], alpha, max_u);
                        sum[ch] += w * u as f64;
                    }
                }
            }
        }
        for (p, s) in self.prior_flat.iter_mut().zip(sum.iter()) {
            *p = (s * inv_eta) as f32;
        }
    }

    /// Rolls out U* (in `prior_flat`) once, recording trajectories and the cost of every term
    /// into `out` (its buffers reused).
    fn optimal_rollout(
        &mut self,
        system: &SystemInfo,
        starts: &[VesselState],
        agents: &[PlanAgent],
        out: &mut Plan,
    ) {
        let n = agents.len();
        let nc = 4 * n;
        let dt = self.config.dt_s as f32;
        let n_steps = self.config.n_steps;
        let shared = Shared::of(
            &self.model,
            system,
            &self.field,
            self.inland.as_deref(),
            &self.cost_config,
            dt,
        );
        let terms = &self.terms;
        let sc = &mut self.single;
        sc.lanes.reset(starts);
        let per_term = &mut self.per_term;
        per_term.clear();
        per_term.resize(terms.len(), 0.0);
        out.resize_agents(n);
        for (plan, a) in out.agents.iter_mut().zip(agents) {
            plan.id = a.id;
            plan.goal = a.goal;
            plan.inputs.clear();
            plan.inputs.reserve(n_steps);
            plan.trajectory.clear();
            plan.trajectory.reserve(n_steps + 1);
            plan.trajectory.push(a.state);
        }
        for t in 0..n_steps {
            for (a, plan) in out.agents.iter_mut().enumerate() {
                let u: [f32; 4] = std::array::from_fn(|c| self.prior_flat[t * nc + a * 4 + c]);
                for (c, v) in u.iter().enumerate() {
                    sc.inputs[c][a] = *v;
                }
                plan.inputs.push(u.map(f64::from));
            }
            shared.advance(sc, t, |ctx| {
                for (term, acc) in terms.iter().zip(per_term.iter_mut()) {
                    let mut c = [0.0f32];
                    term.add(ctx, &mut c);
                    *acc += c[0] as f64;
                }
            });
            for (a, plan) in out.agents.iter_mut().enumerate() {
                let l = &sc.lanes;
                plan.trajectory.push(VesselState {
                    x: l.x[a] as f64,
                    y: l.y[a] as f64,
                    heading: l.psi[a] as f64,
                    vx: l.vx[a] as f64,
                    vy: l.vy[a] as f64,
                    yaw_rate: l.r[a] as f64,
                });
            }
        }
        out.costs.clear();
        out.costs
            .extend(terms.iter().zip(per_term.iter()).map(|(t, v)| TermCost {
                name: t.name(),
                value: *v,
            }));
    }
}

/// What every horizon step of every block reads.
struct Shared<'a> {
    model: &'a ModelF32,
    system: &'a SystemInfo,
    field: &'a PlannerField,
    inland: Option<&'a InlandField>,
    config: &'a CostConfig,
    dt: f32,
}

impl<'a> Shared<'a> {
    fn of(
        model: &'a ModelF32,
        system: &'a SystemInfo,
        field: &'a PlannerField,
        inland: Option<&'a InlandField>,
        config: &'a CostConfig,
        dt: f32,
    ) -> Self {
        Self {
            model,
            system,
            field,
            inland,
            config,
            dt,
        }
    }

    /// Steps a block whose inputs for step `t` are set, fills the pair intermediates, and hands the
    /// step's context to `score`.
    fn advance(&self, sc: &mut BlockScratch, t: usize, score: impl FnOnce(&StepContext<'_>)) {
        let lanes = sc.lanes.lanes;
        step_first_lanes(
            self.model,
            &mut sc.lanes,
            &sc.inputs,
            self.dt,
            self.system.n_free * lanes,
        );
        self.after_step(sc, t, score);
    }

    /// [`Self::advance`] with the sampled inputs of step `t` (the prior `prior[t · nc ..]` plus
    /// the block's knot noise, interpolated and clamped) computed in the model's loop.
    fn advance_sampled(
        &self,
        sc: &mut BlockScratch,
        t: usize,
        prior: &[f32],
        interval: usize,
        max_u: f32,
        score: impl FnOnce(&StepContext<'_>),
    ) {
        let nc = 4 * self.system.n_agents();
        let inputs = KnotInputs {
            noise: &sc.noise.values,
            prior: &prior[t * nc..(t + 1) * nc],
            q: t / interval,
            alpha: (t % interval) as f32 / interval as f32,
            max_u,
        };
        step_first_lanes_sampled(
            self.model,
            &mut sc.lanes,
            &inputs,
            self.dt,
            self.system.n_free,
        );
        self.after_step(sc, t, score);
    }

    /// The fixed vessels' states, the pair geometry and the costs of the step just taken.
    fn after_step(&self, sc: &mut BlockScratch, t: usize, score: impl FnOnce(&StepContext<'_>)) {
        for a in self.system.n_free..self.system.n_agents() {
            let Some(v) = self.system.fixed_state(a, t + 1) else {
                continue;
            };
            // After the first step the lanes hold the state after t steps (the model moves only
            // the sampled agents): where the track holds it, there is nothing new to write.
            if t > 0
                && self
                    .system
                    .fixed_state(a, t)
                    .is_some_and(|p| p.same_bits(v))
            {
                continue;
            }
            sc.lanes.set_agent_to(a, v);
        }
        compute_agents(self.system, &sc.lanes, &mut sc.agents);
        compute_pairs(self.system, &sc.lanes, &mut sc.pairs);
        score(&StepContext {
            t,
            time_s: (t + 1) as f32 * self.dt,
            state: &sc.lanes,
            agents: &sc.agents,
            pairs: &sc.pairs,
            system: self.system,
            field: self.field,
            inland: self.inland,
            config: self.config,
        });
    }
}

/// Keeps each worker's scratch on cache lines of its own: the hot loop reads the scratch's vector
/// headers all the time, and a neighbour writing next to them would evict them from this core.
#[derive(Debug)]
#[repr(align(128))]
struct Padded<T>(T);

/// The ego (first) and every other vessel within `radius_m` of it, nearest first.
pub fn select_system(ego: &PlanAgent, others: &[PlanAgent], radius_m: f64) -> Vec<PlanAgent> {
    let (mut near, mut out) = (Vec::new(), Vec::new());
    select_system_into(ego, others, radius_m, &mut near, &mut out);
    out
}

/// [`select_system`] into `out`, with `near` as its sorting buffer (both reused).
pub fn select_system_into(
    ego: &PlanAgent,
    others: &[PlanAgent],
    radius_m: f64,
    near: &mut Vec<(f64, PlanAgent)>,
    out: &mut Vec<PlanAgent>,
) {
    let p = ego.state.position();
    near.clear();
    near.extend(
        others
            .iter()
            .filter(|o| o.id != ego.id)
            .map(|o| (o.state.position().distance(p), *o))
            .filter(|(d, _)| *d <= radius_m),
    );
    // Unstable: no buffer, and no two entries compare equal (the ids differ).
    near.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.id.cmp(&b.1.id)));
    out.clear();
    out.push(*ego);
    out.extend(near.iter().map(|(_, o)| *o));
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The noise scales of one sample's knots (`σ·√ν` per channel; none for fixed agents' channels,
/// which the model never steps: their states come from their tracks) and, when some agents are
/// fixed, which Box–Muller pairs are needed: decoupled planning samples only the first `n_free`
/// vessels, and the pairs whose two values both belong to fixed ones are not transformed in the
/// blocks (the weighted update draws every value again, `NoiseSource::samples`).
fn noise_scales(
    cfg: &PlannerConfig,
    system: &SystemInfo,
    sigma: &mut Vec<f32>,
    needed: &mut Vec<bool>,
) {
    let nc = 4 * system.n_agents();
    let std_scale = cfg.nu.sqrt();
    let per_sample = cfg.n_knots() * nc;
    sigma.clear();
    sigma.extend((0..per_sample).map(|i| {
        if (i % nc) / 4 < system.n_free {
            (cfg.sigma_n[(i % nc) % 4] * std_scale) as f32
        } else {
            0.0
        }
    }));
    needed.clear();
    if system.n_free < system.n_agents() {
        pairs_needed_into(per_sample, |v| (v % nc) / 4 < system.n_free, needed);
    }
}
