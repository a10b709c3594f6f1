//! The vessel trajectory dataset (paper §III-B, Table III): experiments with 1–4 vessels between
//! random starts and goals in the maps' `dataset` regions, sailed with the centralized IA-MPPI
//! planner and recorded at 10 Hz.
//!
//! Layout of a dataset folder:
//! - `config.json` — the resolved [`DatasetConfig`] (preset, seed, planner, costs, simulator);
//! - `parts/EEEEEEEE.parquet` + `.json` — one experiment's records and its summary, written
//!   atomically (the summary last): an experiment whose summary exists is done, which is how an
//!   interrupted run resumes;
//! - once every planned experiment is there: `trajectories.parquet` (every included experiment,
//!   in id order), `metadata.json` (software version, config, per-map counts of experiments,
//!   frames, vessels and outcomes, every experiment's summary) and `splits.json`.
//!
//! Experiment `e` has its own seed derived from the dataset seed and `e`, timestamps offset by
//! `e · 10⁴ s` and vessel ids `10·e + i`: unique across the dataset, and the same whether the
//! work was sharded or not. A shard (`i/n`) runs the experiments with `e mod n = i`; `merge`
//! joins shard folders into the dataset an unsharded run would have written, byte for byte.

pub mod parquet_io;
mod stats;

pub use stats::{MapStats, check, stats_table};

use crate::episode::{EpisodeSetup, run_centralized};
use crate::error::ExperimentError;
use crate::util::{experiment_scenario, fnv, splitmix, write_atomic};
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::log::TrajectoryRecorder;
use gracht_world::{Map, RegionTag, SimConfig, load_shipped};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Time between the starts of two experiments' timestamps, s (longer than any episode).
pub const EXPERIMENT_TIME_OFFSET_S: f64 = 10_000.0;
/// Vessel ids of experiment e are `VESSEL_ID_STRIDE · e + i`.
pub const VESSEL_ID_STRIDE: u32 = 10;

/// The preset experiment counts per map, in the paper's order.
pub fn preset_counts(preset: &str) -> Result<Vec<MapCount>, ExperimentError> {
    let counts: [usize; 5] = match preset {
        // Paper Table III.
        "paper" => [1000, 1247, 1188, 1182, 79],
        // About 10 % of it.
        "small" => [100, 125, 119, 118, 8],
        // A few, for tests.
        "tiny" => [0, 2, 0, 2, 1],
        other => {
            return Err(ExperimentError::Invalid(format!(
                "unknown dataset preset `{other}` (expected paper, small or tiny)"
            )));
        }
    };
    Ok([
        "herengracht",
        "prinsengracht",
        "bloemgracht",
        "open-crossing",
        "amstel",
    ]
    .iter()
    .zip(counts)
    .map(|(m, n)| MapCount {
        map: m.to_string(),
        experiments: n,
    })
    .collect())
}

/// Maps whose experiments only ever go to the test split (never seen in training).
pub const TEST_ONLY_MAPS: [&str; 1] = ["amstel"];

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapCount {
    pub map: String,
    pub experiments: usize,
}

/// How a dataset is generated; written to `config.json` and into the metadata.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetConfig {
    pub preset: String,
    /// Seed of everything random in the dataset (scenarios, planner noise, splits).
    pub seed: u64,
    /// Experiments per map; the position in this list fixes the experiment ids.
    pub maps: Vec<MapCount>,
    /// Experiments per map actually generated (a subset of `maps`; all of them by default).
    pub selected_maps: Vec<String>,
    /// Vessels per experiment are drawn uniformly from 1..=max_vessels (default: 4).
    pub max_vessels: usize,
    /// Outcomes whose experiments are kept out of `trajectories.parquet` and the splits
    /// (default: collision).
    pub exclude_outcomes: Vec<String>,
    /// Vessel preset.
    pub vessel: String,
    pub sim: SimConfig,
    pub planner: PlannerConfig,
    pub cost: CostConfig,
}

