//! Decentralized navigation: every vessel plans on its own — IA-MPPI with communicated or
//! CVM-estimated goals for the other, or decoupled MPPI among its forecast — on the head-on
//! encounter of the planner's behaviour tests.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_experiments::{EpisodeSetup, Method, StepView, run_method};
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::log::TrajectoryRecorder;
use gracht_world::test_maps::STRAIGHT_CANAL;
use gracht_world::*;
use std::sync::Arc;

/// The head-on encounter in the straight canal (map rasterised at `resolution_m`): two vessels
/// at rest, 96 m apart, each bound for the other's start.
fn head_on_scenario(resolution_m: f64) -> (Arc<Map>, VesselParams, Scenario) {
    let map =
        Arc::new(Map::from_toml_str(STRAIGHT_CANAL, "straight.toml", Some(resolution_m)).unwrap());
    let p = VesselParams::preset("roboat-full").unwrap();
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
    let pairs = [
        (Vec2::new(12.0, 20.0), Vec2::new(108.0, 20.0)),
        (Vec2::new(108.0, 20.0), Vec2::new(12.0, 20.0)),
    ];
    let mut vessels = Vec::new();
    let mut routes = Vec::new();
    for (i, (s, g)) in pairs.iter().enumerate() {
        let route = rp.plan(*s, *g).unwrap();
        let heading = (route.point_at(3.0) - *s).angle();
        vessels.push(ScenarioVessel {
            id: i as AgentId,
            start: VesselState::at_rest(*s, heading),
            goal: *g,
            start_region: String::new(),
            goal_region: String::new(),
            behaviour: Default::default(),
            hull_m: None,
            class: None,
        });
        routes.push(route);
    }
    let scenario = Scenario {
        map: map.name.clone(),
        tag: RegionTag::Low,
        seed: 0,
        vessels,
        routes,
    };
    (map, p, scenario)
}

fn head_on(method: &str) -> (Outcome, Option<bool>, usize) {
    let (map, p, scenario) = head_on_scenario(0.1);
    let planner = PlannerConfig {
        n_samples: 768,
        seed: 7,
        ..PlannerConfig::default()
    };
    let (sim, cost) = (SimConfig::default(), CostConfig::default());
    let setup = EpisodeSetup {
        map: map.clone(),
        params: &p,
        sim: &sim,
        planner: &planner,
        cost: &cost,
        scenario: &scenario,
    };
    let mut estimated = 0;
    let (r, _) = run_method(
        &setup,
        &Method::parse(method).unwrap(),
        TrajectoryRecorder::default(),
        |_, view| {
            if let StepView::Navigation(steps) = view {
                estimated += steps.iter().map(|s| s.estimated.len()).sum::<usize>();
            }
        },
    )
    .unwrap();
    // Which side vessel 1 is on, seen from vessel 0, when they are abeam.
    let mut side = None;
    let rows = |id| r.records.iter().filter(move |x| x.vessel_id == id);
    for (a, b) in rows(0).zip(rows(1)) {
        if a.x >= b.x {
            side = Some(Vec2::from_angle(a.heading).cross(Vec2::new(b.x - a.x, b.y - a.y)) > 0.0);
            break;
        }
    }
    (r.outcome, side, estimated)
}

#[test]
fn decentralized_head_on_with_communicated_and_estimated_goals_and_decoupled() {
    for est in ["ia-mppi-comm", "ia-mppi-cvm", "mppi-cvm"] {
        let (outcome, port, estimated) = head_on(est);
        assert!(
            matches!(outcome, Outcome::Success { .. }),
            "{est}: {outcome}"
        );
        assert_eq!(port, Some(true), "{est}: must pass port to port");
        assert!(
            estimated > 100,
            "{est}: each vessel estimated the other's goal every step"
        );
    }
    assert!(gracht_experiments::methods::goal_estimator("nope", &Default::default()).is_err());
}

/// A predictor that cannot forecast anything.
#[derive(Debug)]
struct Broken;

impl Predictor for Broken {
    fn name(&self) -> &str {
        "broken"
    }
    fn predict(
        &self,
        _scene: &PredictionScene<'_>,
        _agent: usize,
        _horizon_s: f64,
    ) -> Result<Forecast, WorldError> {
        Err(WorldError::Simulation {
            message: "model file unreadable".into(),
        })
    }
}

