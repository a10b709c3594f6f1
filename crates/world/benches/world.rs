//! Simulator step with 4 vessels, loading + rasterising the largest map (BG), its routes, and the
//! local goal along a route.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
use criterion::{Criterion, criterion_group, criterion_main};
use gracht_world::*;
use std::hint::black_box;
use std::sync::Arc;

fn sim_step(c: &mut Criterion) {
    let map = Arc::new(load_shipped("prinsengracht", None).expect("shipped map"));
    let p = VesselParams::preset("roboat-full").expect("preset");
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
    let s = sample_scenario(
        &map,
        &rp,
        &p,
        &ScenarioRequest::new(4, RegionTag::High, 1, &p),
    )
    .expect("scenario");
    let world = World::new(
        map,
        SimConfig::default(),
        s.sim_vessels(&p),
        s.routes.clone(),
    )
    .expect("world");
    let inputs = vec![[100.0, 90.0, 5.0, -5.0]; 4];
    c.bench_function("sim_step_4_vessels", |b| {
        b.iter_batched_ref(
            || world.clone(),
            |w| black_box(w.step(black_box(&inputs)).expect("step")),
            criterion::BatchSize::SmallInput,
        )
    });
}

fn map_load(c: &mut Criterion) {
    let mut g = c.benchmark_group("map_load");
    g.sample_size(10);
    g.bench_function("bloemgracht_0.1m", |b| {
        b.iter(|| black_box(load_shipped("bloemgracht", None).expect("map")))
    });
    g.finish();
}

/// The route planner of an episode: its search grid with the keep-to-starboard lanes (built once
/// per episode), and one route across the map.
fn routes(c: &mut Criterion) {
    let map = load_shipped("bloemgracht", None).expect("map");
    let p = VesselParams::preset("roboat-full").expect("preset");
    let mut g = c.benchmark_group("routes");
    g.sample_size(10);
    g.bench_function("route_planner_new_bloemgracht", |b| {
        b.iter(|| black_box(RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m))))
    });
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
    let s = sample_scenario(
        &map,
        &rp,
        &p,
        &ScenarioRequest::new(1, RegionTag::Low, 3, &p),
    )
    .expect("scenario");
    let (a, z) = (s.vessels[0].start.position(), s.vessels[0].goal);
    g.bench_function("plan_bloemgracht", |b| {
        b.iter(|| black_box(rp.plan(black_box(a), black_box(z)).expect("route")))
    });
    g.finish();
}

/// The local goal in sight along a route (every vessel, every planning step) and, for a vessel
/// that sees none of its route, the rejoin waypoint: Bloemgracht experiment 14 of Table I, vessel 2
/// westbound with its route through the north arch of the east mouth bridge, pushed into the south
/// arch (where it stood for 20 s before the rejoin).
fn local_goal(c: &mut Criterion) {
    let map = load_shipped("bloemgracht", None).expect("map");
    let p = VesselParams::preset("roboat-full").expect("preset");
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
    let route = rp
        .plan(Vec2::new(301.43, 130.01), Vec2::new(267.67, 98.17))
        .expect("route");
    let mut f = RouteFollower::new(route);
    let (r, clearance, step) = (p.local_goal_radius_m, 0.5 * p.beam_m + 2.0, 0.5);
    let mut g = c.benchmark_group("local_goal");
    let on_route = f.route.point_at(5.0);
    f.update(on_route);
    g.bench_function("in_sight_on_the_route", |b| {
        b.iter(|| black_box(f.goal_in_sight(&map, black_box(on_route), r, clearance, step, true)))
    });
    let mut f = RouteFollower::new(f.route.clone());
    let arch = Vec2::new(282.3, 100.1);
    f.update(arch);
    g.bench_function("rejoin_from_the_other_arch", |b| {
        b.iter(|| black_box(f.goal_in_sight(&map, black_box(arch), r, clearance, step, true)))
    });
    g.bench_function("nearest_route_point_from_the_other_arch", |b| {
        b.iter(|| black_box(f.goal_in_sight(&map, black_box(arch), r, clearance, step, false)))
    });
    g.finish();
}

criterion_group!(benches, sim_step, map_load, routes, local_goal);
criterion_main!(benches);