impl DatasetConfig {
    /// The configuration of a preset with gracht's defaults: planner K = 1000 (see BENCHMARKS.md,
    /// "Dataset": the cheaper planner keeps success and smoothness) on one thread per experiment,
    /// and for `tiny` a far smaller planner so that tests run in seconds.
    pub fn for_preset(preset: &str, seed: u64) -> Result<Self, ExperimentError> {
        let maps = preset_counts(preset)?;
        let mut planner = PlannerConfig {
            n_samples: 1000,
            n_threads: 1,
            ..PlannerConfig::default()
        };
        if preset == "tiny" {
            planner.n_samples = 96;
            planner.n_steps = 40;
        }
        Ok(Self {
            preset: preset.to_string(),
            seed,
            selected_maps: maps
                .iter()
                .filter(|m| m.experiments > 0)
                .map(|m| m.map.clone())
                .collect(),
            maps,
            max_vessels: 4,
            exclude_outcomes: vec!["collision".into()],
            vessel: "roboat-full".into(),
            sim: SimConfig::default(),
            planner,
            cost: CostConfig::default(),
        })
    }

    pub fn validate(&self) -> Result<(), ExperimentError> {
        self.sim.validate("dataset config")?;
        self.planner.validate()?;
        self.cost.validate()?;
        if self.max_vessels == 0 || self.max_vessels > 9 {
            return Err(ExperimentError::Invalid(format!(
                "max_vessels must be in 1..=9, got {}",
                self.max_vessels
            )));
        }
        for m in &self.selected_maps {
            if !self.maps.iter().any(|c| &c.map == m) {
                return Err(ExperimentError::Invalid(format!(
                    "map `{m}` is not in preset {} (its maps: {})",
                    self.preset,
                    self.maps
                        .iter()
                        .map(|c| c.map.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        }
        for o in &self.exclude_outcomes {
            if !["success", "collision", "deadlock"].contains(&o.as_str()) {
                return Err(ExperimentError::Invalid(format!(
                    "exclude_outcomes: unknown outcome `{o}`"
                )));
            }
        }
        Ok(())
    }

    /// Every experiment of the selected maps, in id order.
    pub fn plan(&self) -> Vec<PlannedExperiment> {
        let mut out = Vec::new();
        let mut id = 0u64;
        for mc in &self.maps {
            for index in 0..mc.experiments {
                if self.selected_maps.contains(&mc.map) {
                    let seed = splitmix(self.seed ^ splitmix(id.wrapping_add(0x5EED)));
                    out.push(PlannedExperiment {
                        id,
                        map: mc.map.clone(),
                        index,
                        seed,
                        n_vessels: 1 + (splitmix(seed) % self.max_vessels as u64) as usize,
                    });
                }
                id += 1;
            }
        }
        out
    }
}

/// One experiment to run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlannedExperiment {
    pub id: u64,
    pub map: String,
    /// Position among this map's experiments.
    pub index: usize,
    pub seed: u64,
    pub n_vessels: usize,
}

/// What one finished experiment was (its `parts/….json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSummary {
    pub id: u64,
    pub map: String,
    pub seed: u64,
    pub n_vessels: usize,
    /// success, collision or deadlock.
    pub outcome: String,
    pub sim_time_s: f64,
    /// Rows (one vessel at one instant).
    pub frames: usize,
    /// Distinct instants.
    pub timesteps: usize,
    pub vessel_ids: Vec<u32>,
    /// Mean |yaw rate| over all rows, rad/s: a smoothness measure.
    pub mean_abs_yaw_rate: f64,
    /// Planner steps that failed (the vessels coasted).
    pub planner_failures: usize,
}

/// A shard `index/count` of the experiments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    pub fn contains(&self, id: u64) -> bool {
        id % self.count as u64 == self.index as u64
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// `i/n` with 0 ≤ i < n.
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("shard `{s}`: expected i/n, e.g. 0/4"))?;
        let i: usize = i
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: `{i}` is not a number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: `{n}` is not a number"))?;
        if n == 0 || i >= n {
            return Err(format!("shard `{s}`: need 0 ≤ i < n"));
        }
        Ok(Shard { index: i, count: n })
    }
}

