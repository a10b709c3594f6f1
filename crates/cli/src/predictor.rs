//! `gracht predictor train | eval`: the learned predictor (LBM) on a dataset.

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use gracht_dataset::Split;
use gracht_predict::config::TrainingConfig;
use gracht_predict::data::{self, load_maps, read_dataset, read_records};
use gracht_predict::training::{self, Phase, TrainingData};
use gracht_predict::{LbmPredictor, metrics};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Subcommand)]
pub enum PredictorCommand {
    /// Train a model on a dataset folder's train split, early-stopping on its validation split
    /// (an interrupted run resumes in the same --out folder).
    Train(TrainArgs),
    /// Displacement error per prediction step, LBM vs constant velocity, per map (Fig. 4 PNGs,
    /// table.md, eval.json).
    Eval(EvalArgs),
    /// Record the SHA-256 of a model folder's files (SHA256SUMS) after checking that they load
    /// as a model: for a folder you trust that was written before checksums, or by hand. gracht
    /// writes SHA256SUMS with every model it trains and refuses a folder whose files differ.
    Seal {
        /// The model folder.
        dir: PathBuf,
    },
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
    #[arg(long, conflicts_with_all = ["config", "init"])]
    pub smoke: bool,
    /// Override the step limit (at least 1).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_steps: Option<u64>,
    /// The split early stopping watches: validation, or test for datasets too small to have a
    /// validation split (the `tiny` preset).
    #[arg(long, default_value = "validation")]
    pub validation_split: String,
    /// Fine-tune: start from this model folder's weights, normalisation and map encoder (or
    /// `shipped`, the model of `models/lbm/`); the configuration's features and widths must be
    /// that model's (leave them out of --config to take them from it).
    #[arg(long)]
    pub init: Option<String>,
    /// Also train on the tracks of this trajectory file (.parquet or .csv, e.g. a real
    /// recording), its records between --real-train-s; --real-validation-s of it joins the
    /// validation split.
    #[arg(long, requires_all = ["real_map", "real_train_s", "real_validation_s"])]
    pub real: Option<PathBuf>,
    /// The map of the --real tracks (shipped name, map TOML or map_server YAML); it keeps the
    /// name of the records' `map` column.
    #[arg(long, requires = "real")]
    pub real_map: Option<String>,
    /// The time range of the --real records that is trained on, FROM..UNTIL seconds.
    #[arg(long, requires = "real", value_name = "FROM..UNTIL")]
    pub real_train_s: Option<TimeRange>,
    /// The time range of the --real records that is validated on (must not overlap the
    /// training range).
    #[arg(long, requires = "real", value_name = "FROM..UNTIL")]
    pub real_validation_s: Option<TimeRange>,
    /// Threads of burn's CPU backend (small networks train fastest on one).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Model folder (default: the shipped model, `models/lbm`, compiled in).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// A dataset folder (with splits.json) or a trajectory file (.parquet or .csv).
    #[arg(long)]
    pub data: PathBuf,
    /// Use this map (shipped name or file) for every record, whatever map the records name.
    #[arg(long)]
    pub map: Option<String>,
    /// Split of a dataset folder: test, validation, train or all.
    #[arg(long, default_value = "test")]
    pub split: String,
    /// Only the records with a timestamp in `FROM..UNTIL` (seconds, either end may be left
    /// out: `1800..`), so that every window, its observed and its predicted steps, lies in that
    /// time range (e.g. the last 10 minutes of a recording held back from training).
    #[arg(long, value_name = "FROM..UNTIL")]
    pub time_s: Option<TimeRange>,
    /// Window ends every this many 0.4 s steps.
    #[arg(long, default_value_t = 4)]
    pub stride: usize,
    /// Output folder (default: MODEL/eval-SPLIT; required with the shipped model).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// A time range `FROM..UNTIL` in seconds (either end may be left out), inclusive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeRange {
    pub from_s: f64,
    pub until_s: f64,
}

