//! Decentralized navigation: every vessel runs its own IA-MPPI over itself and its neighbours,
//! with its own local goal from its route and *estimated* local goals for the others — either
//! communicated (their true local goals) or extracted from a forecast of any [`Predictor`]. Or,
//! decoupled (the paper's MPPI-LBM baseline), its own single-vessel MPPI among the neighbours'
//! forecast trajectories as fixed moving obstacles ([`Planner::plan_among`]).

use crate::cooperation::CooperationEstimator;
use crate::defence::{
    AHEAD_ALONG_COURSE, DefenceConfig, DefenceReport, MANOEUVRES, ahead_along_course,
    canal_track_into, closest_approach_among, constant_turn_track_into,
    constant_velocity_track_into, manoeuvre_track, safer,
};
use crate::error::PlanError;
use crate::goals::{ExtractionConfig, extract_local_goal, forecast_states_into, route_goal};
use crate::optimizer::{Planner, select_system_into};
use crate::overtake::{Other, OvertakeState};
use crate::plan::{MovingObstacle, Plan};
use crate::system::PlanAgent;
use gracht_world::predict::{AgentHistory, Forecast, PredictionScene, Predictor};
use gracht_world::{
    AgentId, ConstantVelocity, Map, Thrust, Vec2, VesselParams, VesselState, World,
};
use std::sync::Arc;

/// The forecast of a neighbour that does not communicate its goal, with `ia-mppi-comm`.
static CONSTANT_VELOCITY: ConstantVelocity = ConstantVelocity { dt_s: 0.4 };

/// How a vessel learns the others' local goals.
#[derive(Clone, Debug)]
pub enum GoalEstimator {
    /// Each neighbour's true local goal (`ia-mppi-comm`).
    Communication,
    /// A forecast from the predictor, then the extraction heuristic (`ia-mppi-cvm`, …).
    Forecast(Arc<dyn Predictor>),
}

impl GoalEstimator {
    /// `comm`, or the predictor's name (`cvm`, …): the suffix of the method names that use it.
    pub fn name(&self) -> &str {
        match self {
            GoalEstimator::Communication => "comm",
            GoalEstimator::Forecast(p) => p.name(),
        }
    }
}

/// One vessel's planning at one step.
#[derive(Clone, Debug)]
pub struct NavStep {
    pub id: AgentId,
    pub command: Thrust,
    /// Its own local goal.
    pub goal: Vec2,
    /// The local goals it assumed for the neighbours it planned with.
    pub estimated: Vec<(AgentId, Vec2)>,
    /// Those neighbours' true local goals (for the Goal DE metric; never used for planning).
    pub truth: Vec<(AgentId, Vec2)>,
    pub plan: Plan,
    /// Cooperation-aware planning ([`Coupling::Adaptive`]): each neighbour within the sensing
    /// radius with its estimated probability of cooperating and whether it was planned jointly
    /// (`true`) or as a fixed obstacle on its forecast; empty for the other couplings.
    pub cooperation: Vec<(AgentId, f64, bool)>,
    /// The last line of defence ([`Navigator::defence`]), when it fired at this step: the chosen
    /// plan's closest approach to a neighbour holding its velocity, and whether the evasive plan
    /// was taken instead (then `plan` is the evasive one).
    pub defence: Option<DefenceReport>,
    /// The slow vessel it is overtaking at this step, its local goal then the passing goal
    /// ([`crate::overtake`]; `[planner.overtake]`).
    pub overtaking: Option<AgentId>,
}

impl NavStep {
    /// A step with nothing in it, for [`Navigator::step_scene_into`] to fill.
    pub fn empty(id: AgentId) -> Self {
        Self {
            id,
            command: [0.0; 4],
            goal: Vec2::new(0.0, 0.0),
            estimated: Vec::new(),
            truth: Vec::new(),
            plan: Plan::empty(),
            cooperation: Vec::new(),
            defence: None,
            overtaking: None,
        }
    }
}

