//! Planner API properties: determinism across thread counts, typed failures, warm start.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_mppi::*;
use gracht_world::*;

fn agents_pg() -> (Map, Vec<PlanAgent>) {
    let map = load_shipped("prinsengracht", Some(0.2)).unwrap();
    (map, fixtures::pg_junction(4))
}

fn planner(map: &Map, threads: usize) -> Planner {
    let cfg = PlannerConfig {
        n_samples: 500,
        n_steps: 60,
        n_threads: threads,
        seed: 42,
        ..Default::default()
    };
    Planner::for_map(
        cfg,
        CostConfig::default(),
        &VesselParams::preset("roboat-full").unwrap(),
        map,
    )
    .unwrap()
}

#[test]
fn identical_results_for_any_thread_count() {
    let (map, agents) = agents_pg();
    let mut one = planner(&map, 1);
    let mut two = planner(&map, 2);
    let mut three = planner(&map, 3);
    for _ in 0..3 {
        let (a, b, c) = (one.plan(&agents), two.plan(&agents), three.plan(&agents));
        assert!(a.failure.is_none());
        for (x, y) in [(&a, &b), (&a, &c)] {
            assert_eq!(x.command.map(f64::to_bits), y.command.map(f64::to_bits));
            assert_eq!(x.agents, y.agents);
            assert_eq!(x.total_cost.to_bits(), y.total_cost.to_bits());
        }
    }
    // A different seed gives a different plan (the noise is really used).
    let cfg = PlannerConfig {
        seed: 43,
        ..one.config().clone()
    };
    let mut other = Planner::for_map(
        cfg,
        CostConfig::default(),
        &VesselParams::preset("roboat-full").unwrap(),
        &map,
    )
    .unwrap();
    assert_ne!(
        other.plan(&agents).command,
        planner(&map, 1).plan(&agents).command
    );
}

#[test]
fn plan_has_every_vessel_and_a_cost_breakdown() {
    let (map, agents) = agents_pg();
    let mut p = planner(&map, 0);
    let plan = p.plan(&agents);
    assert_eq!(plan.agents.len(), 4);
    for a in &plan.agents {
        assert_eq!(a.inputs.len(), 60);
        assert_eq!(a.trajectory.len(), 61);
        assert!(a.inputs.iter().flatten().all(|u| u.abs() <= 225.0));
    }
    let names: Vec<_> = plan.costs.iter().map(|c| c.name).collect();
    for n in [
        "tracking",
        "static_obstacle",
        "collision",
        "head_on",
        "crossing",
        "stand_on",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    assert!((plan.total_cost - plan.costs.iter().map(|c| c.value).sum::<f64>()).abs() < 1e-9);
    assert!(plan.effective_samples >= 1.0 && plan.effective_samples <= 500.0);
    assert_eq!(plan.command, plan.agents[0].inputs[0]);
    let tracking = plan
        .costs
        .iter()
        .find(|c| c.name == "tracking")
        .unwrap()
        .value;
    assert!(tracking > 0.0);
}

#[test]
fn a_lone_vessel_sets_off_towards_its_goal() {
    let (map, agents) = agents_pg();
    let mut p = planner(&map, 1);
    let mut ego = agents[0];
    ego.state.vx = 0.0;
    ego.state.vy = 0.0;
    let mut plan = p.plan(&[ego]);
    for _ in 0..10 {
        plan = p.plan(&[ego]);
    }
    assert!(
        plan.command[0] + plan.command[1] > 100.0,
        "{:?}",
        plan.command
    );
    let end = plan.agents[0].trajectory.last().unwrap();
    // Full thrust from rest covers ≈ 5 m in the 6 s horizon.
    assert!(end.y > ego.state.y + 3.0, "{end:?}");
}

#[test]
fn non_finite_state_is_a_typed_failure_with_a_safe_command() {
    let (map, mut agents) = agents_pg();
    let mut p = planner(&map, 1);
    agents[2].state.vx = f64::NAN;
    let plan = p.plan(&agents);
    assert!(
        matches!(
            plan.failure,
            Some(PlanError::NonFiniteState { agent: 2, .. })
        ),
        "{:?}",
        plan.failure
    );
    assert_eq!(plan.command, [0.0; 4]);
    assert_eq!(plan.command_for(0), Some([0.0; 4]));
    agents[2].state.vx = 0.0;
    agents[1].goal = Vec2::new(f64::INFINITY, 0.0);
    assert!(matches!(
        p.plan(&agents).failure,
        Some(PlanError::NonFiniteGoal { agent: 1 })
    ));
    assert!(matches!(p.plan(&[]).failure, Some(PlanError::NoAgents)));
}

#[test]
fn bad_config_is_rejected_with_its_key() {
    let (map, _) = agents_pg();
    let p = VesselParams::preset("roboat-full").unwrap();
    let e = Planner::for_map(
        PlannerConfig {
            lambda: 0.0,
            ..Default::default()
        },
        CostConfig::default(),
        &p,
        &map,
    )
    .unwrap_err();
    assert!(e.to_string().contains("planner.lambda"), "{e}");
    // Physically meaningless values are refused with the allowed range (a 1 km distance-field
    // cell would stop the planner seeing quays).
    for v in [1000.0, 1e9, f64::NAN, -1.0, 0.0] {
        let e = PlannerConfig {
            field_resolution_m: v,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("planner.field_resolution_m") && e.contains("[0.01, 1]"),
            "{v}: {e}"
        );
    }
    for (c, key) in [
        (
            CostConfig {
                collision: 1e30,
                ..Default::default()
            },
            "cost.collision",
        ),
        (
            CostConfig {
                head_on_radius_m: 1e9,
                ..Default::default()
            },
            "cost.head_on_radius_m",
        ),
        (
            CostConfig {
                collision_margin_m: 500.0,
                ..Default::default()
            },
            "cost.collision_margin_m",
        ),
        (
            CostConfig {
                stand_on_react_s: -1.0,
                ..Default::default()
            },
            "cost.stand_on_react_s",
        ),
        (
            CostConfig {
                reversing_narrow: Some(f64::NAN),
                ..Default::default()
            },
            "cost.reversing_narrow",
        ),
    ] {
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains(key) && e.contains("must be in"), "{e}");
    }
    for c in [
        PlannerConfig {
            dt_s: 1e-300,
            ..Default::default()
        },
        PlannerConfig {
            sensing_radius_m: 1e9,
            ..Default::default()
        },
        PlannerConfig {
            goal_sight_margin_m: f64::INFINITY,
            ..Default::default()
        },
    ] {
        assert!(c.validate().is_err(), "{c:?}");
    }
    let e = Planner::for_map(
        PlannerConfig::default(),
        CostConfig {
            head_on_angle_deg: 10.0,
            ..Default::default()
        },
        &p,
        &map,
    )
    .unwrap_err();
    assert!(e.to_string().contains("cost.head_on_angle_deg"), "{e}");
}