#[test]
fn a_predictor_error_is_an_error_of_the_episode() {
    let (map, p, scenario) = head_on_scenario(0.2);
    let planner = PlannerConfig {
        n_samples: 64,
        n_steps: 20,
        ..PlannerConfig::default()
    };
    let (sim, cost) = (SimConfig::default(), CostConfig::default());
    let setup = EpisodeSetup {
        map: map.clone(),
        params: &p,
        sim: &sim,
        planner: &planner,
        cost: &cost,
        scenario: &scenario,
    };
    let est = gracht_mppi::navigator::GoalEstimator::Forecast(Arc::new(Broken));
    for coupling in [
        gracht_mppi::navigator::Coupling::Interactive,
        gracht_mppi::navigator::Coupling::Decoupled,
    ] {
        let e = gracht_experiments::run_decentralized(
            &setup,
            &est,
            coupling,
            TrajectoryRecorder::default(),
            |_, _| {},
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("broken") && e.contains("model file unreadable") && e.contains("vessel 0"),
            "{e}"
        );
    }
}

/// The constant-velocity model, counting its forecasts.
#[derive(Debug, Default)]
struct Counting(std::sync::atomic::AtomicUsize);

impl Predictor for Counting {
    fn name(&self) -> &str {
        "cvm"
    }
    fn predict(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
        horizon_s: f64,
    ) -> Result<Forecast, WorldError> {
        self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        ConstantVelocity::default().predict(scene, agent, horizon_s)
    }
}

#[test]
fn each_vessel_is_forecast_once_per_step_for_all_navigators() {
    // Three vessels: shared, 3 forecasts per step; one per ego and neighbour would be 6.
    let (map, p, mut scenario) = head_on_scenario(0.2);
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
    let (s, g) = (Vec2::new(40.0, 17.0), Vec2::new(100.0, 17.0));
    scenario.vessels.push(ScenarioVessel {
        id: 2,
        start: VesselState::at_rest(s, 0.0),
        goal: g,
        start_region: String::new(),
        goal_region: String::new(),
        behaviour: Default::default(),
        hull_m: None,
        class: None,
    });
    scenario.routes.push(rp.plan(s, g).unwrap());
    let planner = PlannerConfig {
        n_samples: 64,
        n_steps: 20,
        seed: 3,
        ..PlannerConfig::default()
    };
    let sim = SimConfig {
        min_timeout_s: 2.0,
        timeout_route_factor: 1e-3,
        ..SimConfig::default()
    };
    let cost = CostConfig::default();
    let setup = EpisodeSetup {
        map: map.clone(),
        params: &p,
        sim: &sim,
        planner: &planner,
        cost: &cost,
        scenario: &scenario,
    };
    let counting = Arc::new(Counting::default());
    let mut steps = 0usize;
    let run = |est: gracht_mppi::navigator::GoalEstimator, steps: &mut usize| {
        gracht_experiments::run_decentralized(
            &setup,
            &est,
            gracht_mppi::navigator::Coupling::Interactive,
            TrajectoryRecorder::default(),
            |_, s| {
                assert_eq!(s.len(), 3);
                *steps += 1;
            },
        )
        .unwrap()
    };
    let shared = run(
        gracht_mppi::navigator::GoalEstimator::Forecast(counting.clone()),
        &mut steps,
    );
    assert!(steps >= 10, "{steps} steps");
    assert_eq!(
        counting.0.load(std::sync::atomic::Ordering::Relaxed),
        3 * steps
    );
    // The same episode as with the plain constant-velocity model.
    let plain = run(
        gracht_experiments::methods::goal_estimator("cvm", &Default::default()).unwrap(),
        &mut 0,
    );
    assert_eq!(shared.records, plain.records);
}

