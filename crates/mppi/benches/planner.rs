//! One IA-MPPI iteration at the paper's size (K = 4500, T = 100) on the Prinsengracht junction
//! with N ∈ {1, 2, 4} vessels, on 1 and 2 threads.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use criterion::{Criterion, criterion_group, criterion_main};
use gracht_mppi::{CostConfig, Planner, PlannerConfig, fixtures};
use gracht_world::{VesselParams, load_shipped};
use std::hint::black_box;

fn iteration(c: &mut Criterion) {
    let map = load_shipped("prinsengracht", None).unwrap();
    let params = VesselParams::preset("roboat-full").unwrap();
    let mut g = c.benchmark_group("ia_mppi_iteration_k4500_t100");
    g.sample_size(20);
    for threads in [1, 2] {
        for n in [1, 2, 4] {
            let cfg = PlannerConfig {
                n_threads: threads,
                ..PlannerConfig::default()
            };
            let mut planner = Planner::for_map(cfg, CostConfig::default(), &params, &map).unwrap();
            let agents = fixtures::pg_junction(n);
            planner.plan(&agents);
            g.bench_function(format!("n{n}_threads{threads}"), |b| {
                b.iter(|| black_box(planner.plan(black_box(&agents))))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, iteration);
criterion_main!(benches);