#[test]
fn warm_start_carries_the_plan_forward() {
    let (map, agents) = agents_pg();
    let mut p = planner(&map, 1);
    let first = p.plan(&agents);
    // With no noise at all, the next plan is exactly the shifted previous one.
    let cfg = PlannerConfig {
        sigma_n: [0.0; 4],
        ..p.config().clone()
    };
    let mut q = Planner::for_map(
        cfg,
        CostConfig::default(),
        &VesselParams::preset("roboat-full").unwrap(),
        &map,
    )
    .unwrap();
    let a = q.plan(&agents);
    let b = q.plan(&agents);
    // A vessel new to the planner starts from the thrust that holds its velocity (here it
    // sails, so not zero).
    let hold = gracht_world::holding_thrust(
        &VesselParams::preset("roboat-full").unwrap(),
        &agents[0].state,
    )
    .map(|u| u as f32 as f64);
    assert!(hold.iter().any(|u| *u != 0.0));
    assert_eq!(a.agents[0].inputs, vec![hold; 60]);
    assert_eq!(b.agents[0].inputs[0], a.agents[0].inputs[1]);
    assert!(first.failure.is_none());
}

#[test]
fn decoupled_planning_avoids_a_fixed_moving_obstacle() {
    let (map, agents) = agents_pg();
    let ego = agents[0];
    // A vessel lying across the ego's course, 7 m ahead, that stays there whatever the ego does.
    let blocker = VesselState::at_rest(Vec2::new(ego.state.x, ego.state.y + 7.0), 0.0);
    let obstacle = MovingObstacle {
        id: 9,
        goal: blocker.position(),
        states: vec![blocker; 61],
        class: Default::default(),
    };
    let closest = |plan: &Plan| {
        plan.agents[0]
            .trajectory
            .iter()
            .map(|q| q.position().distance(blocker.position()))
            .fold(f64::INFINITY, f64::min)
    };
    let mut alone = planner(&map, 1);
    let mut among = planner(&map, 1);
    let (mut free, mut avoid) = (
        alone.plan(&[ego]),
        among.plan_among(&ego, std::slice::from_ref(&obstacle)),
    );
    for _ in 0..15 {
        free = alone.plan(&[ego]);
        avoid = among.plan_among(&ego, std::slice::from_ref(&obstacle));
    }
    assert!(free.failure.is_none() && avoid.failure.is_none());
    // Negative control: without the obstacle the ego's plan runs through where it lies.
    assert!(closest(&free) < 1.5, "alone: {}", closest(&free));
    assert!(closest(&avoid) > 3.0, "among: {}", closest(&avoid));
    // The obstacle is reported with exactly the trajectory it was given.
    assert_eq!(avoid.agents.len(), 2);
    assert_eq!(avoid.agents[1].id, 9);
    for q in &avoid.agents[1].trajectory {
        assert!(q.position().distance(blocker.position()) < 1e-5, "{q:?}");
    }
}

