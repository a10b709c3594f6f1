//! `gracht run`: one episode end to end with any method (centralized IA-MPPI by default). Parses
//! the command line, samples the scenario, and lets `gracht_experiments::record_run` sail and
//! record it; then draws the picture and the HTML replay from the written folder.

use crate::config::{PlannerArgs, RunConfig};
use anyhow::{Context, Result, bail};
use clap::Args;
use gracht_experiments::{Method, RunInfo, record_run};
use gracht_viz::{RenderOptions, Replay, render_map, write_replay_html};
use gracht_world::files::write_atomic;
use gracht_world::files::{FileLock, LockKind};
use gracht_world::run_folder::files;
use gracht_world::{
    RegionTag, RouteConfig, RoutePlanner, ScenarioFile, ScenarioRequest, VesselParams, resolve_map,
    sample_scenario,
};
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Map: a shipped name or code (prinsengracht, PG, …) or a .toml / map_server .yaml file
    /// (with --scenario: default the scenario file's `map`).
    #[arg(long)]
    pub map: Option<String>,
    /// Number of vessels (1–4 in the paper's experiments) [default: 4].
    #[arg(long)]
    pub vessels: Option<usize>,
    /// Sail the vessels of a scenario file (TOML: `map`, `vessel`, `[[vessels]]` with `start`,
    /// `goal`, optional `heading_deg`) instead of sampling them from the map's regions; any map
    /// can host it, one without regions too. The format: docs/scenario-files.md.
    #[arg(long, value_name = "FILE.toml")]
    pub scenario: Option<PathBuf>,
    /// Write the scenario sailed (sampled or from --scenario) as a scenario file, to sail it
    /// again exactly with --scenario.
    #[arg(long, value_name = "FILE.toml")]
    pub save_scenario: Option<PathBuf>,
    /// A file of vessel presets of your own (TOML laid out like configs/vessels.toml, every
    /// parameter documented in docs/vessels.md), where the preset (`vessel` in --config or the
    /// scenario file) is looked up first.
    #[arg(long, value_name = "FILE.toml")]
    pub vessel_presets: Option<PathBuf>,
    /// Start/goal regions to sample from.
    #[arg(long, default_value = "high", value_parser = parse_tag)]
    pub regions: RegionTag,
    /// Seed of the scenario and of the planner's noise [default: 1]. Without it, a
    /// `planner.seed` in the --config file seeds the planner's noise.
    #[arg(long)]
    pub seed: Option<u64>,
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
    /// centralized (one planner for all, true goals), or decentralized, the neighbours' goals
    /// communicated (-comm) or from constant-velocity (-cvm) or learned (-lbm) forecasts:
    /// ia-mppi-comm / ia-mppi-cvm / ia-mppi-lbm (recommended: cooperation-aware — jointly only
    /// with the neighbours seen to react, the others fixed on their forecasts — with the last
    /// line of defence against vessels that hold their course), ia-mppi-joint-* (the paper's
    /// IA-MPPI: every neighbour jointly), ca-mppi-* (cooperation-aware, no defence) or
    /// mppi-cvm / mppi-lbm (decoupled: single-vessel MPPI among the others' forecasts).
    /// Default: centralized, or ia-mppi-lbm for a scenario with traffic that is not autonomous
    /// (the centralized planner steers every vessel).
    #[arg(long)]
    pub method: Option<String>,
    /// Model folder of the learned predictor for the `-lbm` methods (default: the shipped model,
    /// models/lbm).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Replace an existing, non-empty --out folder (it is only replaced once the new run is
    /// complete).
    #[arg(long)]
    pub force: bool,
}

pub fn parse_tag(s: &str) -> Result<RegionTag, String> {
    s.parse()
}