/// How a navigator plans with its neighbours.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coupling {
    /// IA-MPPI: the neighbours are planned jointly with the ego, towards their estimated goals.
    Interactive,
    /// MPPI: only the ego is sampled; the neighbours follow their forecasts whatever it does
    /// (needs a forecasting estimator).
    Decoupled,
    /// Cooperation-aware IA-MPPI: the neighbours the ego has seen react to it
    /// ([`CooperationEstimator`]) are planned jointly, the others are fixed obstacles on their
    /// forecasts ([`Planner::plan_mixed`]); a small joint plan of everyone (the navigator's
    /// `probe`) gives the estimator its "it cooperates" hypothesis. Vessels that communicate
    /// (known autonomous vessels, with [`GoalEstimator::Communication`]) are trusted.
    Adaptive,
}

/// One vessel as a navigator sees it at one step: what a boat's tracker and radio tell it.
#[derive(Clone, Copy, Debug)]
pub struct SeenVessel<'a> {
    pub id: AgentId,
    pub state: VesselState,
    pub params: &'a VesselParams,
    /// Still sailing; a vessel that arrived or left is skipped.
    pub active: bool,
    /// An autonomous vessel that communicates: with [`GoalEstimator::Communication`] its
    /// `local_goal` is used and it is trusted to cooperate.
    pub autonomous: bool,
    /// Its local goal when known: the ego's own (from its route; required) and a communicating
    /// neighbour's. A neighbour's also serves as the truth of the Goal DE metric.
    pub local_goal: Option<Vec2>,
}

impl<'a> SeenVessel<'a> {
    /// Every vessel of `world`, in its order, each with its own local goal from its route
    /// ([`route_goal`] with `config`): what the simulator knows of everyone.
    pub fn of_world(world: &'a World, config: &crate::config::PlannerConfig) -> Vec<Self> {
        world
            .vessels
            .iter()
            .enumerate()
            .map(|(i, v)| SeenVessel {
                id: v.id,
                state: v.state,
                params: &v.params,
                active: v.is_active(),
                autonomous: v.kind.is_autonomous(),
                local_goal: v.is_active().then(|| route_goal(world, i, config)),
            })
            .collect()
    }
}

/// What a navigator plans from at one step: the map, the time, every vessel seen (the ego
/// among them) and their recent states (the predictors' input, `histories[i]` of
/// `vessels[i]`).
#[derive(Clone, Copy, Debug)]
pub struct NavScene<'a> {
    pub map: &'a Map,
    pub time_s: f64,
    pub vessels: &'a [SeenVessel<'a>],
    pub histories: &'a [AgentHistory],
}

/// Every sailing vessel's forecast at one simulator step, made once by one predictor and shared by
/// all the navigators that need it (otherwise each neighbour is forecast by each of the N − 1
/// egos, with the same scene and the same result).
#[derive(Debug)]
pub struct StepForecasts {
    predictor: String,
    horizon_s: f64,
    /// By the world's vessel index; `None` for a vessel not sailing.
    forecasts: Vec<Option<Result<Forecast, String>>>,
}

impl StepForecasts {
    /// Forecasts every active vessel of `scene` over `horizon_s`.
    pub fn compute(predictor: &dyn Predictor, scene: &NavScene<'_>, horizon_s: f64) -> Self {
        let vessels = scene.vessels;
        let histories = scene.histories;
        let scene = PredictionScene {
            map: scene.map,
            agents: histories,
        };
        let active: Vec<usize> = (0..vessels.len().min(histories.len()))
            .filter(|&i| vessels[i].active)
            .collect();
        let mut forecasts: Vec<Option<Result<Forecast, String>>> =
            (0..vessels.len()).map(|_| None).collect();
        for (i, f) in active
            .iter()
            .zip(predictor.predict_scene(&scene, &active, horizon_s))
        {
            forecasts[*i] = Some(f.map_err(|e| e.to_string()));
        }
        Self {
            predictor: predictor.name().to_string(),
            horizon_s,
            forecasts,
        }
    }

    /// The forecast of vessel index `i`, if this set was made by `predictor` over `horizon_s`.
    fn get(&self, predictor: &str, horizon_s: f64, i: usize) -> Option<&Result<Forecast, String>> {
        if self.predictor != predictor || self.horizon_s != horizon_s {
            return None;
        }
        self.forecasts.get(i)?.as_ref()
    }
}

/// A neighbour's track if it holds its course (or its turn): its id, its index among the
/// scene's vessels (for its hull) and the track.
type HoldingTrack = (AgentId, usize, Vec<VesselState>);

