//! # gracht as a library: an autopilot for a boat of your own
//!
//! gracht's planners usually sail inside its own simulator. This crate is the way in for a robot
//! stack (ROS 2, a Python binding, your own loop): give the [`Autopilot`] what your boat knows at
//! each control step — its own state, the neighbours your tracker sees, the time — and it gives
//! back the thrusts to apply, with the plan behind them. Everything else a step needs lives inside
//! it: the global route to the goal, the neighbours' recent tracks for the predictor, the warm
//! start of the sampling planner, the estimates of who cooperates.
//!
//! ```
//! use gracht_autopilot::{Autopilot, AutopilotConfig, Neighbour, Observation};
//! use gracht_world::{Vec2, VesselState, load_shipped};
//!
//! let map = load_shipped("prinsengracht", None)?;
//! // A small planner for the example; the default is the paper's K = 4500, T = 100.
//! let mut config = AutopilotConfig::default();
//! config.planner.n_samples = 64;
//! let mut pilot = Autopilot::new(map, None, "ia-mppi-cvm", config)?;
//! let own = VesselState::at_rest(Vec2::new(10.0, 38.0), 0.0);
//! pilot.set_goal(own.position(), Vec2::new(66.0, 34.0))?;
//! let obs = Observation {
//!     time_s: 0.0,
//!     own,
//!     neighbours: vec![Neighbour::seen(7, VesselState::at_rest(Vec2::new(37.0, 60.0), -1.57))],
//! };
//! let command = pilot.step(&obs)?;
//! assert_eq!(command.thrust.len(), 4);
//! assert!(command.failure.is_none());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## The loop
//!
//! 1. [`Autopilot::new`]: the map (a shipped one, [`gracht_world::resolve_map`] for a file of your
//!    own), the boat ([`gracht_world::VesselParams`]: a preset or your own hull and thrusters;
//!    `None` takes the map's preset), the method and the planner's settings.
//! 2. [`Autopilot::set_goal`] plans a route over the map from where the boat is to the goal, or
//!    [`Autopilot::set_route`] takes waypoints of your own.
//! 3. At every control step (the planner's `dt_s`, 0.1 s by default), [`Autopilot::step`] with an
//!    [`Observation`]; apply [`Command::thrust`] (N per thruster: port surge, starboard surge,
//!    bow sway, stern sway). Observations need not come at exactly `dt_s`; the predictor reads
//!    the neighbours' tracks by their time stamps.
//! 4. In a real-time loop, keep one [`Command`] (and one [`Observation`]) and call
//!    [`Autopilot::step_into`]: once warmed up (a few steps, as the scene's size settles) a step
//!    allocates nothing, with the planner on the calling thread — with the learned predictor
//!    only when its embedding cache grows as the boats enter new map cells.
//!
//! ## Methods
//!
//! The names of `gracht run --method`, without `centralized` (an autopilot plans its own boat):
//! `ia-mppi-lbm` (recommended: cooperation-aware IA-MPPI with the learned predictor and the last
//! line of defence), `ia-mppi-cvm` (constant-velocity forecasts), `ia-mppi-comm` (the goals that
//! communicating neighbours send, [`Neighbour::local_goal`]), the paper's joint IA-MPPI
//! `ia-mppi-joint-*`, `ca-mppi-*` (cooperation-aware without the defence) and decoupled MPPI
//! `mppi-cvm`, `mppi-lbm`.
//!
//! ## What you get back
//!
//! A [`Command`]: the thrusts, the ego's planned trajectory over the horizon, the local goal it
//! steered for, for each neighbour its estimated local goal, its planned trajectory when it was
//! planned jointly and its estimated cooperation, whether the last line of defence fired, the
//! time the step took, and the planner's failure if it had one (then the thrusts are zero: a
//! safe stop, never a guess).

pub mod simulation;

use gracht_experiments::ExperimentError;
use gracht_experiments::episode::{HISTORY_S, NavigatorSpec, navigator_for};
use gracht_experiments::methods::{Method, PredictorOptions};
use gracht_mppi::defence::DefenceReport;
use gracht_mppi::goals::follower_goal;
use gracht_mppi::navigator::{NavScene, NavStep, Navigator, SeenVessel};
use gracht_mppi::{CostConfig, PlanError, PlannerConfig};
use gracht_world::predict::AgentHistory;
use gracht_world::{
    AgentId, Map, Route, RouteConfig, RouteFollower, RoutePlanner, Thrust, Vec2, VesselParams,
    VesselState, WorldError,
};
use std::collections::BTreeMap;
use std::time::Instant;

