//! `gracht bench planner`: times IA-MPPI (or decoupled MPPI) iterations on a map's encounter
//! fixture.

use crate::config::RunConfig;
use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use gracht_mppi::{Planner, fixtures};
use gracht_world::{RegionTag, VesselParams, resolve_map};
use std::path::PathBuf;

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Milliseconds per IA-MPPI iteration (median after warm-up) and joint sample-steps per second.
    Planner(PlannerBench),
    /// Milliseconds per simulator step of a decentralized episode: every vessel's planner and
    /// the step's forecasts (the first steps of a seeded four-vessel encounter).
    Step(StepBench),
    /// Milliseconds per forecast of the learned predictor (an ego's 3 neighbours in one forward
    /// pass, and one vessel alone) on one core, and per training step at batch 16.
    Predictor(PredictorBench),
}

#[derive(Debug, Args)]
pub struct PredictorBench {
    /// Model folder (default: the shipped model, models/lbm).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Timed forecast calls.
    #[arg(long, default_value_t = 200)]
    pub calls: usize,
    /// Also time this many training steps (0: none).
    #[arg(long, default_value_t = 0)]
    pub train_steps: usize,
    /// Threads of burn's CPU backend.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
}

#[derive(Debug, Args)]
pub struct PlannerBench {
    /// K, samples per iteration.
    #[arg(long, default_value_t = 4500)]
    pub samples: usize,
    /// T, horizon steps.
    #[arg(long, default_value_t = 100)]
    pub steps: usize,
    /// Number of planned vessels.
    #[arg(long, default_value_t = 4)]
    pub vessels: usize,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Map (the Prinsengracht junction fixture puts every pair in range of the pair terms).
    #[arg(long, default_value = "prinsengracht")]
    pub map: String,
    /// Which copy of the hot loops to run: auto (AVX-512 where the CPU has it), avx2 or avx512
    /// (the plans are bit-identical either way; `GRACHT_SIMD=avx2` does the same for any command).
    #[arg(long, default_value = "auto")]
    pub simd: String,
    /// Timed iterations.
    #[arg(long, default_value_t = 30)]
    pub iterations: usize,
    /// Untimed iterations first.
    #[arg(long, default_value_t = 5)]
    pub warmup: usize,
    /// Configuration file overriding configs/default.toml.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Decoupled MPPI (the `mppi-*` methods): only the first vessel is sampled, the others follow
    /// constant-velocity tracks as fixed moving obstacles.
    #[arg(long)]
    pub decoupled: bool,
}

pub fn run(cmd: BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Planner(b) => planner(b),
        BenchCommand::Predictor(b) => predictor(b),
        BenchCommand::Step(b) => step(b),
    }
}

#[derive(Debug, Args)]
pub struct StepBench {
    /// The method: ia-mppi-comm, ia-mppi-cvm, ia-mppi-lbm (cooperation-aware, with the last line
    /// of defence), ia-mppi-joint-* (the paper's joint IA-MPPI), ca-mppi-* (cooperation-aware,
    /// no defence), mppi-cvm, mppi-lbm or centralized.
    #[arg(long, default_value = "ia-mppi-cvm")]
    pub method: String,
    /// Map of the encounter.
    #[arg(long, default_value = "prinsengracht")]
    pub map: String,
    /// Seed of the scenario (`high` regions, four vessels: every pair soon within range).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulator steps timed (after 5 untimed ones).
    #[arg(long, default_value_t = 40)]
    pub steps: usize,
    /// K, samples per planner iteration.
    #[arg(long, default_value_t = 4500)]
    pub samples: usize,
    /// Threads of each planner (1 = the whole step on one core).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Which copy of the hot loops to run: auto, avx2 or avx512.
    #[arg(long, default_value = "auto")]
    pub simd: String,
    /// Vessels of the encounter (each ego then has up to N − 1 neighbours in range).
    #[arg(long, default_value_t = 4)]
    pub vessels: usize,
    /// Regions the starts and goals are drawn in.
    #[arg(long, default_value = "high", value_parser = crate::run::parse_tag)]
    pub regions: RegionTag,
}

fn simd_level(name: &str) -> Result<gracht_mppi::simd::Level> {
    use gracht_mppi::simd::{Level, avx512_available, level, set_level};
    Ok(match name {
        "auto" => level(),
        "avx2" => set_level(Level::Avx2),
        "avx512" => {
            if !avx512_available() {
                bail!("--simd avx512: this CPU has no AVX-512 (F, VL, BW, DQ)");
            }
            set_level(Level::Avx512)
        }
        other => bail!("--simd `{other}`: expected auto, avx2 or avx512"),
    })
}