fn parts_dir(dir: &Path) -> PathBuf {
    dir.join("parts")
}

fn part_path(dir: &Path, id: u64, ext: &str) -> PathBuf {
    parts_dir(dir).join(format!("{id:08}.{ext}"))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ExperimentError> {
    let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| ExperimentError::dataset(path, e.to_string()))
}

fn to_json<T: Serialize>(v: &T) -> Vec<u8> {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_default();
    s.push('\n');
    s.into_bytes()
}

/// Writes `config.json`, or checks that a folder being resumed was started with the same config.
fn claim_folder(dir: &Path, cfg: &DatasetConfig) -> Result<(), ExperimentError> {
    std::fs::create_dir_all(parts_dir(dir)).map_err(|e| ExperimentError::io(dir, e))?;
    let path = dir.join("config.json");
    if path.exists() {
        let old: DatasetConfig = read_json(&path)?;
        if &old != cfg {
            return Err(ExperimentError::dataset(
                &path,
                "this folder holds a dataset generated with a different configuration; resume it with the same preset, maps and config, or use a new folder",
            ));
        }
        Ok(())
    } else {
        write_atomic(&path, &to_json(cfg))
    }
}

/// Whether experiment `id` is finished in `dir`.
pub fn is_done(dir: &Path, id: u64) -> bool {
    part_path(dir, id, "json").exists() && part_path(dir, id, "parquet").exists()
}

/// Runs one experiment and writes its part files.
pub fn run_experiment(
    dir: &Path,
    cfg: &DatasetConfig,
    maps: &BTreeMap<String, Arc<Map>>,
    e: &PlannedExperiment,
) -> Result<ExperimentSummary, ExperimentError> {
    let (map, params, scenario) = experiment_scenario(
        maps,
        &e.map,
        &cfg.vessel,
        e.n_vessels,
        RegionTag::Dataset,
        e.seed,
    )?;
    let planner = PlannerConfig {
        seed: e.seed,
        ..cfg.planner.clone()
    };
    let setup = EpisodeSetup {
        map,
        params: &params,
        sim: &cfg.sim,
        planner: &planner,
        cost: &cfg.cost,
        scenario: &scenario,
    };
    let recorder = TrajectoryRecorder::new(
        e.id,
        e.id as f64 * EXPERIMENT_TIME_OFFSET_S,
        e.id as u32 * VESSEL_ID_STRIDE,
    );
    let result = run_centralized(&setup, recorder, |_, _| {})?;
    let recs = &result.records;
    let mut ids: Vec<u32> = recs.iter().map(|r| r.vessel_id).collect();
    ids.sort_unstable();
    ids.dedup();
    let mut times: Vec<u64> = recs.iter().map(|r| r.timestamp.to_bits()).collect();
    times.sort_unstable();
    times.dedup();
    let summary = ExperimentSummary {
        id: e.id,
        map: e.map.clone(),
        seed: e.seed,
        n_vessels: e.n_vessels,
        outcome: result.outcome.label().to_string(),
        sim_time_s: result.world.time_s,
        frames: recs.len(),
        timesteps: times.len(),
        vessel_ids: ids,
        mean_abs_yaw_rate: recs.iter().map(|r| r.yaw_rate.abs()).sum::<f64>()
            / recs.len().max(1) as f64,
        planner_failures: result.failures,
    };
    parquet_io::write(&part_path(dir, e.id, "parquet"), recs)?;
    write_atomic(&part_path(dir, e.id, "json"), &to_json(&summary))?;
    Ok(summary)
}

/// Loads the shipped maps an experiment list needs.
pub fn load_maps(names: &[String]) -> Result<BTreeMap<String, Arc<Map>>, ExperimentError> {
    names
        .iter()
        .map(|n| Ok((n.clone(), Arc::new(load_shipped(n, None)?))))
        .collect()
}

