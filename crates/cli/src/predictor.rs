//! `gracht predictor train | eval`: the learned predictor (LBM) on a dataset.

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use gracht_dataset::Split;
use gracht_predict::data::{self, load_maps, read_dataset, read_records};
use gracht_predict::training::{self, Phase, TrainingConfig, TrainingData};
use gracht_predict::{LbmPredictor, metrics};
use std::path::{Path, PathBuf};

#[derive(Debug, Subcommand)]
pub enum PredictorCommand {
    /// Train a model on a dataset folder's train split, early-stopping on its validation split
    /// (an interrupted run resumes in the same --out folder).
    Train(TrainArgs),
    /// Displacement error per prediction step, LBM vs constant velocity, per map (Fig. 4 PNGs,
    /// table.md, eval.json).
    Eval(EvalArgs),
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Dataset folder (trajectories.parquet + splits.json).
    #[arg(long)]
    pub data: PathBuf,
    /// Model folder to write (created; resumed if it holds a run of the same configuration).
    #[arg(long)]
    pub out: PathBuf,
    /// Training configuration (JSON or TOML; missing top-level keys take their defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start from the smoke configuration (tiny widths, 100 steps) instead of the default.
    #[arg(long)]
    pub smoke: bool,
    /// Override the step limit.
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// The split early stopping watches: validation, or test for datasets too small to have a
    /// validation split (the `tiny` preset).
    #[arg(long, default_value = "validation")]
    pub validation_split: String,
    /// Threads of burn's CPU backend (small networks train fastest on one).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Model folder.
    #[arg(long)]
    pub model: PathBuf,
    /// A dataset folder (with splits.json) or a trajectory file (.parquet or .csv).
    #[arg(long)]
    pub data: PathBuf,
    /// Use this map (shipped name or file) for every record, whatever map the records name.
    #[arg(long)]
    pub map: Option<String>,
    /// Split of a dataset folder: test, validation, train or all.
    #[arg(long, default_value = "test")]
    pub split: String,
    /// Window ends every this many 0.4 s steps.
    #[arg(long, default_value_t = 4)]
    pub stride: usize,
    /// Output folder (default: MODEL/eval-SPLIT).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(cmd: PredictorCommand) -> Result<()> {
    match cmd {
        PredictorCommand::Train(a) => train(a),
        PredictorCommand::Eval(a) => eval(a),
    }
}

fn read_config(p: &Path) -> Result<TrainingConfig> {
    let text = std::fs::read_to_string(p)
        .with_context(|| format!("cannot read config {}", p.display()))?;
    let is_toml = p.extension().is_some_and(|e| e == "toml");
    if is_toml {
        toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
    } else {
        serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
    }
}

