//! `gracht dataset stats` (the paper's Table III and outcome counts) and `gracht dataset check`.

use super::{
    DatasetConfig, ExperimentSummary, Metadata, Splits, TEST_ONLY_MAPS, VESSEL_ID_STRIDE,
    make_splits, part_path, read_json,
};
use crate::error::ExperimentError;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// One map's row of Table III, with the outcomes behind it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MapStats {
    pub map: String,
    /// Experiments in the dataset (excluded outcomes left out).
    pub experiments: usize,
    /// Rows: one vessel at one instant, 10 Hz.
    pub frames: usize,
    pub vessels: usize,
    /// Experiments run, before exclusion.
    pub generated: usize,
    pub success: usize,
    pub collision: usize,
    pub deadlock: usize,
    pub excluded: usize,
}

/// The markdown table of a finished dataset. The data are verified first — against the hash
/// `metadata.json` records for `trajectories.parquet`, or, for a dataset written before hashes,
/// by reading it and counting its rows — so that a deleted, emptied or truncated file is an
/// error, not a table.
pub fn stats_table(dir: &Path) -> Result<String, ExperimentError> {
    let meta: Metadata = read_json(&dir.join("metadata.json"))?;
    let data = dir.join("trajectories.parquet");
    match &meta.trajectories_sha256 {
        Some(h) => gracht_dataset::integrity::verify(&data, h)?,
        None => {
            let rows = gracht_dataset::parquet::read(&data)?.len();
            let frames: usize = meta.maps.iter().map(|m| m.frames).sum();
            if rows != frames {
                return Err(ExperimentError::dataset(
                    &data,
                    format!("has {rows} rows, metadata.json counts {frames}"),
                ));
            }
        }
    }
    let mut s = String::from(
        "| Scenario | Exp. | Frames | Vessels | Generated | Success | Collision | Deadlock | Excluded |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let mut t = MapStats {
        map: "Total".into(),
        experiments: 0,
        frames: 0,
        vessels: 0,
        generated: 0,
        success: 0,
        collision: 0,
        deadlock: 0,
        excluded: 0,
    };
    for m in &meta.maps {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            m.map,
            m.experiments,
            m.frames,
            m.vessels,
            m.generated,
            m.success,
            m.collision,
            m.deadlock,
            m.excluded
        );
        t.experiments += m.experiments;
        t.frames += m.frames;
        t.vessels += m.vessels;
        t.generated += m.generated;
        t.success += m.success;
        t.collision += m.collision;
        t.deadlock += m.deadlock;
        t.excluded += m.excluded;
    }
    s += &format!(
        "| **Total** | {} | {} | {} | {} | {} | {} | {} | {} |\n",
        t.experiments,
        t.frames,
        t.vessels,
        t.generated,
        t.success,
        t.collision,
        t.deadlock,
        t.excluded
    );
    s += &format!(
        "\nExcluded outcomes: {}. Frames are rows (one vessel at one instant, 10 Hz).\n",
        meta.config
            .exclude_outcomes
            .iter()
            .map(|o| o.label())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(s)
}

/// Validates a finished dataset: metadata, parts, `trajectories.parquet` and the splits agree,
/// and the records are well formed. Returns the problems found (empty = valid).
pub fn check(dir: &Path) -> Result<Vec<String>, ExperimentError> {
    let meta: Metadata = read_json(&dir.join("metadata.json"))?;
    let cfg: DatasetConfig = read_json(&dir.join("config.json"))?;
    let splits: Splits = read_json(&dir.join("splits.json"))?;
    let mut problems = Vec::new();
    if cfg != meta.config {
        problems.push("config.json and metadata.json disagree on the configuration".to_string());
    }
    let included: Vec<&ExperimentSummary> = meta
        .experiments
        .iter()
        .filter(|s| !cfg.exclude_outcomes.contains(&s.outcome))
        .collect();
    check_plan(dir, &cfg, &meta, &mut problems);
    check_splits(&cfg, &included, &splits, &mut problems);
    check_records(dir, &meta, &included, &mut problems);
    Ok(problems)
}

/// The metadata's experiments against the configuration's plan and the parts written.
fn check_plan(dir: &Path, cfg: &DatasetConfig, meta: &Metadata, problems: &mut Vec<String>) {
    let plan = cfg.plan();
    if plan.len() != meta.experiments.len() {
        problems.push(format!(
            "metadata lists {} experiments, the config plans {}",
            meta.experiments.len(),
            plan.len()
        ));
    }
    for (e, s) in plan.iter().zip(&meta.experiments) {
        if e.id != s.id || e.map != s.map || e.seed != s.seed || e.n_vessels != s.n_vessels {
            problems.push(format!(
                "experiment {}: metadata does not match the plan",
                e.id
            ));
        }
        if let Err(e) = super::finalise::verify_part(dir, s) {
            problems.push(e.to_string());
        }
        match read_json::<ExperimentSummary>(&part_path(dir, s.id, "json")) {
            Ok(p) if &p == s => {}
            Ok(_) => problems.push(format!(
                "experiment {}: parts/{:08}.json differs from the metadata",
                s.id, s.id
            )),
            Err(e) => problems.push(e.to_string()),
        }
    }
}