impl TimeRange {
    pub fn contains(&self, t: f64) -> bool {
        t >= self.from_s && t <= self.until_s
    }
}

impl std::str::FromStr for TimeRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, b) = s
            .split_once("..")
            .ok_or_else(|| format!("`{s}`: expected FROM..UNTIL in seconds, e.g. 1800..2399"))?;
        let end = |x: &str, default: f64| -> Result<f64, String> {
            let x = x.trim();
            if x.is_empty() {
                return Ok(default);
            }
            x.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("`{x}` in `{s}` is not a number of seconds"))
        };
        let r = TimeRange {
            from_s: end(a, f64::NEG_INFINITY)?,
            until_s: end(b, f64::INFINITY)?,
        };
        if r.from_s >= r.until_s {
            return Err(format!("`{s}`: FROM must be before UNTIL"));
        }
        Ok(r)
    }
}

pub fn run(cmd: PredictorCommand) -> Result<()> {
    match cmd {
        PredictorCommand::Train(a) => train(a),
        PredictorCommand::Eval(a) => eval(a),
        PredictorCommand::Seal { dir } => {
            let files = gracht_predict::model_folder::ModelFiles::read_unverified(&dir)?;
            LbmPredictor::from_files(files, &dir)?;
            gracht_predict::checksums::seal(&dir)?;
            crate::say!(
                "{}: wrote {}",
                dir.display(),
                gracht_predict::checksums::CHECKSUMS_FILE
            )?;
            Ok(())
        }
    }
}

fn read_config(p: &Path) -> Result<TrainingConfig> {
    let text = gracht_world::files::read_text(p)
        .with_context(|| format!("cannot read config {}", p.display()))?;
    let is_toml = p.extension().is_some_and(|e| e == "toml");
    if is_toml {
        toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
    } else {
        serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
    }
}

/// Experiment ids of `--real` records start here (away from any dataset's ids, so that real and
/// simulated vessels are never each other's neighbours).
const REAL_EXPERIMENT_BASE: u64 = 1 << 48;

/// The training configuration of `predictor train`: the file's (missing keys at their defaults;
/// when fine-tuning, `features` and `model` the starting model's), or the smoke or default one,
/// with the step limit and the starting model's weights id.
fn resolve_config(
    config: Option<&Path>,
    smoke: bool,
    init: Option<&gracht_predict::model_folder::InitModel>,
    max_steps: Option<usize>,
) -> Result<TrainingConfig> {
    let mut cfg = match (config, init) {
        (Some(p), Some(im)) => {
            // Features and widths default to the starting model's.
            let text = gracht_world::files::read_text(p)
                .with_context(|| format!("cannot read config {}", p.display()))?;
            let mut given: toml::Table = if p.extension().is_some_and(|e| e == "toml") {
                toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
            } else {
                serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
            };
            for key in ["features", "model"] {
                if !given.contains_key(key) {
                    let v = match key {
                        "features" => toml::Value::try_from(&im.config.features),
                        _ => toml::Value::try_from(&im.config.model),
                    }
                    .context("cannot carry the starting model's configuration over")?;
                    given.insert(key.into(), v);
                }
            }
            let c: TrainingConfig = given
                .try_into()
                .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
            c
        }
        (Some(p), None) => read_config(p)?,
        (None, Some(im)) => TrainingConfig {
            features: im.config.features.clone(),
            model: im.config.model.clone(),
            ..TrainingConfig::default()
        },
        (None, None) if smoke => TrainingConfig::smoke(),
        (None, None) => TrainingConfig::default(),
    };
    if let Some(n) = max_steps {
        cfg.max_steps = n;
    }
    if let Some(im) = init {
        cfg.fine_tuned_from = Some(gracht_predict::config::FineTunedFrom {
            weights_id: im.weights_id(),
        });
    }
    Ok(cfg)
}