/// The head-on scenario with vessel 1 stubborn, sailed by `method` with `planner`: the outcome and
/// vessel 0's estimates of vessel 1, step by step (time, estimate, planned jointly).
fn stubborn_head_on(planner: &PlannerConfig, method: &str) -> (Outcome, Vec<(f64, f64, bool)>) {
    let (map, p, mut scenario) = head_on_scenario(0.1);
    scenario.vessels[1].behaviour =
        gracht_world::traffic::Behaviour::Stubborn(gracht_world::traffic::SkipperConfig::default());
    let (sim, cost) = (SimConfig::default(), CostConfig::default());
    let setup = EpisodeSetup {
        map,
        params: &p,
        sim: &sim,
        planner,
        cost: &cost,
        scenario: &scenario,
    };
    let mut seen: Vec<(f64, f64, bool)> = Vec::new();
    let (r, _) = run_method(
        &setup,
        &Method::parse(method).unwrap(),
        TrajectoryRecorder::default(),
        |world, view| {
            if let StepView::Navigation(steps) = view {
                for s in steps.iter().filter(|s| s.id == 0) {
                    for &(id, c, reacts) in &s.cooperation {
                        if id == 1 {
                            seen.push((world.time_s, c, reacts));
                        }
                    }
                }
            }
        },
    )
    .unwrap();
    (r.outcome, seen)
}

/// Cooperation-aware planning (`ca-mppi-*`): a stubborn vessel that holds its course head-on is
/// seen not to react and is planned as a fixed obstacle on its forecast, and the ego gets past
/// it; vessels that communicate are trusted outright.
#[test]
fn cooperation_aware_planning_does_not_count_on_a_stubborn_vessel() {
    let planner = PlannerConfig {
        n_samples: 768,
        seed: 7,
        ..PlannerConfig::default()
    };
    let (outcome, seen) = stubborn_head_on(&planner, "ca-mppi-cvm");
    assert!(matches!(outcome, Outcome::Success { .. }), "{outcome}");
    assert!(seen.len() > 100, "{}", seen.len());
    // Never planned jointly: it never reacted as the joint plan expected.
    assert!(seen.iter().all(|(_, _, reacts)| !reacts), "{seen:?}");
    let lowest = seen.iter().map(|s| s.1).fold(1.0, f64::min);
    assert!(lowest < 0.05, "lowest cooperation {lowest}");

    let (map, p, _) = head_on_scenario(0.1);
    let (sim, cost) = (SimConfig::default(), CostConfig::default());
    // Two autonomous vessels that communicate: each trusts the other.
    let (_, _, scenario) = head_on_scenario(0.1);
    let setup = EpisodeSetup {
        map,
        params: &p,
        sim: &sim,
        planner: &planner,
        cost: &cost,
        scenario: &scenario,
    };
    let mut trusted = 0;
    let (r, _) = run_method(
        &setup,
        &Method::parse("ca-mppi-comm").unwrap(),
        TrajectoryRecorder::default(),
        |_, view| {
            if let StepView::Navigation(steps) = view {
                for s in steps {
                    assert!(s.cooperation.iter().all(|c| c.1 == 1.0 && c.2), "{s:?}");
                    trusted += s.cooperation.len();
                }
            }
        },
    )
    .unwrap();
    assert!(
        matches!(r.outcome, Outcome::Success { .. }),
        "{}",
        r.outcome
    );
    assert!(trusted > 100);
}

/// The estimator's settings come from the planner's configuration (`[planner.cooperation]`): with
/// a prior above `react_above` a stubborn vessel is planned jointly from the first step, and its
/// estimate falls as it is seen not to react.
#[test]
fn the_cooperation_settings_reach_the_estimator() {
    let mut planner = PlannerConfig {
        n_samples: 768,
        seed: 7,
        ..PlannerConfig::default()
    };
    planner.cooperation.prior = 0.9;
    planner.validate().unwrap();
    let (outcome, seen) = stubborn_head_on(&planner, "ia-mppi-cvm");
    assert!(matches!(outcome, Outcome::Success { .. }), "{outcome}");
    let (_, estimate, joint) = seen.first().copied().unwrap();
    assert!(joint && estimate > 0.85, "first estimate {estimate}");
    // The evidence goes against it (with the default prior of 0.3 the same vessel falls below
    // 0.05 and is never planned jointly: the test above).
    let lowest = seen.iter().map(|c| c.1).fold(1.0, f64::min);
    assert!(lowest < 0.8, "lowest cooperation {lowest}");
}

