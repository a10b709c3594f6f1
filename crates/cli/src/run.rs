//! `gracht run`: one episode end to end with any method (centralized IA-MPPI by default). Parses
//! the command line, samples the scenario, and lets `gracht_experiments::record_run` sail and
//! record it; then draws the picture and the HTML replay from the written folder.

use crate::config::{PlannerArgs, RunConfig};
use anyhow::{Context, Result, bail};
use clap::Args;
use gracht_experiments::{EpisodeSetup, Method, RunInfo, record_run};
use gracht_viz::{RenderOptions, Replay, render_map, write_replay_html};
use gracht_world::files::write_atomic;
use gracht_world::run_folder::files;
use gracht_world::{
    RegionTag, RouteConfig, RoutePlanner, ScenarioRequest, VesselParams, resolve_map,
    sample_scenario,
};
use std::path::PathBuf;
use std::sync::Arc;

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
    #[command(flatten)]
    pub planner: PlannerArgs,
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
    args.planner.apply(&mut cfg.planner);
    if let Some(n) = args.threads {
        cfg.planner.n_threads = n;
    }
    cfg.planner.validate().context("command line")?;
    if args.vessels == 0 {
        bail!("--vessels must be at least 1");
    }
    let method = Method::parse(&args.method)?;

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
    write_atomic(&args.out.join(files::CONFIG), cfg.to_toml()?.as_bytes())?;

    // The timeout bounds the episode's length: the progress bar's end.
    let longest = scenario
        .routes
        .iter()
        .map(|r| r.length())
        .fold(0.0, f64::max);
    let timeout_s = cfg.sim.timeout_for(longest / params.v_ref_mps);
    let bar = crate::progress::bar((timeout_s / cfg.sim.dt_s).ceil() as u64, "", args.quiet);
    let setup = EpisodeSetup {
        map: map.clone(),
        params: &params,
        sim: &cfg.sim,
        planner: &cfg.planner,
        cost: &cfg.cost,
        scenario: &scenario,
    };
    let info = RunInfo {
        map_source: args.map.clone(),
        regions: args.regions,
        seed: args.seed,
        vessel: vessel_name,
    };
    let run = record_run(&setup, &method, &info, |world, ms, failed| {
        if let Some(f) = failed {
            bar.println(format!(
                "warning: t = {:.1} s: planning failed ({f}); thrusters off",
                world.time_s
            ));
        }
        bar.set_position(world.step_index);
        let active = world.vessels.iter().filter(|v| v.is_active()).count();
        bar.set_message(format!(
            "sim {:.1} s, {active} sailing, planner {ms:.0} ms",
            world.time_s
        ));
    })?;
    bar.finish_and_clear();
    run.write(&args.out)?;

    // The picture and the HTML replay, from the files just written (the reader `gracht view`
    // and `gracht animate` use).
    let replay = Replay::load(&args.out)?;
    render_map(
        &map,
        Some(&replay.scene(None)),
        &RenderOptions::default(),
        &args.out.join(files::PICTURE),
    )?;
    write_replay_html(&map, &replay, &args.out.join(files::REPLAY))?;

    let s = &run.summary;
    println!(
        "{} ({}), {} vessels, {} regions, seed {}: {}; planner {:.1} ms/step (median), {:.1} s wall; wrote {}",
        map.name,
        map.code,
        args.vessels,
        args.regions.as_str(),
        args.seed,
        s.outcome,
        s.planner_ms_per_step.median,
        s.wall_time_s,
        args.out.display()
    );
    Ok(())
}