fn step(b: StepBench) -> Result<()> {
    use gracht_experiments::Method;
    use gracht_world::{RouteConfig, RoutePlanner, ScenarioRequest, sample_scenario};
    use std::time::Instant;
    if b.steps == 0 {
        bail!("--steps must be at least 1");
    }
    let level = simd_level(&b.simd)?;
    let mut cfg = RunConfig::load(None)?;
    cfg.planner.n_samples = b.samples;
    cfg.planner.n_threads = b.threads;
    cfg.planner.seed = b.seed;
    cfg.planner.validate().map_err(anyhow::Error::msg)?;
    const WARMUP: usize = 5;
    // The episode ends (as a timeout) after the steps to time.
    cfg.sim.min_timeout_s = (b.steps + WARMUP + 1) as f64 * cfg.sim.dt_s;
    cfg.sim.timeout_route_factor = 1e-3;
    cfg.sim.stall_timeout_s = 1e4;
    let predictors = crate::config::predictor_options(None, &[&b.method])?;
    let method = Method::parse_with(&b.method, &predictors)?;
    let map = std::sync::Arc::new(resolve_map(&b.map, None)?);
    let params = VesselParams::preset(&map.vessel)?;
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(params.beam_m));
    if b.vessels == 0 {
        bail!("--vessels must be at least 1");
    }
    let req = ScenarioRequest::new(b.vessels, b.regions, b.seed, &params);
    let scenario = sample_scenario(&map, &rp, &params, &req)?;
    let setup = cfg.episode(&map, &params, &scenario);
    let mut stamps = vec![Instant::now()];
    // Per ego and step (decentralized methods): its planning time and neighbours in range.
    let mut ego: Vec<(f64, usize)> = Vec::new();
    let mut step = 0usize;
    let (result, _) = gracht_experiments::run_method(
        &setup,
        &method,
        gracht_world::log::TrajectoryRecorder::new(0, 0.0, 0),
        |_, view| {
            stamps.push(Instant::now());
            step += 1;
            if let gracht_experiments::StepView::Navigation(steps) = view
                && step > WARMUP
                && step <= WARMUP + b.steps
            {
                for s in steps {
                    ego.push((
                        s.plan.timings.total_ms,
                        s.plan.agents.len().saturating_sub(1),
                    ));
                }
            }
        },
    )?;
    let mut step_ms: Vec<f64> = stamps
        .windows(2)
        .skip(WARMUP)
        .take(b.steps)
        .map(|w| (w[1] - w[0]).as_secs_f64() * 1e3)
        .collect();
    let mut planner_ms: Vec<f64> = result
        .planner_ms
        .iter()
        .skip(WARMUP)
        .take(b.steps)
        .copied()
        .collect();
    if step_ms.is_empty() || planner_ms.is_empty() {
        bail!(
            "the episode ended before the timed steps (every vessel arrived): try another --seed"
        );
    }
    step_ms.sort_by(f64::total_cmp);
    planner_ms.sort_by(f64::total_cmp);
    let vessels = scenario.vessels.len();
    crate::say!(
        "{} step on {} (seed {}, {vessels} vessels, K = {}, T = {}, planner threads = {}, {}): {:.1} ms per simulator step (median of {}; fastest {:.1}), of which planners {:.1} ms",
        b.method,
        map.name,
        b.seed,
        b.samples,
        cfg.planner.n_steps,
        b.threads,
        level.name(),
        step_ms[step_ms.len() / 2],
        step_ms.len(),
        step_ms[0],
        planner_ms[planner_ms.len() / 2],
    )?;
    if !ego.is_empty() {
        let most = ego.iter().map(|e| e.1).max().unwrap_or(0);
        // The egos with the most neighbours in range: median and 99th percentile.
        let mut full: Vec<f64> = ego.iter().filter(|e| e.1 == most).map(|e| e.0).collect();
        full.sort_by(f64::total_cmp);
        let pct = |q: f64| full[((q * full.len() as f64).ceil() as usize).clamp(1, full.len()) - 1];
        crate::say!(
            "per ego plan with {most} neighbours in range: median {:.1} ms, p99 {:.1} ms, max {:.1} ms ({} ego-steps of {}; fewer neighbours in the rest)",
            pct(0.5),
            pct(0.99),
            full[full.len() - 1],
            full.len(),
            ego.len()
        )?;
    }
    Ok(())
}

