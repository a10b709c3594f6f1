//! `gracht run`: one episode end to end with any method (centralized IA-MPPI by default). Writes the
//! trajectory log (CSV), a picture of the run, `summary.json`, the replay and the resolved config.

use crate::config::RunConfig;
use anyhow::{Context, Result, bail};
use clap::Args;
use gracht_experiments::{EpisodeSetup, Method, StepView, method_label, run_method};
use gracht_viz::replay::{PlanFrame, PlansFile, VesselPlan};
use gracht_viz::{RenderOptions, Replay, Scene, VesselTrack, render_map, write_replay_html};
use gracht_world::log::{TrajectoryRecorder, write_csv};
use gracht_world::{
    RegionTag, RouteConfig, RoutePlanner, ScenarioRequest, VesselParams, VesselStatus, resolve_map,
    sample_scenario,
};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Map: a shipped name or code (prinsengracht, PG, …) or a .toml / map_server .yaml file.
    #[arg(long)]
    pub map: String,
    /// Number of vessels (1–4 in the paper's experiments).
    #[arg(long, default_value_t = 4)]
    pub vessels: usize,
    /// Start/goal regions to sample from.
    #[arg(long, default_value = "high", value_parser = parse_tag)]
    pub regions: RegionTag,
    /// Seed of the scenario and of the planner's noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Configuration file overriding configs/default.toml.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override planner.n_samples (K).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Override planner.n_steps (T).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Override planner.n_threads.
    #[arg(long)]
    pub threads: Option<usize>,
    /// centralized (one planner for all, true goals), or decentralized: ia-mppi-comm
    /// (communicated goals), ia-mppi-cvm (goals from constant-velocity forecasts) or mppi-cvm
    /// (decoupled: single-vessel MPPI among the others' forecasts).
    #[arg(long, default_value = "centralized")]
    pub method: String,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn parse_tag(s: &str) -> Result<RegionTag, String> {
    s.parse()
}

