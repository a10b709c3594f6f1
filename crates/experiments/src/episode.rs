//! One episode, centralized or decentralized, recorded in the dataset format; in mixed traffic
//! the vessels that are not autonomous are driven by their behaviour (`gracht_world::traffic`).

use crate::error::ExperimentError;
use gracht_mppi::cooperation::CooperationEstimator;
use gracht_mppi::defence::DefenceConfig;
use gracht_mppi::navigator::{
    Coupling, GoalEstimator, NavScene, NavStep, Navigator, SeenVessel, StepForecasts,
};
use gracht_mppi::{CentralizedController, CostConfig, Plan, Planner, PlannerConfig};
use gracht_world::log::{TrajectoryRecord, TrajectoryRecorder};
use gracht_world::predict::AgentHistory;
use gracht_world::traffic::{Driver, Seen};
use gracht_world::{
    AgentId, Map, Outcome, Scenario, SimConfig, Thrust, VesselParams, VesselState, VesselStatus,
    World,
};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Everything an episode is made of.
#[derive(Clone, Debug)]
pub struct EpisodeSetup<'a> {
    pub map: Arc<Map>,
    pub params: &'a VesselParams,
    pub sim: &'a SimConfig,
    pub planner: &'a PlannerConfig,
    pub cost: &'a CostConfig,
    pub scenario: &'a Scenario,
}

/// What an episode produced.
#[derive(Debug)]
pub struct EpisodeResult {
    /// The world at the end (vessel statuses, distances, routes).
    pub world: World,
    pub outcome: Outcome,
    /// Every active vessel at every frame, from t = 0.
    pub records: Vec<TrajectoryRecord>,
    /// Planner time per step, ms.
    pub planner_ms: Vec<f64>,
    /// Steps at which planning failed (the vessels then coasted with thrusters off).
    pub failures: usize,
    /// Mixed traffic: each autonomous vessel's closest approach (centre to centre) to each vessel
    /// that is not autonomous, m, over the frames both were sailing: `(autonomous, other, m)`.
    pub closest_approach: Vec<(AgentId, AgentId, f64)>,
    /// The last line of defence (methods that have it): vessel-steps at which it fired, and at
    /// which of them the evasive plan was taken; `None` for the other methods.
    pub defence: Option<DefenceCount>,
}

/// How often the last line of defence fired in an episode (`gracht_mppi::defence`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DefenceCount {
    /// Vessel-steps whose chosen plan came within the margin of a constant-velocity track.
    pub fired: usize,
    /// Vessel-steps that took the evasive plan instead.
    pub acted: usize,
}

/// What one control step produced, for the episode loop.
struct Control<S> {
    inputs: Vec<Thrust>,
    /// Planner time of the step (summed over planners), ms.
    ms: f64,
    failures: usize,
    /// Vessels whose last line of defence fired, and acted, at this step.
    defence: DefenceCount,
    /// What the caller's `on_step` sees (the plan, or every vessel's navigation step).
    detail: S,
}

/// The next state of every driven vessel that is sailing (`None` for the others), into
/// `placed`: each driver sees the other sailing vessels as they are now. What
/// [`World::step_mixed`] places instead of stepping their thruster model.
pub fn place_driven(
    world: &World,
    drivers: &mut [Option<Driver>],
    placed: &mut Vec<Option<VesselState>>,
) {
    placed.clear();
    for (i, d) in drivers.iter_mut().enumerate() {
        let v = &world.vessels[i];
        placed.push(match d {
            Some(d) if v.is_active() => {
                let others: Vec<Seen> = world
                    .vessels
                    .iter()
                    .enumerate()
                    .filter(|(j, o)| *j != i && o.is_active())
                    .map(|(_, o)| Seen {
                        state: o.state,
                        length_m: o.params.length_m,
                        class: o.params.vessel_class(),
                    })
                    .collect();
                Some(d.next(
                    &world.map,
                    &v.state,
                    world.time_s,
                    world.config.dt_s,
                    &others,
                ))
            }
            _ => None,
        });
    }
}