/// The run's configuration: the file (or the defaults) with the command line's overrides; and
/// the scenario's seed.
fn configure(args: &RunArgs, file_seed: Option<u64>) -> Result<(RunConfig, u64)> {
    let mut cfg = RunConfig::load(args.config.as_deref())?;
    let seed = args.seed.or(file_seed).unwrap_or(1);
    let file_seeds_planner = match &args.config {
        Some(p) => RunConfig::file_sets(p, &["planner", "seed"])?,
        None => false,
    };
    if args.seed.is_some() || file_seed.is_some() || !file_seeds_planner {
        cfg.planner.seed = seed;
    }
    args.planner.apply(&mut cfg.planner);
    if let Some(n) = args.threads {
        cfg.planner.n_threads = n;
    }
    cfg.planner.validate().context("command line")?;
    if args.vessels == Some(0) {
        bail!("--vessels must be at least 1");
    }
    Ok((cfg, seed))
}

/// The scenario file of `--scenario`, if any, and the map to sail on: `--map`, else the file's.
fn scenario_file_and_map(args: &RunArgs) -> Result<(Option<ScenarioFile>, String)> {
    let file = match &args.scenario {
        Some(p) => {
            if args.vessels.is_some() {
                bail!(
                    "--vessels: the scenario file {} lists the vessels",
                    p.display()
                );
            }
            Some(ScenarioFile::read(p)?)
        }
        None => None,
    };
    let from_file = match (&file, &args.scenario) {
        (Some(f), Some(p)) => f.map_source(p),
        _ => None,
    };
    let map_source = match (&args.map, from_file) {
        (Some(m), _) => m.clone(),
        (None, Some(m)) => m,
        (None, None) => match &args.scenario {
            Some(p) => bail!(
                "no map: give --map, or `map = \"…\"` in the scenario file {}",
                p.display()
            ),
            None => bail!("--map is required (a shipped map name or code, or a map file)"),
        },
    };
    Ok((file, map_source))
}

/// The vessel preset sailed — the scenario file's, the config's, or the map's — with the preset
/// file it was looked up in (`--vessel-presets`, or the scenario file's `vessel_presets`).
fn vessel(
    args: &RunArgs,
    file: Option<&ScenarioFile>,
    cfg: &RunConfig,
    map: &gracht_world::Map,
) -> Result<(String, Option<PathBuf>, VesselParams)> {
    let name = match file.and_then(|f| f.vessel.clone()) {
        Some(v) => v,
        None if cfg.vessel.is_empty() => map.vessel.clone(),
        None => cfg.vessel.clone(),
    };
    let presets = match (&args.vessel_presets, file, &args.scenario) {
        (Some(p), _, _) => Some(p.clone()),
        (None, Some(f), Some(path)) => f.presets_path(path),
        _ => None,
    };
    let params = VesselParams::preset_from(&name, presets.as_deref())?;
    Ok((name, presets, params))
}

/// `--method`, or by default `centralized` — `ia-mppi-lbm` when the scenario has traffic, which
/// the centralized planner cannot sail.
fn default_method(args: &RunArgs, scenario: &gracht_world::Scenario) -> String {
    match &args.method {
        Some(m) => m.clone(),
        None if scenario
            .vessels
            .iter()
            .all(|v| v.behaviour.kind().is_autonomous()) =>
        {
            "centralized".into()
        }
        None => "ia-mppi-lbm".into(),
    }
}