pub fn run(args: RunArgs) -> Result<()> {
    let mut cfg = RunConfig::load(args.config.as_deref())?;
    cfg.planner.seed = args.seed;
    if let Some(k) = args.samples {
        cfg.planner.n_samples = k;
    }
    if let Some(t) = args.steps {
        cfg.planner.n_steps = t;
    }
    if let Some(n) = args.threads {
        cfg.planner.n_threads = n;
    }
    cfg.planner.validate().context("command line")?;
    if args.vessels == 0 {
        bail!("--vessels must be at least 1");
    }

    let map = Arc::new(resolve_map(&args.map, None)?);
    let vessel_name = if cfg.vessel.is_empty() {
        map.vessel.clone()
    } else {
        cfg.vessel.clone()
    };
    let params = VesselParams::preset(&vessel_name)?;
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(params.beam_m));
    let req = ScenarioRequest::new(args.vessels, args.regions, args.seed, &params);
    let scenario = sample_scenario(&map, &rp, &params, &req)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output folder {}", args.out.display()))?;
    let resolved = cfg.to_toml()?;
    write_file(&args.out.join("config.toml"), resolved.as_bytes())?;

    // The timeout bounds the episode's length: the progress bar's end.
    let longest = scenario
        .routes
        .iter()
        .map(|r| r.length())
        .fold(0.0, f64::max);
    let timeout_s = cfg.sim.timeout_for(longest / params.v_ref_mps);
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new((timeout_s / cfg.sim.dt_s).ceil() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} {elapsed_precise} [{bar:30}] sim {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let setup = EpisodeSetup {
        map: map.clone(),
        params: &params,
        sim: &cfg.sim,
        planner: &cfg.planner,
        cost: &cfg.cost,
        scenario: &scenario,
    };
    let wall = Instant::now();
    let mut plans = PlansFile::default();
    let t_of = |world: &gracht_world::World| {
        ((world.step_index - 1) as f64 * world.config.dt_s * 1e6).round() / 1e6
    };
    let progress = |world: &gracht_world::World, ms: f64, failed: Option<String>| {
        if let Some(f) = failed {
            bar.println(format!(
                "warning: t = {:.1} s: planning failed ({f}); thrusters off",
                world.time_s
            ));
        }
        bar.set_position(world.step_index);
        let active = world.vessels.iter().filter(|v| v.is_active()).count();
        bar.set_message(format!(
            "{:.1} s, {active} sailing, planner {ms:.0} ms",
            world.time_s
        ));
    };
    // Recorded for the replay: each vessel's local goal, planned trajectory (every 5th point) and,
    // decentralized, the goals it estimated for the others — at the time the plan started from.
    let thin = |traj: &[gracht_world::VesselState]| {
        traj.iter()
            .step_by(5)
            .map(|q| [q.x, q.y])
            .collect::<Vec<_>>()
    };
    let method = Method::parse(&args.method)?;
    let on_step = |world: &gracht_world::World, view: StepView<'_>| {
        let frame = match view {
            StepView::Centralized(plan) => (plan.failure.is_none()).then(|| PlanFrame {
                t: t_of(world),
                vessels: plan
                    .agents
                    .iter()
                    .map(|a| VesselPlan {
                        id: a.id,
                        goal: [a.goal.x, a.goal.y],
                        planned: thin(&a.trajectory),
                        estimated: Vec::new(),
                    })
                    .collect(),
            }),
            StepView::Navigation(steps) => Some(PlanFrame {
                t: t_of(world),
                vessels: steps
                    .iter()
                    .filter(|s| s.plan.failure.is_none())
                    .map(|s| VesselPlan {
                        id: s.id,
                        goal: [s.goal.x, s.goal.y],
                        planned: s
                            .plan
                            .agents
                            .first()
                            .map(|a| thin(&a.trajectory))
                            .unwrap_or_default(),
                        estimated: s.estimated.iter().map(|(o, g)| (*o, [g.x, g.y])).collect(),
                    })
                    .collect(),
            }),
        };
        if let Some(f) = frame {
            plans.frames.push(f);
        }
        progress(world, view.planner_ms(), view.failure());
    };
    let (result, metrics) =
        run_method(&setup, &method, TrajectoryRecorder::new(0, 0.0, 0), on_step)?;
    bar.finish_and_clear();
    let wall_s = wall.elapsed().as_secs_f64();
    let (world, outcome) = (&result.world, result.outcome);
    let warnings = result.failures;

    write_csv(&args.out.join("trajectory.csv"), &result.records)?;

    // The picture: every vessel's whole track.
    let mut scene = Scene {
        caption: Some(format!(
            "{}, {} regions, seed {}: {outcome}",
            method_label(&args.method),
            args.regions.as_str(),
            args.seed
        )),
        goal_tolerance_m: cfg.sim.goal_tolerance_m,
        ..Scene::default()
    };
    for v in &scenario.vessels {
        let mut track = VesselTrack::new(
            v.id,
            format!("vessel {}", v.id),
            &params,
            v.start.position(),
            v.goal,
        );
        for r in result.records.iter().filter(|r| r.vessel_id == v.id) {
            track.push(r.timestamp, r.state());
        }
        scene.vessels.push(track);
    }
    let png = args.out.join("run.png");
    render_map(&map, Some(&scene), &RenderOptions::default(), &png)?;
    write_file(
        &args.out.join("plans.json"),
        serde_json::to_string(&plans)?.as_bytes(),
    )?;

    let mut sorted = result.planner_ms.clone();
    sorted.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        sorted
            .get(((sorted.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    let mean = sorted.iter().sum::<f64>() / sorted.len().max(1) as f64;
    let vessels: Vec<_> = world
        .vessels
        .iter()
        .zip(scenario.vessels.iter().zip(&scenario.routes))
        .map(|(v, (s, route))| {
            json!({
                "id": v.id,
                "start": [s.start.x, s.start.y],
                "goal": [v.goal.x, v.goal.y],
                "start_region": s.start_region,
                "goal_region": s.goal_region,
                "status": v.status,
                "time_s": match v.status { VesselStatus::Done { time_s } => Some(time_s), _ => None },
                "distance_m": v.distance_m,
                "route_length_m": route.length(),
            })
        })
        .collect();
    let summary = json!({
        "map": map.name,
        "map_source": args.map,
        "goal_tolerance_m": cfg.sim.goal_tolerance_m,
        "regions": args.regions.as_str(),
        "seed": args.seed,
        "n_vessels": args.vessels,
        "vessel": vessel_name,
        "method": args.method,
        "outcome": outcome,
        "outcome_label": outcome.label(),
        "sim_time_s": world.time_s,
        "steps": world.step_index,
        "wall_time_s": wall_s,
        "planner_ms_per_step": { "mean": mean, "median": pct(0.5), "p95": pct(0.95), "max": pct(1.0) },
        "planner_failures": warnings,
        "rule_violations": {
            "head_on": metrics.head_on_pairs.len(),
            "crossing": metrics.crossing_pairs.len(),
            "head_on_pairs": metrics.head_on_pairs,
            "crossing_pairs": metrics.crossing_pairs,
            "head_on_encounters": metrics.head_on_encounters,
            "crossing_encounters": metrics.crossing_encounters,
        },
        "goal_de_m": metrics.goal_de_m,
        "n_samples": cfg.planner.n_samples,
        "n_steps": cfg.planner.n_steps,
        "vessels": vessels,
        "files": { "trajectory": "trajectory.csv", "picture": "run.png", "replay": "run.html", "plans": "plans.json", "config": "config.toml" },
    });
    write_file(
        &args.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    // The HTML replay, from the files just written (the same reader `gracht view` uses).
    let replay = Replay::load(&args.out)?;
    write_replay_html(&map, &replay, &args.out.join("run.html"))?;

    println!(
        "{} ({}), {} vessels, {} regions, seed {}: {outcome}; planner {:.1} ms/step (median), {:.1} s wall; wrote {}",
        map.name,
        map.code,
        args.vessels,
        args.regions.as_str(),
        args.seed,
        pct(0.5),
        wall_s,
        args.out.display()
    );
    Ok(())
}

/// Writes through a temporary file and a rename, so a reader never sees half a file.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}