/// What can go wrong; every message names what was wrong with which input.
#[derive(Debug, thiserror::Error)]
pub enum AutopilotError {
    #[error("method `{method}`: {message}")]
    Method { method: String, message: String },
    #[error("autopilot config: {0}")]
    Config(String),
    #[error(transparent)]
    World(#[from] WorldError),
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("observation at {time_s} s: {message}")]
    Observation { time_s: f64, message: String },
    #[error("no goal: call set_goal or set_route before step")]
    NoGoal,
}

impl From<ExperimentError> for AutopilotError {
    fn from(e: ExperimentError) -> Self {
        AutopilotError::Config(e.to_string())
    }
}

/// The planner's settings, the cost terms' weights and which learned model the `-lbm` methods
/// load. The defaults are gracht's (`configs/default.toml`).
#[derive(Clone, Debug, PartialEq)]
pub struct AutopilotConfig {
    pub planner: PlannerConfig,
    pub cost: CostConfig,
    pub predictors: PredictorOptions,
    /// The ego's id in the plans it reports (neighbours must use others).
    pub own_id: AgentId,
    /// The boat has arrived within this distance of its goal, m.
    pub goal_tolerance_m: f64,
}

impl Default for AutopilotConfig {
    fn default() -> Self {
        Self {
            planner: PlannerConfig::default(),
            cost: CostConfig::default(),
            predictors: PredictorOptions::default(),
            own_id: 0,
            goal_tolerance_m: gracht_world::SimConfig::default().goal_tolerance_m,
        }
    }
}

/// A vessel the boat's tracker sees.
#[derive(Clone, Debug, PartialEq)]
pub struct Neighbour {
    /// The tracker's id, stable over time (its track is what the predictor reads).
    pub id: AgentId,
    /// Position (m), heading (rad, counter-clockwise from east), velocity (m/s) and yaw rate
    /// (rad/s) in the map frame, as well as the tracker knows them.
    pub state: VesselState,
    /// Its hull, m (`None`: the ego's own size).
    pub length_m: Option<f64>,
    pub beam_m: Option<f64>,
    /// An autonomous vessel that communicates (trusted to cooperate with `ia-mppi-comm`).
    pub autonomous: bool,
    /// The local goal it communicates, if any.
    pub local_goal: Option<Vec2>,
}

impl Neighbour {
    /// A vessel seen by the tracker only: the ego's size, no communication.
    pub fn seen(id: AgentId, state: VesselState) -> Self {
        Self {
            id,
            state,
            length_m: None,
            beam_m: None,
            autonomous: false,
            local_goal: None,
        }
    }
}

/// What the boat knows at one control step.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// Seconds on any clock that does not go back.
    pub time_s: f64,
    pub own: VesselState,
    pub neighbours: Vec<Neighbour>,
}

/// A neighbour as the ego planned with it.
#[derive(Clone, Debug, PartialEq)]
pub struct NeighbourPlan {
    pub id: AgentId,
    /// The local goal the ego assumed for it (from the forecast, or communicated).
    pub estimated_goal: Vec2,
    /// Its trajectory in the ego's joint plan (empty: it was a fixed obstacle on its forecast).
    pub planned: Vec<VesselState>,
    /// Cooperation-aware methods: the estimated probability that it reacts, and whether it was
    /// planned jointly.
    pub cooperation: Option<(f64, bool)>,
}