/// The last line of defence: a stubborn vessel bearing down head-on, 14 m away at 1.5 m/s each.
/// The joint plan counts on it to share the avoidance and keeps less than the margin against its
/// constant-velocity track: the check fires and the ego takes a plan that keeps a wider gap.
/// With the other vessel far away it does not fire.
#[test]
fn the_last_line_of_defence_fires_when_the_plan_counts_on_a_vessel_that_holds_its_course() {
    use gracht_mppi::Planner;
    use gracht_mppi::defence::{DefenceConfig, closest_approach, constant_velocity_track};
    use gracht_mppi::navigator::{Coupling, GoalEstimator, Navigator};
    use gracht_world::predict::AgentHistory;
    let (map, p, mut scenario) = head_on_scenario(0.1);
    scenario.vessels[1].behaviour =
        gracht_world::traffic::Behaviour::Stubborn(gracht_world::traffic::SkipperConfig::default());
    let planner = PlannerConfig {
        n_samples: 512,
        seed: 3,
        ..PlannerConfig::default()
    };
    let (sim, cost) = (SimConfig::default(), CostConfig::default());
    let navigator = || Navigator {
        id: 0,
        planner: Planner::for_map(planner.clone(), cost.clone(), &p, &map).unwrap(),
        estimator: GoalEstimator::Forecast(Arc::new(ConstantVelocity::default())),
        coupling: Coupling::Interactive,
        cooperation: None,
        probe: None,
        defence: Some(DefenceConfig::default()),
        overtake: Default::default(),
        scratch: Default::default(),
    };
    let at = |gap_x: f64| {
        let mut world = World::new(
            map.clone(),
            sim.clone(),
            scenario.sim_vessels(&p),
            scenario.routes.clone(),
        )
        .unwrap();
        // On the same line, bow to bow, both at 1.5 m/s.
        world.vessels[0].state = VesselState {
            vx: 1.5,
            ..VesselState::at_rest(Vec2::new(40.0, 20.0), 0.0)
        };
        world.vessels[1].state = VesselState {
            vx: -1.5,
            ..VesselState::at_rest(Vec2::new(40.0 + gap_x, 20.0), std::f64::consts::PI)
        };
        let histories: Vec<AgentHistory> = world
            .vessels
            .iter()
            .map(|v| AgentHistory {
                id: v.id,
                states: vec![(world.time_s - 0.1, v.state), (world.time_s, v.state)],
            })
            .collect();
        let mut nav = navigator();
        let step = nav.step(&world, &histories).unwrap().unwrap();
        (world, step)
    };
    let (world, step) = at(14.0);
    let d = step.defence.expect("the check fires");
    assert_eq!(d.threat.other, 1);
    assert!(d.threat.gap_m < 0.5 && d.threat.in_s <= 4.0, "{d:?}");
    assert!(d.acted, "{d:?}");
    // What it sails now keeps a wider gap against the other holding its course.
    let track = constant_velocity_track(&world.vessels[1].state, 0.1, 100);
    let kept = closest_approach(
        &step.plan.agents[0].trajectory,
        &p,
        &[(1, &p, track.as_slice())],
        0.1,
        4.0,
    )
    .unwrap();
    assert!(kept.gap_m >= d.threat.gap_m + 0.1, "{kept:?} against {d:?}");
    // 80 m apart: no threat within 4 s, nothing fires.
    let (_, far) = at(80.0);
    assert!(far.defence.is_none(), "{:?}", far.defence);
}

/// The recommended `ia-mppi-*` methods count the defence's firings in the episode; the paper's
/// joint IA-MPPI has none to count.
#[test]
fn defended_methods_count_the_defence_and_the_joint_one_does_not() {
    let (map, p, scenario) = head_on_scenario(0.2);
    let planner = PlannerConfig {
        n_samples: 64,
        n_steps: 30,
        seed: 7,
        ..PlannerConfig::default()
    };
    let sim = SimConfig {
        min_timeout_s: 5.0,
        timeout_route_factor: 1e-3,
        ..SimConfig::default()
    };
    let cost = CostConfig::default();
    let setup = EpisodeSetup {
        map: map.clone(),
        params: &p,
        sim: &sim,
        planner: &planner,
        cost: &cost,
        scenario: &scenario,
    };
    let count = |m: &str| {
        run_method(
            &setup,
            &Method::parse(m).unwrap(),
            TrajectoryRecorder::default(),
            |_, _| {},
        )
        .unwrap()
        .0
        .defence
    };
    assert!(count("ia-mppi-cvm").is_some());
    assert!(count("ia-mppi-joint-cvm").is_none());
    assert!(count("ca-mppi-cvm").is_none());
}