/// The episode loop shared by both modes: control, step, record, report, until an outcome.
fn drive<S>(
    setup: &EpisodeSetup<'_>,
    defended: bool,
    mut recorder: TrajectoryRecorder,
    mut control: impl FnMut(&World) -> Result<Control<S>, ExperimentError>,
    mut on_step: impl FnMut(&World, &S),
) -> Result<EpisodeResult, ExperimentError> {
    let s = setup.scenario;
    let mut world = World::new(
        setup.map.clone(),
        setup.sim.clone(),
        s.sim_vessels(setup.params),
        s.routes.clone(),
    )?;
    // The vessels that steer themselves (mixed traffic), by vessel index.
    let mut drivers: Vec<Option<Driver>> = s
        .vessels
        .iter()
        .zip(&s.routes)
        .map(|(v, r)| Driver::new(&v.behaviour, r, setup.params))
        .collect();
    let mixed = drivers.iter().any(Option::is_some);
    let mut closest: BTreeMap<(AgentId, AgentId), f64> = BTreeMap::new();
    let mut placed: Vec<Option<VesselState>> = Vec::new();
    recorder.record(&world);
    let mut planner_ms = Vec::new();
    let mut failures = 0;
    let mut defence = DefenceCount::default();
    let outcome = loop {
        let c = control(&world)?;
        failures += c.failures;
        defence.fired += c.defence.fired;
        defence.acted += c.defence.acted;
        planner_ms.push(c.ms);
        if mixed {
            place_driven(&world, &mut drivers, &mut placed);
        }
        let out = world.step_mixed(&c.inputs, &placed)?;
        if mixed {
            // Sailing this frame: active, or leaving the scene at this very step.
            let now = world.time_s;
            let sailing = |v: &gracht_world::SimVessel| match v.status {
                VesselStatus::Done { time_s } => time_s == now,
                _ => true,
            };
            for a in world.vessels.iter().filter(|v| v.kind.is_autonomous()) {
                for o in world.vessels.iter().filter(|v| !v.kind.is_autonomous()) {
                    if sailing(a) && sailing(o) {
                        let d = a.state.position().distance(o.state.position());
                        let e = closest.entry((a.id, o.id)).or_insert(f64::INFINITY);
                        *e = e.min(d);
                    }
                }
            }
        }
        recorder.record(&world);
        on_step(&world, &c.detail);
        if let Some(o) = out {
            break o;
        }
    };
    Ok(EpisodeResult {
        world,
        outcome,
        records: recorder.records,
        planner_ms,
        failures,
        closest_approach: closest.into_iter().map(|((a, o), d)| (a, o, d)).collect(),
        defence: defended.then_some(defence),
    })
}

/// Runs the episode to its end with one planner for every vessel (their true local goals).
/// `recorder` sets the experiment id and the time and id offsets of the records; `on_step` sees
/// the world and the plan after every step (progress bars, logs).
pub fn run_centralized(
    setup: &EpisodeSetup<'_>,
    recorder: TrajectoryRecorder,
    on_step: impl FnMut(&World, &Plan),
) -> Result<EpisodeResult, ExperimentError> {
    if setup.scenario.is_mixed() {
        return Err(ExperimentError::Invalid(
            "the centralized planner steers every vessel: a scenario with vessels that are not autonomous needs a decentralized method (ia-mppi-cvm, ia-mppi-lbm, mppi-lbm, …)".into(),
        ));
    }
    let planner = Planner::for_map(
        setup.planner.clone(),
        setup.cost.clone(),
        setup.params,
        &setup.map,
    )?;
    let mut ctl = CentralizedController::new(planner);
    drive(
        setup,
        false,
        recorder,
        |world| {
            let (inputs, plan) = ctl.control(world);
            Ok(Control {
                inputs,
                ms: plan.timings.total_ms,
                failures: plan.failure.is_some() as usize,
                defence: DefenceCount::default(),
                detail: plan,
            })
        },
        on_step,
    )
}

/// Samples of the probe planner of cooperation-aware planning (its joint plan is the
/// "it cooperates" hypothesis of every neighbour, not a command).
pub const PROBE_SAMPLES: usize = 1024;

/// How much history the navigators' predictors see, s.
pub const HISTORY_S: f64 = 6.0;

/// Runs the episode with every vessel navigating on its own (decentralized IA-MPPI, or decoupled
/// MPPI), each with the same goal estimator; `on_step` sees the world after each step and every
/// vessel's planning.
pub fn run_decentralized(
    setup: &EpisodeSetup<'_>,
    estimator: &GoalEstimator,
    coupling: Coupling,
    recorder: TrajectoryRecorder,
    on_step: impl FnMut(&World, &[NavStep]),
) -> Result<EpisodeResult, ExperimentError> {
    run_decentralized_with(setup, estimator, coupling, None, recorder, on_step)
}

/// How a navigator plans: its goal estimator, its coupling and its last line of defence.
#[derive(Clone, Copy, Debug)]
pub struct NavigatorSpec<'a> {
    pub estimator: &'a GoalEstimator,
    pub coupling: Coupling,
    pub defence: Option<&'a DefenceConfig>,
}

