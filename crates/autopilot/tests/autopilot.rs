//! The autopilot as a user embeds it: the example's canal crossing, the simulator's episode
//! replayed through it step by step (the same thrusts), and observations it must refuse.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[path = "../examples/canal_crossing.rs"]
#[allow(dead_code)]
mod canal_crossing;

use gracht_autopilot::{Autopilot, AutopilotConfig, AutopilotError, Neighbour, Observation};
use gracht_experiments::episode::run_decentralized_with;
use gracht_experiments::{EpisodeSetup, Method};
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::log::TrajectoryRecorder;
use gracht_world::traffic::{Behaviour, SkipperConfig};
use gracht_world::*;
use std::sync::Arc;

#[test]
fn the_example_crosses_the_junction_without_touching_the_other_boat() {
    let c = canal_crossing::sail(256, 120.0).unwrap();
    assert!(c.arrived_s.is_some(), "{c:?}");
    assert!(c.min_gap_m > 0.5, "{c:?}");
}

/// A head-on encounter in the straight canal: vessel 0 autonomous, vessel 1 stubborn (it follows
/// its route and never reacts).
fn encounter() -> (Arc<Map>, VesselParams, Scenario) {
    let map = Arc::new(
        Map::from_toml_str(test_maps::STRAIGHT_CANAL, "straight.toml", Some(0.1)).unwrap(),
    );
    let p = VesselParams::preset("roboat-full").unwrap();
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
    let mut vessels = Vec::new();
    let mut routes = Vec::new();
    for (i, (s, g)) in [
        (Vec2::new(12.0, 20.0), Vec2::new(100.0, 20.0)),
        (Vec2::new(70.0, 20.5), Vec2::new(12.0, 20.5)),
    ]
    .into_iter()
    .enumerate()
    {
        let route = rp.plan(s, g).unwrap();
        let heading = (route.point_at(3.0) - s).angle();
        vessels.push(ScenarioVessel {
            id: i as AgentId,
            start: VesselState::at_rest(s, heading),
            goal: g,
            start_region: String::new(),
            goal_region: String::new(),
            behaviour: if i == 0 {
                Behaviour::Autonomous
            } else {
                Behaviour::Stubborn(SkipperConfig::default())
            },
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

/// The simulator's episode and the autopilot fed what vessel 0 saw at each step give the same
/// thrusts: the episodes drive the planner the autopilot embeds.
#[test]
fn an_episode_replayed_through_the_autopilot_gives_the_same_thrusts() {
    for method in ["ia-mppi-cvm", "mppi-cvm", "ia-mppi-joint-cvm"] {
        let (map, p, scenario) = encounter();
        let planner = PlannerConfig {
            n_samples: 128,
            n_steps: 40,
            seed: 11,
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
        let Method::Decentralized {
            estimator,
            coupling,
            defence,
            ..
        } = Method::parse(method).unwrap()
        else {
            panic!("{method}")
        };
        // What each step saw (the world before it) and what vessel 0 planned.
        let start: Vec<(AgentId, VesselState, bool)> = scenario
            .vessels
            .iter()
            .map(|v| (v.id, v.start, true))
            .collect();
        let mut seen = vec![(0.0, start)];
        let mut thrusts = Vec::new();
        run_decentralized_with(
            &setup,
            &estimator,
            coupling,
            defence.as_ref(),
            TrajectoryRecorder::default(),
            |world, steps| {
                if let Some(s) = steps.iter().find(|s| s.id == 0) {
                    thrusts.push(s.command);
                }
                seen.push((
                    world.time_s,
                    world
                        .vessels
                        .iter()
                        .map(|v| (v.id, v.state, v.is_active()))
                        .collect(),
                ));
            },
        )
        .unwrap();
        assert!(thrusts.len() > 50, "{method}: {} steps", thrusts.len());
        let mut pilot = Autopilot::new(
            (*map).clone(),
            Some(p.clone()),
            method,
            AutopilotConfig {
                planner: planner.clone(),
                cost: cost.clone(),
                ..AutopilotConfig::default()
            },
        )
        .unwrap();
        pilot.set_route(scenario.routes[0].points.clone()).unwrap();
        for (k, want) in thrusts.iter().enumerate() {
            let (t, states) = &seen[k];
            let obs = Observation {
                time_s: *t,
                own: states[0].1,
                neighbours: states[1..]
                    .iter()
                    .filter(|s| s.2)
                    .map(|s| Neighbour::seen(s.0, s.1))
                    .collect(),
            };
            let got = pilot.step(&obs).unwrap();
            assert_eq!(got.thrust, *want, "{method}: step {k} at {t} s");
            assert!(got.step_ms > 0.0);
        }
    }
}

fn pilot() -> Autopilot {
    let map = Map::from_toml_str(test_maps::STRAIGHT_CANAL, "straight.toml", Some(0.2)).unwrap();
    let config = AutopilotConfig {
        planner: PlannerConfig {
            n_samples: 32,
            n_steps: 20,
            ..PlannerConfig::default()
        },
        ..AutopilotConfig::default()
    };
    Autopilot::new(
        map,
        Some(VesselParams::preset("roboat-full").unwrap()),
        "ia-mppi-cvm",
        config,
    )
    .unwrap()
}

fn at(x: f64) -> VesselState {
    VesselState::at_rest(Vec2::new(x, 20.0), 0.0)
}

#[test]
fn bad_observations_are_refused_with_what_was_wrong_and_change_nothing() {
    let mut p = pilot();
    let obs = |t: f64, neighbours: Vec<Neighbour>| Observation {
        time_s: t,
        own: at(12.0),
        neighbours,
    };
    assert!(matches!(
        p.step(&obs(0.0, vec![])),
        Err(AutopilotError::NoGoal)
    ));
    p.set_goal(Vec2::new(12.0, 20.0), Vec2::new(100.0, 20.0))
        .unwrap();
    p.step(&obs(1.0, vec![Neighbour::seen(3, at(60.0))]))
        .unwrap();
    let cases: Vec<(Observation, &str)> = vec![
        (obs(0.5, vec![]), "time goes back"),
        (obs(f64::NAN, vec![]), "time_s"),
        (obs(2.0, vec![Neighbour::seen(0, at(60.0))]), "the ego's id"),
        (
            obs(
                2.0,
                vec![Neighbour::seen(3, at(60.0)), Neighbour::seen(3, at(70.0))],
            ),
            "id 3 repeats",
        ),
        (
            obs(2.0, vec![Neighbour::seen(4, at(f64::INFINITY))]),
            "neighbours[0] (id 4): state",
        ),
        (
            obs(
                2.0,
                vec![Neighbour {
                    length_m: Some(-1.0),
                    ..Neighbour::seen(4, at(60.0))
                }],
            ),
            "length_m = -1",
        ),
        (
            Observation {
                own: at(f64::NAN),
                ..obs(2.0, vec![])
            },
            "own state",
        ),
    ];
    for (o, want) in cases {
        let e = p.step(&o).unwrap_err().to_string();
        assert!(e.contains(want), "{e} (wanted `{want}`)");
    }
    // Nothing was taken in: the next good observation is planned as if they had not come.
    p.step(&obs(1.1, vec![Neighbour::seen(3, at(59.9))]))
        .unwrap();
}

#[test]
fn methods_goals_and_routes_that_cannot_work_are_named() {
    let map = Map::from_toml_str(test_maps::STRAIGHT_CANAL, "straight.toml", Some(0.2)).unwrap();
    let e = Autopilot::new(map.clone(), None, "centralized", AutopilotConfig::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("centralized") && e.contains("its own boat"),
        "{e}"
    );
    let e = Autopilot::new(map.clone(), None, "ia-mppi-xyz", AutopilotConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("ia-mppi-xyz"), "{e}");
    let mut bad = AutopilotConfig::default();
    bad.planner.n_samples = 0;
    let e = Autopilot::new(map, None, "ia-mppi-cvm", bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("n_samples"), "{e}");
    let mut p = pilot();
    assert!(p.set_route(vec![Vec2::new(1.0, 1.0)]).is_err());
    // A goal on land has no water route.
    assert!(
        p.set_goal(Vec2::new(12.0, 20.0), Vec2::new(60.0, -50.0))
            .is_err()
    );
}

#[test]
fn the_command_reports_the_plan_and_the_neighbours() {
    let mut p = pilot();
    p.set_goal(Vec2::new(12.0, 20.0), Vec2::new(100.0, 20.0))
        .unwrap();
    let mut other = VesselState {
        vx: -1.0,
        ..VesselState::at_rest(Vec2::new(40.0, 20.0), std::f64::consts::PI)
    };
    let mut own = at(12.0);
    let mut last = None;
    for k in 0..30 {
        let t = k as f64 * 0.1;
        let c = p
            .step(&Observation {
                time_s: t,
                own,
                neighbours: vec![Neighbour::seen(9, other)],
            })
            .unwrap();
        own = gracht_world::vessel::step(p.vessel(), &own, &c.thrust, 0.1);
        other.x += other.vx * 0.1;
        last = Some(c);
    }
    let c = last.unwrap();
    assert_eq!(c.planned.len(), 21, "the current state and T = 20 more");
    assert!(c.failure.is_none());
    assert!(!c.arrived);
    assert_eq!(c.neighbours.len(), 1);
    let n = &c.neighbours[0];
    assert_eq!(n.id, 9);
    // Cooperation-aware: an estimate for it; a boat that merely holds its course is not trusted.
    let (prob, joint) = n.cooperation.unwrap();
    assert!((0.0..=1.0).contains(&prob) && !joint, "{n:?}");
    assert!(c.local_goal.x > own.x, "{c:?}");
}

#[test]
fn with_overtaking_on_the_command_names_the_slow_boat_it_passes() {
    let map = Map::from_toml_str(test_maps::STRAIGHT_CANAL, "straight.toml", Some(0.2)).unwrap();
    // Both sail east at 0.6 m/s, the Roboat 10 m behind: a slow boat, passed once it has been
    // slow for `slow_for_s` (5 s).
    let own = |t: f64| VesselState {
        vx: 0.6,
        ..VesselState::at_rest(Vec2::new(12.0 + 0.6 * t, 16.0), 0.0)
    };
    let slow = |t: f64| VesselState {
        vx: 0.6,
        ..VesselState::at_rest(Vec2::new(22.0 + 0.6 * t, 16.0), 0.0)
    };
    for enabled in [false, true] {
        let mut planner = PlannerConfig {
            n_samples: 32,
            n_steps: 20,
            ..PlannerConfig::default()
        };
        planner.overtake.enabled = enabled;
        let mut p = Autopilot::new(
            map.clone(),
            Some(VesselParams::preset("roboat-full").unwrap()),
            "ia-mppi-cvm",
            AutopilotConfig {
                planner,
                ..AutopilotConfig::default()
            },
        )
        .unwrap();
        p.set_goal(Vec2::new(12.0, 16.0), Vec2::new(110.0, 16.0))
            .unwrap();
        let mut step = |t: f64| {
            p.step(&Observation {
                time_s: t,
                own: own(t),
                neighbours: vec![Neighbour::seen(3, slow(t))],
            })
            .unwrap()
        };
        for t in [0.0, 2.0, 4.0] {
            assert_eq!(step(t).overtaking, None, "{t} s");
        }
        let c = step(5.5);
        if enabled {
            assert_eq!(c.overtaking, Some(3));
            // The passing goal: to port (north) of the slow boat, ahead of its bow.
            assert!(
                c.local_goal.y > 18.0 && c.local_goal.x > 24.0 + 0.6 * 5.5,
                "{:?}",
                c.local_goal
            );
        } else {
            assert_eq!(c.overtaking, None);
        }
    }
}