/// A neighbour's forecast resampled to the planner's steps.
type ForecastTrack = (AgentId, Vec<VesselState>);

/// What a navigator's steps reuse from one to the next ([`Navigator::step_scene_into`]): once they
/// have grown to the scene's size, a step that the last line of defence does not act in
/// allocates nothing (with a predictor that forecasts in place, [`Predictor::predict_into`]).
#[derive(Debug, Default)]
pub struct NavScratch {
    others: Vec<PlanAgent>,
    tracks: Vec<ForecastTrack>,
    forecast: Forecast,
    near: Vec<(f64, PlanAgent)>,
    system: Vec<PlanAgent>,
    alive: Vec<AgentId>,
    free: Vec<PlanAgent>,
    obstacles: Vec<MovingObstacle>,
    probe: Plan,
    holding: Vec<HoldingTrack>,
    goals: Vec<Vec2>,
}

/// Slot `n` of `v`, grown with `make` when it is shorter; the slots past the last one used are
/// dropped by the caller's `truncate`.
fn slot<T>(v: &mut Vec<T>, n: usize, make: impl FnOnce() -> T) -> &mut T {
    if v.len() <= n {
        v.push(make());
    }
    &mut v[n]
}

/// A vessel's navigator: its planner, its goal estimator and how it couples to the others.
#[derive(Debug)]
pub struct Navigator {
    pub id: AgentId,
    pub planner: Planner,
    pub estimator: GoalEstimator,
    pub coupling: Coupling,
    /// [`Coupling::Adaptive`]: the estimates of the neighbours' cooperation …
    pub cooperation: Option<CooperationEstimator>,
    /// … and the small joint planner whose plan is the cooperative hypothesis.
    pub probe: Option<Planner>,
    /// The last line of defence ([`crate::defence`]): every plan checked against the
    /// neighbours' constant-velocity tracks, an evasive plan when it would come too close.
    pub defence: Option<DefenceConfig>,
    /// Overtaking ([`crate::overtake`]): how long its neighbours have been slow, the pass under
    /// way.
    pub overtake: OvertakeState,
    /// The buffers its steps reuse.
    pub scratch: NavScratch,
}

impl Navigator {
    /// Plans for vessel `self.id` in `world` (`None` when it is no longer sailing); `histories`
    /// holds every vessel's recent states (the predictor's input), in the world's vessel order.
    /// A neighbour the predictor cannot forecast is an error.
    pub fn step(
        &mut self,
        world: &World,
        histories: &[AgentHistory],
    ) -> Result<Option<NavStep>, PlanError> {
        self.step_shared(world, histories, None)
    }

    /// [`Navigator::step`] with the neighbours' forecasts taken from `shared` where it has them
    /// (made by this navigator's predictor over its horizon), so that one step's forecasts are
    /// made once for all navigators; the plan is the same either way.
    pub fn step_shared(
        &mut self,
        world: &World,
        histories: &[AgentHistory],
        shared: Option<&StepForecasts>,
    ) -> Result<Option<NavStep>, PlanError> {
        let seen = SeenVessel::of_world(world, self.planner.config());
        let scene = NavScene {
            map: &world.map,
            time_s: world.time_s,
            vessels: &seen,
            histories,
        };
        self.step_scene(&scene, shared)
    }

    /// Plans for vessel `self.id` from what it sees (`None` when it is not among the scene's
    /// sailing vessels): the simulator's episodes and an embedding
    /// autopilot both come here. The ego's `local_goal` must be set.
    pub fn step_scene(
        &mut self,
        scene: &NavScene<'_>,
        shared: Option<&StepForecasts>,
    ) -> Result<Option<NavStep>, PlanError> {
        let mut out = NavStep::empty(self.id);
        Ok(self
            .step_scene_into(scene, shared, &mut out)?
            .then_some(out))
    }

