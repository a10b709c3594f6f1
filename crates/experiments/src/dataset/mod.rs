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

mod config;
mod finalise;
mod generate;
mod stats;

pub use config::{
    DatasetConfig, ExperimentSummary, MapCount, PlannedExperiment, Shard, TEST_ONLY_MAPS,
    preset_counts,
};
pub use finalise::{Metadata, finalise_if_complete, make_splits, merge};
pub use generate::{GenerateReport, generate, load_maps, missing, run_experiment};
pub use gracht_dataset::Splits;
pub use stats::{MapStats, check, stats_table};

use crate::error::ExperimentError;
use crate::util::claim_folder;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Time between the starts of two experiments' timestamps, s (longer than any episode).
pub const EXPERIMENT_TIME_OFFSET_S: f64 = 10_000.0;
/// Vessel ids of experiment e are `VESSEL_ID_STRIDE · e + i`.
pub const VESSEL_ID_STRIDE: u32 = 10;

pub(super) fn parts_dir(dir: &Path) -> PathBuf {
    dir.join("parts")
}

pub(super) fn part_path(dir: &Path, id: u64, ext: &str) -> PathBuf {
    parts_dir(dir).join(format!("{id:08}.{ext}"))
}

pub(super) fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ExperimentError> {
    let text = gracht_world::files::read_text(path)?;
    serde_json::from_str(&text).map_err(|e| ExperimentError::dataset(path, e.to_string()))
}

pub(super) fn to_json<T: Serialize>(v: &T) -> Result<Vec<u8>, ExperimentError> {
    let mut s = serde_json::to_string_pretty(v)
        .map_err(|e| ExperimentError::Invalid(format!("cannot serialise to JSON: {e}")))?;
    s.push('\n');
    Ok(s.into_bytes())
}

/// Writes `config.json`, or checks that a folder being resumed was started with the same config.
pub(super) fn claim(dir: &Path, cfg: &DatasetConfig) -> Result<(), ExperimentError> {
    let text = String::from_utf8_lossy(&to_json(cfg)?).into_owned();
    let path = dir.join("config.json");
    claim_folder(
        dir,
        &["parts"],
        "config.json",
        &text,
        |old| {
            let old: DatasetConfig = serde_json::from_str(old)
                .map_err(|e| ExperimentError::dataset(&path, e.to_string()))?;
            Ok(&old == cfg)
        },
        "this folder holds a dataset generated with a different configuration; resume it with the same preset, maps and config, or use a new folder",
    )
}

/// Whether experiment `id` is finished in `dir`.
pub fn is_done(dir: &Path, id: u64) -> bool {
    part_path(dir, id, "json").exists() && part_path(dir, id, "parquet").exists()
}
