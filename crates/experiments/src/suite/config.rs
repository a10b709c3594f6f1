//! A suite's configuration (`config.toml`): the presets, the experiments and their seeds.

use crate::error::ExperimentError;
use crate::methods::{Method, PredictorOptions};
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::seed::{fnv, splitmix};
use gracht_world::traffic::VesselKind;
use gracht_world::{RegionTag, SimConfig, VesselParams, shipped_names};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The block size [`SuiteConfig::experiments_hash`] hashes whatever the suite runs with.
const HASHED_BLOCK_SIZE: usize = 64;

/// How a suite is run; written to `config.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteConfig {
    /// high, low or decoupled.
    pub suite: String,
    pub seed: u64,
    /// Region tag the starts and goals are drawn in (`high` or `low`).
    pub regions: String,
    /// Maps, in the table's order: by name (a shipped map's, or one of `map_files`).
    pub maps: Vec<String>,
    /// Maps of the user's own, by name: the file each is read from (absolute).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub map_files: BTreeMap<String, String>,
    /// Experiments per map.
    pub experiments: usize,
    /// Method names (see [`crate::methods`]), in the table's order.
    pub methods: Vec<String>,
    pub n_vessels: usize,
    /// Vessel preset.
    pub vessel: String,
    pub sim: SimConfig,
    pub planner: PlannerConfig,
    pub cost: CostConfig,
    /// The learned predictor's weights (`[predictors] lbm_model`; default: the shipped model).
    #[serde(default)]
    pub predictors: PredictorOptions,
    /// Mixed traffic (`gracht suite mixed`): which vessels are not autonomous and how they sail.
    /// Absent for the cooperative suites (their `config.toml` and experiment hash are as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traffic: Option<TrafficConfig>,
}

/// The mixed-traffic suite's vessels: the first `autonomous` of each experiment are planned by the
/// method, the others are non-cooperative traffic of one kind, the kinds taking turns over the
/// experiments (experiment `index` has `kinds[index mod kinds.len()]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrafficConfig {
    pub autonomous: usize,
    pub kinds: Vec<VesselKind>,
}

impl SuiteConfig {
    /// A suite's defaults: the paper's maps, counts and regions, gracht's default planner
    /// (K = 4500, T = 100) on one thread per episode.
    pub fn preset(suite: &str) -> Result<SuiteConfig, ExperimentError> {
        let all: Vec<String> = shipped_names().iter().map(|n| n.to_string()).collect();
        let (regions, maps, experiments, methods): (&str, Vec<String>, usize, &[&str]) = match suite
        {
            "high" => (
                "high",
                all[..3].to_vec(),
                20,
                &["ia-mppi-lbm", "ia-mppi-cvm", "ia-mppi-comm"],
            ),
            "low" => (
                "low",
                all.clone(),
                40,
                &["ia-mppi-lbm", "ia-mppi-cvm", "ia-mppi-comm"],
            ),
            "decoupled" => (
                "low",
                all,
                20,
                &[
                    "mppi-lbm",
                    "ia-mppi-lbm",
                    "mppi-cvm",
                    "ia-mppi-cvm",
                    "ia-mppi-comm",
                ],
            ),
            "mixed" => (
                "low",
                all,
                12,
                &["ia-mppi-cvm", "ia-mppi-lbm", "mppi-lbm", "ia-mppi-comm"],
            ),
            other => {
                return Err(ExperimentError::Invalid(format!(
                    "unknown suite `{other}` (expected high, low, decoupled or mixed)"
                )));
            }
        };
        let traffic = (suite == "mixed").then(|| TrafficConfig {
            autonomous: 2,
            kinds: vec![
                VesselKind::Replay,
                VesselKind::Skipper,
                VesselKind::Stubborn,
            ],
        });
        Ok(SuiteConfig {
            suite: suite.to_string(),
            seed: 1,
            regions: regions.into(),
            maps,
            map_files: BTreeMap::new(),
            experiments,
            methods: methods.iter().map(|m| m.to_string()).collect(),
            n_vessels: 4,
            vessel: "roboat-full".into(),
            sim: SimConfig::default(),
            planner: PlannerConfig {
                n_threads: 1,
                ..PlannerConfig::default()
            },
            cost: CostConfig::default(),
            predictors: PredictorOptions::default(),
            traffic,
        })
    }

    pub fn validate(&self) -> Result<(), ExperimentError> {
        self.sim.validate("suite config")?;
        self.planner.validate()?;
        self.cost.validate()?;
        self.region_tag()?;
        if self.n_vessels == 0 || self.n_vessels > 9 {
            return Err(ExperimentError::Invalid(format!(
                "n_vessels must be in 1..=9, got {}",
                self.n_vessels
            )));
        }
        if self.maps.is_empty() || self.methods.is_empty() || self.experiments == 0 {
            return Err(ExperimentError::Invalid(
                "a suite needs at least one map, one method and one experiment".into(),
            ));
        }
        for m in &self.methods {
            Method::parse_with(m, &self.predictors)?;
        }
        for (i, m) in self.methods.iter().enumerate() {
            if self.methods[..i].contains(m) {
                return Err(ExperimentError::Invalid(format!(
                    "method `{m}` given twice"
                )));
            }
        }
        VesselParams::preset(&self.vessel)?;
        if let Some(t) = &self.traffic {
            if t.autonomous == 0 || t.autonomous >= self.n_vessels {
                return Err(ExperimentError::Invalid(format!(
                    "traffic.autonomous must be in 1..{} (n_vessels {}): a mixed suite needs autonomous and non-cooperative vessels, got {}",
                    self.n_vessels, self.n_vessels, t.autonomous
                )));
            }
            if t.kinds.is_empty() || t.kinds.iter().any(|k| k.is_autonomous()) {
                return Err(ExperimentError::Invalid(
                    "traffic.kinds must list non-cooperative kinds (replay, skipper, stubborn)"
                        .into(),
                ));
            }
            if let Some(m) = self.methods.iter().find(|m| *m == "centralized") {
                return Err(ExperimentError::Invalid(format!(
                    "method `{m}`: the centralized planner steers every vessel; mixed traffic needs decentralized methods"
                )));
            }
        }
        Ok(())
    }

