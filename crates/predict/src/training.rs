//! Training: the map autoencoder first (then frozen; its codes cached per patch cell), then the
//! predictor with RMSProp, exponential learning-rate decay, global-norm clipping, a β ramp on the
//! KL, L2, early stopping on the validation split, resumable checkpoints.
//!
//! A model folder holds:
//! - `config.json` — the resolved [`TrainingConfig`], written before training starts;
//! - `normalisation.json` — the scales computed from the training split;
//! - `encoder.safetensors` — the frozen map encoder;
//! - `model.safetensors` — the predictor at its best validation NLL;
//! - `curve.csv` — step, losses, learning rate, β, and validation metrics where evaluated;
//! - `checkpoint/` — the latest checkpoint (`state.json` written last points at its files).
//!
//! Determinism: the initial weights, the order of the windows (a permutation per epoch), and
//! the latent noise of each step are all drawn from the seed (the noise and the epoch order from
//! `(seed, step)` and `(seed, epoch)`), so a run resumed from a checkpoint continues the same
//! curve as an uninterrupted one.

use crate::config::{MOORED_EXPERIMENT_BASE, MooredTracks, TrainingConfig, ValidationMetric};
use crate::data::{Batch, Normalisation, Tracks, WindowRef};
use crate::error::{PredictError, read_json, splitmix, write_atomic, write_json};
use crate::features::FeatureConfig;
use crate::loss;
use crate::model::{Init, Lbm, MapAutoencoder, MapEncoder, SequentialIds};
use crate::model_folder::{
    CHECKPOINT_DIR, CONFIG_FILE, CURVE_FILE, ENCODER_FILE, InitModel, LOCK_FILE, MODEL_FILE,
    NORMALISATION_FILE, VALIDATION_FILE, load_module, load_module_bytes, save_module,
};
use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{GradientsParams, ModuleOptimizer, RmsPropConfig};
use burn::tensor::{Device, Tensor, TensorData};
use gracht_world::Map;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// The data a run trains on: tracks of the training and validation splits and their maps.
#[derive(Debug)]
pub struct TrainingData {
    pub train: Tracks,
    pub validation: Tracks,
    pub maps: BTreeMap<String, Arc<Map>>,
}

/// One row of the training curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveRow {
    pub step: usize,
    pub loss: f64,
    pub nll: f64,
    pub kl: f64,
    pub lr: f64,
    pub beta: f64,
    pub val_nll: Option<f64>,
    pub val_ade_m: Option<f64>,
    pub val_fde_m: Option<f64>,
    /// The worst, over the validation maps, of the FDE ratio to the constant-velocity forecast.
    #[serde(default)]
    pub val_worst_fde_ratio: Option<f64>,
    /// Per validation map: windows, the model's FDE and CVM's, m (`validation.csv`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub val_by_map: BTreeMap<String, (usize, f64, f64)>,
}

/// What the progress callback sees after every step.
#[derive(Clone, Debug)]
pub struct Progress {
    pub phase: Phase,
    pub step: usize,
    pub max_steps: usize,
    pub row: Option<CurveRow>,
    /// The latest validation metrics `(nll, ADE m, FDE m)`.
    pub last_validation: Option<(f64, f64, f64)>,
    pub elapsed_s: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Features,
    Autoencoder,
    Embedding,
    Training,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    pub steps: usize,
    pub best_step: usize,
    pub best_val_nll: f64,
    pub stopped_by: String,
    pub resumed_from: Option<usize>,
    pub train_windows: usize,
    pub validation_windows: usize,
    /// Mean wall time of a training step in this run, ms.
    pub ms_per_step: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct CheckpointState {
    step: usize,
    best_val_nll: f64,
    best_step: usize,
    evals_without_improvement: usize,
    curve: Vec<CurveRow>,
}

/// The device training runs on: burn's pure-Rust CPU backend with autodiff.
pub fn training_device() -> Device {
    Device::flex().autodiff()
}

/// Global-norm clipping of all gradients of `module`: scales them by `min(1, max/‖g‖)`.
/// Returns ‖g‖.
pub fn clip_global_norm<M: Module>(module: &M, grads: &mut GradientsParams, max: f64) -> f64 {
    struct Norm<'a> {
        grads: &'a GradientsParams,
        sum: f64,
    }
    impl ModuleVisitor for Norm<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.get::<D>(param.id) {
                self.sum += g.square().sum().into_scalar::<f32>() as f64;
            }
        }
    }
    struct Scale<'a> {
        grads: &'a mut GradientsParams,
        factor: f64,
    }
    impl ModuleVisitor for Scale<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.remove::<D>(param.id) {
                self.grads.register(param.id, g * self.factor);
            }
        }
    }
    let mut n = Norm { grads, sum: 0.0 };
    module.visit(&mut n);
    let norm = n.sum.sqrt();
    if norm > max && norm.is_finite() {
        let mut s = Scale {
            grads,
            factor: max / norm,
        };
        module.visit(&mut s);
    }
    norm
}

