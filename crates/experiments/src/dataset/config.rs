//! What a dataset is: presets, the configuration, the experiment plan, summaries and shards.

use crate::error::ExperimentError;
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::seed::splitmix;
use gracht_world::{OutcomeKind, SimConfig};
use serde::{Deserialize, Serialize};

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
    Ok(gracht_world::shipped_names()
        .into_iter()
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
    pub exclude_outcomes: Vec<OutcomeKind>,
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
            exclude_outcomes: vec![OutcomeKind::Collision],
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
    pub outcome: OutcomeKind,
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
    /// SHA-256 of the experiment's Parquet part, verified before the part is used (parts
    /// written before hashes existed have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parquet_sha256: Option<String>,
}

pub use crate::shard::Shard;
