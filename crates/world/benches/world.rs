//! Simulator step with 4 vessels, and loading + rasterising the largest map (BG).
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

criterion_group!(benches, sim_step, map_load);
criterion_main!(benches);
