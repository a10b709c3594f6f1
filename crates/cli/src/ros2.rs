//! `gracht ros2 node` and `gracht ros2 sim`: the planner and the simulator as ROS 2 nodes
//! (`gracht_ros`), and `gracht export mcap`.

use crate::config::{PlannerArgs, RunConfig};
use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use gracht_autopilot::simulation::{ScenarioSource, load_scenario};
use gracht_autopilot::{Autopilot, AutopilotConfig};
use gracht_ros::config::NodeConfig;
use gracht_ros::dds::DdsConfig;
use gracht_ros::node::RosNode;
use gracht_ros::sim::{SimNode, SimOptions, node_configs};
use gracht_viz::Replay;
use gracht_viz::replay::ReplayVessel;
use gracht_world::files::write_atomic;
use gracht_world::{AgentId, ScenarioFile, VesselParams, resolve_map};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set by Ctrl-C or SIGTERM: the node or the simulator stops at its next tick and reports.
fn interrupted() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    ctrlc::set_handler(move || f.store(true, Ordering::SeqCst))
        .context("installing the Ctrl-C / SIGTERM handler")?;
    Ok(flag)
}

#[derive(Debug, Subcommand)]
pub enum Ros2Command {
    /// One autonomous vessel's planner as a ROS 2 node: odometry in; thrusts, paths, markers and
    /// a status out, at a fixed rate with a deadline (README, "On a boat").
    Node(NodeArgs),
    /// The simulator as a ROS 2 node: every vessel's odometry, its goal and /clock out, the
    /// thrusts of the vessels that are ROS nodes in; traffic of any kind from a scenario file.
    Sim(Box<SimArgs>),
}

#[derive(Debug, Args)]
pub struct NodeArgs {
    /// The node's configuration (TOML; every key in docs/ros2.md).
    #[arg(long, value_name = "FILE.toml")]
    pub config: PathBuf,
    /// Stop after this many seconds on the node's clock (default: run until killed).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
}

#[derive(Debug, Args)]
pub struct SimArgs {
    /// Map: a shipped name or code, or a .toml / map_server .yaml file (with --scenario:
    /// default the scenario file's `map`).
    #[arg(long)]
    pub map: Option<String>,
    /// The vessels of a scenario file instead of sampled ones.
    #[arg(long, value_name = "FILE.toml")]
    pub scenario: Option<PathBuf>,
    /// Number of vessels to sample [default: 4].
    #[arg(long)]
    pub vessels: Option<usize>,
    /// Start/goal regions to sample from.
    #[arg(long, default_value = "high")]
    pub regions: String,
    /// Seed of the sampled scenario and of the in-process planners' noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The autonomous vessels that are ROS nodes (comma-separated ids; default: all). The
    /// others are planned in-process with --method.
    #[arg(long, value_delimiter = ',')]
    pub external: Option<Vec<AgentId>>,
    /// The method of the in-process autopilots and of the node configs written.
    #[arg(long, default_value = "ia-mppi-lbm")]
    pub method: String,
    /// Configuration file (configs/default.toml's layout) for the in-process autopilots and the
    /// node configs written.
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Step with the wall clock and apply whatever thrusts came, instead of waiting for every
    /// node's thrusts at each step.
    #[arg(long)]
    pub realtime: bool,
    /// Lock step: how long to wait for a step's thrusts before applying the last ones, s.
    #[arg(long, default_value_t = 2.0)]
    pub wait: f64,
    /// How long to wait for every node's first thrusts, s.
    #[arg(long, default_value_t = 60.0)]
    pub connect: f64,
    /// ROS domain id [default: ROS_DOMAIN_ID, else 0].
    #[arg(long)]
    pub domain_id: Option<u16>,
    /// Only this local address for DDS (e.g. 127.0.0.1: no packet leaves the machine).
    #[arg(long, value_name = "ADDR")]
    pub only_network: Option<String>,
    /// Write a node config for each external vessel into this folder (`vessel0.toml`, …), then
    /// run.
    #[arg(long, value_name = "DIR")]
    pub write_node_configs: Option<PathBuf>,
    /// Write `trajectory.csv` and `outcome.json` into this folder (new or empty).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write the run as MCAP (as `gracht export mcap` does).
    #[arg(long, value_name = "FILE.mcap")]
    pub mcap: Option<PathBuf>,
    /// Stop after this many simulated seconds.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
}

#[derive(Debug, Subcommand)]
pub enum ExportCommand {
    /// A run folder as MCAP for Foxglove and `ros2 bag play`: CDR odometry and paths,
    /// foxglove.SceneUpdate, FrameTransforms, Grid and Log.
    Mcap(McapArgs),
}