    /// The non-cooperative kind of experiment `index` (mixed suites).
    pub fn traffic_kind(&self, index: usize) -> Option<VesselKind> {
        self.traffic
            .as_ref()
            .and_then(|t| t.kinds.get(index % t.kinds.len().max(1)).copied())
    }

    pub(super) fn region_tag(&self) -> Result<RegionTag, ExperimentError> {
        self.regions
            .parse()
            .map_err(|e: String| ExperimentError::Invalid(format!("regions: {e}")))
    }

    /// What makes two folders' rows comparable: everything but the selection of maps, methods
    /// and experiment count.
    pub(super) fn same_experiments(&self, other: &SuiteConfig) -> bool {
        self.stripped() == other.stripped()
    }

    /// The configuration without its selection (maps, methods, experiment count, suite name):
    /// what defines the episodes.
    fn stripped(&self) -> SuiteConfig {
        let mut predictors = self.predictors.clone();
        // Which weights the -lbm methods use is checked per row (`RunRow::lbm_weights`), so that
        // a method can still be added to a suite that ran without the learned predictor.
        predictors.lbm_weights = None;
        // A block size that is a multiple of 64 only splits the work (the plans are the same for
        // any, `gracht-mppi`'s `tests/exact.rs`): not part of what defines the episodes. Held at
        // the value every folder recorded before the default became 256 (now 384), so that their
        // hashes stay what they were.
        let mut planner = self.planner.clone();
        if planner
            .block_size
            .is_multiple_of(gracht_mppi::costs::LANE_GROUP)
        {
            planner.block_size = HASHED_BLOCK_SIZE;
        }
        SuiteConfig {
            maps: Vec::new(),
            methods: Vec::new(),
            experiments: 0,
            suite: String::new(),
            predictors,
            planner,
            ..self.clone()
        }
    }

    /// A hash of what [`SuiteConfig::same_experiments`] compares (FNV-1a of its TOML, hex): the
    /// same for every selection of maps, methods and experiment count of one configuration.
    pub fn experiments_hash(&self) -> String {
        let strip = self.stripped();
        let text = toml::to_string(&strip).unwrap_or_else(|e| format!("{strip:?} {e}"));
        format!("{:016x}", fnv(&text))
    }

    /// Map `name` of the suite: a user's file of `map_files`, or a shipped map.
    pub fn load_map(&self, name: &str) -> Result<gracht_world::Map, ExperimentError> {
        Ok(match self.map_files.get(name) {
            Some(path) => gracht_world::resolve_map(path, None)?,
            None => gracht_world::load_shipped(name, None)?,
        })
    }

    /// Every experiment of the selection, map by map.
    pub fn plan(&self) -> Vec<SuiteExperiment> {
        let mut out = Vec::new();
        for map in &self.maps {
            for index in 0..self.experiments {
                let seed = splitmix(
                    self.seed ^ splitmix(fnv(map) ^ splitmix(fnv(&self.regions) ^ index as u64)),
                );
                out.push(SuiteExperiment {
                    map: map.clone(),
                    index,
                    seed,
                });
            }
        }
        out
    }
}

/// One experiment (scenario) of a suite.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SuiteExperiment {
    pub map: String,
    pub index: usize,
    pub seed: u64,
}

impl SuiteExperiment {
    /// `prinsengracht-007`.
    pub fn key(&self) -> String {
        format!("{}-{:03}", self.map, self.index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_block_size_is_not_part_of_a_suites_identity() {
        let base = SuiteConfig::preset("high").unwrap_or_else(|e| panic!("{e}"));
        for b in [64, 128, 256, 384, 1024] {
            let mut c = base.clone();
            c.planner.block_size = b;
            assert!(c.same_experiments(&base), "block {b}");
            assert_eq!(c.experiments_hash(), base.experiments_hash(), "block {b}");
        }
        // What does define the episodes still counts.
        let mut c = base.clone();
        c.planner.n_samples += 1;
        assert!(!c.same_experiments(&base));
        assert_ne!(c.experiments_hash(), base.experiments_hash());
        // A block size that is not a multiple of 64 stays part of the identity: today it is a cap
        // (`PlannerConfig::block_lanes` sizes blocks in multiples of 64, the same plans), but a
        // folder recorded with one before was planned with blocks of exactly that many lanes,
        // whose lane groups decide footprint gaps differently.
        let mut c = base.clone();
        c.planner.block_size = 100;
        assert!(!c.same_experiments(&base));
    }
}