/// What a `generate` call did.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerateReport {
    /// Experiments of this shard.
    pub planned: usize,
    /// Already done before this call (resumed).
    pub skipped: usize,
    /// Run by this call.
    pub ran: usize,
    /// Frames (rows) written by this call.
    pub frames: usize,
    /// Whether the folder now holds the whole dataset (and was finalised).
    pub finalised: bool,
}

/// Generates (or resumes) the experiments of `shard` into `dir`, on the current rayon pool;
/// `progress` is called after each finished experiment. Finalises the dataset when it is complete.
pub fn generate(
    dir: &Path,
    cfg: &DatasetConfig,
    shard: Shard,
    progress: &(dyn Fn(&ExperimentSummary) + Sync),
) -> Result<GenerateReport, ExperimentError> {
    cfg.validate()?;
    claim_folder(dir, cfg)?;
    let mine: Vec<PlannedExperiment> = cfg
        .plan()
        .into_iter()
        .filter(|e| shard.contains(e.id))
        .collect();
    let pending: Vec<&PlannedExperiment> = mine.iter().filter(|e| !is_done(dir, e.id)).collect();
    let maps = load_maps(&cfg.selected_maps)?;
    let results: Vec<Result<usize, ExperimentError>> = pending
        .par_iter()
        .map(|e| {
            let s = run_experiment(dir, cfg, &maps, e)?;
            progress(&s);
            Ok(s.frames)
        })
        .collect();
    let mut frames = 0;
    for r in results {
        frames += r?;
    }
    let finalised = finalise_if_complete(dir, cfg)?;
    Ok(GenerateReport {
        planned: mine.len(),
        skipped: mine.len() - pending.len(),
        ran: pending.len(),
        frames,
        finalised,
    })
}

/// Experiments of the whole dataset that are not yet in `dir`.
pub fn missing(dir: &Path, cfg: &DatasetConfig) -> Vec<u64> {
    cfg.plan()
        .iter()
        .filter(|e| !is_done(dir, e.id))
        .map(|e| e.id)
        .collect()
}

/// Per-map counts for the metadata (the paper's Table III plus outcomes).
fn map_stats(cfg: &DatasetConfig, summaries: &[ExperimentSummary]) -> Vec<MapStats> {
    cfg.maps
        .iter()
        .filter(|m| cfg.selected_maps.contains(&m.map))
        .map(|m| {
            let of_map: Vec<&ExperimentSummary> =
                summaries.iter().filter(|s| s.map == m.map).collect();
            let included: Vec<&&ExperimentSummary> = of_map
                .iter()
                .filter(|s| !cfg.exclude_outcomes.contains(&s.outcome))
                .collect();
            let count = |o: &str| of_map.iter().filter(|s| s.outcome == o).count();
            MapStats {
                map: m.map.clone(),
                experiments: included.len(),
                frames: included.iter().map(|s| s.frames).sum(),
                vessels: included.iter().map(|s| s.vessel_ids.len()).sum(),
                generated: of_map.len(),
                success: count("success"),
                collision: count("collision"),
                deadlock: count("deadlock"),
                excluded: of_map.len() - included.len(),
            }
        })
        .collect()
}

/// Train / validation / test experiment ids.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Splits {
    pub rule: String,
    pub train: Vec<u64>,
    pub validation: Vec<u64>,
    pub test: Vec<u64>,
}

/// Splits by experiment, stratified per map: 10 % test, then 72 % / 18 % train / validation of
/// the whole; test-only maps go to test entirely. Reproducible from the seed.
pub fn make_splits(cfg: &DatasetConfig, included: &[&ExperimentSummary]) -> Splits {
    let mut s = Splits {
        rule: "per map: 10 % test, then of the rest 80 % train / 20 % validation (72 % / 18 % overall); amstel test only".into(),
        train: Vec::new(),
        validation: Vec::new(),
        test: Vec::new(),
    };
    for m in &cfg.maps {
        let mut ids: Vec<u64> = included
            .iter()
            .filter(|e| e.map == m.map)
            .map(|e| e.id)
            .collect();
        if TEST_ONLY_MAPS.contains(&m.map.as_str()) {
            s.test.extend(ids);
            continue;
        }
        let mut rng =
            rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(splitmix(cfg.seed ^ fnv(&m.map)));
        ids.shuffle(&mut rng);
        let n_test = (ids.len() as f64 * 0.1).round() as usize;
        let n_val = ((ids.len() - n_test) as f64 * 0.2).round() as usize;
        s.test.extend(&ids[..n_test]);
        s.validation.extend(&ids[n_test..n_test + n_val]);
        s.train.extend(&ids[n_test + n_val..]);
    }
    s.train.sort_unstable();
    s.validation.sort_unstable();
    s.test.sort_unstable();
    s
}