    /// [`Navigator::step_scene`] into `out`, whose buffers it reuses (see [`NavScratch`]):
    /// `false` when the ego is not among the scene's sailing vessels (then `out` is unchanged).
    pub fn step_scene_into(
        &mut self,
        scene: &NavScene<'_>,
        shared: Option<&StepForecasts>,
        out: &mut NavStep,
    ) -> Result<bool, PlanError> {
        let vessels = scene.vessels;
        let Some(k) = vessels.iter().position(|v| v.id == self.id && v.active) else {
            return Ok(false);
        };
        let ego_v = &vessels[k];
        let Some(ego_goal) = ego_v.local_goal else {
            return Err(PlanError::Config {
                key: "local_goal".into(),
                message: format!("vessel {}: the ego needs its own local goal", self.id),
            });
        };
        // Behind a slow vessel where there is room to pass: the passing goal instead.
        let overtake = &self.planner.config().overtake;
        let pass = if overtake.enabled {
            let others: Vec<Other<'_>> = vessels
                .iter()
                .enumerate()
                .filter(|(i, v)| *i != k && v.active)
                .map(|(_, v)| Other {
                    id: v.id,
                    state: v.state,
                    params: v.params,
                })
                .collect();
            self.overtake.step(
                scene.map,
                scene.time_s,
                &ego_v.state,
                ego_v.params,
                ego_goal,
                &others,
                overtake,
            )
        } else {
            None
        };
        let ego = PlanAgent {
            id: ego_v.id,
            state: ego_v.state,
            goal: pass.map_or(ego_goal, |p| p.goal),
            goal_estimated: false,
            class: ego_v.params.vessel_class(),
            passing: pass.is_some(),
        };
        let mut sc = std::mem::take(&mut self.scratch);
        let result = self.plan_step(scene, k, &ego, shared, &mut sc, out);
        out.overtaking = pass.map(|p| p.overtaken);
        self.scratch = sc;
        result.map(|()| true)
    }

    fn plan_step(
        &mut self,
        scene: &NavScene<'_>,
        k: usize,
        ego: &PlanAgent,
        shared: Option<&StepForecasts>,
        sc: &mut NavScratch,
        out: &mut NavStep,
    ) -> Result<(), PlanError> {
        let vessels = scene.vessels;
        self.estimate_others(scene, k, shared, sc)?;
        select_system_into(
            ego,
            &sc.others,
            self.planner.config().sensing_radius_m,
            &mut sc.near,
            &mut sc.system,
        );
        let system = &sc.system;
        out.truth.clear();
        out.truth.extend(system[1..].iter().filter_map(|a| {
            vessels
                .iter()
                .find(|v| v.id == a.id)
                .and_then(|v| v.local_goal)
                .map(|g| (a.id, g))
        }));
        out.cooperation.clear();
        match self.coupling {
            Coupling::Interactive => self.planner.plan_into(system, &mut out.plan),
            Coupling::Adaptive => {
                self.plan_adaptive(scene, sc, &mut out.cooperation, &mut out.plan)?
            }
            Coupling::Decoupled => {
                fill_obstacles(&mut sc.obstacles, &system[1..], &sc.tracks, |_| true);
                self.planner
                    .plan_mixed_into(&system[..1], &sc.obstacles, &mut out.plan);
            }
        }
        let system = &sc.system;
        out.defence = match &self.defence {
            Some(d) if system.len() > 1 && out.plan.failure.is_none() => {
                let d = d.clone();
                let others = std::mem::take(&mut sc.system);
                let report = self.defend(scene, ego, &others[1..], &mut out.plan, &d, sc);
                sc.system = others;
                report
            }
            _ => None,
        };
        out.id = self.id;
        out.command = out.plan.command;
        out.goal = ego.goal;
        out.estimated.clear();
        out.estimated
            .extend(sc.system[1..].iter().map(|a| (a.id, a.goal)));
        Ok(())
    }