/// What to do now, and why.
#[derive(Clone, Debug)]
pub struct Command {
    /// N per thruster: port surge, starboard surge, bow sway, stern sway.
    pub thrust: Thrust,
    /// The local goal the ego steered for (on its route, or — overtaking — on the passing lane).
    pub local_goal: Vec2,
    /// The neighbour it is overtaking (`[planner.overtake]` in its config; `gracht_mppi::overtake`).
    pub overtaking: Option<AgentId>,
    /// The ego's planned trajectory: the current state, then one state per planner step.
    pub planned: Vec<VesselState>,
    /// The thrusts of the plan, one per planner step (`planned_thrust[0] == thrust` unless the
    /// planner failed): what a loop that misses its next deadline can go on applying.
    pub planned_thrust: Vec<Thrust>,
    /// The neighbours within the sensing radius, as planned with.
    pub neighbours: Vec<NeighbourPlan>,
    /// The last line of defence, when it fired this step.
    pub defence: Option<DefenceReport>,
    /// Within the goal tolerance of the route's end.
    pub arrived: bool,
    /// Wall time of this step, ms (forecasts, planning, defence).
    pub step_ms: f64,
    /// The planner's failure, if it had one: then `thrust` is zero.
    pub failure: Option<String>,
}

impl Command {
    /// A command with nothing in it, for [`Autopilot::step_into`] to fill.
    pub fn empty() -> Self {
        Self {
            thrust: [0.0; 4],
            local_goal: Vec2::new(0.0, 0.0),
            overtaking: None,
            planned: Vec::new(),
            planned_thrust: Vec::new(),
            neighbours: Vec::new(),
            defence: None,
            arrived: false,
            step_ms: 0.0,
            failure: None,
        }
    }
}

/// The navigator's step as a command, into `command` (its buffers reused).
fn fill_command(step: &NavStep, command: &mut Command) {
    command.thrust = step.command;
    command.local_goal = step.goal;
    command.overtaking = step.overtaking;
    command.planned.clear();
    command.planned_thrust.clear();
    if let Some(a) = step.plan.agents.first() {
        command.planned.extend_from_slice(&a.trajectory);
        command.planned_thrust.extend_from_slice(&a.inputs);
    }
    command.neighbours.truncate(step.estimated.len());
    for (i, (id, goal)) in step.estimated.iter().enumerate() {
        if command.neighbours.len() <= i {
            command.neighbours.push(NeighbourPlan {
                id: *id,
                estimated_goal: *goal,
                planned: Vec::new(),
                cooperation: None,
            });
        }
        let n = &mut command.neighbours[i];
        n.id = *id;
        n.estimated_goal = *goal;
        n.planned.clear();
        if let Some(a) = step.plan.agents.iter().find(|a| a.id == *id) {
            n.planned.extend_from_slice(&a.trajectory);
        }
        n.cooperation = step
            .cooperation
            .iter()
            .find(|(c, _, _)| c == id)
            .map(|(_, p, joint)| (*p, *joint));
    }
    command.defence = step.defence;
    command.failure = step.plan.failure.as_ref().map(|e| e.to_string());
}

/// The planner of one boat; see the [crate documentation](crate).
#[derive(Debug)]
pub struct Autopilot {
    map: Map,
    params: VesselParams,
    config: AutopilotConfig,
    method: String,
    navigator: Navigator,
    follower: Option<RouteFollower>,
    /// Recent states by id, the ego's included, oldest first.
    tracks: BTreeMap<AgentId, Vec<(f64, VesselState)>>,
    last_time_s: Option<f64>,
    /// What a step reuses from the last (`step_into`).
    scratch: Scratch,
}

/// The buffers of [`Autopilot::step_into`].
#[derive(Debug, Default)]
struct Scratch {
    params: Vec<VesselParams>,
    histories: Vec<AgentHistory>,
    /// The scene's vessels; empty between steps (only its buffer is kept).
    seen: Vec<SeenVessel<'static>>,
    nav: Option<NavStep>,
}

