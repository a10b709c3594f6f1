//! A lone vessel must reach any goal it has a route to (issue 11): on every shipped map, between
//! every pair of `low` regions, and from the quay corner where HG-014's last vessel stalled. Small
//! K (the sampler needs no more for one vessel), the full horizon; one test per map so that the
//! maps sail on parallel test threads.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_mppi::{CentralizedController, CostConfig, Planner, PlannerConfig};
use gracht_world::*;
use std::sync::Arc;

fn planner_config() -> PlannerConfig {
    PlannerConfig {
        n_samples: 256,
        n_threads: 1,
        seed: 11,
        ..PlannerConfig::default()
    }
}

/// Sails one vessel from `start` (at rest, heading along its route) to `goal`; the outcome.
fn sail(map: &Arc<Map>, planner: &mut Option<Planner>, start: Vec2, goal: Vec2) -> Outcome {
    let p = VesselParams::preset(&map.vessel).unwrap();
    let rp = RoutePlanner::new(map, RouteConfig::for_beam(p.beam_m));
    let route = rp.plan(start, goal).unwrap();
    let heading = (route.point_at(3.0) - start).angle();
    let vessel = SimVessel::new(0, p.clone(), VesselState::at_rest(start, heading), goal);
    let mut world =
        World::new(map.clone(), SimConfig::default(), vec![vessel], vec![route]).unwrap();
    // One planner per map (its distance field is the expensive part), warm starts forgotten.
    let mut pl = match planner.take() {
        Some(pl) => pl,
        None => Planner::for_map(planner_config(), CostConfig::default(), &p, map).unwrap(),
    };
    pl.reset();
    let mut ctl = CentralizedController::new(pl);
    let outcome = loop {
        let (inputs, plan) = ctl.control(&world);
        assert!(plan.failure.is_none(), "{:?}", plan.failure);
        if let Some(o) = world.step(&inputs).unwrap() {
            break o;
        }
    };
    *planner = Some(ctl.planner);
    outcome
}

/// The point of a region with the most clearance (on a 1 m lattice): a start or goal that any
/// scenario could have drawn there.
fn region_point(map: &Map, r: &Region) -> Vec2 {
    let b = r.bounds;
    let (nx, ny) = (b.width().ceil() as usize, b.height().ceil() as usize);
    let mut best = (f64::NEG_INFINITY, b.center());
    for i in 0..=nx {
        for j in 0..=ny {
            let q = Vec2::new(
                b.min.x + b.width() * i as f64 / nx.max(1) as f64,
                b.min.y + b.height() * j as f64 / ny.max(1) as f64,
            );
            let c = map.clearance(q);
            if c > best.0 {
                best = (c, q);
            }
        }
    }
    best.1
}

/// Every unordered pair of the map's `low` regions, sailed one way (the other way round is the
/// same route reversed; the pairs alternate the direction).
fn every_low_pair(name: &str) {
    let map = Arc::new(load_shipped(name, None).unwrap());
    let points: Vec<(String, Vec2)> = map
        .regions_tagged(RegionTag::Low)
        .map(|(_, r)| (r.name.clone(), region_point(&map, r)))
        .collect();
    assert!(points.len() >= 2, "{name} has {} low regions", points.len());
    let mut planner = None;
    let mut failed = Vec::new();
    let mut n = 0;
    for a in 0..points.len() {
        for b in (a + 1)..points.len() {
            let (from, to) = if (a + b) % 2 == 0 {
                (&points[a], &points[b])
            } else {
                (&points[b], &points[a])
            };
            let o = sail(&map, &mut planner, from.1, to.1);
            n += 1;
            if !matches!(o, Outcome::Success { .. }) {
                failed.push(format!("{} → {}: {o}", from.0, to.0));
            }
        }
    }
    assert!(
        failed.is_empty(),
        "{name}: {} of {n} failed: {failed:?}",
        failed.len()
    );
}

#[test]
fn lone_vessel_sails_between_every_pair_of_low_regions_herengracht() {
    every_low_pair("herengracht");
}

#[test]
fn lone_vessel_sails_between_every_pair_of_low_regions_prinsengracht() {
    every_low_pair("prinsengracht");
}

#[test]
fn lone_vessel_sails_between_every_pair_of_low_regions_bloemgracht() {
    every_low_pair("bloemgracht");
}

#[test]
fn lone_vessel_sails_between_every_pair_of_low_regions_open_crossing() {
    every_low_pair("open-crossing");
}

#[test]
fn lone_vessel_sails_between_every_pair_of_low_regions_amstel() {
    every_low_pair("amstel");
}

/// HG-014 (high suite, seed 1, w/comm.): vessel 0, bound from the west arm to the north arm,
/// yielded in the junction and was left north of the bridge pier near (70, 31), facing west; its
/// local goal 15 m along its route, (80.25, 41.9), lay behind the corner of the northern bridge's
/// west pier, and it stalled there for good after the other three had arrived. Alone, on its own
/// route, from there (its progress as it was: where it had sailed), it must arrive. With the goal
/// r_pg ahead along the route it deadlocks here (no progress for 20 s) at K = 256 and at 4500.
///
/// The route is the one HG-014 had, down the middle of the canals (`keep_starboard = 0`): with
/// today's lanes the route from its start runs through the south arch of the bridge instead, 15 m
/// from this pose, and the situation does not arise.
#[test]
fn lone_vessel_leaves_the_hg014_quay_corner() {
    let map = Arc::new(load_shipped("herengracht", None).unwrap());
    let p = VesselParams::preset(&map.vessel).unwrap();
    let rp = RoutePlanner::new(
        &map,
        RouteConfig {
            keep_starboard: 0.0,
            ..RouteConfig::for_beam(p.beam_m)
        },
    );
    let (start, goal) = (Vec2::new(40.22, 20.13), Vec2::new(89.33, 55.72));
    let route = rp.plan(start, goal).unwrap();
    // Where it was at 100 s, facing west (at rest: its speed was 0.13 m/s).
    let state = VesselState::at_rest(Vec2::new(70.2, 31.5), 3.09);
    let vessel = SimVessel::new(0, p.clone(), state, goal);
    let mut world =
        World::new(map.clone(), SimConfig::default(), vec![vessel], vec![route]).unwrap();
    // Its track in the episode, every 5 s up to the stall: the progress it had reached.
    for (x, y) in [
        (43.3, 20.4),
        (48.7, 20.8),
        (54.3, 21.7),
        (60.0, 22.4),
        (65.8, 22.9),
        (70.6, 23.0),
        (73.7, 24.2),
        (73.7, 25.4),
        (72.5, 29.0),
        (72.3, 30.3),
        (71.9, 30.4),
        (70.2, 31.5),
    ] {
        world.followers[0].update(Vec2::new(x, y));
    }
    let planner = Planner::for_map(planner_config(), CostConfig::default(), &p, &map).unwrap();
    let mut ctl = CentralizedController::new(planner);
    let outcome = loop {
        let (inputs, plan) = ctl.control(&world);
        assert!(plan.failure.is_none(), "{:?}", plan.failure);
        if let Some(o) = world.step(&inputs).unwrap() {
            break o;
        }
    };
    assert!(matches!(outcome, Outcome::Success { .. }), "{outcome}");
}