    /// Every other sailing vessel of `scene` (the ego is `vessels[k]`) with its estimated local
    /// goal, into `sc.others`, and — for the couplings that fix neighbours on their forecasts —
    /// its forecast resampled to the planner's steps, into `sc.tracks`.
    fn estimate_others(
        &self,
        scene: &NavScene<'_>,
        k: usize,
        shared: Option<&StepForecasts>,
        sc: &mut NavScratch,
    ) -> Result<(), PlanError> {
        let ego_v = &scene.vessels[k];
        let r_pg = ego_v.params.local_goal_radius_m;
        let horizon_s = self.planner.config().n_steps as f64 * self.planner.config().dt_s;
        let extraction = ExtractionConfig::new(r_pg, 0.5 * ego_v.params.beam_m);
        let prediction = PredictionScene {
            map: scene.map,
            agents: scene.histories,
        };
        let (dt, n_steps) = (self.planner.config().dt_s, self.planner.config().n_steps);
        sc.others.clear();
        let mut n_tracks = 0;
        for (i, v) in scene.vessels.iter().enumerate() {
            if i == k || !v.active {
                continue;
            }
            // A vessel that does not communicate (not autonomous, or no goal sent): even with
            // communication, its goal comes from a forecast (constant velocity).
            let predictor: Option<&dyn Predictor> = match (&self.estimator, v.local_goal) {
                (GoalEstimator::Communication, Some(_)) if v.autonomous => None,
                (GoalEstimator::Communication, _) => Some(&CONSTANT_VELOCITY),
                (GoalEstimator::Forecast(p), _) => Some(p.as_ref()),
            };
            let goal = match predictor {
                None => v.local_goal.unwrap_or(v.state.position()),
                Some(p) => {
                    let made = match shared.and_then(|s| s.get(p.name(), horizon_s, i)) {
                        Some(Ok(f)) => {
                            sc.forecast.dt_s = f.dt_s;
                            sc.forecast.positions.clear();
                            sc.forecast.positions.extend_from_slice(&f.positions);
                            Ok(())
                        }
                        Some(Err(e)) => Err(e.clone()),
                        None => p
                            .predict_into(&prediction, i, horizon_s, &mut sc.forecast)
                            .map_err(|e| e.to_string()),
                    };
                    if let Err(message) = made {
                        sc.tracks.truncate(n_tracks);
                        return Err(PlanError::Forecast {
                            agent: self.id,
                            other: v.id,
                            predictor: p.name().to_string(),
                            message,
                        });
                    }
                    let f = &sc.forecast;
                    if self.coupling != Coupling::Interactive {
                        let (id, states) = slot(&mut sc.tracks, n_tracks, || (v.id, Vec::new()));
                        *id = v.id;
                        forecast_states_into(&v.state, &f.positions, f.dt_s, dt, n_steps, states);
                        n_tracks += 1;
                    }
                    extract_local_goal(scene.map, v.state.position(), &f.positions, &extraction)
                }
            };
            sc.others.push(PlanAgent {
                id: v.id,
                state: v.state,
                goal,
                goal_estimated: predictor.is_some(),
                class: v.params.vessel_class(),
                passing: false,
            });
        }
        sc.tracks.truncate(n_tracks);
        Ok(())
    }

    /// The last line of defence: checks `plan` against every neighbour of `others` holding its
    /// velocity; when it would come within the margin, plans once more with all of them fixed on
    /// those tracks and takes the evasive plan if it keeps a wider gap (see [`crate::defence`]).
    /// Only a check that fires allocates.
    fn defend(
        &mut self,
        scene: &NavScene<'_>,
        ego: &PlanAgent,
        others: &[PlanAgent],
        plan: &mut Plan,
        config: &DefenceConfig,
        sc: &mut NavScratch,
    ) -> Option<DefenceReport> {
        let (dt, n_steps) = (self.planner.config().dt_s, self.planner.config().n_steps);
        let ego_params = scene.vessels.iter().find(|v| v.id == ego.id)?.params;
        holding_tracks(scene, others, config, dt, n_steps, sc);
        let view = || {
            sc.holding
                .iter()
                .map(|(id, i, t)| (*id, scene.vessels[*i].params, t.as_slice()))
        };
        let ego_plan = plan.agents.first()?;
        let threat = closest_approach_among(
            &ego_plan.trajectory,
            ego_params,
            view(),
            dt,
            config.horizon_s,
        )?;
        if threat.gap_m >= config.margin_m {
            return None;
        }
        let saved = self.planner.warm_start();
        let obstacles: Vec<MovingObstacle> = sc
            .holding
            .iter()
            .zip(&sc.goals)
            .map(|((id, i, states), goal)| MovingObstacle {
                id: *id,
                goal: *goal,
                states: states.clone(),
                class: scene.vessels[*i].params.vessel_class(),
            })
            .collect();
        let mut evasive = self.planner.plan_among_full_horizon(ego, &obstacles);
        let evasive_threat = match (&evasive.failure, evasive.agents.first()) {
            (None, Some(e)) => {
                closest_approach_among(&e.trajectory, ego_params, view(), dt, config.horizon_s)
            }
            _ => None,
        };
        let acted = evasive_threat.is_some_and(|e| e.gap_m >= threat.gap_m + config.improvement_m);
        let mut best = if acted {
            evasive_threat.unwrap_or(threat)
        } else {
            threat
        };
        // Neither keeps the margin: the emergency manoeuvres, each held over the horizon.
        let manoeuvre = if best.gap_m < config.margin_m {
            safest_manoeuvre(
                scene.map, ego_params, &ego.state, view, &mut best, config, dt,
            )
        } else {
            None
        };
        let report = DefenceReport {
            threat,
            evasive: evasive_threat,
            acted: acted || manoeuvre.is_some(),
            manoeuvre: manoeuvre.as_ref().map(|m| m.0),
        };
        if let Some((_, u, track)) = manoeuvre {
            // The manoeuvre is the command; the evasive plan (everyone fixed) warm-starts the
            // next step.
            if evasive.failure.is_none() {
                evasive.timings.total_ms += plan.timings.total_ms;
                *plan = evasive;
            }
            plan.command = u;
            if let Some(a) = plan.agents.first_mut() {
                a.inputs = vec![u; track.len() - 1];
                a.trajectory = track;
            }
            return Some(report);
        }
        if acted {
            // The step's planning time includes the plan it replaced.
            evasive.timings.total_ms += plan.timings.total_ms;
            *plan = evasive;
        } else {
            self.planner.restore(saved);
            plan.timings.total_ms += evasive.timings.total_ms;
        }
        Some(report)
    }