/// `--real FILE --real-map MAP --real-train-s A..B --real-validation-s C..D`: the tracks of a
/// recording added to the training and validation data, split by time, its map beside the
/// dataset's.
fn add_real_tracks(
    tdata: &mut TrainingData,
    maps: &mut BTreeMap<String, std::sync::Arc<gracht_world::Map>>,
    fc: &gracht_predict::features::FeatureConfig,
    real: &Path,
    map: &str,
    (tr, va): (TimeRange, TimeRange),
) -> Result<()> {
    if tr.from_s < va.until_s && va.from_s < tr.until_s {
        bail!(
            "--real-train-s {}..{} and --real-validation-s {}..{} overlap",
            tr.from_s,
            tr.until_s,
            va.from_s,
            va.until_s
        );
    }
    let mut rec = read_records(real)?;
    for r in rec.iter_mut() {
        r.experiment_id = r
            .experiment_id
            .checked_add(REAL_EXPERIMENT_BASE)
            .with_context(|| {
                format!(
                    "{}: experiment id {} is too large",
                    real.display(),
                    r.experiment_id
                )
            })?;
    }
    let real_maps =
        load_maps(&mut rec, Some(map)).map_err(|e| anyhow::anyhow!("--real-map {map}: {e}"))?;
    for name in real_maps.keys() {
        if maps.contains_key(name) {
            bail!(
                "{}: its map is named `{name}`, like a map of the dataset; rename the records' map",
                real.display()
            );
        }
    }
    maps.extend(real_maps);
    let part = |range: TimeRange| -> Vec<gracht_world::log::TrajectoryRecord> {
        rec.iter()
            .filter(|r| range.contains(r.timestamp))
            .cloned()
            .collect()
    };
    let (rt, rv) = (part(tr), part(va));
    if rt.is_empty() || rv.is_empty() {
        bail!(
            "{}: no records in the {} range",
            real.display(),
            if rt.is_empty() {
                "--real-train-s"
            } else {
                "--real-validation-s"
            }
        );
    }
    tdata
        .train
        .tracks
        .extend(data::tracks_from_records(&rt, fc, None)?.tracks);
    tdata
        .validation
        .tracks
        .extend(data::tracks_from_records(&rv, fc, None)?.tracks);
    Ok(())
}