/// The batch as tensors: `(vel, emb, inter, target)`.
pub fn batch_tensors(
    b: &Batch,
    cfg: &FeatureConfig,
    emb_dim: usize,
    device: &Device,
) -> (Tensor<3>, Tensor<3>, Tensor<3>, Tensor<4>) {
    let (n, t, h) = (b.batch, cfg.obs_steps, cfg.pred_steps);
    (
        Tensor::from_data(TensorData::new(b.vel.clone(), [n, t, 2]), device),
        Tensor::from_data(TensorData::new(b.emb.clone(), [n, t, emb_dim]), device),
        Tensor::from_data(
            TensorData::new(b.inter.clone(), [n, t, cfg.interaction_dim()]),
            device,
        ),
        Tensor::from_data(TensorData::new(b.target.clone(), [n, t, h, 2]), device),
    )
}

fn rmsprop(cfg: &TrainingConfig) -> ModuleOptimizer {
    RmsPropConfig::new()
        .with_alpha(cfg.rmsprop.alpha as f32)
        .with_momentum(cfg.rmsprop.momentum as f32)
        .with_epsilon(cfg.rmsprop.epsilon as f32)
        .init()
}

/// Pre-trains the map autoencoder on patches of the training tracks; returns the encoder.
pub fn train_autoencoder(
    cfg: &TrainingConfig,
    tracks: &Tracks,
    windows: &[WindowRef],
    maps: &BTreeMap<String, Arc<Map>>,
    device: &Device,
) -> Result<(MapEncoder, f64), PredictError> {
    let fc = &cfg.features;
    let at = &cfg.autoencoder_training;
    let mut cells = tracks.patch_keys(fc, windows);
    if cells.is_empty() {
        return Err(PredictError::Data(
            "no training positions for the map autoencoder".into(),
        ));
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(splitmix(cfg.seed ^ 0xAE));
    cells.shuffle(&mut rng);
    cells.truncate(at.max_patches.max(1));
    let mut patches = Vec::with_capacity(cells.len() * fc.patch_len());
    let mut buf = Vec::new();
    for key in &cells {
        patches.extend_from_slice(crate::data::patch_of(maps, fc, key, &mut buf)?);
    }
    let mut init = Init::new(splitmix(cfg.seed ^ 0xA0E), device);
    let mut ae = MapAutoencoder::new(&mut init, &cfg.model.autoencoder, fc.patch_cells)
        .map(&mut SequentialIds::default());
    let mut optim = rmsprop(cfg);
    let (n, per) = (cells.len(), fc.patch_len());
    let mut last = f64::NAN;
    for _ in 0..at.steps {
        let idx: Vec<usize> = (0..at.batch_size).map(|_| rng.random_range(0..n)).collect();
        let mut x = Vec::with_capacity(idx.len() * per);
        for &i in &idx {
            x.extend_from_slice(&patches[i * per..(i + 1) * per]);
        }
        let x = Tensor::<4>::from_data(
            TensorData::new(x, [idx.len(), 1, fc.patch_cells, fc.patch_cells]),
            device,
        );
        let y = ae.forward(x.clone());
        let mse = (y - x).square().mean();
        last = mse.clone().into_scalar::<f32>() as f64;
        let mut grads = GradientsParams::from_grads(mse.backward(), &ae);
        clip_global_norm(&ae, &mut grads, cfg.grad_clip_norm);
        ae = optim.step(at.learning_rate, ae, grads);
    }
    Ok((ae.encoder, last))
}

/// Validation metrics of a model: over all windows, and per map against the constant-velocity
/// forecast (the observed velocity of the last step held).
#[derive(Clone, Debug, PartialEq)]
pub struct ValidationReport {
    pub nll: f64,
    pub ade_m: f64,
    pub fde_m: f64,
    /// Per map: (windows, model FDE m, CVM FDE m).
    pub by_map: BTreeMap<String, (usize, f64, f64)>,
    /// The largest per-map ratio of the model's FDE to CVM's.
    pub worst_fde_ratio: f64,
}

/// Validation: deterministic forecasts (z = μ_q) of the windows' last steps — NLL, ADE and FDE
/// over all windows, and the per-map FDE of the model and of the constant-velocity forecast.
pub fn validate_maps(
    model: &Lbm,
    tracks: &Tracks,
    windows: &[WindowRef],
    cfg: &TrainingConfig,
    norm: &Normalisation,
    device: &Device,
) -> Result<ValidationReport, PredictError> {
    let fc = &cfg.features;
    let emb_dim = cfg.model.autoencoder.embedding;
    let (mut nll, mut ade, mut fde, mut n) = (0.0, 0.0, 0.0, 0usize);
    let mut by_map: BTreeMap<String, (usize, f64, f64)> = BTreeMap::new();
    let scale = norm.velocity_scale_mps * fc.dt_s;
    let (t, h) = (fc.obs_steps, fc.pred_steps);
    for chunk in windows.chunks(64) {
        let b = tracks.batch(fc, emb_dim, chunk)?;
        let (vel, emb, inter, target) = batch_tensors(&b, fc, emb_dim, device);
        let out = model.forward(vel, emb, inter, None);
        let mean = out.mean.narrow(1, t - 1, 1);
        let ls = out.log_sigma.narrow(1, t - 1, 1);
        let tgt = target.narrow(1, t - 1, 1);
        nll += loss::gaussian_nll(mean.clone(), ls, tgt.clone()).into_scalar::<f32>() as f64
            * chunk.len() as f64;
        let m: Vec<f32> = mean.into_data().iter::<f32>().collect();
        let g: Vec<f32> = tgt.into_data().iter::<f32>().collect();
        for (w, win) in chunk.iter().enumerate() {
            let (mut px, mut py, mut gx, mut gy, mut sum) = (0.0, 0.0, 0.0, 0.0, 0.0);
            // The observed velocity of the last step (what CVM holds), in the window's frame.
            let o = (w * t + t - 1) * 2;
            let (cx, cy) = (b.vel[o] as f64 * scale, b.vel[o + 1] as f64 * scale);
            for k in 0..h {
                let i = (w * h + k) * 2;
                px += m[i] as f64 * scale;
                py += m[i + 1] as f64 * scale;
                gx += g[i] as f64 * scale;
                gy += g[i + 1] as f64 * scale;
                let d = ((px - gx).powi(2) + (py - gy).powi(2)).sqrt();
                sum += d;
                if k == h - 1 {
                    fde += d;
                    let kk = h as f64;
                    let cvm_fde = ((cx * kk - gx).powi(2) + (cy * kk - gy).powi(2)).sqrt();
                    let e = by_map
                        .entry(tracks.tracks[win.track as usize].map.clone())
                        .or_default();
                    e.0 += 1;
                    e.1 += d;
                    e.2 += cvm_fde;
                }
            }
            ade += sum / h as f64;
        }
        n += chunk.len();
    }
    for e in by_map.values_mut() {
        let k = e.0.max(1) as f64;
        e.1 /= k;
        e.2 /= k;
    }
    let worst_fde_ratio = by_map
        .values()
        .map(|(_, l, c)| l / c.max(1e-9))
        .fold(0.0, f64::max);
    let n = n.max(1) as f64;
    Ok(ValidationReport {
        nll: nll / n,
        ade_m: ade / n,
        fde_m: fde / n,
        by_map,
        worst_fde_ratio,
    })
}

fn evenly_spaced(mut w: Vec<WindowRef>, max: usize) -> Vec<WindowRef> {
    if w.len() <= max || max == 0 {
        return w;
    }
    let step = w.len() as f64 / max as f64;
    let picked = (0..max).map(|i| w[(i as f64 * step) as usize]).collect();
    w.clear();
    picked
}

fn write_curve(path: &Path, curve: &[CurveRow]) -> Result<(), PredictError> {
    let mut s =
        String::from("step,loss,nll,kl,lr,beta,val_nll,val_ade_m,val_fde_m,val_worst_fde_ratio\n");
    let o = |v: Option<f64>| v.map(|x| format!("{x}")).unwrap_or_default();
    for r in curve {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            r.step,
            r.loss,
            r.nll,
            r.kl,
            r.lr,
            r.beta,
            o(r.val_nll),
            o(r.val_ade_m),
            o(r.val_fde_m),
            o(r.val_worst_fde_ratio)
        ));
    }
    write_atomic(path, s.as_bytes())
}