pub fn run(args: RunArgs) -> Result<()> {
    let (file, map_source) = scenario_file_and_map(&args)?;
    let (mut cfg, seed) = configure(&args, file.as_ref().and_then(|f| f.seed))?;
    let map = Arc::new(resolve_map(&map_source, None)?);
    let (vessel_name, presets, params) = vessel(&args, file.as_ref(), &cfg, &map)?;
    // config.toml records the preset sailed, not an empty "the map's".
    cfg.vessel = vessel_name.clone();
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(params.beam_m));
    let scenario = match (&file, &args.scenario) {
        (Some(f), Some(p)) => {
            let base = p.parent().unwrap_or(Path::new(""));
            let mut read = gracht_experiments::traffic::track_reader(base);
            f.scenario(&p.display().to_string(), &map, &rp, &params, &mut read)?
        }
        _ => {
            check_regions(&map, &map_source, args.regions)?;
            let req = ScenarioRequest::new(args.vessels.unwrap_or(4), args.regions, seed, &params);
            sample_scenario(&map, &rp, &params, &req)?
        }
    };
    let method_name = default_method(&args, &scenario);
    let predictors = crate::config::predictor_options(args.model.as_deref(), &[&method_name])?;
    let method = Method::parse_with(&method_name, &predictors)?;
    if let Some(p) = &args.save_scenario {
        save_scenario(
            p,
            &args,
            &scenario,
            &map_source,
            &vessel_name,
            presets.as_deref(),
            cfg.planner.seed,
        )?;
    }
    // The run is written into a staging folder beside --out and moved into place when complete:
    // a run that fails or is killed leaves --out as it was.
    let inputs: Vec<&Path> = [
        args.map.as_deref().map(Path::new),
        args.scenario.as_deref(),
        args.config.as_deref(),
        args.model.as_deref(),
        args.save_scenario.as_deref(),
    ]
    .into_iter()
    .flatten()
    .collect();
    let stage = OutputFolder::claim(&args.out, args.force, &inputs)?;
    let dir = stage.path();
    write_atomic(&dir.join(files::CONFIG), cfg.to_toml()?.as_bytes())?;

    // The timeout bounds the episode's length: the progress bar's end.
    let longest = scenario
        .routes
        .iter()
        .map(|r| r.length())
        .fold(0.0, f64::max);
    let timeout_s = cfg.sim.timeout_for(longest / params.v_ref_mps);
    let bar = crate::progress::bar((timeout_s / cfg.sim.dt_s).ceil() as u64, "", args.quiet);
    let setup = cfg.episode(&map, &params, &scenario);
    let info = RunInfo {
        // A map file is recorded by its absolute path: the replay resolves relative paths
        // against the run folder, wherever it is opened from.
        map_source: match gracht_world::shipped::find_shipped(&map_source) {
            Some(_) => map_source.clone(),
            None => std::fs::canonicalize(&map_source)
                .map(|p| p.display().to_string())
                .unwrap_or_else(|_| map_source.clone()),
        },
        regions: args.regions,
        seed,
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
    run.write(dir)?;

    // The picture and the HTML replay, from the files just written (the reader `gracht view`
    // and `gracht animate` use).
    let replay = Replay::load(dir)?;
    render_map(
        &map,
        Some(&replay.scene(None)),
        &RenderOptions::default(),
        &dir.join(files::PICTURE),
    )?;
    write_replay_html(&map, &replay, &dir.join(files::REPLAY))?;
    stage.commit()?;

    crate::say!(
        "{}",
        summary_line(&args, &map, scenario.vessels.len(), seed, &run.summary)
    )?;
    Ok(())
}

/// `--save-scenario`: the scenario sailed, with the planners' seed and every path absolute, so
/// that `--scenario FILE` sails it again exactly from any folder (the file's folder is created).
fn save_scenario(
    path: &Path,
    args: &RunArgs,
    scenario: &gracht_world::Scenario,
    map_source: &str,
    vessel: &str,
    presets: Option<&Path>,
    seed: u64,
) -> Result<()> {
    let absolute = |p: &str| gracht_world::scenario_file::absolute_path(Path::new(""), p);
    let map = match gracht_world::shipped::find_shipped(map_source) {
        Some(_) => map_source.to_string(),
        None => absolute(map_source),
    };
    let mut file = ScenarioFile::from_scenario(scenario, Some(map), Some(vessel.to_string()));
    file.vessel_presets = presets.map(|p| absolute(&p.display().to_string()));
    file.seed = Some(seed);
    // Tracks are named as the scenario file named them: relative to its folder.
    let base = args
        .scenario
        .as_ref()
        .and_then(|p| p.parent())
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let text = file.with_absolute_paths(&base).to_toml()?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--save-scenario: cannot create {}", dir.display()))?;
    }
    write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// Refuses a sampled run on a map without regions of `tag`, saying which it has and what to do.
