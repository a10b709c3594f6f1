//! Simulator step with 4 vessels, loading + rasterising the largest map (BG), and its routes.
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

criterion_group!(benches, sim_step, map_load, routes);
criterion_main!(benches);