fn write_validation(path: &Path, curve: &[CurveRow]) -> Result<(), PredictError> {
    let mut s = String::from("step,map,windows,fde_m,cvm_fde_m,ratio\n");
    for r in curve {
        for (map, (n, l, c)) in &r.val_by_map {
            s.push_str(&format!(
                "{},{map},{n},{l:.4},{c:.4},{:.4}\n",
                r.step,
                l / c.max(1e-9)
            ));
        }
    }
    write_atomic(path, s.as_bytes())
}

fn save_checkpoint(
    dir: &Path,
    model: &Lbm,
    optim: &ModuleOptimizer,
    state: &CheckpointState,
) -> Result<(), PredictError> {
    let ck = dir.join(CHECKPOINT_DIR);
    std::fs::create_dir_all(&ck).map_err(|e| PredictError::io(&ck, e))?;
    // Files of this step, then the state naming them (written last): a run killed in between
    // resumes from the previous, still complete, checkpoint.
    let tag = format!("{:08}", state.step);
    save_module(model, &ck.join(format!("model-{tag}.safetensors")))?;
    let bytes = optim
        .into_bytes()
        .map_err(|e| PredictError::file(&ck, format!("cannot serialise the optimizer: {e:?}")))?;
    write_atomic(&ck.join(format!("optimizer-{tag}.bpk")), &bytes)?;
    let previous: Option<CheckpointState> = read_json(&ck.join("state.json")).ok();
    write_json(&ck.join("state.json"), state)?;
    if let Some(p) = previous
        && p.step != state.step
    {
        let old = format!("{:08}", p.step);
        let _ = std::fs::remove_file(ck.join(format!("model-{old}.safetensors")));
        let _ = std::fs::remove_file(ck.join(format!("optimizer-{old}.bpk")));
    }
    Ok(())
}