#[derive(Debug, Args)]
pub struct McapArgs {
    /// A `gracht run` folder.
    pub run_dir: PathBuf,
    #[arg(long, value_name = "FILE.mcap")]
    pub out: PathBuf,
}

pub fn run(cmd: Ros2Command) -> Result<()> {
    match cmd {
        Ros2Command::Node(a) => node(a),
        Ros2Command::Sim(a) => sim(*a),
    }
}

pub fn export(cmd: ExportCommand) -> Result<()> {
    match cmd {
        ExportCommand::Mcap(a) => {
            let replay = Replay::load(&a.run_dir)?;
            let map = crate::replay::run_map(&a.run_dir, &replay.map)?;
            let counts = gracht_ros::mcap::export_run(&replay, &map, &a.out)?;
            let total: u64 = counts.values().sum();
            println!(
                "{}: {total} messages on {} topics",
                a.out.display(),
                counts.len()
            );
            Ok(())
        }
    }
}

/// The autopilot of a node config.
fn autopilot_for(c: &NodeConfig) -> Result<Autopilot> {
    let map = resolve_map(&c.map, None).with_context(|| format!("node `{}`: map", c.name))?;
    let vessel = (!c.vessel.is_empty())
        .then(|| VesselParams::preset(&c.vessel))
        .transpose()
        .with_context(|| format!("node `{}`: vessel", c.name))?;
    let model = c.model_folder();
    let predictors = crate::config::predictor_options(model.as_deref(), &[&c.method])?;
    let config = AutopilotConfig {
        planner: c.planner.clone(),
        cost: c.cost.clone(),
        predictors,
        ..AutopilotConfig::default()
    };
    Ok(Autopilot::new(map, vessel, &c.method, config)?)
}