    /// [`Coupling::Adaptive`]: the estimator settles what it predicted of every neighbour a lag
    /// ago, the probe plans everyone jointly (what each would do if it cooperated), the
    /// estimator records both hypotheses for a lag from now, and the ego plans jointly with the
    /// neighbours that react and among the others' forecasts.
    fn plan_adaptive(
        &mut self,
        scene: &NavScene<'_>,
        sc: &mut NavScratch,
        cooperation: &mut Vec<(AgentId, f64, bool)>,
        plan: &mut Plan,
    ) -> Result<(), PlanError> {
        let now = scene.time_s;
        let (Some(est), Some(probe)) = (self.cooperation.as_mut(), self.probe.as_mut()) else {
            return Err(PlanError::Config {
                key: "coupling".into(),
                message: "adaptive needs a cooperation estimator and a probe planner".into(),
            });
        };
        let system = &sc.system;
        let tracks = &sc.tracks;
        let dt = self.planner.config().dt_s;
        let lag_steps = ((est.config.lag_s / dt).round() as usize).max(1);
        sc.alive.clear();
        sc.alive
            .extend(scene.vessels.iter().filter(|v| v.active).map(|v| v.id));
        est.retain(&sc.alive);
        for a in &system[1..] {
            let v = scene.vessels.iter().find(|v| v.id == a.id);
            if matches!(self.estimator, GoalEstimator::Communication)
                && v.is_some_and(|v| v.autonomous)
            {
                est.trust(a.id, now);
            }
            est.observe(a.id, now, a.state.position());
        }
        let joint = &mut sc.probe;
        probe.plan_into(system, joint);
        for a in &system[1..] {
            let coop = joint
                .agents
                .iter()
                .find(|p| p.id == a.id)
                .filter(|_| joint.failure.is_none())
                .and_then(|p| p.trajectory.get(lag_steps))
                .map(|s| s.position());
            if let Some(ignore) = tracks
                .iter()
                .find(|(id, _)| *id == a.id)
                .and_then(|(_, t)| t.get(lag_steps).or(t.last()))
                .map(|s| s.position())
            {
                est.predict(a.id, now, coop, ignore);
            }
        }
        sc.free.clear();
        sc.free.push(system[0]);
        for a in &system[1..] {
            let reacts = est.reacts(a.id);
            cooperation.push((a.id, est.cooperation(a.id), reacts));
            // Reacting, or no forecast to fix it on (a trusted vessel that communicates).
            if reacts || !tracks.iter().any(|(id, _)| *id == a.id) {
                sc.free.push(*a);
            }
        }
        fill_obstacles(&mut sc.obstacles, &system[1..], tracks, |id| {
            !est.reacts(id)
        });
        self.planner.plan_mixed_into(&sc.free, &sc.obstacles, plan);
        // The step's planning time includes the probe's.
        plan.timings.total_ms += joint.timings.total_ms;
        Ok(())
    }
}