fn load_checkpoint(
    dir: &Path,
    model: Lbm,
    optim: ModuleOptimizer,
) -> Result<Option<(Lbm, ModuleOptimizer, CheckpointState)>, PredictError> {
    let ck = dir.join(CHECKPOINT_DIR);
    let sp = ck.join("state.json");
    if !sp.exists() {
        return Ok(None);
    }
    let state: CheckpointState = read_json(&sp)?;
    let tag = format!("{:08}", state.step);
    let model = load_module(model, &ck.join(format!("model-{tag}.safetensors")))?;
    let op = ck.join(format!("optimizer-{tag}.bpk"));
    let bytes = std::fs::read(&op).map_err(|e| PredictError::io(&op, e))?;
    let optim = optim
        .from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))
        .map_err(|e| PredictError::file(&op, format!("not an optimizer state: {e:?}")))?;
    Ok(Some((model, optim, state)))
}

/// Trains a model into `dir` (created if needed). A folder with a `config.json` is resumed if
/// the config is the same (else an error says so); `progress` is called after every step.
pub fn train(
    dir: &Path,
    data: TrainingData,
    cfg: &TrainingConfig,
    progress: &mut dyn FnMut(&Progress),
) -> Result<TrainReport, PredictError> {
    train_from(dir, data, cfg, None, progress)
}