/// The dataset's `metadata.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metadata {
    pub software: String,
    pub config: DatasetConfig,
    /// Per map: included experiments, frames (rows) and vessels (Table III) and outcome counts.
    pub maps: Vec<MapStats>,
    pub experiments: Vec<ExperimentSummary>,
}

/// Writes `trajectories.parquet`, `metadata.json` and `splits.json` when every planned experiment
/// is present. Returns whether it did.
pub fn finalise_if_complete(dir: &Path, cfg: &DatasetConfig) -> Result<bool, ExperimentError> {
    if !missing(dir, cfg).is_empty() {
        return Ok(false);
    }
    let plan = cfg.plan();
    let summaries: Vec<ExperimentSummary> = plan
        .iter()
        .map(|e| read_json(&part_path(dir, e.id, "json")))
        .collect::<Result<_, _>>()?;
    let included: Vec<&ExperimentSummary> = summaries
        .iter()
        .filter(|s| !cfg.exclude_outcomes.contains(&s.outcome))
        .collect();
    let mut writer = parquet_io::StreamWriter::create(&dir.join("trajectories.parquet"))?;
    for s in &included {
        writer.write(&parquet_io::read(&part_path(dir, s.id, "parquet"))?)?;
    }
    writer.finish()?;
    let meta = Metadata {
        software: format!("gracht {}", env!("CARGO_PKG_VERSION")),
        config: cfg.clone(),
        maps: map_stats(cfg, &summaries),
        experiments: summaries.clone(),
    };
    write_atomic(
        &dir.join("splits.json"),
        &to_json(&make_splits(cfg, &included)),
    )?;
    write_atomic(&dir.join("metadata.json"), &to_json(&meta))?;
    Ok(true)
}

/// Joins shard folders into `out`: every shard must have the same config; the parts are copied
/// and the dataset finalised. Fails, naming what is missing, when the shards do not cover it.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<DatasetConfig, ExperimentError> {
    let first = shards
        .first()
        .ok_or_else(|| ExperimentError::Invalid("merge needs at least one shard folder".into()))?;
    let cfg: DatasetConfig = read_json(&first.join("config.json"))?;
    for s in &shards[1..] {
        let other: DatasetConfig = read_json(&s.join("config.json"))?;
        if other != cfg {
            return Err(ExperimentError::dataset(
                &s.join("config.json"),
                format!(
                    "differs from {}: shards must come from the same preset, maps and config",
                    first.join("config.json").display()
                ),
            ));
        }
    }
    claim_folder(out, &cfg)?;
    for s in shards {
        for e in cfg.plan() {
            if is_done(s, e.id) && !is_done(out, e.id) {
                for ext in ["parquet", "json"] {
                    let (from, to) = (part_path(s, e.id, ext), part_path(out, e.id, ext));
                    std::fs::copy(&from, &to).map_err(|err| ExperimentError::io(&from, err))?;
                }
            }
        }
    }
    let gone = missing(out, &cfg);
    if !gone.is_empty() {
        return Err(ExperimentError::Invalid(format!(
            "the shards hold {} of {} experiments; missing ids: {}{}",
            cfg.plan().len() - gone.len(),
            cfg.plan().len(),
            gone.iter()
                .take(10)
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            if gone.len() > 10 { ", …" } else { "" }
        )));
    }
    finalise_if_complete(out, &cfg)?;
    Ok(cfg)
}