#[test]
fn mixed_planning_is_joint_with_the_free_vessels_and_decoupled_from_the_fixed() {
    let (map, agents) = agents_pg();
    assert!(agents.len() >= 3, "{}", agents.len());
    // No obstacle: exactly plan(); only the ego free: exactly plan_among.
    let (mut a, mut b) = (planner(&map, 1), planner(&map, 1));
    let (pa, pb) = (a.plan(&agents), b.plan_mixed(&agents, &[]));
    assert_eq!(pa.command, pb.command);
    assert_eq!(pa.agents[0].trajectory, pb.agents[0].trajectory);
    let track = |s: VesselState| -> Vec<VesselState> {
        // Holding its velocity for the horizon.
        (0..=60)
            .map(|t| {
                let dt = 0.1 * t as f64;
                VesselState {
                    x: s.x + s.vx * dt,
                    y: s.y + s.vy * dt,
                    ..s
                }
            })
            .collect()
    };
    let obstacles: Vec<MovingObstacle> = agents[1..]
        .iter()
        .map(|o| MovingObstacle {
            id: o.id,
            goal: o.goal,
            states: track(o.state),
            class: Default::default(),
        })
        .collect();
    let (mut c, mut d) = (planner(&map, 1), planner(&map, 1));
    let (pc, pd) = (
        c.plan_among(&agents[0], &obstacles),
        d.plan_mixed(&agents[..1], &obstacles),
    );
    assert_eq!(pc.command, pd.command);
    assert_eq!(pc.agents.len(), pd.agents.len());
    // Ego and the first neighbour free, the others fixed: the neighbour is planned (its
    // trajectory is the optimizer's, not the given track), the others keep their tracks.
    let mut e = planner(&map, 1);
    let pe = e.plan_mixed(&agents[..2], &obstacles[1..]);
    assert!(pe.failure.is_none());
    assert_eq!(pe.agents.len(), agents.len());
    assert_eq!(pe.agents[1].id, agents[1].id);
    assert!(!pe.agents[1].inputs.is_empty());
    for (plan, given) in pe.agents[2..].iter().zip(&obstacles[1..]) {
        assert_eq!(plan.id, given.id);
        for (q, g) in plan.trajectory.iter().zip(&given.states) {
            assert!(q.position().distance(g.position()) < 1e-4, "{q:?} vs {g:?}");
        }
    }
    // Nothing free: no agents (an obstacle never becomes the ego).
    let mut f = planner(&map, 1);
    assert_eq!(
        f.plan_mixed(&[], &obstacles).failure,
        Some(PlanError::NoAgents)
    );
}

/// A planner with the default 10 s horizon (500 samples, one thread) and `cost`.
fn planner_with(map: &Map, cost: CostConfig) -> Planner {
    let cfg = PlannerConfig {
        n_samples: 500,
        n_steps: 100,
        n_threads: 1,
        seed: 42,
        ..Default::default()
    };
    Planner::for_map(
        cfg,
        cost,
        &VesselParams::preset("roboat-full").unwrap(),
        map,
    )
    .unwrap()
}

/// [`planner_with`] counting a fixed give-way vessel `react_s` ahead when it stands on.
fn standing_on(map: &Map, react_s: f64) -> Planner {
    planner_with(
        map,
        CostConfig {
            stand_on_react_s: react_s,
            ..Default::default()
        },
    )
}

