//! `gracht dataset generate | stats | check | merge`.

use crate::progress::{self, OutcomeCounts};
use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use gracht_experiments::dataset::{self, DatasetConfig, Shard};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Subcommand)]
pub enum DatasetCommand {
    /// Generate (or resume) a dataset: experiments with 1–4 vessels in the maps' dataset regions,
    /// sailed with the centralized planner, recorded at 10 Hz.
    Generate(GenerateArgs),
    /// Print the paper's Table III (experiments, frames, vessels per map) and the outcomes.
    Stats {
        /// Dataset folder.
        dir: PathBuf,
    },
    /// Validate a dataset: files, schema, records, counts and splits — or a single trajectory
    /// file (.parquet or .csv in the trajectory schema, docs/trajectory-schema.md): its columns,
    /// cells and tracks, with a summary.
    Check {
        /// Dataset folder, or a trajectory file.
        dir: PathBuf,
    },
    /// Draw a few random experiments of each map of a dataset, one PNG per map.
    Show {
        /// Dataset folder.
        dir: PathBuf,
        /// Output folder for the pictures.
        #[arg(long)]
        out: PathBuf,
        /// Experiments drawn per map.
        #[arg(long, default_value_t = 3)]
        per_map: usize,
        /// Draw these experiments (ids, comma-separated; any outcome) instead of random ones.
        #[arg(long, value_delimiter = ',')]
        experiments: Option<Vec<u64>>,
        /// Seed of the choice.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Picture width, pixels.
        #[arg(long, default_value_t = 1600)]
        width: u32,
    },
    /// Join shard folders (from `generate --shard i/n`) into one dataset.
    Merge {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// The shard folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
}

#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// paper (4696 experiments, Table III), small (≈ 10 %) or tiny (a few, for tests).
    #[arg(long, default_value = "small")]
    pub preset: String,
    /// Only these maps of the preset, comma-separated (experiment ids stay those of the preset).
    #[arg(long, value_delimiter = ',')]
    pub maps: Option<Vec<String>>,
    /// Run only experiments with id mod n = i (for an indexed job), or `slurm`: the shard of this
    /// Slurm array task (SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT).
    #[arg(long, default_value = "0/1", value_parser = Shard::parse_arg)]
    pub shard: Shard,
    /// Seed of the whole dataset.
    #[arg(long, default_value_t = 2024)]
    pub seed: u64,
    /// TOML overriding the preset's configuration: any of `vessel`, `max_vessels`,
    /// `exclude_outcomes` and the `[sim]`, `[planner]`, `[cost]` keys of configs/default.toml.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Experiments run in parallel (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output folder (created if missing; an interrupted run resumes in it).
    #[arg(long)]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Refuses a generated dataset folder (one with `metadata.json`) that `dataset check` would
/// refuse, before anything reads it: a folder whose files disagree is not data. A folder without
/// `metadata.json` (trajectories and splits made by hand) has nothing to check it against.
pub fn refuse_unchecked(dir: &std::path::Path) -> Result<()> {
    if !dir.join("metadata.json").exists() {
        return Ok(());
    }
    let problems = dataset::check(dir)?;
    if problems.is_empty() {
        return Ok(());
    }
    let shown: Vec<&str> = problems.iter().take(3).map(String::as_str).collect();
    bail!(
        "{}: not a consistent dataset ({} problem(s), e.g. {}); `gracht dataset check {}` lists them",
        dir.display(),
        problems.len(),
        shown.join("; "),
        dir.display()
    )
}

pub fn run(cmd: DatasetCommand) -> Result<()> {
    match cmd {
        DatasetCommand::Generate(a) => generate(a),
        DatasetCommand::Stats { dir } => {
            refuse_unchecked(&dir)?;
            crate::say_raw!("{}", dataset::stats_table(&dir)?)?;
            Ok(())
        }
        DatasetCommand::Check { dir } if dir.is_file() => check_file(&dir),
        DatasetCommand::Check { dir } => {
            let problems = dataset::check(&dir)?;
            if problems.is_empty() {
                crate::say!("{}: valid", dir.display())?;
                Ok(())
            } else {
                for p in &problems {
                    eprintln!("problem: {p}");
                }
                bail!("{}: {} problem(s) found", dir.display(), problems.len())
            }
        }
        DatasetCommand::Show {
            dir,
            out,
            per_map,
            experiments,
            seed,
            width,
        } => {
            refuse_unchecked(&dir)?;
            show(&dir, &out, per_map, experiments.as_deref(), seed, width)
        }
        DatasetCommand::Merge { out, shards } => {
            let cfg = dataset::merge(&out, &shards)?;
            crate::say!(
                "merged {} shard(s): {} experiments of preset {} in {}",
                shards.len(),
                cfg.plan().len(),
                cfg.preset,
                out.display()
            )?;
            Ok(())
        }
    }
}

/// Deep-merges TOML table `over` into `base`.
fn merge_toml(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(bv) if bv.is_table() && v.is_table() => merge_toml(bv, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

/// `cfg` with the keys of the TOML file `p` merged over it; only the top-level keys in `allowed`
/// may appear, and a wrong key or value is an error naming the file.
pub fn override_from_file<T>(cfg: &T, p: &Path, allowed: &[&str]) -> Result<T>
where
    T: serde::Serialize + serde::de::DeserializeOwned,
{
    let text = gracht_world::files::read_text(p)
        .with_context(|| format!("cannot read config {}", p.display()))?;
    let over: toml::Value =
        toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
    if let Some(t) = over.as_table() {
        for k in t.keys() {
            if !allowed.contains(&k.as_str()) {
                let expected: Vec<String> = allowed
                    .iter()
                    .map(|a| {
                        if ["sim", "planner", "cost"].contains(a) {
                            format!("[{a}]")
                        } else {
                            a.to_string()
                        }
                    })
                    .collect();
                bail!(
                    "{}: unknown key `{k}` (expected {})",
                    p.display(),
                    expected.join(", ")
                );
            }
        }
    }
    let mut base = toml::Value::try_from(cfg)?;
    merge_toml(&mut base, over);
    base.try_into()
        .map_err(|e: toml::de::Error| anyhow::anyhow!("{}: {e}", p.display()))
}

/// The preset's configuration with the user's overrides.
pub fn resolve_config(
    preset: &str,
    seed: u64,
    maps: Option<&[String]>,
    file: Option<&Path>,
) -> Result<DatasetConfig> {
    let mut cfg = DatasetConfig::for_preset(preset, seed)?;
    if let Some(m) = maps {
        cfg.selected_maps = m.iter().map(|s| s.trim().to_string()).collect();
    }
    if let Some(p) = file {
        cfg = override_from_file(
            &cfg,
            p,
            &[
                "vessel",
                "max_vessels",
                "exclude_outcomes",
                "sim",
                "planner",
                "cost",
            ],
        )?;
    }
    cfg.validate()?;
    Ok(cfg)
}

fn generate(a: GenerateArgs) -> Result<()> {
    let cfg = resolve_config(&a.preset, a.seed, a.maps.as_deref(), a.config.as_deref())?;
    let mine = cfg
        .plan()
        .into_iter()
        .filter(|e| a.shard.contains(e.id))
        .count();
    let pending = cfg
        .plan()
        .iter()
        .filter(|e| a.shard.contains(e.id) && !dataset::is_done(&a.out, e.id))
        .count();
    let bar = progress::bar(pending as u64, "experiments", a.quiet);
    let counts = OutcomeCounts::default();
    let pool = progress::worker_pool(a.threads)?;
    let t0 = Instant::now();
    let report = pool.install(|| {
        dataset::generate(&a.out, &cfg, a.shard, &|s| {
            bar.set_message(counts.add(s.outcome));
            bar.inc(1);
        })
    })?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    crate::say!(
        "dataset {} (preset {}, shard {}/{}): {} experiments, {} already done, ran {} in {:.1} s ({:.0} frames/s){}",
        a.out.display(),
        cfg.preset,
        a.shard.index,
        a.shard.count,
        mine,
        report.skipped,
        report.ran,
        wall,
        report.frames as f64 / wall.max(1e-9),
        if report.finalised {
            "; complete: trajectories.parquet, metadata.json, splits.json written"
        } else {
            "; incomplete (other shards): join them with `gracht dataset merge`"
        }
    )?;
    Ok(())
}

/// One PNG per map with `per_map` randomly chosen included experiments drawn over it, or the
/// experiments `chosen`.
fn show(
    dir: &Path,
    out: &Path,
    per_map: usize,
    chosen: Option<&[u64]>,
    seed: u64,
    width: u32,
) -> Result<()> {
    use gracht_viz::{RenderOptions, Scene, VesselTrack, render_map};
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    let meta: dataset::Metadata = {
        let p = dir.join("metadata.json");
        let text = gracht_world::files::read_text(&p)
            .with_context(|| format!("cannot read {} (is the dataset complete?)", p.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{}", p.display()))?
    };
    let recs = gracht_dataset::parquet::read(&dir.join("trajectories.parquet"))?;
    let params = gracht_world::VesselParams::preset(&meta.config.vessel)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    if let Some(c) = chosen
        && let Some(id) = c
            .iter()
            .find(|id| !meta.experiments.iter().any(|e| e.id == **id))
    {
        bail!(
            "--experiments: {} has no experiment {id} (ids 0–{})",
            dir.display(),
            meta.experiments.len().saturating_sub(1)
        );
    }
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    for m in &meta.maps {
        let mut ids: Vec<u64> = meta
            .experiments
            .iter()
            .filter(|e| {
                e.map == m.map
                    && match chosen {
                        Some(c) => c.contains(&e.id),
                        None => !meta.config.exclude_outcomes.contains(&e.outcome),
                    }
            })
            .map(|e| e.id)
            .collect();
        if chosen.is_none() {
            ids.shuffle(&mut rng);
            ids.truncate(per_map);
        }
        ids.sort_unstable();
        if ids.is_empty() {
            continue;
        }
        let map = gracht_world::load_shipped(&m.map, None)?;
        let mut scene = Scene {
            caption: Some(format!(
                "dataset {} (preset {}): experiments {}",
                dir.display(),
                meta.config.preset,
                ids.iter()
                    .map(|i| i.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
            ..Scene::default()
        };
        for id in &ids {
            let mut vessel_ids: Vec<u32> = recs
                .iter()
                .filter(|r| r.experiment_id == *id)
                .map(|r| r.vessel_id)
                .collect();
            vessel_ids.sort_unstable();
            vessel_ids.dedup();
            for v in vessel_ids {
                let rows: Vec<_> = recs.iter().filter(|r| r.vessel_id == v).collect();
                let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
                    continue;
                };
                let goal = gracht_world::Vec2::new(last.goal_x, last.goal_y);
                let mut track = VesselTrack::new(
                    v,
                    format!("exp {id} / vessel {}", v % dataset::VESSEL_ID_STRIDE),
                    &params,
                    first.state().position(),
                    goal,
                );
                for r in &rows {
                    track.push(r.timestamp - first.timestamp, r.state());
                }
                scene.vessels.push(track);
            }
        }
        let path = out.join(format!("{}.png", m.map));
        render_map(
            &map,
            Some(&scene),
            &RenderOptions {
                width_px: width,
                show_regions: false,
                hull_every_s: 10.0,
                ..RenderOptions::default()
            },
            &path,
        )?;
        crate::say!("{}", path.display())?;
    }
    Ok(())
}

/// `gracht dataset check FILE`: one trajectory file read as a scenario's replayed track or the
/// predictor would read it, its tracks checked, and what it holds summarised.
fn check_file(path: &std::path::Path) -> Result<()> {
    use std::collections::BTreeMap;
    let records = match path.extension().and_then(|e| e.to_str()) {
        Some("parquet") => gracht_dataset::parquet::read(path)?,
        Some("csv") => gracht_world::log::read_csv(path)?,
        _ => bail!(
            "{}: a trajectory file is .parquet or .csv (docs/trajectory-schema.md); a dataset is a folder",
            path.display()
        ),
    };
    if records.is_empty() {
        bail!("{}: no rows", path.display());
    }
    let mut tracks: BTreeMap<(u64, u32), Vec<f64>> = BTreeMap::new();
    let mut maps: BTreeMap<&str, usize> = BTreeMap::new();
    for r in &records {
        tracks
            .entry((r.experiment_id, r.vessel_id))
            .or_default()
            .push(r.timestamp);
        *maps.entry(r.map.as_str()).or_default() += 1;
    }
    let mut problems = Vec::new();
    let mut steps = Vec::new();
    for ((e, v), ts) in tracks.iter_mut() {
        ts.sort_by(f64::total_cmp);
        if let Some(w) = ts.windows(2).find(|w| w[1] == w[0]) {
            problems.push(format!(
                "experiment {e}, vessel {v}: two rows at t = {} s",
                w[0]
            ));
        }
        steps.extend(ts.windows(2).map(|w| w[1] - w[0]));
    }
    steps.sort_by(f64::total_cmp);
    let (t0, t1) = records
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r.timestamp), b.max(r.timestamp))
        });
    let experiments: std::collections::BTreeSet<u64> = tracks.keys().map(|k| k.0).collect();
    if !problems.is_empty() {
        bail!(
            "{}: {} problem(s): {}",
            path.display(),
            problems.len(),
            problems.join("; ")
        )
    }
    crate::say!(
        "{}: {} rows, {} vessel tracks in {} experiment(s), t = {t0:.1} to {t1:.1} s, {} between rows (median), maps: {}; valid",
        path.display(),
        records.len(),
        tracks.len(),
        experiments.len(),
        steps
            .get(steps.len() / 2)
            .map(|d| format!("{d:.2} s"))
            .unwrap_or_else(|| "one row per track, no step".into()),
        maps.iter()
            .map(|(m, n)| format!("{m} ({n} rows)"))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    Ok(())
}