/// The neighbours of `others` for which `fixed` holds and that have a forecast track, as moving
/// obstacles on it, into `obstacles` (its buffers reused), in the order of `others`.
fn fill_obstacles(
    obstacles: &mut Vec<MovingObstacle>,
    others: &[PlanAgent],
    tracks: &[ForecastTrack],
    fixed: impl Fn(AgentId) -> bool,
) {
    let mut n = 0;
    for a in others {
        let Some((_, states)) = tracks.iter().find(|(id, _)| *id == a.id) else {
            continue;
        };
        if !fixed(a.id) {
            continue;
        }
        let o = slot(obstacles, n, || MovingObstacle {
            id: a.id,
            goal: a.goal,
            states: Vec::new(),
            class: a.class,
        });
        o.id = a.id;
        o.goal = a.goal;
        o.class = a.class;
        o.states.clear();
        o.states.extend_from_slice(states);
        n += 1;
    }
    obstacles.truncate(n);
}

/// Each neighbour of `others` holding its course, and — when it is turning — also holding its
/// turn: the tracks the last line of defence checks against, into `sc.holding`, with each one's
/// goal in `sc.goals`.
fn holding_tracks(
    scene: &NavScene<'_>,
    others: &[PlanAgent],
    config: &DefenceConfig,
    dt: f64,
    n_steps: usize,
    sc: &mut NavScratch,
) {
    sc.goals.clear();
    let mut n = 0;
    for a in others {
        let Some(i) = scene.vessels.iter().position(|v| v.id == a.id) else {
            continue;
        };
        let (id, at, track) = slot(&mut sc.holding, n, || (a.id, i, Vec::new()));
        (*id, *at) = (a.id, i);
        constant_velocity_track_into(&a.state, dt, n_steps, track);
        sc.goals.push(a.goal);
        n += 1;
        if a.state.yaw_rate.abs() > config.min_yaw_rate {
            let (id, at, track) = slot(&mut sc.holding, n, || (a.id, i, Vec::new()));
            (*id, *at) = (a.id, i);
            constant_turn_track_into(&a.state, dt, n_steps, config.max_yaw_rate, track);
            sc.goals.push(a.goal);
            n += 1;
        }
        if config.follow_canal {
            let (id, at, track) = slot(&mut sc.holding, n, || (a.id, i, Vec::new()));
            (*id, *at) = (a.id, i);
            if canal_track_into(scene.map, &a.state, dt, n_steps, config.max_yaw_rate, track) {
                sc.goals.push(a.goal);
                n += 1;
            }
        }
    }
    sc.holding.truncate(n);
}

/// The safest of the emergency manoeuvres ([`MANOEUVRES`], then — when the config says so —
/// [`AHEAD_ALONG_COURSE`]) that is
/// safer than `best` (which it then becomes): its name, thrust and track.
fn safest_manoeuvre<'p, 's, I>(
    map: &Map,
    ego_params: &VesselParams,
    start: &VesselState,
    view: impl Fn() -> I,
    best: &mut crate::defence::Threat,
    config: &DefenceConfig,
    dt: f64,
) -> Option<(&'static str, Thrust, Vec<VesselState>)>
where
    I: Iterator<Item = (AgentId, &'p VesselParams, &'s [VesselState])> + Clone,
{
    let steps = (config.horizon_s / dt).round() as usize;
    let m = ego_params.max_thrust_n;
    let mut manoeuvre = None;
    let along = ahead_along_course(start)
        .filter(|_| config.ahead_along_course)
        .map(|frac| (AHEAD_ALONG_COURSE, frac));
    for (name, frac) in MANOEUVRES.iter().copied().chain(along) {
        let u = frac.map(|f| f * m);
        let Some(track) = manoeuvre_track(map, ego_params, start, &u, dt, steps) else {
            continue;
        };
        if let Some(t) = closest_approach_among(&track, ego_params, view(), dt, config.horizon_s)
            && safer(&t, best, config.margin_m)
        {
            *best = t;
            manoeuvre = Some((name, u, track));
        }
    }
    manoeuvre
}
