//! Behaviour of the centralized planner on canal encounters, at reduced K (tests must be quick) but
//! with the full horizon: each fails if the planner, a cost term or a rule is wrong.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_mppi::{CentralizedController, CostConfig, Planner, PlannerConfig};
use gracht_world::test_maps::STRAIGHT_CANAL;
use gracht_world::*;
use std::sync::Arc;

fn planner_config() -> PlannerConfig {
    PlannerConfig {
        n_samples: 768,
        seed: 7,
        ..PlannerConfig::default()
    }
}

struct Run {
    world: World,
    outcome: Outcome,
    /// Per step, every vessel's state (vessels that are done keep their last state).
    states: Vec<Vec<VesselState>>,
}

fn run(map: Map, starts: &[(Vec2, Vec2)]) -> Run {
    run_with(CostConfig::default(), map, starts)
}

/// The same costs without the navigation rules: the negative control of the rule tests.
fn no_rules() -> CostConfig {
    CostConfig {
        head_on: 0.0,
        crossing: 0.0,
        stand_on: 0.0,
        ..CostConfig::default()
    }
}

fn run_with(costs: CostConfig, map: Map, starts: &[(Vec2, Vec2)]) -> Run {
    let p = VesselParams::preset("roboat-full").unwrap();
    let map = Arc::new(map);
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
    let mut vessels = Vec::new();
    let mut routes = Vec::new();
    for (i, (s, g)) in starts.iter().enumerate() {
        let route = rp.plan(*s, *g).unwrap();
        let heading = (route.point_at(3.0) - *s).angle();
        vessels.push(SimVessel::new(
            i as AgentId,
            p.clone(),
            VesselState::at_rest(*s, heading),
            *g,
        ));
        routes.push(route);
    }
    let mut world = World::new(map.clone(), SimConfig::default(), vessels, routes).unwrap();
    let planner = Planner::for_map(planner_config(), costs, &p, &map).unwrap();
    let mut ctl = CentralizedController::new(planner);
    let mut states = vec![world.vessels.iter().map(|v| v.state).collect::<Vec<_>>()];
    let outcome = loop {
        let (inputs, plan) = ctl.control(&world);
        assert!(plan.failure.is_none(), "{:?}", plan.failure);
        let out = world.step(&inputs).unwrap();
        states.push(world.vessels.iter().map(|v| v.state).collect());
        if let Some(o) = out {
            break o;
        }
    };
    Run {
        world,
        outcome,
        states,
    }
}

/// Smallest distance between two hull rectangles (0 when they overlap), sampled on the outlines.
fn hull_distance(p: &VesselParams, a: &VesselState, b: &VesselState) -> f64 {
    let ha = p.hull(a.position(), a.heading);
    let hb = p.hull(b.position(), b.heading);
    if ha.overlaps(&hb) {
        return 0.0;
    }
    let (mut pa, mut pb) = (Vec::new(), Vec::new());
    ha.sample_points(0.1, &mut pa);
    hb.sample_points(0.1, &mut pb);
    pa.iter()
        .flat_map(|x| pb.iter().map(move |y| x.distance(*y)))
        .fold(f64::INFINITY, f64::min)
}

/// (whether the east-bound vessel had the other on its port side when abeam, closest hull gap).
fn head_on(costs: CostConfig) -> (Outcome, Option<bool>, f64) {
    let map = Map::from_toml_str(STRAIGHT_CANAL, "straight.toml", Some(0.1)).unwrap();
    let r = run_with(
        costs,
        map,
        &[
            (Vec2::new(12.0, 20.0), Vec2::new(108.0, 20.0)),
            (Vec2::new(108.0, 20.0), Vec2::new(12.0, 20.0)),
        ],
    );
    let p = VesselParams::preset("roboat-full").unwrap();
    let mut min_gap = f64::INFINITY;
    let mut passed_port = None;
    for s in &r.states {
        let (a, b) = (&s[0], &s[1]);
        if r.world.vessels.iter().all(|v| v.distance_m > 0.0) && a.x < b.x + 30.0 {
            min_gap = min_gap.min(hull_distance(&p, a, b));
        }
        // At the moment they are abeam: which side is the other vessel on?
        if passed_port.is_none() && a.x >= b.x {
            let h = Vec2::from_angle(a.heading);
            passed_port = Some(h.cross(b.position() - a.position()) > 0.0);
        }
    }
    (r.outcome, passed_port, min_gap)
}

#[test]
fn head_on_in_a_straight_canal_passes_port_to_port() {
    let (outcome, passed_port, min_gap) = head_on(CostConfig::default());
    assert!(matches!(outcome, Outcome::Success { .. }), "{outcome}");
    assert_eq!(
        passed_port,
        Some(true),
        "the east-bound vessel must have the other on its port side"
    );
    assert!(
        min_gap >= 2.0,
        "hulls came within {min_gap:.2} m (less than a hull width)"
    );
}

/// (outcome, x of vessel 1 minus x of vessel 0 when vessel 0 crosses vessel 1's track).
fn crossing(costs: CostConfig) -> (Outcome, f64) {
    let map = load_shipped("prinsengracht", None).unwrap();
    // Vessel 0 comes up the Leidsegracht from the south heading north; vessel 1 comes from the east
    // along the Prinsengracht heading west: 1 is on 0's starboard side, so 0 gives way. Vessel 0 is
    // closer to the junction: left alone it would cross first, ahead of vessel 1.
    let r = run_with(
        costs,
        map,
        &[
            (Vec2::new(41.0, 12.0), Vec2::new(41.0, 70.0)),
            (Vec2::new(70.0, 36.5), Vec2::new(6.0, 37.5)),
        ],
    );
    let s = r
        .states
        .iter()
        .find(|s| s[0].y >= s[1].y)
        .expect("vessel 0 crosses the Prinsengracht");
    (r.outcome, s[1].x - s[0].x)
}

#[test]
fn crossing_at_the_prinsengracht_junction_give_way_passes_behind() {
    let (outcome, dx) = crossing(CostConfig::default());
    assert!(matches!(outcome, Outcome::Success { .. }), "{outcome}");
    // When vessel 0 crosses vessel 1's track, vessel 1 must already be past (west of) it.
    assert!(
        dx < -2.0,
        "vessel 1 is {dx:.1} m east of vessel 0 when it crosses"
    );
    // Negative control: without the rules the give-way vessel crosses ahead.
    let (_, dx) = crossing(no_rules());
    assert!(dx > 0.0, "{dx}");
}

#[test]
fn around_the_bloemgracht_corner_without_touching_a_quay() {
    let map = load_shipped("bloemgracht", None).unwrap();
    let r = run(map, &[(Vec2::new(240.0, 101.0), Vec2::new(297.0, 150.0))]);
    assert!(
        matches!(r.outcome, Outcome::Success { .. }),
        "{}",
        r.outcome
    );
    let p = VesselParams::preset("roboat-full").unwrap();
    let min_clear = r
        .states
        .iter()
        .map(|s| {
            let mut pts = Vec::new();
            p.hull(s[0].position(), s[0].heading)
                .sample_points(0.2, &mut pts);
            pts.iter()
                .map(|q| r.world.map.clearance(*q))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        min_clear > 0.3,
        "hull came within {min_clear:.2} m of a quay"
    );
}