/// The navigator of vessel `id` (its planner seeded from `planner.seed` and the id, so that every
/// vessel samples its own noise): what an episode gives each autonomous vessel and what an
/// embedding autopilot runs.
pub fn navigator_for(
    id: AgentId,
    spec: &NavigatorSpec<'_>,
    planner: &PlannerConfig,
    cost: &CostConfig,
    params: &VesselParams,
    map: &Map,
) -> Result<Navigator, ExperimentError> {
    if let Some(d) = spec.defence {
        d.validate().map_err(ExperimentError::Invalid)?;
    }
    let cfg = PlannerConfig {
        seed: planner.seed ^ (0x9E37_79B9 * (id as u64 + 1)),
        ..planner.clone()
    };
    // Cooperation-aware planning: the estimator and the small joint planner of its cooperative
    // hypothesis (its own noise; PROBE_SAMPLES samples).
    let (cooperation, probe) = if spec.coupling == Coupling::Adaptive {
        let probe_cfg = PlannerConfig {
            n_samples: PROBE_SAMPLES.min(cfg.n_samples),
            seed: cfg.seed ^ 0xC0_0BE5,
            ..cfg.clone()
        };
        (
            Some(CooperationEstimator::new(cfg.cooperation.clone())),
            Some(Planner::for_map(probe_cfg, cost.clone(), params, map)?),
        )
    } else {
        (None, None)
    };
    Ok(Navigator {
        id,
        planner: Planner::for_map(cfg, cost.clone(), params, map)?,
        estimator: spec.estimator.clone(),
        coupling: spec.coupling,
        cooperation,
        probe,
        defence: spec.defence.cloned(),
        overtake: Default::default(),
        scratch: Default::default(),
    })
}

/// [`run_decentralized`], every navigator with the last line of defence `defence`
/// (`gracht_mppi::defence`) when one is given.
pub fn run_decentralized_with(
    setup: &EpisodeSetup<'_>,
    estimator: &GoalEstimator,
    coupling: Coupling,
    defence: Option<&DefenceConfig>,
    recorder: TrajectoryRecorder,
    on_step: impl FnMut(&World, &[NavStep]),
) -> Result<EpisodeResult, ExperimentError> {
    let mut navigators = Vec::with_capacity(setup.scenario.vessels.len());
    for v in setup
        .scenario
        .vessels
        .iter()
        .filter(|v| v.behaviour.kind().is_autonomous())
    {
        navigators.push(navigator_for(
            v.id,
            &NavigatorSpec {
                estimator,
                coupling,
                defence,
            },
            setup.planner,
            setup.cost,
            setup.params,
            &setup.map,
        )?);
    }
    let keep = (HISTORY_S / setup.sim.dt_s).round() as usize + 1;
    let horizon_s = setup.planner.n_steps as f64 * setup.planner.dt_s;
    let mut histories: Vec<AgentHistory> = Vec::new();
    let mut on_step = on_step;
    drive(
        setup,
        defence.is_some(),
        recorder,
        |world| {
            // Every vessel's recent states, for the predictors.
            if histories.is_empty() {
                histories = world
                    .vessels
                    .iter()
                    .map(|v| AgentHistory {
                        id: v.id,
                        states: Vec::new(),
                    })
                    .collect();
            }
            for (h, v) in histories.iter_mut().zip(&world.vessels) {
                h.states.push((world.time_s, v.state));
                if h.states.len() > keep {
                    h.states.remove(0);
                }
            }
            // What every navigator sees: the vessels with their own local goals, once per step.
            let seen = SeenVessel::of_world(world, setup.planner);
            let scene = NavScene {
                map: &world.map,
                time_s: world.time_s,
                vessels: &seen,
                histories: &histories,
            };
            // Each vessel forecast once per step, for every navigator that plans with it.
            let shared = match estimator {
                GoalEstimator::Forecast(p) => {
                    Some(StepForecasts::compute(p.as_ref(), &scene, horizon_s))
                }
                GoalEstimator::Communication => None,
            };
            let mut steps: Vec<NavStep> = Vec::with_capacity(navigators.len());
            for n in navigators.iter_mut() {
                if let Some(s) = n.step_scene(&scene, shared.as_ref())? {
                    steps.push(s);
                }
            }
            let inputs = world
                .vessels
                .iter()
                .map(|v| {
                    steps
                        .iter()
                        .find(|s| s.id == v.id)
                        .map(|s| s.command)
                        .unwrap_or([0.0; 4])
                })
                .collect();
            Ok(Control {
                inputs,
                ms: steps.iter().map(|s| s.plan.timings.total_ms).sum(),
                failures: steps.iter().filter(|s| s.plan.failure.is_some()).count(),
                defence: DefenceCount {
                    fired: steps.iter().filter(|s| s.defence.is_some()).count(),
                    acted: steps
                        .iter()
                        .filter(|s| s.defence.is_some_and(|d| d.acted))
                        .count(),
                },
                detail: steps,
            })
        },
        |world, steps: &Vec<NavStep>| on_step(world, steps),
    )
}