fn check_regions(map: &gracht_world::Map, source: &str, tag: RegionTag) -> Result<()> {
    if map.regions_tagged(tag).next().is_some() {
        return Ok(());
    }
    let has: Vec<&str> = RegionTag::ALL
        .iter()
        .filter(|t| map.regions_tagged(**t).next().is_some())
        .map(|t| t.as_str())
        .collect();
    let source = if source == map.name {
        source.to_string()
    } else {
        format!("{} ({source})", map.name)
    };
    if has.is_empty() {
        bail!(
            "map {source}: it has no regions to sample starts and goals from: sail a scenario file with the vessels' starts and goals (--scenario FILE.toml; see README, \"Your own map\")"
        );
    }
    bail!(
        "map {source}: it has no `{}` regions (--regions, default high); it has {}: try --regions {}, or sail a scenario file (--scenario FILE.toml)",
        tag.as_str(),
        has.iter()
            .map(|t| format!("`{t}`"))
            .collect::<Vec<_>>()
            .join(", "),
        has[0]
    )
}

/// The line `gracht run` ends with.
fn summary_line(
    args: &RunArgs,
    map: &gracht_world::Map,
    vessels: usize,
    seed: u64,
    s: &gracht_world::run_folder::RunSummary,
) -> String {
    format!(
        "{}{}, {} vessels, {}, seed {}: {}; planner {:.1} ms/step (median), {:.1} s wall; wrote {}",
        map.name,
        if map.code.is_empty() {
            String::new()
        } else {
            format!(" ({})", map.code)
        },
        vessels,
        match &args.scenario {
            Some(p) => format!("scenario {}", p.display()),
            None => format!("{} regions", args.regions.as_str()),
        },
        seed,
        s.outcome,
        // `+ 0.0`: a zero that came out negative prints as 0.0, not -0.0.
        s.planner_ms_per_step.median + 0.0,
        s.wall_time_s + 0.0,
        args.out.display()
    )
}

/// A run's output folder, written in a staging folder (`.NAME.partial-PID` beside it) and moved
/// into place by [`OutputFolder::commit`], under an advisory lock (`.NAME.lock` beside it) that
/// one process at a time holds: two runs into one folder never mix.
#[derive(Debug)]
struct OutputFolder {
    target: PathBuf,
    staging: PathBuf,
    /// The lock file, locked while this value lives (removed on drop).
    lock: Option<FileLock>,
}

/// A gracht run folder: what `--force` may replace (every run writes `summary.json`).
fn is_run_folder(dir: &Path) -> bool {
    dir.join(files::SUMMARY).is_file()
}

/// `--out` as an absolute path with `.` and `..` resolved (the existing part of it through the
/// file system, links included), so that what is removed is what the user named.
fn resolve_out(out: &Path) -> Result<PathBuf> {
    let cwd = std::env::current_dir().context("cannot read the current folder")?;
    let abs = if out.is_absolute() {
        out.to_path_buf()
    } else {
        cwd.join(out)
    };
    // The longest existing prefix, canonicalised, then the rest lexically.
    let mut existing = abs.clone();
    let mut rest: Vec<std::ffi::OsString> = Vec::new();
    while !existing.exists() {
        match (existing.file_name(), existing.parent()) {
            (Some(n), Some(p)) => {
                rest.push(n.to_os_string());
                existing = p.to_path_buf();
            }
            _ => break,
        }
    }
    let mut resolved = existing
        .canonicalize()
        .with_context(|| format!("cannot resolve --out {}", out.display()))?;
    for part in rest.iter().rev() {
        match part.to_str() {
            Some(".") => {}
            Some("..") => {
                resolved.pop();
            }
            _ => resolved.push(part),
        }
    }
    Ok(resolved)
}