fn train(a: TrainArgs) -> Result<()> {
    let mut cfg = match &a.config {
        Some(p) => read_config(p)?,
        None if a.smoke => TrainingConfig::smoke(),
        None => TrainingConfig::default(),
    };
    if let Some(n) = a.max_steps {
        cfg.max_steps = n;
    }
    let (mut records, splits) = read_dataset(&a.data)?;
    let maps = load_maps(&mut records, None)?;
    let fc = &cfg.features;
    let val_split: Split = a
        .validation_split
        .parse()
        .map_err(|e: String| anyhow::anyhow!("--validation-split: {e}"))?;
    if val_split == Split::Train {
        bail!("--validation-split must be validation or test, not the training split");
    }
    let val_ids = splits.ids(val_split);
    if val_ids.is_empty() {
        bail!(
            "{}: the {} split is empty (a dataset this small needs --validation-split test)",
            a.data.join("splits.json").display(),
            a.validation_split
        );
    }
    let tdata = TrainingData {
        train: data::tracks_from_records(&records, fc, Some(&splits.train))?,
        validation: data::tracks_from_records(&records, fc, Some(val_ids))?,
        maps,
    };
    drop(records);
    let bar = crate::progress::bar(cfg.max_steps as u64, "steps", a.quiet);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.max(1))
        .build()
        .context("cannot start the worker threads")?;
    let report = pool.install(|| {
        training::train(&a.out, tdata, &cfg, &mut |p| match p.phase {
            Phase::Features => bar.set_message("computing features"),
            Phase::Autoencoder => bar.set_message("pre-training the map autoencoder"),
            Phase::Embedding => bar.set_message("embedding the map patches"),
            Phase::Training => {
                bar.set_position(p.step as u64);
                if let Some(r) = &p.row {
                    let val = p
                        .last_validation
                        .map(|(n, ade, fde)| {
                            format!(", val NLL {n:.3} ADE {ade:.2} m FDE {fde:.2} m")
                        })
                        .unwrap_or_default();
                    bar.set_message(format!(
                        "loss {:.3} (NLL {:.3}, KL {:.3}){val}",
                        r.loss, r.nll, r.kl
                    ));
                }
            }
        })
    })?;
    bar.finish_and_clear();
    crate::say!(
        "trained {} steps ({}; {:.1} ms/step); best validation NLL {:.4} at step {}; {} training / {} validation windows; model in {}",
        report.steps,
        report.stopped_by,
        report.ms_per_step,
        report.best_val_nll,
        report.best_step,
        report.train_windows,
        report.validation_windows,
        a.out.display()
    )?;
    Ok(())
}

fn eval(a: EvalArgs) -> Result<()> {
    if a.stride == 0 {
        bail!("--stride must be at least 1");
    }
    let predictor = LbmPredictor::load(&a.model)?;
    let (mut records, ids) = if a.data.is_dir() {
        let (records, splits) = read_dataset(&a.data)?;
        let ids = if a.split == "all" {
            None
        } else {
            let s: Split = a
                .split
                .parse()
                .map_err(|e: String| anyhow::anyhow!("--split: {e} (or all)"))?;
            Some(splits.ids(s).to_vec())
        };
        (records, ids)
    } else {
        (read_records(&a.data)?, None)
    };
    let maps = load_maps(&mut records, a.map.as_deref())?;
    let evals = metrics::evaluate(&predictor, &records, &maps, ids.as_deref(), a.stride)?;
    let out = a
        .out
        .unwrap_or_else(|| a.model.join(format!("eval-{}", a.split)));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let dt = predictor.config.features.dt_s;
    for e in &evals {
        gracht_viz::write_error_plot(
            &out.join(format!("fig4-{}.png", e.map)),
            &format!("{}: displacement error ({} windows)", e.map, e.windows),
            dt,
            &[
                gracht_viz::ErrorSeries {
                    label: "LBM".into(),
                    mean: e.lbm.mean.clone(),
                    std: e.lbm.std.clone(),
                },
                gracht_viz::ErrorSeries {
                    label: "CVM".into(),
                    mean: e.cvm.mean.clone(),
                    std: e.cvm.std.clone(),
                },
            ],
        )?;
    }
    let table = metrics::table_md(&evals);
    gracht_predict::error::write_atomic(&out.join("table.md"), table.as_bytes())?;
    gracht_predict::error::write_json(&out.join("eval.json"), &evals)?;
    crate::say_raw!("{table}")?;
    crate::say!("written to {}", out.display())?;
    Ok(())
}

#[cfg(test)]
mod card_tests {
    use super::*;

    /// The shipped model's `train.toml` is the configuration its `config.json` records: the
    /// model card's training command gives that model's configuration.
    #[test]
    fn the_shipped_training_config_is_the_recorded_one() {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/lbm"));
        let given = read_config(&dir.join("train.toml")).unwrap_or_else(|e| panic!("{e}"));
        let recorded: TrainingConfig = serde_json::from_str(
            &std::fs::read_to_string(dir.join("config.json")).unwrap_or_else(|e| panic!("{e}")),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(given, recorded);
    }
}