fn train(a: TrainArgs) -> Result<()> {
    let init = match a.init.as_deref() {
        None => None,
        Some("shipped") => Some(gracht_predict::model_folder::InitModel::shipped()?),
        Some(dir) => Some(gracht_predict::model_folder::InitModel::load(Path::new(
            dir,
        ))?),
    };
    let cfg = resolve_config(
        a.config.as_deref(),
        a.smoke,
        init.as_ref(),
        a.max_steps.map(|n| n as usize),
    )?;
    crate::dataset::refuse_unchecked(&a.data)?;
    let (mut records, splits) = read_dataset(&a.data)?;
    let mut maps = load_maps(&mut records, None)?;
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
    let mut tdata = TrainingData {
        train: data::tracks_from_records(&records, fc, Some(&splits.train))?,
        validation: data::tracks_from_records(&records, fc, Some(val_ids))?,
        maps: BTreeMap::new(),
    };
    drop(records);
    if let (Some(real), Some(map), Some(tr), Some(va)) =
        (&a.real, &a.real_map, a.real_train_s, a.real_validation_s)
    {
        add_real_tracks(&mut tdata, &mut maps, fc, real, map, (tr, va))?;
    }
    tdata.maps = maps;
    let bar = crate::progress::bar(cfg.max_steps as u64, "steps", a.quiet);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.max(1))
        .build()
        .context("cannot start the worker threads")?;
    let report = pool.install(|| {
        training::train_from(&a.out, tdata, &cfg, init.as_ref(), &mut |p| match p.phase {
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
        "trained {} steps ({}; {:.1} ms/step); best validation {} {:.4} at step {}; {} training / {} validation windows; model in {}",
        report.steps,
        report.stopped_by,
        report.ms_per_step,
        match cfg.validation_metric {
            gracht_predict::config::ValidationMetric::Nll => "NLL",
            gracht_predict::config::ValidationMetric::WorstFdeRatio => "worst FDE ratio to CVM",
        },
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
    let model = crate::config::model_folder(a.model.as_deref());
    let predictor = match model {
        Some(m) => LbmPredictor::load(m)?,
        None => gracht_predict::shipped::load()?,
    };
    let (mut records, ids) = if a.data.is_dir() {
        crate::dataset::refuse_unchecked(&a.data)?;
        let (records, splits) = read_dataset(&a.data)?;
        let ids = if a.split == "all" {
            None
        } else {
            let s: Split = a
                .split
                .parse()
                .map_err(|e: String| anyhow::anyhow!("--split: {e} (or all)"))?;
            let ids = splits.ids(s).to_vec();
            if ids.is_empty() {
                bail!(
                    "--split {}: the {} split of {} is empty (no experiment in it): choose another --split (train, validation, test or all)",
                    a.split,
                    a.split,
                    a.data.join("splits.json").display()
                );
            }
            Some(ids)
        };
        (records, ids)
    } else {
        (read_records(&a.data)?, None)
    };
    if let Some(r) = a.time_s {
        let before = records.len();
        records.retain(|x| r.contains(x.timestamp));
        if records.is_empty() {
            bail!(
                "{}: none of its {before} records has a timestamp in --time-s {}..{}",
                a.data.display(),
                r.from_s,
                r.until_s
            );
        }
    }
    let maps = load_maps(&mut records, a.map.as_deref()).map_err(|e| match &a.map {
        Some(m) => anyhow::anyhow!("--map {m}: {e}"),
        None => e.into(),
    })?;
    let windows = metrics::evaluate_windows(&predictor, &records, &maps, ids.as_deref(), a.stride)?;
    let evals = metrics::summarise(&windows, predictor.config.features.pred_steps);
    let out = match (a.out, model) {
        (Some(o), _) => o,
        (None, Some(m)) => m.join(format!("eval-{}", a.split)),
        (None, None) => bail!("--out is required when evaluating the shipped model"),
    };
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
    gracht_predict::error::write_atomic(
        &out.join("windows.csv"),
        metrics::windows_csv(&windows).as_bytes(),
    )?;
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
        let models = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models"));
        let recorded = |dir: &Path| -> TrainingConfig {
            serde_json::from_str(
                &std::fs::read_to_string(dir.join("config.json")).unwrap_or_else(|e| panic!("{e}")),
            )
            .unwrap_or_else(|e| panic!("{e}"))
        };
        // The shipped model: fine-tuned from the paper-preset model with its train.toml.
        let init = gracht_predict::model_folder::InitModel::load(&models.join("lbm-paper"))
            .unwrap_or_else(|e| panic!("{e}"));
        let dir = models.join("lbm");
        let given = resolve_config(Some(&dir.join("train.toml")), false, Some(&init), None)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(given, recorded(&dir));
        // The paper-preset model: trained from scratch with its own.
        let dir = models.join("lbm-paper");
        let given = read_config(&dir.join("train.toml")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(given, recorded(&dir));
    }
}

#[cfg(test)]
mod time_range_tests {
    use super::TimeRange;

    #[test]
    fn time_ranges_parse_with_open_ends_and_refuse_nonsense() {
        let r: TimeRange = "1800..2399".parse().unwrap_or_else(|e| panic!("{e}"));
        assert!(r.contains(1800.0) && r.contains(2399.0) && !r.contains(2399.5));
        let open: TimeRange = "1800..".parse().unwrap_or_else(|e| panic!("{e}"));
        assert!(open.contains(1e9) && !open.contains(1799.9));
        let upto: TimeRange = "..1500".parse().unwrap_or_else(|e| panic!("{e}"));
        assert!(upto.contains(-5.0) && !upto.contains(1500.1));
        for bad in ["1800", "a..b", "2000..1000", "5..5", "nan..1"] {
            assert!(bad.parse::<TimeRange>().is_err(), "{bad}");
        }
    }
}
