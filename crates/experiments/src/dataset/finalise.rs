//! Finishing a dataset: `trajectories.parquet`, `metadata.json`, `splits.json`; merging shards.

use super::*;
use crate::error::ExperimentError;
use gracht_dataset::Splits;
use gracht_world::OutcomeKind;
use gracht_world::files::write_atomic;
use gracht_world::seed::{fnv, splitmix};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Per-map counts for the metadata (the paper's Table III plus outcomes).
pub(super) fn map_stats(cfg: &DatasetConfig, summaries: &[ExperimentSummary]) -> Vec<MapStats> {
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
            let count = |o: OutcomeKind| of_map.iter().filter(|s| s.outcome == o).count();
            MapStats {
                map: m.map.clone(),
                experiments: included.len(),
                frames: included.iter().map(|s| s.frames).sum(),
                vessels: included.iter().map(|s| s.vessel_ids.len()).sum(),
                generated: of_map.len(),
                success: count(OutcomeKind::Success),
                collision: count(OutcomeKind::Collision),
                deadlock: count(OutcomeKind::Deadlock),
                excluded: of_map.len() - included.len(),
            }
        })
        .collect()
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
    /// SHA-256 of `trajectories.parquet` (datasets written before hashes existed have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectories_sha256: Option<String>,
}

/// Verifies a part's Parquet file against the hash its summary recorded (if it recorded one).
pub(super) fn verify_part(dir: &Path, s: &ExperimentSummary) -> Result<(), ExperimentError> {
    if let Some(h) = &s.parquet_sha256 {
        gracht_dataset::integrity::verify(&part_path(dir, s.id, "parquet"), h)?;
    }
    Ok(())
}

/// Writes `trajectories.parquet`, `metadata.json` and `splits.json` when every planned experiment
/// is present. Returns whether it did.
pub fn finalise_if_complete(dir: &Path, cfg: &DatasetConfig) -> Result<bool, ExperimentError> {
    // Two shards finishing at once would write the same files through the same temporaries.
    let _claim = crate::util::claim_lock(dir)?;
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
    let mut writer =
        gracht_dataset::parquet::StreamWriter::create(&dir.join("trajectories.parquet"))?;
    for s in &included {
        verify_part(dir, s)?;
        writer.write(&gracht_dataset::parquet::read(&part_path(
            dir, s.id, "parquet",
        ))?)?;
    }
    writer.finish()?;
    let meta = Metadata {
        software: format!("gracht {}", env!("CARGO_PKG_VERSION")),
        config: cfg.clone(),
        maps: map_stats(cfg, &summaries),
        experiments: summaries.clone(),
        trajectories_sha256: Some(gracht_dataset::integrity::sha256_file(
            &dir.join("trajectories.parquet"),
        )?),
    };
    write_atomic(
        &dir.join("splits.json"),
        &to_json(&make_splits(cfg, &included))?,
    )?;
    write_atomic(&dir.join("metadata.json"), &to_json(&meta)?)?;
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
    let _lock = crate::util::lock_folder(
        out,
        crate::util::LOCK_FILE,
        gracht_world::files::LockKind::Exclusive,
    )?;
    claim(out, &cfg)?;
    for s in shards {
        for e in cfg.plan() {
            if is_done(s, e.id) && !is_done(out, e.id) {
                let summary: ExperimentSummary = read_json(&part_path(s, e.id, "json"))?;
                verify_part(s, &summary)?;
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