fn predictor(b: PredictorBench) -> Result<()> {
    use gracht_predict::{LbmPredictor, bench};
    if b.calls == 0 {
        bail!("--calls must be at least 1");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(b.threads.max(1))
        .build()?;
    pool.install(|| -> Result<()> {
        let p = match crate::config::model_folder(b.model.as_deref()) {
            Some(d) => LbmPredictor::load(d)?,
            None => gracht_predict::shipped::load()?,
        };
        let dir = p.dir.clone();
        let map = resolve_map("open-crossing", None)?;
        let t = bench::forecast_ms(&p, &map, 20, b.calls)?;
        crate::say!(
            "lbm ({}): {:.3} ms per ego forecast of 3 neighbours (one forward pass), {:.3} ms per single-vessel forecast; {} thread(s); of the 3-neighbour forecast: inputs {:.3} ms, network {:.3} ms, map patches and their embeddings (the rest) {:.3} ms; a cache miss: patch {:.3} ms + encoder {:.3} ms",
            dir.display(),
            t.batched_3_ms,
            t.single_ms,
            b.threads.max(1),
            t.inputs_ms,
            t.network_ms,
            (t.batched_3_ms - t.inputs_ms - t.network_ms).max(0.0),
            t.patch_ms,
            t.encode_ms
        )?;
        if b.train_steps > 0 {
            let ms = bench::train_step_ms(&p.config, 3, b.train_steps);
            crate::say!(
                "{ms:.1} ms per training step (batch {}, {} observed steps)",
                p.config.batch_size, p.config.features.obs_steps
            )?;
        }
        Ok(())
    })
}

fn planner(b: PlannerBench) -> Result<()> {
    if b.iterations == 0 || b.vessels == 0 {
        bail!("--iterations and --vessels must be at least 1");
    }
    let level = simd_level(&b.simd)?;
    let mut cfg = RunConfig::load(b.config.as_deref())?;
    cfg.planner.n_samples = b.samples;
    cfg.planner.n_steps = b.steps;
    cfg.planner.n_threads = b.threads;
    let map = resolve_map(&b.map, None)?;
    let params = VesselParams::preset(if cfg.vessel.is_empty() {
        &map.vessel
    } else {
        &cfg.vessel
    })?;
    let agents = fixtures::encounter(&map, &params, b.vessels).map_err(anyhow::Error::msg)?;
    let mut planner = Planner::for_map(cfg.planner.clone(), cfg.cost.clone(), &params, &map)?;
    // Decoupled: the others on their constant-velocity tracks over the horizon.
    let obstacles = fixtures::cvm_obstacles(&map, &agents, cfg.planner.dt_s, b.steps)?;
    let mut plan = || {
        if b.decoupled {
            planner.plan_among(&agents[0], &obstacles)
        } else {
            planner.plan(&agents)
        }
    };
    for _ in 0..b.warmup {
        plan();
    }
    let mut runs = Vec::with_capacity(b.iterations);
    for _ in 0..b.iterations {
        let p = plan();
        if let Some(f) = p.failure {
            bail!("planning failed: {f}");
        }
        runs.push(p.timings);
    }
    let med = |f: fn(&gracht_mppi::PlanTimings) -> f64| {
        let mut v: Vec<f64> = runs.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let total = med(|t| t.total_ms);
    let fastest = runs
        .iter()
        .map(|t| t.total_ms)
        .fold(f64::INFINITY, f64::min);
    let sampled = if b.decoupled { 1 } else { b.vessels };
    let rate = (b.samples * b.steps * sampled) as f64 / (total * 1e-3);
    crate::say!(
        "{} planner on {} (K = {}, T = {}, N = {}, threads = {}, {}): {:.2} ms per iteration (median of {}, fastest {:.2}; noise {:.2}, rollout {:.2}, update {:.2}); {:.1} M joint sample-steps/s",
        if b.decoupled {
            "decoupled MPPI"
        } else {
            "IA-MPPI"
        },
        map.name,
        b.samples,
        b.steps,
        b.vessels,
        if b.threads == 0 {
            "all".to_string()
        } else {
            b.threads.to_string()
        },
        level.name(),
        total,
        b.iterations,
        fastest,
        med(|t| t.noise_ms),
        med(|t| t.rollout_ms),
        med(|t| t.update_ms),
        rate / 1e6
    )?;
    Ok(())
}
