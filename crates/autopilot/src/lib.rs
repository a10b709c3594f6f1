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

use gracht_experiments::ExperimentError;
use gracht_experiments::episode::{HISTORY_S, NavigatorSpec, navigator_for};
use gracht_experiments::methods::{Method, PredictorOptions};
use gracht_mppi::defence::DefenceReport;
use gracht_mppi::goals::follower_goal;
use gracht_mppi::navigator::{NavScene, Navigator, SeenVessel};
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
    /// The local goal the ego steered for (on its route).
    pub local_goal: Vec2,
    /// The ego's planned trajectory: the current state, then one state per planner step.
    pub planned: Vec<VesselState>,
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
        let parsed =
            Method::parse_with(method, &config.predictors).map_err(|e| AutopilotError::Method {
                method: method.into(),
                message: e.to_string(),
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
        let params: Vec<VesselParams> = obs
            .neighbours
            .iter()
            .map(|n| VesselParams {
                length_m: n.length_m.unwrap_or(self.params.length_m),
                beam_m: n.beam_m.unwrap_or(self.params.beam_m),
                ..self.params.clone()
            })
            .collect();
        let mut seen = Vec::with_capacity(obs.neighbours.len() + 1);
        seen.push(SeenVessel {
            id: own_id,
            state: obs.own,
            params: &self.params,
            active: true,
            autonomous: true,
            local_goal: Some(own_goal),
        });
        for (n, p) in obs.neighbours.iter().zip(&params) {
            seen.push(SeenVessel {
                id: n.id,
                state: n.state,
                params: p,
                active: true,
                autonomous: n.autonomous,
                local_goal: n.local_goal,
            });
        }
        let histories: Vec<AgentHistory> = seen
            .iter()
            .map(|v| AgentHistory {
                id: v.id,
                states: self.tracks.get(&v.id).cloned().unwrap_or_default(),
            })
            .collect();
        let scene = NavScene {
            map: &self.map,
            time_s: now,
            vessels: &seen,
            histories: &histories,
        };
        let step = self.navigator.step_scene(&scene, None)?;
        let Some(step) = step else {
            return Err(AutopilotError::Config(
                "the ego is not in its own scene".into(),
            ));
        };
        let cooperation: BTreeMap<AgentId, (f64, bool)> = step
            .cooperation
            .iter()
            .map(|(id, p, joint)| (*id, (*p, *joint)))
            .collect();
        let neighbours = step
            .estimated
            .iter()
            .map(|(id, goal)| NeighbourPlan {
                id: *id,
                estimated_goal: *goal,
                planned: step
                    .plan
                    .agents
                    .iter()
                    .find(|a| a.id == *id)
                    .map(|a| a.trajectory.clone())
                    .unwrap_or_default(),
                cooperation: cooperation.get(id).copied(),
            })
            .collect();
        let planned = step
            .plan
            .agents
            .first()
            .map(|a| a.trajectory.clone())
            .unwrap_or_default();
        Ok(Command {
            thrust: step.command,
            local_goal: step.goal,
            planned,
            neighbours,
            defence: step.defence,
            arrived,
            step_ms: t0.elapsed().as_secs_f64() * 1e3,
            failure: step.plan.failure.as_ref().map(|e| e.to_string()),
        })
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
        let mut ids = std::collections::BTreeSet::new();
        for (i, n) in obs.neighbours.iter().enumerate() {
            if n.id == self.config.own_id {
                return Err(bad(format!(
                    "neighbours[{i}] has the ego's id {} (AutopilotConfig::own_id)",
                    n.id
                )));
            }
            if !ids.insert(n.id) {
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
