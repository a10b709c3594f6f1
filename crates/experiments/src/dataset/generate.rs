//! Running (or resuming) the experiments of a dataset, one part per experiment.

use super::*;
use crate::episode::run_centralized;
use crate::error::ExperimentError;
use crate::util::SeededExperiment;
use gracht_world::files::write_atomic;
use gracht_world::log::TrajectoryRecorder;
use gracht_world::{Map, RegionTag, load_shipped};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Runs one experiment and writes its part files.
pub fn run_experiment(
    dir: &Path,
    cfg: &DatasetConfig,
    maps: &BTreeMap<String, Arc<Map>>,
    e: &PlannedExperiment,
) -> Result<ExperimentSummary, ExperimentError> {
    let x = SeededExperiment::new(
        maps,
        &e.map,
        &cfg.vessel,
        e.n_vessels,
        RegionTag::Dataset,
        e.seed,
        &cfg.planner,
    )?;
    let setup = x.setup(&cfg.sim, &cfg.cost);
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
    let mut summary = ExperimentSummary {
        id: e.id,
        map: e.map.clone(),
        seed: e.seed,
        n_vessels: e.n_vessels,
        outcome: result.outcome.kind(),
        sim_time_s: result.world.time_s,
        frames: recs.len(),
        timesteps: times.len(),
        vessel_ids: ids,
        mean_abs_yaw_rate: recs.iter().map(|r| r.yaw_rate.abs()).sum::<f64>()
            / recs.len().max(1) as f64,
        planner_failures: result.failures,
        parquet_sha256: None,
    };
    let part = part_path(dir, e.id, "parquet");
    gracht_dataset::parquet::write(&part, recs)?;
    summary.parquet_sha256 = Some(gracht_dataset::integrity::sha256_file(&part)?);
    write_atomic(&part_path(dir, e.id, "json"), &to_json(&summary)?)?;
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
    let _locks = lock_shard(dir, shard)?;
    claim(dir, cfg)?;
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

/// The locks of a generation of `shard` into `dir`: the whole dataset takes the folder's lock
/// exclusively; a shard takes it shared (shards of one dataset run at once, as a Slurm job array
/// does) and its own shard's lock exclusively, so the same shard twice is refused.
fn lock_shard(
    dir: &Path,
    shard: Shard,
) -> Result<Vec<gracht_world::files::FileLock>, ExperimentError> {
    use crate::util::{LOCK_FILE, lock_folder};
    use gracht_world::files::LockKind;
    if shard.is_all() {
        return Ok(vec![lock_folder(dir, LOCK_FILE, LockKind::Exclusive)?]);
    }
    Ok(vec![
        lock_folder(dir, LOCK_FILE, LockKind::Shared)?,
        lock_folder(
            dir,
            &format!(".shard-{}-of-{}.lock", shard.index, shard.count),
            LockKind::Exclusive,
        )?,
    ])
}

/// Experiments of the whole dataset that are not yet in `dir`.
pub fn missing(dir: &Path, cfg: &DatasetConfig) -> Vec<u64> {
    cfg.plan()
        .iter()
        .filter(|e| !is_done(dir, e.id))
        .map(|e| e.id)
        .collect()
}