/// An empty vector with `v`'s buffer, for borrows of another lifetime: the standard library
/// collects a vector's iterator into the same allocation when the element layouts match.
// (`filter` would keep the element type; it is the lifetime that must change.)
#[allow(clippy::unnecessary_filter_map)]
fn recycle<'a, 'b>(mut v: Vec<SeenVessel<'a>>) -> Vec<SeenVessel<'b>> {
    v.clear();
    v.into_iter().filter_map(|_| None).collect()
}

impl Autopilot {
    /// An autopilot on `map` for a boat `vessel` (`None`: the map's preset) planning with
    /// `method` (see [Methods](crate#methods)).
    pub fn new(
        map: Map,
        vessel: Option<VesselParams>,
        method: &str,
        config: AutopilotConfig,
    ) -> Result<Self, AutopilotError> {
        let params = match vessel {
            Some(p) => p,
            None => VesselParams::preset(&map.vessel)?,
        };
        let parsed = Method::parse_with(method, &config.predictors).map_err(|e| {
            let message = e.to_string();
            // The parser's message may name the method already.
            let prefix = format!("method `{method}`: ");
            AutopilotError::Method {
                method: method.into(),
                message: message
                    .strip_prefix(&prefix)
                    .map(str::to_string)
                    .unwrap_or(message),
            }
        })?;
        let Method::Decentralized {
            name,
            estimator,
            coupling,
            defence,
        } = parsed
        else {
            return Err(AutopilotError::Method {
                method: method.into(),
                message: "`centralized` plans every vessel; an autopilot plans its own boat (use ia-mppi-lbm)".into(),
            });
        };
        let navigator = navigator_for(
            config.own_id,
            &NavigatorSpec {
                estimator: &estimator,
                coupling,
                defence: defence.as_ref(),
            },
            &config.planner,
            &config.cost,
            &params,
            &map,
        )?;
        Ok(Self {
            map,
            params,
            config,
            method: name,
            navigator,
            follower: None,
            tracks: BTreeMap::new(),
            last_time_s: None,
            scratch: Scratch::default(),
        })
    }

    /// The method's name, as parsed (`ia-mppi-lbm`, …).
    pub fn method(&self) -> &str {
        &self.method
    }

    /// The boat it plans for.
    pub fn vessel(&self) -> &VesselParams {
        &self.params
    }

    /// The map it plans on.
    pub fn map(&self) -> &Map {
        &self.map
    }

    /// Plans a route over the map from `from` (where the boat is) to `goal`; fails when the map
    /// has no water route between them for this hull.
    pub fn set_goal(&mut self, from: Vec2, goal: Vec2) -> Result<&Route, AutopilotError> {
        let planner = RoutePlanner::new(&self.map, RouteConfig::for_beam(self.params.beam_m));
        let route = planner.plan(from, goal)?;
        Ok(&self.follower.insert(RouteFollower::new(route)).route)
    }

    /// Follows the waypoints given (at least two, in the map frame), in straight lines.
    pub fn set_route(&mut self, waypoints: Vec<Vec2>) -> Result<&Route, AutopilotError> {
        if waypoints.len() < 2
            || waypoints
                .iter()
                .any(|p| !p.x.is_finite() || !p.y.is_finite())
        {
            return Err(AutopilotError::Config(format!(
                "a route needs at least two finite waypoints (got {})",
                waypoints.len()
            )));
        }
        let route = Route::from_points(waypoints);
        Ok(&self.follower.insert(RouteFollower::new(route)).route)
    }

    /// The route it follows, if any.
    pub fn route(&self) -> Option<&Route> {
        self.follower.as_ref().map(|f| &f.route)
    }

    /// One control step: the thrusts to apply now. An observation is refused (nothing changes)
    /// when its time goes back, a number is not finite, or an id repeats or is the ego's.
    pub fn step(&mut self, obs: &Observation) -> Result<Command, AutopilotError> {
        let mut command = Command::empty();
        self.step_into(obs, &mut command)?;
        Ok(command)
    }

    /// [`Autopilot::step`] into `command`, whose buffers it reuses: kept from step to step, once
    /// warmed up a step allocates nothing (the learned predictor only when its embedding cache
    /// grows; the last line of defence when it acts). On an error `command` is left as it was.
    pub fn step_into(
        &mut self,
        obs: &Observation,
        command: &mut Command,
    ) -> Result<(), AutopilotError> {
        let t0 = Instant::now();
        self.check(obs)?;
        let Some(follower) = self.follower.as_mut() else {
            return Err(AutopilotError::NoGoal);
        };
        follower.update(obs.own.position());
        let arrived =
            obs.own.position().distance(follower.route.goal()) <= self.config.goal_tolerance_m;
        let own_goal = follower_goal(
            &self.map,
            follower,
            &obs.own,
            &self.params,
            &self.config.planner,
        );
        // The tracks: this observation added, what is older than the predictor reads dropped,
        // and vessels not seen for as long forgotten.
        let own_id = self.config.own_id;
        let now = obs.time_s;
        self.record(own_id, now, obs.own);
        for n in &obs.neighbours {
            self.record(n.id, now, n.state);
        }
        self.tracks.retain(|_, t| {
            t.retain(|(ts, _)| *ts >= now - HISTORY_S - 1e-9);
            !t.is_empty()
        });
        self.last_time_s = Some(now);
        // The scene: the ego first, then the neighbours in the observation's order.
        let sc = &mut self.scratch;
        sc.params.clear();
        sc.params
            .extend(obs.neighbours.iter().map(|n| VesselParams {
                length_m: n.length_m.unwrap_or(self.params.length_m),
                beam_m: n.beam_m.unwrap_or(self.params.beam_m),
                ..self.params.clone()
            }));
        let mut seen = recycle(std::mem::take(&mut sc.seen));
        seen.push(SeenVessel {
            id: own_id,
            state: obs.own,
            params: &self.params,
            active: true,
            autonomous: true,
            local_goal: Some(own_goal),
        });
        for (n, p) in obs.neighbours.iter().zip(&sc.params) {
            seen.push(SeenVessel {
                id: n.id,
                state: n.state,
                params: p,
                active: true,
                autonomous: n.autonomous,
                local_goal: n.local_goal,
            });
        }
        sc.histories.truncate(seen.len());
        for (i, v) in seen.iter().enumerate() {
            if sc.histories.len() <= i {
                sc.histories.push(AgentHistory {
                    id: v.id,
                    states: Vec::new(),
                });
            }
            let h = &mut sc.histories[i];
            h.id = v.id;
            h.states.clear();
            if let Some(t) = self.tracks.get(&v.id) {
                h.states.extend_from_slice(t);
            }
        }
        let scene = NavScene {
            map: &self.map,
            time_s: now,
            vessels: &seen,
            histories: &sc.histories,
        };
        let step = sc.nav.get_or_insert_with(|| NavStep::empty(own_id));
        let planned = self.navigator.step_scene_into(&scene, None, step);
        sc.seen = recycle(seen);
        if !planned? {
            return Err(AutopilotError::Config(
                "the ego is not in its own scene".into(),
            ));
        }
        fill_command(step, command);
        command.arrived = arrived;
        command.step_ms = t0.elapsed().as_secs_f64() * 1e3;
        Ok(())
    }

    fn record(&mut self, id: AgentId, t: f64, state: VesselState) {
        let track = self.tracks.entry(id).or_default();
        match track.last_mut() {
            Some(last) if last.0 == t => *last = (t, state),
            _ => track.push((t, state)),
        }
    }

    fn check(&self, obs: &Observation) -> Result<(), AutopilotError> {
        let bad = |message: String| AutopilotError::Observation {
            time_s: obs.time_s,
            message,
        };
        if !obs.time_s.is_finite() {
            return Err(bad("time_s is not finite".into()));
        }
        if let Some(last) = self.last_time_s
            && obs.time_s < last
        {
            return Err(bad(format!("time goes back (the last was {last} s)")));
        }
        if !obs.own.is_finite() {
            return Err(bad(format!("own state is not finite: {:?}", obs.own)));
        }
        for (i, n) in obs.neighbours.iter().enumerate() {
            if n.id == self.config.own_id {
                return Err(bad(format!(
                    "neighbours[{i}] has the ego's id {} (AutopilotConfig::own_id)",
                    n.id
                )));
            }
            // Quadratic, and no allocation: a tracker sees tens of vessels, not thousands.
            if obs.neighbours[..i].iter().any(|m| m.id == n.id) {
                return Err(bad(format!("neighbours[{i}]: id {} repeats", n.id)));
            }
            if !n.state.is_finite() {
                return Err(bad(format!(
                    "neighbours[{i}] (id {}): state is not finite",
                    n.id
                )));
            }
            for (key, v) in [("length_m", n.length_m), ("beam_m", n.beam_m)] {
                if let Some(v) = v
                    && !(v.is_finite() && v > 0.0)
                {
                    return Err(bad(format!(
                        "neighbours[{i}] (id {}): {key} = {v}, expected a positive size",
                        n.id
                    )));
                }
            }
            if let Some(g) = n.local_goal
                && !(g.x.is_finite() && g.y.is_finite())
            {
                return Err(bad(format!(
                    "neighbours[{i}] (id {}): local_goal is not finite",
                    n.id
                )));
            }
        }
        Ok(())
    }
}