/// The splits: the included experiments' split under the dataset seed, each in exactly one, the
/// test-only maps in the test split.
fn check_splits(
    cfg: &DatasetConfig,
    included: &[&ExperimentSummary],
    splits: &Splits,
    problems: &mut Vec<String>,
) {
    if make_splits(cfg, included) != *splits {
        problems.push(
            "splits.json is not the split of the included experiments under the dataset seed"
                .into(),
        );
    }
    let split_of: BTreeMap<u64, &str> = splits
        .train
        .iter()
        .map(|i| (*i, "train"))
        .chain(splits.validation.iter().map(|i| (*i, "validation")))
        .chain(splits.test.iter().map(|i| (*i, "test")))
        .collect();
    if split_of.len() != splits.train.len() + splits.validation.len() + splits.test.len() {
        problems.push("an experiment is in more than one split".into());
    }
    for s in included {
        match split_of.get(&s.id) {
            None => problems.push(format!("experiment {} is in no split", s.id)),
            Some(sp) if TEST_ONLY_MAPS.contains(&s.map.as_str()) && *sp != "test" => {
                problems.push(format!(
                    "experiment {} ({}) must be test only, is in {sp}",
                    s.id, s.map
                ))
            }
            _ => {}
        }
    }
}

/// The records of `trajectories.parquet`: its hash, every row against its experiment, and the
/// rows and vessel ids per experiment against the metadata.
fn check_records(
    dir: &Path,
    meta: &Metadata,
    included: &[&ExperimentSummary],
    problems: &mut Vec<String>,
) {
    // The records themselves.
    let path = dir.join("trajectories.parquet");
    // (A dataset written before hashes existed is checked by its rows alone.)
    if let Some(h) = &meta.trajectories_sha256
        && let Err(e) = gracht_dataset::integrity::verify(&path, h)
    {
        problems.push(e.to_string());
    }
    // A file that does not even decode is one more problem of this dataset, not a failure of
    // the check (a flipped byte may land in a page header as well as in the values).
    let recs = match gracht_dataset::parquet::read(&path) {
        Ok(recs) => recs,
        Err(e) => {
            problems.push(e.to_string());
            return;
        }
    };
    let by_exp: BTreeMap<u64, &ExperimentSummary> = included.iter().map(|s| (s.id, *s)).collect();
    let mut frames: BTreeMap<u64, usize> = BTreeMap::new();
    let mut last: BTreeMap<u32, (u64, f64)> = BTreeMap::new();
    let mut seen_ids: BTreeMap<u64, BTreeSet<u32>> = BTreeMap::new();
    for (row, r) in recs.iter().enumerate() {
        let Some(s) = by_exp.get(&r.experiment_id) else {
            problems.push(format!(
                "{}: row {row}: experiment {} is not an included experiment",
                path.display(),
                r.experiment_id
            ));
            break;
        };
        if r.map != s.map {
            problems.push(format!(
                "{}: row {row}: map {} but experiment {} is on {}",
                path.display(),
                r.map,
                s.id,
                s.map
            ));
        }
        if r.vessel_id / VESSEL_ID_STRIDE != r.experiment_id as u32 {
            problems.push(format!(
                "{}: row {row}: vessel id {} does not belong to experiment {}",
                path.display(),
                r.vessel_id,
                r.experiment_id
            ));
        }
        let t0 = r.experiment_id as f64 * super::EXPERIMENT_TIME_OFFSET_S;
        if r.timestamp < t0 || r.timestamp >= t0 + super::EXPERIMENT_TIME_OFFSET_S {
            problems.push(format!(
                "{}: row {row}: timestamp {} outside experiment {}'s range",
                path.display(),
                r.timestamp,
                r.experiment_id
            ));
        }
        if let Some((e, t)) = last.get(&r.vessel_id) {
            let step = r.timestamp - t;
            if *e != r.experiment_id || !(step > 0.0999 && step < 0.1001) {
                problems.push(format!(
                    "{}: row {row}: vessel {} is not sampled every 0.1 s (step {step:.4} s)",
                    path.display(),
                    r.vessel_id
                ));
            }
        }
        last.insert(r.vessel_id, (r.experiment_id, r.timestamp));
        *frames.entry(r.experiment_id).or_default() += 1;
        seen_ids
            .entry(r.experiment_id)
            .or_default()
            .insert(r.vessel_id);
        if problems.len() > 50 {
            problems.push("… (stopped after 50 problems)".into());
            return;
        }
    }
    for s in included {
        let n = frames.get(&s.id).copied().unwrap_or(0);
        if n != s.frames {
            problems.push(format!(
                "experiment {}: {} rows in trajectories.parquet, metadata says {}",
                s.id, n, s.frames
            ));
        }
        let ids: Vec<u32> = seen_ids
            .get(&s.id)
            .map(|v| v.iter().copied().collect())
            .unwrap_or_default();
        if ids != s.vessel_ids {
            problems.push(format!(
                "experiment {}: vessel ids {:?} in the data, metadata says {:?}",
                s.id, ids, s.vessel_ids
            ));
        }
    }
}
