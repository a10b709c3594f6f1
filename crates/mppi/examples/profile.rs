//! Prints where one IA-MPPI iteration spends its time: `cargo run --release -p gracht-mppi
//! --example profile -- [vessels] [threads] [block size]`.
use gracht_mppi::{CostConfig, Planner, PlannerConfig, fixtures};
use gracht_world::{VesselParams, load_shipped};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(4);
    let threads: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(1);
    let defaults = PlannerConfig::default();
    let block_size: usize = args
        .next()
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(defaults.block_size);
    let map = load_shipped("prinsengracht", None)?;
    let params = VesselParams::preset("roboat-full")?;
    let cfg = PlannerConfig {
        n_threads: threads,
        block_size,
        ..defaults
    };
    let mut planner = Planner::for_map(cfg, CostConfig::default(), &params, &map)?;
    let agents = fixtures::pg_junction(n);
    let mut t = Vec::new();
    for _ in 0..60 {
        t.push(planner.plan(&agents).timings);
    }
    let t = &t[10..];
    let mean =
        |f: fn(&gracht_mppi::PlanTimings) -> f64| t.iter().map(f).sum::<f64>() / t.len() as f64;
    println!(
        "n={n} threads={threads} block={block_size}: total {:.2} ms = noise {:.2} + rollout {:.2} + update {:.2}",
        mean(|x| x.total_ms),
        mean(|x| x.noise_ms),
        mean(|x| x.rollout_ms),
        mean(|x| x.update_ms)
    );
    Ok(())
}