/// Checks a fine-tuning start against `cfg` (its features, widths and weights id) and claims
/// `dir`: a folder with another run's configuration is refused (a run may be resumed with other
/// limits only); `cfg` is written there. The returned lock refuses a second training into the
/// folder while it lives.
fn claim_folder(
    dir: &Path,
    cfg: &TrainingConfig,
    init_model: Option<&InitModel>,
) -> Result<gracht_world::files::FileLock, PredictError> {
    cfg.validate()?;
    if let Some(im) = init_model {
        let cp = im.dir.join(CONFIG_FILE);
        if im.config.features != cfg.features {
            return Err(PredictError::file(
                &cp,
                "fine-tuning keeps the model's features: the training configuration's `features` differ from this model's",
            ));
        }
        if im.config.model != cfg.model {
            return Err(PredictError::file(
                &cp,
                "fine-tuning keeps the model's widths: the training configuration's `model` differs from this model's",
            ));
        }
        let id = im.weights_id();
        if cfg.fine_tuned_from.as_ref().map(|f| &f.weights_id) != Some(&id) {
            return Err(PredictError::config(
                "fine_tuned_from.weights_id",
                format!("must be the starting model's weights id {id}"),
            ));
        }
    } else if cfg.fine_tuned_from.is_some() {
        return Err(PredictError::config(
            "fine_tuned_from",
            "a run from fresh weights must not name a model it was fine-tuned from",
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| PredictError::io(dir, e))?;
    let lock_path = dir.join(LOCK_FILE);
    let lock = gracht_world::files::FileLock::try_acquire(
        &lock_path,
        gracht_world::files::LockKind::Exclusive,
    )?
    .ok_or_else(|| {
        PredictError::file(
            dir,
            format!(
                "another gracht process is training into this folder (it holds {}); wait for it to finish or use another folder",
                lock_path.display()
            ),
        )
    })?;
    let cfg_path = dir.join(CONFIG_FILE);
    if cfg_path.exists() {
        // A run may be resumed with other limits (steps, wall time), nothing else.
        let old: TrainingConfig = read_json(&cfg_path)?;
        let limits = |c: &TrainingConfig| TrainingConfig {
            max_steps: 0,
            max_wall_minutes: 0.0,
            ..c.clone()
        };
        if limits(&old) != limits(cfg) {
            return Err(PredictError::file(
                &cfg_path,
                "a run with another configuration is in this folder (only max_steps and max_wall_minutes may change on resume); use a new folder",
            ));
        }
    }
    write_json(&cfg_path, cfg)?;
    Ok(lock)
}

/// Synthetic moored and drifting boats, as a 1 Hz tracker sees them, added to the training
/// tracks of every training map (`[moored]`).
fn add_moored(
    data: &mut TrainingData,
    m: &MooredTracks,
    fc: &FeatureConfig,
    seed: u64,
) -> Result<(), PredictError> {
    let names: std::collections::BTreeSet<String> =
        data.train.tracks.iter().map(|t| t.map.clone()).collect();
    for (i, name) in names.iter().enumerate() {
        let recs = crate::synthetic::moored(
            &data.maps[name],
            name,
            m.tracks_per_map,
            m.duration_s,
            m.max_drift_mps,
            (m.clearance_min_m, m.clearance_max_m),
            m.quantum_m,
            MOORED_EXPERIMENT_BASE + (i as u64) * 1_000_000,
            0,
            splitmix(seed ^ splitmix(i as u64 + 0x300)),
        );
        data.train
            .tracks
            .extend(crate::data::tracks_from_records(&recs, fc, None)?.tracks);
    }
    Ok(())
}

/// The validation windows: evenly spaced up to `max_validation_windows`, over the whole split
/// (the NLL) or per map (the worst FDE ratio).
fn validation_windows(
    validation: &crate::data::Tracks,
    fc: &FeatureConfig,
    cfg: &TrainingConfig,
) -> Vec<WindowRef> {
    match cfg.validation_metric {
        ValidationMetric::Nll => evenly_spaced(
            validation.windows(fc, cfg.validation_stride),
            cfg.max_validation_windows,
        ),
        // Up to the limit of every map.
        ValidationMetric::WorstFdeRatio => {
            let mut by_map: BTreeMap<&str, Vec<WindowRef>> = BTreeMap::new();
            for w in validation.windows(fc, cfg.validation_stride) {
                by_map
                    .entry(validation.tracks[w.track as usize].map.as_str())
                    .or_default()
                    .push(w);
            }
            by_map
                .into_values()
                .flat_map(|w| evenly_spaced(w, cfg.max_validation_windows))
                .collect()
        }
    }
}

/// [`train`], starting from the weights, normalisation and map encoder of `init` when given
/// (fine-tuning): `cfg.features` and `cfg.model` must be `init`'s, and `cfg.fine_tuned_from`
/// its weights id.
pub fn train_from(
    dir: &Path,
    mut data: TrainingData,
    cfg: &TrainingConfig,
    init_model: Option<&InitModel>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<TrainReport, PredictError> {
    let _lock = claim_folder(dir, cfg, init_model)?;
    let started = Instant::now();
    let device = training_device();
    let report = |phase, step| Progress {
        phase,
        step,
        max_steps: cfg.max_steps,
        row: None,
        last_validation: None,
        elapsed_s: started.elapsed().as_secs_f64(),
    };
    progress(&report(Phase::Features, 0));
    let (norm, train_windows, val_windows) = prepare_windows(dir, &mut data, cfg, init_model)?;

    let plain = Device::flex();
    embed_windows(
        dir,
        &mut data,
        cfg,
        init_model,
        (&train_windows, &val_windows),
        &device,
        &mut |phase| progress(&report(phase, 0)),
    )?;

    let (mut model, mut optim, mut state, resumed_from) =
        start_model(dir, cfg, init_model, &device)?;
    let n_train = train_windows.len();
    let draw = MapDraw::new(cfg, &train_windows, &data.train)?;
    let per_epoch = n_train.div_ceil(cfg.batch_size);
    let mut order: Vec<usize> = Vec::new();
    let mut order_epoch = usize::MAX;
    let mut stopped_by = "max_steps".to_string();
    let mut last_val: Option<(f64, f64, f64)> = None;
    let loop_start = Instant::now();
    let first_step = state.step;
    while state.step < cfg.max_steps {
        let step = state.step;
        let epoch = step / per_epoch;
        if epoch != order_epoch {
            order = draw.epoch_order(cfg, epoch, n_train);
            order_epoch = epoch;
        }
        let within = step % per_epoch;
        let batch: Vec<WindowRef> = order
            [within * cfg.batch_size..((within + 1) * cfg.batch_size).min(n_train)]
            .iter()
            .map(|&i| train_windows[i])
            .collect();
        let mut row;
        (model, row) = train_step(model, &mut optim, &data.train, &batch, cfg, step, &device)?;
        state.step += 1;
        let mut stop = false;
        if state.step % cfg.eval_every == 0 || state.step == cfg.max_steps {
            let valid = model.valid();
            let v = validate_maps(&valid, &data.validation, &val_windows, cfg, &norm, &plain)?;
            last_val = Some((v.nll, v.ade_m, v.fde_m));
            if record_validation(dir, cfg, &valid, &v, &mut row, &mut state)? {
                stopped_by = "early stopping".into();
                stop = true;
            }
        }
        if cfg.max_wall_minutes > 0.0
            && started.elapsed().as_secs_f64() > cfg.max_wall_minutes * 60.0
        {
            stopped_by = "max_wall_minutes".into();
            stop = true;
        }
        state.curve.push(row.clone());
        if state.step % cfg.checkpoint_every == 0 || stop || state.step == cfg.max_steps {
            save_checkpoint(dir, &model, &optim, &state)?;
            write_curve(&dir.join(CURVE_FILE), &state.curve)?;
            write_validation(&dir.join(VALIDATION_FILE), &state.curve)?;
        }
        progress(&Progress {
            phase: Phase::Training,
            step: state.step,
            max_steps: cfg.max_steps,
            row: Some(row),
            last_validation: last_val,
            elapsed_s: started.elapsed().as_secs_f64(),
        });
        if stop {
            break;
        }
    }
    if !dir.join(MODEL_FILE).exists() {
        save_module(&model.valid(), &dir.join(MODEL_FILE))?;
    }
    crate::checksums::seal(dir)?;
    let done = state.step - first_step;
    Ok(TrainReport {
        steps: state.step,
        best_step: state.best_step,
        best_val_nll: state.best_val_nll,
        stopped_by,
        resumed_from,
        train_windows: n_train,
        validation_windows: val_windows.len(),
        ms_per_step: if done > 0 {
            loop_start.elapsed().as_secs_f64() * 1e3 / done as f64
        } else {
            0.0
        },
    })
}

/// The features of both splits (moored boats added, the normalisation computed or the starting
/// model's, and written) and their windows; no window in either split is an error.
fn prepare_windows(
    dir: &Path,
    data: &mut TrainingData,
    cfg: &TrainingConfig,
    init_model: Option<&InitModel>,
) -> Result<(Normalisation, Vec<WindowRef>, Vec<WindowRef>), PredictError> {
    let fc = &cfg.features;
    data.train.check_maps(&data.maps)?;
    data.validation.check_maps(&data.maps)?;
    if let Some(m) = &cfg.moored {
        add_moored(data, m, fc, cfg.seed)?;
    }
    let norm = match init_model {
        Some(im) => im.normalisation.clone(),
        None => data.train.normalisation(fc)?,
    };
    write_json(&dir.join(NORMALISATION_FILE), &norm)?;
    data.train.compute_features(fc, &norm);
    data.validation.compute_features(fc, &norm);
    let train_windows = data.train.windows(fc, cfg.train_stride);
    let val_windows = validation_windows(&data.validation, fc, cfg);
    if train_windows.is_empty() {
        return Err(PredictError::Data(format!(
            "no training windows: every training track is shorter than {} grid steps ({:.1} s)",
            fc.obs_steps + fc.pred_steps + 1,
            (fc.obs_steps + fc.pred_steps) as f64 * fc.dt_s
        )));
    }
    if val_windows.is_empty() {
        return Err(PredictError::Data(
            "no validation windows: the validation split has no track long enough".into(),
        ));
    }
    Ok((norm, train_windows, val_windows))
}

/// The frozen map encoder — the starting model's, or pre-trained once (kept on resume) — and
/// both splits' windows embedded with it; `phase` is told when each part starts.
fn embed_windows(
    dir: &Path,
    data: &mut TrainingData,
    cfg: &TrainingConfig,
    init_model: Option<&InitModel>,
    (train_windows, val_windows): (&[WindowRef], &[WindowRef]),
    device: &Device,
    phase: &mut dyn FnMut(Phase),
) -> Result<(), PredictError> {
    let fc = &cfg.features;
    let emb_dim = cfg.model.autoencoder.embedding;
    let plain = Device::flex();
    let enc_path = dir.join(ENCODER_FILE);
    if let Some(im) = init_model {
        write_atomic(&enc_path, &im.encoder)?;
    } else if !enc_path.exists() {
        phase(Phase::Autoencoder);
        let (enc, _mse) = train_autoencoder(cfg, &data.train, train_windows, &data.maps, device)?;
        save_module(&enc, &enc_path)?;
    }
    let encoder = load_module(
        MapAutoencoder::new(
            &mut Init::new(0, &plain),
            &cfg.model.autoencoder,
            fc.patch_cells,
        )
        .encoder,
        &enc_path,
    )?;
    phase(Phase::Embedding);
    data.train
        .embed(&encoder, &data.maps, fc, emb_dim, train_windows, &plain)?;
    data.validation
        .embed(&encoder, &data.maps, fc, emb_dim, val_windows, &plain)?;
    Ok(())
}

/// The predictor and its optimizer — fresh, the starting model's weights, or the checkpoint's —
/// with the training state and the step resumed from.
fn start_model(
    dir: &Path,
    cfg: &TrainingConfig,
    init_model: Option<&InitModel>,
    device: &Device,
) -> Result<(Lbm, ModuleOptimizer, CheckpointState, Option<usize>), PredictError> {
    let mut init = Init::new(cfg.seed, device);
    let model = Lbm::new(&mut init, &cfg.model, &cfg.features);
    let model = match init_model {
        Some(im) => load_module_bytes(model, im.model.clone(), &im.dir.join(MODEL_FILE))?,
        None => model,
    };
    let optim = rmsprop(cfg);
    Ok(match load_checkpoint(dir, model.clone(), optim.clone())? {
        Some((m, o, s)) => {
            let step = s.step;
            (m, o, s, Some(step))
        }
        None => (
            model,
            optim,
            CheckpointState {
                step: 0,
                best_val_nll: f64::INFINITY,
                best_step: 0,
                evals_without_improvement: 0,
                curve: Vec::new(),
            },
            None,
        ),
    })
}

/// How an epoch's windows are drawn: the training windows' indices map by map (for
/// `balance_maps`) and, with map weights, the cumulative weights of those maps (empty: all weigh
/// the same, the draw of the runs before map weights existed).
struct MapDraw {
    by_map: Vec<Vec<usize>>,
    cumulative: Vec<f64>,
}

impl MapDraw {
    fn new(
        cfg: &TrainingConfig,
        windows: &[WindowRef],
        tracks: &Tracks,
    ) -> Result<Self, PredictError> {
        let map_of = |w: &WindowRef| tracks.tracks[w.track as usize].map.as_str();
        let by_map: Vec<Vec<usize>> = {
            let mut m: BTreeMap<&str, Vec<usize>> = Default::default();
            for (i, w) in windows.iter().enumerate() {
                m.entry(map_of(w)).or_default().push(i);
            }
            m.into_values().collect()
        };
        if cfg.map_weights.is_empty() {
            return Ok(Self {
                by_map,
                cumulative: Vec::new(),
            });
        }
        let names: Vec<&str> = windows
            .iter()
            .map(map_of)
            .collect::<std::collections::BTreeSet<&str>>()
            .into_iter()
            .collect();
        if let Some(k) = cfg
            .map_weights
            .keys()
            .find(|k| !names.contains(&k.as_str()))
        {
            return Err(PredictError::config(
                &format!("map_weights.{k}"),
                format!(
                    "no training windows on map `{k}` (the training maps: {})",
                    names.join(", ")
                ),
            ));
        }
        let cumulative = names
            .iter()
            .scan(0.0, |acc, n| {
                *acc += cfg.map_weights.get(*n).copied().unwrap_or(1.0);
                Some(*acc)
            })
            .collect();
        Ok(Self { by_map, cumulative })
    }

    /// The order of the `n` windows in `epoch`, drawn from the seed and the epoch.
    fn epoch_order(&self, cfg: &TrainingConfig, epoch: usize, n: usize) -> Vec<usize> {
        let mut rng =
            Xoshiro256PlusPlus::seed_from_u64(splitmix(cfg.seed ^ splitmix(epoch as u64 + 1)));
        let by_map = &self.by_map;
        if cfg.balance_maps && self.cumulative.is_empty() {
            (0..n)
                .map(|_| {
                    let m = &by_map[rng.random_range(0..by_map.len())];
                    m[rng.random_range(0..m.len())]
                })
                .collect()
        } else if cfg.balance_maps {
            let total = self.cumulative.last().copied().unwrap_or(1.0);
            (0..n)
                .map(|_| {
                    let u = rng.random_range(0.0..total);
                    let mi = self
                        .cumulative
                        .partition_point(|&c| c <= u)
                        .min(by_map.len() - 1);
                    let m = &by_map[mi];
                    m[rng.random_range(0..m.len())]
                })
                .collect()
        } else {
            let mut order: Vec<usize> = (0..n).collect();
            order.shuffle(&mut rng);
            order
        }
    }
}

/// One optimizer step on `batch` (its latent noise drawn from the seed and the step): the model
/// after it and the curve row of its losses.
fn train_step(
    model: Lbm,
    optim: &mut ModuleOptimizer,
    train: &Tracks,
    batch: &[WindowRef],
    cfg: &TrainingConfig,
    step: usize,
    device: &Device,
) -> Result<(Lbm, CurveRow), PredictError> {
    let fc = &cfg.features;
    let emb_dim = cfg.model.autoencoder.embedding;
    let b = train.batch(fc, emb_dim, batch)?;
    let (vel, emb, inter, target) = batch_tensors(&b, fc, emb_dim, device);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(splitmix(
        cfg.seed ^ 0x5EED_0000_0000 ^ splitmix(step as u64),
    ));
    let z = cfg.model.latent;
    let eps: Vec<f32> = (0..b.batch * fc.obs_steps * z)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let eps = Tensor::<3>::from_data(TensorData::new(eps, [b.batch, fc.obs_steps, z]), device);
    let out = model.forward(vel, emb, inter, Some(eps));
    let beta = cfg.kl.at(step);
    let lr = cfg.learning_rate.at(step);
    let l = loss::loss(
        out,
        target,
        beta,
        cfg.l2,
        &model,
        cfg.loss_on_last_step_only,
    );
    let (total, nll, kl) = (
        l.total.clone().into_scalar::<f32>() as f64,
        l.nll.into_scalar::<f32>() as f64,
        l.kl.into_scalar::<f32>() as f64,
    );
    if !total.is_finite() {
        return Err(PredictError::Data(format!(
            "the loss became {total} at step {step} (nll {nll}, kl {kl}); lower the learning rate"
        )));
    }
    let mut grads = GradientsParams::from_grads(l.total.backward(), &model);
    clip_global_norm(&model, &mut grads, cfg.grad_clip_norm);
    let model = optim.step(lr, model, grads);
    let row = CurveRow {
        step: step + 1,
        loss: total,
        nll,
        kl,
        lr,
        beta,
        val_nll: None,
        val_ade_m: None,
        val_fde_m: None,
        val_worst_fde_ratio: None,
        val_by_map: BTreeMap::new(),
    };
    Ok((model, row))
}

/// A validation's metrics into the step's curve row; a better score saves the model (and its
/// checksums). Returns whether early stopping ends the run.
fn record_validation(
    dir: &Path,
    cfg: &TrainingConfig,
    valid: &Lbm,
    v: &ValidationReport,
    row: &mut CurveRow,
    state: &mut CheckpointState,
) -> Result<bool, PredictError> {
    row.val_nll = Some(v.nll);
    row.val_ade_m = Some(v.ade_m);
    row.val_fde_m = Some(v.fde_m);
    row.val_worst_fde_ratio = Some(v.worst_fde_ratio);
    row.val_by_map = v.by_map.clone();
    let score = match cfg.validation_metric {
        ValidationMetric::Nll => v.nll,
        ValidationMetric::WorstFdeRatio => v.worst_fde_ratio,
    };
    if score < state.best_val_nll {
        state.best_val_nll = score;
        state.best_step = state.step;
        state.evals_without_improvement = 0;
        save_module(valid, &dir.join(MODEL_FILE))?;
        crate::checksums::seal(dir)?;
        return Ok(false);
    }
    state.evals_without_improvement += 1;
    Ok(state.step >= cfg.min_steps && state.evals_without_improvement >= cfg.patience)
}

/// The curve rows of a model folder's `curve.csv` (for tests and reports).
pub fn read_curve(dir: &Path) -> Result<Vec<(usize, f64)>, PredictError> {
    let p: PathBuf = dir.join(CURVE_FILE);
    let text = gracht_world::files::read_text(&p)?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let mut f = line.split(',');
        let (Some(s), Some(l)) = (f.next(), f.next()) else {
            return Err(PredictError::file(
                &p,
                format!("line {}: too few fields", i + 1),
            ));
        };
        let s = s
            .parse()
            .map_err(|_| PredictError::file(&p, format!("line {}: bad step", i + 1)))?;
        let l = l
            .parse()
            .map_err(|_| PredictError::file(&p, format!("line {}: bad loss", i + 1)))?;
        out.push((s, l));
    }
    Ok(out)
}