impl OutputFolder {
    /// Resolves `target` and refuses what a run must never replace: `/`, the home folder, the
    /// current folder or one above it, a folder holding one of `inputs`, and — even with
    /// `force` — a non-empty folder that is not a gracht run folder. Refuses a non-empty run
    /// folder unless `force`, and a folder another gracht process is writing. Clears stale
    /// staging folders of earlier killed runs.
    fn claim(target: &Path, force: bool, inputs: &[&Path]) -> Result<Self> {
        let given = target;
        let target = resolve_out(given)?;
        let shown = || format!("--out {}", given.display());
        let (Some(name), Some(parent)) = (target.file_name(), target.parent()) else {
            bail!("{}: refusing to write a run into the root folder", shown());
        };
        let name = name.to_string_lossy().into_owned();
        let cwd = std::env::current_dir()
            .context("cannot read the current folder")?
            .canonicalize()
            .context("cannot resolve the current folder")?;
        if cwd.starts_with(&target) {
            bail!(
                "{} is {} — the current folder or one that holds it; a run replaces its folder, so name a new or empty folder",
                shown(),
                target.display()
            );
        }
        if let Some(home) = std::env::var_os("HOME").and_then(|h| Path::new(&h).canonicalize().ok())
            && home.starts_with(&target)
        {
            bail!(
                "{} is {}, the home folder or one that holds it; name a new or empty folder",
                shown(),
                target.display()
            );
        }
        for input in inputs {
            if let Ok(i) = input.canonicalize()
                && i.starts_with(&target)
            {
                bail!(
                    "{} holds {}, an input of this run; name another folder",
                    shown(),
                    input.display()
                );
            }
        }
        if target.exists() && !target.is_dir() {
            bail!("{} is a file, not a folder", shown());
        }
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
        let lock = lock_beside(parent, &name, given)?;
        let non_empty = std::fs::read_dir(&target)
            .map(|mut d| d.next().is_some())
            .unwrap_or(false);
        if non_empty && !force {
            bail!(
                "{} is not empty; use another folder, or --force to replace it once the new run is complete",
                shown()
            );
        }
        if non_empty && !is_run_folder(&target) {
            bail!(
                "{} is not empty and not a gracht run folder (it has no {}): --force replaces only a run folder; name a new or empty folder",
                shown(),
                files::SUMMARY
            );
        }
        // Staging folders of earlier runs into this folder were killed (the lock is ours).
        if let Ok(entries) = std::fs::read_dir(parent) {
            let prefix = format!(".{name}.partial");
            for e in entries.flatten() {
                if e.file_name().to_string_lossy().starts_with(&prefix) && e.path().is_dir() {
                    std::fs::remove_dir_all(e.path())
                        .with_context(|| format!("cannot clear {}", e.path().display()))?;
                }
            }
        }
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        std::fs::create_dir_all(&staging)
            .with_context(|| format!("cannot create output folder {}", staging.display()))?;
        Ok(Self {
            target,
            staging,
            lock: Some(lock),
        })
    }

    fn path(&self) -> &Path {
        &self.staging
    }

    /// Moves the finished run into place (replacing the run folder, or the empty folder, that
    /// was there).
    fn commit(self) -> Result<()> {
        if self.target.exists() {
            let empty = std::fs::read_dir(&self.target)
                .map(|mut d| d.next().is_none())
                .unwrap_or(false);
            if !empty && !is_run_folder(&self.target) {
                bail!(
                    "{} is no longer a gracht run folder; the run is left in {}",
                    self.target.display(),
                    self.staging.display()
                );
            }
            std::fs::remove_dir_all(&self.target)
                .with_context(|| format!("cannot replace {}", self.target.display()))?;
        }
        std::fs::rename(&self.staging, &self.target)
            .with_context(|| format!("cannot move the run into {}", self.target.display()))
    }
}

/// Takes the advisory lock `.NAME.lock` in `parent` (refusing when another process holds it).
/// The lock file is removed while still locked when done, so a process that opened the old file
/// checks, after locking, that the path is still the file it locked.
fn lock_beside(parent: &Path, name: &str, given: &Path) -> Result<FileLock> {
    let path = parent.join(format!(".{name}.lock"));
    for _ in 0..3 {
        let Some(lock) = FileLock::try_acquire(&path, LockKind::Exclusive)? else {
            bail!(
                "--out {}: another gracht process is writing it (it holds {}); wait for it or name another folder",
                given.display(),
                path.display()
            );
        };
        if lock.holds_path() {
            return Ok(lock);
        }
    }
    bail!(
        "--out {}: its lock file {} keeps changing (another gracht process?)",
        given.display(),
        path.display()
    )
}

impl Drop for OutputFolder {
    /// A run that failed leaves no staging folder (one left by a killed run is cleared by the
    /// next `claim`).
    fn drop(&mut self) {
        if self.staging.exists() {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
        // Removed while still locked; the lock goes with the file handle.
        if let Some(lock) = self.lock.take() {
            let _ = std::fs::remove_file(lock.path());
            drop(lock);
        }
    }
}