#[test]
fn a_stand_on_ego_counts_a_fixed_give_way_vessel_only_as_far_ahead_as_it_is_told() {
    let map = load_shipped("prinsengracht", Some(0.2)).unwrap();
    let ego = fixtures::pg_junction(3)[2]; // (23, 34) heading east at 1.2 m/s
    let crossing = |y: f64, heading: f64| {
        let mut v = fixtures::pg_junction(4)[3];
        v.state = VesselState {
            x: 33.5,
            y,
            heading,
            vx: 0.0,
            vy: 1.2 * heading.sin(),
            yaw_rate: 0.0,
        };
        fixtures::cvm_obstacles(&map, &[ego, v], 0.1, 100).unwrap()
    };
    let sail = |react_s: f64, full: bool, obstacles: &[MovingObstacle]| {
        let mut p = standing_on(&map, react_s);
        let mut plan = Plan::default();
        for _ in 0..11 {
            plan = if full {
                p.plan_among_full_horizon(&ego, obstacles)
            } else {
                p.plan_among(&ego, obstacles)
            };
        }
        assert!(plan.failure.is_none());
        plan.agents[0].trajectory.clone()
    };
    use std::f64::consts::FRAC_PI_2;
    // From the north arm, heading south: the ego is on its starboard bow, it gives way, and on
    // their constant velocities the two would meet in about 8.5 s.
    let give_way = crossing(44.0, -FRAC_PI_2);
    let (whole, late) = (sail(0.0, false, &give_way), sail(4.0, false, &give_way));
    // Counting the whole horizon the ego slows for it; counting 4 s it holds its speed for now.
    assert!(
        late[50].x > whole[50].x + 0.5,
        "at 5 s: {:.2} against {:.2}",
        late[50].x,
        whole[50].x
    );
    // The defence's trial plan counts the whole horizon whatever the setting.
    assert_eq!(sail(4.0, true, &give_way), whole);
    // From the south arm, heading north, the other is on the ego's starboard bow: the ego gives
    // way and counts it over the whole horizon either way.
    let stand_on = crossing(24.0, FRAC_PI_2);
    assert_eq!(sail(4.0, false, &stand_on), sail(0.0, false, &stand_on));
}

#[test]
fn a_crawling_stand_on_ego_counts_the_whole_horizon() {
    // As above, the ego at 0.5 m/s, under half the reference speed (1.5 m/s), the give-way vessel
    // 3.5 m closer: no longer under way enough to stand on, it counts the whole horizon.
    let map = load_shipped("prinsengracht", Some(0.2)).unwrap();
    let mut ego = fixtures::pg_junction(3)[2];
    ego.state.vx = 0.5;
    let mut other = fixtures::pg_junction(4)[3];
    other.state = VesselState {
        x: 33.5,
        y: 40.5,
        heading: -std::f64::consts::FRAC_PI_2,
        vx: 0.0,
        vy: -1.2,
        yaw_rate: 0.0,
    };
    let obstacles = fixtures::cvm_obstacles(&map, &[ego, other], 0.1, 100).unwrap();
    let sail = |react_s: f64| {
        let mut p = standing_on(&map, react_s);
        let mut plan = Plan::default();
        for _ in 0..11 {
            plan = p.plan_among(&ego, &obstacles);
        }
        assert!(plan.failure.is_none());
        plan.agents[0].trajectory.clone()
    };
    assert_eq!(sail(4.0), sail(0.0));
}

#[test]
fn a_vessel_astern_where_it_cannot_turn_backs_through_at_its_own_weight() {
    // Table II's PG-019 (`scenarios/arch/stern-first.toml` at 20 s): stern first in the
    // Leidsegracht north bridge's 7 m east arch, creeping north at 0.19 m/s, its local goal 10 m
    // beyond the arch.
    let map = load_shipped("prinsengracht", Some(0.2)).unwrap();
    let mut ego = fixtures::pg_junction(1)[0];
    ego.state = VesselState {
        x: 41.516,
        y: 50.516,
        heading: -1.083,
        vx: 0.042,
        vy: 0.181,
        yaw_rate: 0.048,
    };
    ego.goal = gracht_world::Vec2::new(40.709, 60.291);
    let sail = |narrow: Option<f64>, ego: &PlanAgent| {
        let cost = CostConfig {
            reversing_narrow: narrow,
            ..Default::default()
        };
        let mut p = planner_with(&map, cost);
        let mut plan = Plan::default();
        for _ in 0..11 {
            plan = p.plan_among(ego, &[]);
        }
        assert!(plan.failure.is_none());
        plan.agents[0].trajectory.clone()
    };
    let (full, narrow) = (sail(None, &ego), sail(Some(2.0), &ego));
    // With the full weight it plans to creep on; with 2 it backs through faster.
    let (crept, backed) = (full[50].y - ego.state.y, narrow[50].y - ego.state.y);
    assert!(
        backed > crept + 0.5,
        "in 5 s: {backed:.2} m against {crept:.2} m"
    );
    // Moving ahead there, or astern in open water, it plans the same either way.
    let mut ahead = ego;
    ahead.state.heading = 1.5;
    assert_eq!(sail(None, &ahead), sail(Some(2.0), &ahead));
    let mut open = ego;
    open.state.x = 40.5;
    open.state.y = 36.0;
    open.goal = gracht_world::Vec2::new(40.5, 44.0);
    assert_eq!(sail(None, &open), sail(Some(2.0), &open));
}