fn node(a: NodeArgs) -> Result<()> {
    if let Some(d) = a.duration
        && !(d.is_finite() && d > 0.0)
    {
        bail!("--duration {d}: expected a positive number of seconds");
    }
    let config = NodeConfig::read(&a.config)?;
    let pilot = autopilot_for(&config)?;
    eprintln!(
        "gracht ros2 node `{}`: {} on {}, {} Hz, {} neighbours{}",
        config.name,
        pilot.method(),
        config.map,
        config.rate_hz,
        config.neighbours.len(),
        if config.use_sim_time {
            ", simulated time"
        } else {
            ""
        }
    );
    let mut node = RosNode::new(config, pilot)?;
    let mut start = None;
    let stop = interrupted()?;
    node.run(|t| {
        let elapsed = t.map(|t| t - *start.get_or_insert(t));
        stop.load(Ordering::SeqCst) || a.duration.zip(elapsed).is_some_and(|(d, e)| e >= d)
    })?;
    let r = node.report();
    let mut ms = r.step_ms.clone();
    ms.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        ms.get(((ms.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    println!(
        "{} ticks: {} planned, {} late, {} stopped for stale odometry, {} stopped otherwise; step {:.1} ms median, {:.1} ms p99{}",
        r.ticks,
        r.planned,
        r.late,
        r.stale,
        r.stopped,
        pct(0.5),
        pct(0.99),
        if r.arrived { "; arrived" } else { "" }
    );
    Ok(())
}

fn sim(a: SimArgs) -> Result<()> {
    let file = a.scenario.as_deref().map(ScenarioFile::read).transpose()?;
    if a.scenario.is_some() && a.vessels.is_some() {
        bail!("--vessels: the scenario file lists the vessels");
    }
    let map_source = match (&a.map, &file, &a.scenario) {
        (Some(m), _, _) => m.clone(),
        (None, Some(f), Some(p)) => f
            .map_source(p)
            .with_context(|| format!("no map: give --map, or `map` in {}", p.display()))?,
        _ => bail!("--map is required (a shipped map name or code, or a map file)"),
    };
    let map = resolve_map(&map_source, None)?;
    let params = VesselParams::preset(&map.vessel)?;
    let source = match &a.scenario {
        Some(p) => ScenarioSource::File(p),
        None => ScenarioSource::Sampled {
            vessels: a.vessels.unwrap_or(4),
            regions: &a.regions,
            seed: a.seed,
        },
    };
    let scenario = load_scenario(&map, &params, source)?;
    let mut cfg = RunConfig::load(a.config.as_deref())?;
    cfg.planner.seed = a.seed;
    a.planner.apply(&mut cfg.planner);
    cfg.planner.validate().context("command line")?;
    let predictors = crate::config::predictor_options(None, &[&a.method])?;
    let dds = DdsConfig {
        domain_id: a.domain_id,
        only_networks: a.only_network.iter().cloned().collect(),
    };
    let options = SimOptions {
        dds,
        external: a.external.clone(),
        internal: Some((
            a.method.clone(),
            AutopilotConfig {
                planner: cfg.planner.clone(),
                cost: cfg.cost.clone(),
                predictors,
                ..AutopilotConfig::default()
            },
        )),
        lockstep: !a.realtime,
        wait_s: a.wait,
        connect_s: a.connect,
        sim: cfg.sim.clone(),
        ..SimOptions::default()
    };
    if let Some(dir) = &a.write_node_configs {
        write_node_configs(dir, &scenario, &map_source, &a.method, &options, &cfg)?;
    }
    if let Some(out) = &a.out {
        claim_empty(out)?;
    }
    let mut node = SimNode::new(map.clone(), &scenario, options)?;
    eprintln!(
        "gracht ros2 sim: {} vessels on {}, {}",
        scenario.vessels.len(),
        map.name,
        if a.realtime { "real time" } else { "lock step" }
    );
    let stop = interrupted()?;
    let report = node.run(|t| stop.load(Ordering::SeqCst) || a.duration.is_some_and(|d| t >= d))?;
    println!("{}", report.text);
    for v in &report.vessels {
        println!(
            "  {}: {}{}{}",
            v.name,
            v.status,
            if v.node { " (ROS node)" } else { "" },
            if v.missed_steps > 0 {
                format!(", thrusts late at {} steps", v.missed_steps)
            } else {
                String::new()
            }
        );
    }
    if let Some(out) = &a.out {
        gracht_world::log::write_csv(&out.join("trajectory.csv"), node.records())?;
        let json = serde_json::to_string_pretty(&report)?;
        write_atomic(&out.join("outcome.json"), json.as_bytes())?;
    }
    if let Some(path) = &a.mcap {
        let replay = replay_of(&node, &scenario, &params, &report, &map_source);
        gracht_ros::mcap::export_run(&replay, &map, path)?;
        println!("{}", path.display());
    }
    Ok(())
}

/// A new or empty folder for the simulator's files.
fn claim_empty(out: &Path) -> Result<()> {
    if out.exists() {
        let mut entries = std::fs::read_dir(out)
            .with_context(|| format!("--out {}: not a folder", out.display()))?;
        if entries.next().is_some() {
            bail!(
                "--out {}: the folder is not empty (choose a new one; nothing was changed)",
                out.display()
            );
        }
    } else {
        std::fs::create_dir_all(out).with_context(|| format!("--out {}", out.display()))?;
    }
    Ok(())
}

fn write_node_configs(
    dir: &Path,
    scenario: &gracht_world::Scenario,
    map_source: &str,
    method: &str,
    options: &SimOptions,
    cfg: &RunConfig,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    // The node loads the map itself: a map file's path made absolute.
    let map = if Path::new(map_source).exists() {
        std::fs::canonicalize(map_source)?.display().to_string()
    } else {
        map_source.to_string()
    };
    for mut c in node_configs(scenario, &map, method, options) {
        c.planner = cfg.planner.clone();
        c.cost = cfg.cost.clone();
        let text = toml::to_string(&c)?;
        let path = dir.join(format!("{}.toml", c.name));
        write_atomic(&path, text.as_bytes())?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// The simulator's run as the replay (and the MCAP export) reads a run folder.
fn replay_of(
    node: &SimNode,
    scenario: &gracht_world::Scenario,
    params: &VesselParams,
    report: &gracht_ros::sim::SimReport,
    map_source: &str,
) -> Replay {
    let w = node.simulation().world();
    let vessels = scenario
        .vessels
        .iter()
        .zip(&report.vessels)
        .map(|(v, r)| ReplayVessel {
            id: v.id,
            label: r.name.clone(),
            kind: v.behaviour.kind(),
            length_m: v.hull_m.map_or(params.length_m, |h| h[0]),
            beam_m: v.hull_m.map_or(params.beam_m, |h| h[1]),
            start: v.start.position(),
            goal: v.goal,
            states: node
                .records()
                .iter()
                .filter(|rec| rec.vessel_id == v.id)
                .map(|rec| (rec.timestamp, rec.state()))
                .collect(),
            status: r.status.clone(),
            done_time_s: None,
        })
        .collect();
    Replay {
        dir: PathBuf::new(),
        map: map_source.to_string(),
        caption: format!("gracht ros2 sim: {}", report.text),
        outcome: report.outcome.clone(),
        dt_s: w.config.dt_s,
        goal_tolerance_m: w.config.goal_tolerance_m,
        vessels,
        plans: Vec::new(),
    }
}
